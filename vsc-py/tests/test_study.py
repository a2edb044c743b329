"""The study from Python: the same numbers, columns and messages as the CLI."""

import json
import math
import subprocess

import numpy as np
import pytest

import vsc
from vsc import alv

# The rows of the reproduction table (alv_pitch::cases), as TOML paths.
CASES = [
    ("csm_paper", "csm", {}),
    ("csm_rho_0.1", "csm", {"csm.rho": 0.1}),
    ("dsm_default", "dsm", {}),
    ("dsm_variant_a", "dsm", {"dsm.variant": "a"}),
    ("dsm_paper_rho", "dsm", {"dsm.variant": "a", "dsm.rho": 1.0}),
    ("dsm_paper_wn", "dsm", {"dsm.wn": 20.0 * math.pi}),
    ("dsm_rate_all_poles", "dsm", {"dsm.reading": "rate_all_poles"}),
    ("dsm_wn_2", "dsm", {"dsm.wn": 2.0}),
    ("dsm_wn_20", "dsm", {"dsm.wn": 20.0}),
    ("dsm_wn_30", "dsm", {"dsm.wn": 30.0}),
]


def toml_value(v):
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v)


def cli_metrics(binary, law, sets):
    args = [binary, "simulate", "--law", law, "--metrics", "-"]
    for k, v in sets.items():
        args += ["--set", f"{k}={toml_value(v)}"]
    out = subprocess.run(args, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def cli_table(binary, csv, *args):
    """Runs the command-line tool with `args` and reads the CSV it wrote to
    `csv`: the column names and the rows, each a list of fields."""
    subprocess.run([binary, *args], check=True, capture_output=True)
    header, *rows = csv.read_text().splitlines()
    return header.split(","), [r.split(",") for r in rows]


def same_bits(a, b):
    """Equal, with floats compared by their bits (NaN equal to NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_bits(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("case,law,sets", CASES, ids=[c[0] for c in CASES])
def test_every_case_of_the_table_equals_the_cli_to_the_last_bit(alv_pitch, case, law, sets):
    sc = alv.Scenario()
    for k, v in sets.items():
        sc.set(k, v)
    metrics, trace = alv.simulate(sc, law, every=0)
    assert trace == {}
    cli = cli_metrics(alv_pitch, law, sets)
    assert same_bits(metrics, cli), (metrics, cli)


def test_the_trace_has_the_cli_columns_and_values(alv_pitch, tmp_path):
    out = tmp_path / "trace.csv"
    names, rows = cli_table(
        alv_pitch, out, "simulate", "--law", "dsm", "--out", str(out), "--every-steps", "500", "--metrics", str(tmp_path / "m.json")
    )
    _, trace = alv.simulate(alv.Scenario(), "dsm", every=500)
    assert list(trace) == names
    assert names[:3] == ["t_s", "theta_c_rad", "theta_rad"]
    assert all(isinstance(v, np.ndarray) and v.dtype == np.float64 for v in trace.values())
    table = np.array([[float(x) for x in r] for r in rows])
    for j, n in enumerate(names):
        np.testing.assert_array_equal(trace[n], table[:, j], err_msg=n)
    # pandas takes it in one line: a dict of equal-length columns.
    assert len({len(v) for v in trace.values()}) == 1


def test_scenario_set_get_toml_round_trip():
    sc = alv.Scenario()
    sc.set("dsm.wn", 8)
    assert sc.get("dsm.wn") == 8.0
    sc.set("dsm.variant", "a")
    assert sc.get("dsm.variant") == "a"
    again = alv.Scenario.from_toml(sc.to_toml())
    assert again == sc
    assert alv.Scenario.from_toml("[dsm]\nwn = 8.0\nvariant = 'a'\n") == sc
    assert "[dsm]" in alv.Scenario.default_toml()


def test_a_scenario_file_is_read_as_the_cli_reads_it(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[csm]\nrho = 0.1\n")
    assert alv.Scenario.from_file(p).get("csm.rho") == 0.1
    with pytest.raises(vsc.InputError, match="cannot read the scenario"):
        alv.Scenario.from_file(tmp_path / "missing.toml")
    with pytest.raises(vsc.InputError, match="is a directory"):
        alv.Scenario.from_file(tmp_path)


def test_design_matches_the_cli(alv_pitch):
    out = subprocess.run([alv_pitch, "design", "--at", "30"], capture_output=True, text=True, check=True)
    cli = json.loads(out.stdout)
    d = alv.design(alv.Scenario(), 30.0)
    assert d["t"] == cli["t"] and d["held"] == cli["held"]
    assert isinstance(d["poles"], np.ndarray)
    np.testing.assert_array_equal(d["poles"], np.array(cli["poles"], dtype=float))
    assert d["cond"] == cli["cond"]


def test_analyze_matches_the_cli_table(alv_pitch, tmp_path):
    out = tmp_path / "m.csv"
    names, rows = cli_table(alv_pitch, out, "analyze", "--law", "csm", "--every", "25", "--out", str(out))
    t = alv.analyze(alv.Scenario(), "csm", every=25.0)
    assert list(t) == names
    assert t["law"] == ["csm"] * len(rows)
    for j, n in enumerate(names):
        if n == "law":
            continue
        np.testing.assert_array_equal(t[n], np.array([float(r[j]) for r in rows]), err_msg=n)
    one = alv.analyze(alv.Scenario(), "csm", at=[25.0, 50.0])
    np.testing.assert_array_equal(one["t_s"], [25.0, 50.0])
    np.testing.assert_array_equal(one["pm_deg"], t["pm_deg"][1:3])


def test_analyze_with_exact_jacobians_agrees_with_the_differences(alv_pitch, tmp_path):
    out = tmp_path / "m.csv"
    names, rows = cli_table(alv_pitch, out, "analyze", "--law", "dsm", "--every", "25", "--jacobians", "exact", "--out", str(out))
    exact = alv.analyze(alv.Scenario(), "dsm", every=25.0, jacobians="exact")
    j = names.index("pm_deg")
    np.testing.assert_array_equal(exact["pm_deg"], [float(r[j]) for r in rows])
    diff = alv.analyze(alv.Scenario(), "dsm", every=25.0)
    np.testing.assert_allclose(exact["pm_deg"], diff["pm_deg"], rtol=1e-9)
    np.testing.assert_allclose(exact["delay_margin_ms"], diff["delay_margin_ms"], rtol=1e-9)
    with pytest.raises(vsc.FieldError, match="jacobians"):
        alv.analyze(alv.Scenario(), "dsm", every=25.0, jacobians="finite")


def test_monte_carlo_matches_the_cli_runs_table(alv_pitch, tmp_path):
    out = tmp_path / "mc"
    names, rows = cli_table(alv_pitch, out / "runs.csv", "monte-carlo", "--law", "both", "--runs", "6", "--seed", "3", "--out", str(out))
    ticks = []
    t = alv.monte_carlo(alv.Scenario(), "both", 6, seed=3, progress=ticks.append)
    assert ticks == [1] * 6
    assert list(t) == names
    for j, n in enumerate(names):
        col = [r[j] for r in rows]
        if n in ("law", "lost_reason") and isinstance(t[n], list):
            assert t[n] == col, n
        elif n == "completed":
            assert t[n].dtype == np.bool_
            np.testing.assert_array_equal(t[n], [x == "true" for x in col])
        else:
            # As pandas reads it: an empty field is NaN.
            np.testing.assert_array_equal(t[n], np.array([float(x) if x else np.nan for x in col]), err_msg=n)
    # Lanes and threads change nothing, to the bit.
    for lanes, threads in [(1, 1), (4, 2), (8, 1)]:
        u = alv.monte_carlo(alv.Scenario(), "both", 6, seed=3, lanes=lanes, threads=threads)
        for n in names:
            same = t[n] == u[n] if isinstance(t[n], list) else t[n].tobytes() == u[n].tobytes()
            assert same, (lanes, threads, n)


def test_a_failing_progress_callback_is_raised_after_the_campaign():
    def boom(n):
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        alv.monte_carlo(alv.Scenario(), "csm", 2, seed=1, progress=boom)


def test_the_first_notebook_example_runs_and_checks_itself():
    import pathlib
    import sys

    script = pathlib.Path(__file__).resolve().parents[1] / "examples" / "first_notebook.py"
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "python-control: phase margin" in out.stdout


def test_the_readme_python_snippet_runs():
    import pathlib
    import re

    readme = (pathlib.Path(__file__).resolve().parents[2] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert blocks, "the README has a Python snippet"
    scope = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)
    assert scope["metrics"]["completed"] is True
    assert len(scope["runs"]["index"]) == 200  # 100 runs, both laws
    assert abs(scope["tr"]["x1[0]"][-1]) < 1e-6
