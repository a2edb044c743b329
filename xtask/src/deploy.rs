//! `cargo xtask test --deploy`: the Slurm recipe on a real Slurm.
//!
//! Starts a one-node cluster from Debian's packages (`slurm-wlm`, `munge`;
//! installed with `apt-get` when they are missing and the user is root,
//! otherwise the step is skipped with the reason), in a directory of its own
//! under `target/deploy-test` with its own `slurm.conf` (`SLURM_CONF`), so no
//! system configuration is touched. Then, as a user would:
//!
//! 1. `deploy/slurm-submit.sh` submits a small campaign (8 runs of both laws
//!    on a 20 s horizon, 4 shards) from a directory outside the repository:
//!    the array job and the merge that waits for it. The merged directory is
//!    the unsharded campaign's, byte for byte.
//! 2. A task that fails (its shard's output path is a file) holds the merge
//!    back (`DependencyNeverSatisfied`); the held merge is cancelled, the
//!    task resubmitted alone (`ALV_RESUBMIT`), and the new merge gives the
//!    same bytes.
//!
//! The tool is the one the docs install, `cargo install --path alv-pitch-cli`
//! (into `target/install`, checked to be the `alv-pitch` on the PATH and to
//! run, before Slurm is looked for), and the recipes call it from the PATH.
//! The daemons started here are stopped at the end, whatever the outcome.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch_cli::campaign::CAMPAIGN_FILES;

use crate::test::{failed, run, Failed};

/// The small campaign flown (the recipe's defaults are 100 000 runs in 16
/// shards; the bytes do not depend on the size).
const CAMPAIGN: [(&str, &str); 4] = [
    ("ALV_RUNS", "8"),
    ("ALV_SEED", "7"),
    ("ALV_SHARDS", "4"),
    ("ALV_LAW", "both"),
];

/// The output of `cmd`, trimmed, or `None` when it cannot run or fails.
fn output(cmd: &mut Command) -> Option<String> {
    let o = cmd.stderr(Stdio::null()).output().ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// Whether the user is root.
fn is_root() -> bool {
    output(Command::new("id").arg("-u")).as_deref() == Some("0")
}

/// Makes sure `sbatch`, `slurmctld`, `slurmd` and `munged` exist: installs
/// Debian's packages when root. `Err(reason)` to skip.
fn ensure_packages() -> Result<(), String> {
    let have = |p: &str| output(Command::new("sh").args(["-c", &format!("command -v {p}")])).is_some();
    let all = || {
        ["sbatch", "slurmctld", "slurmd", "munged"]
            .iter()
            .all(|p| have(p))
    };
    if all() {
        return Ok(());
    }
    if !is_root() || !have("apt-get") {
        return Err(
            "Slurm (sbatch, slurmctld, slurmd, munged) is not installed, and installing \
                    Debian's slurm-wlm and munge needs root and apt-get"
                .into(),
        );
    }
    eprintln!("xtask test --deploy: apt-get install slurm-wlm munge");
    let ok = Command::new("apt-get")
        .env("DEBIAN_FRONTEND", "noninteractive")
        .args([
            "install",
            "-y",
            "-q",
            "--no-install-recommends",
            "slurm-wlm",
            "munge",
        ])
        .status()
        .is_ok_and(|s| s.success());
    if ok && all() {
        Ok(())
    } else {
        Err("apt-get install slurm-wlm munge failed".into())
    }
}

/// The daemons this step started (in the foreground, `-D`: children of this
/// process), stopped when dropped.
struct Cluster {
    conf: PathBuf,
    daemons: Vec<Child>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for d in &mut self.daemons {
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

impl Cluster {
    /// Starts munge (if it is not running) and a one-node Slurm in `dir`.
    fn start(dir: &Path) -> Result<Self, Failed> {
        let host =
            output(Command::new("hostname").arg("-s")).ok_or_else(|| failed("hostname -s failed", 1))?;
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        std::fs::create_dir_all(dir.join("spool"))
            .map_err(|e| failed(format!("{}: {e}", dir.display()), 1))?;
        std::fs::create_dir_all(dir.join("state"))
            .map_err(|e| failed(format!("{}: {e}", dir.display()), 1))?;
        let d = dir.display();
        let conf = dir.join("slurm.conf");
        let text = format!(
            "ClusterName=vsc-test\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nCredType=cred/munge\nProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
             ReturnToService=2\nMpiDefault=none\nJobCompType=jobcomp/none\n\
             AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmdSpoolDir={d}/spool\nStateSaveLocation={d}/state\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             NodeName={host} CPUs={cpus} State=UNKNOWN\n\
             PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP\n"
        );
        std::fs::write(&conf, text).map_err(|e| failed(format!("{}: {e}", conf.display()), 1))?;
        let mut cluster = Cluster {
            conf,
            daemons: Vec::new(),
        };
        let munge_up = || output(Command::new("sh").args(["-c", "munge -n | unmunge"])).is_some();
        if !munge_up() {
            let _ = std::fs::create_dir_all("/run/munge");
            let _ = Command::new("chown").args(["munge:munge", "/run/munge"]).status();
            run(
                "munged",
                Command::new("runuser").args(["-u", "munge", "--", "munged"]),
            )?;
            wait_for("munge", Duration::from_secs(10), munge_up)?;
        }
        for daemon in ["slurmctld", "slurmd"] {
            let child = Command::new(daemon)
                .args(["-D", "-f"])
                .arg(&cluster.conf)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .map_err(|e| failed(format!("cannot start {daemon}: {e}"), 1))?;
            cluster.daemons.push(child);
        }
        let idle = || {
            output(cluster.slurm("sinfo").args(["-h", "-o", "%T"]))
                .is_some_and(|s| s.lines().any(|l| l.starts_with("idle")))
        };
        wait_for("the node to be idle (sinfo)", Duration::from_secs(60), idle)?;
        Ok(cluster)
    }

    /// A Slurm client command on this cluster.
    fn slurm(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// The reason `squeue` gives for job `id` (`None` once it has left the queue).
    fn queued(&self, id: &str) -> Option<String> {
        output(self.slurm("squeue").args(["-h", "-j", id, "-o", "%T %r"])).filter(|s| !s.is_empty())
    }
}

/// Polls `ok` every 200 ms until it holds or `limit` passes.
fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) -> Result<(), Failed> {
    let start = Instant::now();
    while !ok() {
        if start.elapsed() > limit {
            return Err(failed(
                format!("xtask test --deploy: timed out waiting for {what}"),
                1,
            ));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Ok(())
}

/// Runs `deploy/slurm-submit.sh OUT` in `work` and returns the merge job's id.
fn submit(
    cluster: &Cluster,
    root: &Path,
    work: &Path,
    env: &[(&str, String)],
    out: &str,
) -> Result<String, Failed> {
    let mut cmd = cluster.slurm("bash");
    cmd.current_dir(work)
        .env_remove("ALV_PITCH")
        .arg(root.join("deploy/slurm-submit.sh"))
        .arg(out);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd
        .output()
        .map_err(|e| failed(format!("cannot run deploy/slurm-submit.sh: {e}"), 1))?;
    if !o.status.success() {
        return Err(failed(
            format!(
                "deploy/slurm-submit.sh {out} failed ({}): {}",
                o.status,
                String::from_utf8_lossy(&o.stderr).trim()
            ),
            1,
        ));
    }
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    text.lines()
        .find_map(|l| l.strip_prefix("merge "))
        .map(str::to_string)
        .ok_or_else(|| failed(format!("deploy/slurm-submit.sh printed no merge id: {text}"), 1))
}

/// Checks that every file of `dir` is the unsharded campaign's.
fn same_bytes(work: &Path, dir: &str) -> Result<(), Failed> {
    for f in CAMPAIGN_FILES {
        let (a, b) = (work.join(dir).join(f), work.join("whole").join(f));
        let same = matches!((std::fs::read(&a), std::fs::read(&b)), (Ok(x), Ok(y)) if x == y);
        if !same {
            return Err(failed(
                format!(
                    "xtask test --deploy: {} is not the unsharded campaign's {f}",
                    a.display()
                ),
                1,
            ));
        }
    }
    Ok(())
}

/// `cargo install --path alv-pitch-cli` into `target/install` (the binary
/// the recipes call, as the docs install it; the workspace's target
/// directory, so the release artifacts of the wheel's build are reused),
/// then checks that `alv-pitch` on the PATH is that binary and runs.
/// Returns the PATH with its `bin` first.
fn install(cargo: &str, root: &Path, target: &Path) -> Result<String, Failed> {
    let prefix = target.join("install");
    run(
        "cargo install --path alv-pitch-cli",
        Command::new(cargo)
            .current_dir(root)
            .args([
                "install",
                "--quiet",
                "--locked",
                "--force",
                "--path",
                "alv-pitch-cli",
                "--root",
            ])
            .arg(&prefix)
            .arg("--target-dir")
            .arg(target),
    )?;
    let bin = prefix.join("bin");
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let found = output(
        Command::new("sh")
            .env("PATH", &path)
            .args(["-c", "command -v alv-pitch"]),
    );
    if found.as_deref() != Some(bin.join("alv-pitch").to_string_lossy().as_ref()) {
        return Err(failed(
            format!(
                "xtask test --deploy: alv-pitch on the PATH is {found:?}, not the one installed in {}",
                bin.display()
            ),
            1,
        ));
    }
    let version = output(Command::new("alv-pitch").env("PATH", &path).arg("--version")).unwrap_or_default();
    let want = format!("alv-pitch {}", env!("CARGO_PKG_VERSION"));
    if version != want {
        return Err(failed(
            format!("xtask test --deploy: the installed alv-pitch --version says {version:?}, not {want:?}"),
            1,
        ));
    }
    eprintln!("xtask test --deploy: `cargo install --path alv-pitch-cli` put {want} on the PATH");
    Ok(path)
}

/// The step: `cargo install` of the tool, then the Slurm recipe calling it
/// from the PATH; the Slurm part is skipped (with its reason, exit 0) when
/// Slurm cannot be had.
pub fn main(cargo: &str, root: &Path, target: &Path) -> Result<(), Failed> {
    let path = install(cargo, root, target)?;
    if let Err(why) = ensure_packages() {
        eprintln!("xtask test --deploy: skipped: {why}");
        return Ok(());
    }
    if !is_root() {
        eprintln!(
            "xtask test --deploy: skipped: starting slurmctld and slurmd as a one-node cluster needs root"
        );
        return Ok(());
    }
    let base = target.join("deploy-test");
    let _ = std::fs::remove_dir_all(&base);
    let work = base.join("work");
    std::fs::create_dir_all(&work).map_err(|e| failed(format!("{}: {e}", work.display()), 1))?;
    let cluster = Cluster::start(&base.join("slurm"))?;
    // The scenario: the defaults on a 20 s horizon (the file a user would
    // write: the commented default with one line changed).
    let short: Vec<&str> = DEFAULT_TOML
        .lines()
        .map(|l| {
            if l.starts_with("horizon = ") {
                "horizon = 20.0"
            } else {
                l
            }
        })
        .collect();
    if short.iter().filter(|l| **l == "horizon = 20.0").count() != 1 {
        return Err(failed(
            "xtask test --deploy: the default scenario has no one `horizon = ` line",
            1,
        ));
    }
    std::fs::write(work.join("s.toml"), short.join("\n") + "\n")
        .map_err(|e| failed(format!("s.toml: {e}"), 1))?;
    run(
        "the unsharded campaign",
        Command::new("alv-pitch")
            .env("PATH", &path)
            .current_dir(&work)
            .args([
                "--scenario",
                "s.toml",
                "monte-carlo",
                "--law",
                "both",
                "--runs",
                "8",
                "--seed",
                "7",
                "--out",
                "whole",
            ]),
    )?;
    let mut env: Vec<(&str, String)> = CAMPAIGN.iter().map(|(k, v)| (*k, v.to_string())).collect();
    env.push(("ALV_SCENARIO", "s.toml".into()));
    // The recipes call `alv-pitch` on the PATH (ALV_PITCH unset): the
    // installed one; sbatch passes the submitting environment to the jobs.
    env.push(("PATH", path));
    let limit = Duration::from_secs(180);
    // 1. The recipe as a user submits it.
    let merge = submit(&cluster, root, &work, &env, "campaign")?;
    wait_for("the merge job", limit, || cluster.queued(&merge).is_none())?;
    same_bytes(&work, "campaign")?;
    eprintln!("xtask test --deploy: 4 shards and their merge on Slurm: the unsharded campaign's bytes");
    // 2. A failed task holds the merge back; resubmitted, the same bytes.
    std::fs::create_dir_all(work.join("retry.shards"))
        .map_err(|e| failed(format!("retry.shards: {e}"), 1))?;
    std::fs::write(work.join("retry.shards/3"), "in the way\n")
        .map_err(|e| failed(format!("retry.shards/3: {e}"), 1))?;
    let held = submit(&cluster, root, &work, &env, "retry")?;
    wait_for("the merge to be held by the failed task", limit, || {
        cluster
            .queued(&held)
            .is_some_and(|s| s.contains("DependencyNeverSatisfied"))
    })?;
    if work.join("retry").exists() {
        return Err(failed("xtask test --deploy: a merge ran after a failed task", 1));
    }
    let log = std::fs::read_to_string(work.join("retry.logs/shard-2.log")).unwrap_or_default();
    if !log.contains("is not a directory") {
        return Err(failed(
            format!("xtask test --deploy: task 2's log does not say why it failed: {log}"),
            1,
        ));
    }
    run("scancel the held merge", cluster.slurm("scancel").arg(&held))?;
    std::fs::remove_file(work.join("retry.shards/3"))
        .map_err(|e| failed(format!("retry.shards/3: {e}"), 1))?;
    env.push(("ALV_RESUBMIT", "2".into()));
    let merge = submit(&cluster, root, &work, &env, "retry")?;
    wait_for("the merge after the resubmitted task", limit, || {
        cluster.queued(&merge).is_none()
    })?;
    same_bytes(&work, "retry")?;
    eprintln!(
        "xtask test --deploy: a failed task held the merge back; resubmitted alone, the unsharded campaign's bytes"
    );
    drop(cluster);
    Ok(())
}
