"""The Kubernetes recipe, read by a YAML parser (PyYAML, which Dask brings):
what a cluster would take from deploy/k8s-campaign.yaml, checked as far as
this machine allows (there is no cluster here: docs/campaigns.md says so).
Its pod's command, as the parser reads it, runs the Slurm task's command
line (deploy/shard.sh) with a stand-in ``alv-pitch``."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DEPLOY = ROOT / "deploy"


def yaml_or_skip():
    try:
        import yaml
    except ImportError as e:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"PyYAML is not installed ({e}); the test extras (dask) bring it")
    return yaml


@pytest.fixture(scope="module")
def job():
    yaml = yaml_or_skip()
    docs = [d for d in yaml.safe_load_all((DEPLOY / "k8s-campaign.yaml").read_text()) if d is not None]
    assert len(docs) == 1, "one document: the Job"
    return docs[0]


def test_the_manifest_is_an_indexed_job_of_one_pod_a_shard(job):
    assert job["apiVersion"] == "batch/v1" and job["kind"] == "Job"
    spec = job["spec"]
    assert spec["completionMode"] == "Indexed"
    assert spec["completions"] == spec["parallelism"] == 16
    pod = spec["template"]["spec"]
    assert pod["restartPolicy"] == "Never", "a failed shard is retried by the Job (backoffLimit), not in place"
    (c,) = pod["containers"]
    # The shard count in the command is the Job's completions.
    assert c["command"][:2] == ["sh", "-c"]
    assert c["command"][2] == f'exec sh /config/shard.sh "$JOB_COMPLETION_INDEX" {spec["completions"]}'
    # Every variable it sets is one shard.sh reads, as a string.
    env = {e["name"]: e["value"] for e in c["env"]}
    read = (DEPLOY / "shard.sh").read_text()
    for name, value in env.items():
        assert "${" + name in read or "$" + name in read, name
        assert isinstance(value, str), (name, value)
    # The threads are the cores the pod asks for.
    assert env["ALV_THREADS"] == str(c["resources"]["requests"]["cpu"])
    # The scenario and the shards are on the volumes mounted.
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    volumes = {v["name"]: v for v in pod["volumes"]}
    assert set(mounts) == set(volumes)
    assert env["ALV_SCENARIO"].startswith(mounts["config"] + "/")
    assert env["ALV_SHARDS_DIR"].startswith(mounts["results"] + "/")
    assert volumes["config"]["configMap"]["name"] == "alv-campaign"
    assert "persistentVolumeClaim" in volumes["results"]


def test_the_pod_runs_the_slurm_tasks_command_line(job, tmp_path):
    stub = tmp_path / "bin" / "alv-pitch"
    stub.parent.mkdir()
    stub.write_text('#!/bin/sh\necho "$@"\n')
    stub.chmod(0o755)
    (c,) = job["spec"]["template"]["spec"]["containers"]
    env = {e["name"]: e["value"] for e in c["env"]}
    base = {"PATH": f"{stub.parent}:{os.environ['PATH']}"}
    command = [*c["command"][:2], c["command"][2].replace("/config/shard.sh", str(DEPLOY / "shard.sh"))]
    for index, shard in [("0", "1/16"), ("7", "8/16"), ("15", "16/16")]:
        pod = subprocess.run(command, env={**base, **env, "JOB_COMPLETION_INDEX": index},
                             capture_output=True, text=True, cwd=tmp_path)
        assert pod.returncode == 0, pod.stderr
        slurm = subprocess.run(
            ["bash", str(DEPLOY / "slurm-campaign.sh")],
            env={**base, **env, "ALV_DEPLOY": str(DEPLOY), "SLURM_ARRAY_TASK_ID": index,
                 "SLURM_ARRAY_TASK_COUNT": "16", "SLURM_CPUS_PER_TASK": "2"},
            capture_output=True, text=True, cwd=tmp_path,
        )
        assert slurm.returncode == 0, slurm.stderr
        assert pod.stdout == slurm.stdout, "the two recipes differ"
        assert f"--shard {shard} " in pod.stdout and "--scenario /config/scenario.toml" in pod.stdout
