"""vsc.alv.monte_carlo_margins: the margins of every dispersed run, as the
command line's monte-carlo-margins, checked column by column against its
margins.csv and, by numpy's own percentile, against its summary."""

import json
import subprocess

import numpy as np
import pytest

import vsc
from vsc import alv


def short():
    sc = alv.Scenario()
    sc.set("program.horizon", 30.0)
    return sc


def test_the_table_is_the_commands_and_numpy_gives_its_summary(alv_pitch, tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text(short().to_toml())
    out = tmp_path / "m"
    subprocess.run([alv_pitch, "--scenario", str(toml), "monte-carlo-margins", "--law", "dsm", "--runs", "5",
                    "--seed", "4", "--every", "6", "--out", str(out)], check=True, capture_output=True)
    header, *rows = (out / "margins.csv").read_text().splitlines()
    names = header.split(",")
    ticks = []
    t = alv.monte_carlo_margins(short(), "dsm", 5, seed=4, every=6.0, progress=ticks.append, threads=2)
    assert ticks == [1] * 5
    assert list(t) == names
    for j, n in enumerate(names):
        col = [r.split(",")[j] for r in rows]
        if isinstance(t[n], list):
            assert t[n] == col, n
        else:
            np.testing.assert_array_equal(t[n], np.array([float(x) for x in col]), err_msg=n)
    # numpy's percentiles of each instant's rows are the summary's.
    s = json.loads((out / "margins_summary.json").read_text())
    for inst in s["instants"]:
        at = t["t_s"] == inst["t_s"]
        for name in ["pm_deg", "delay_margin_ms", "gm_low_db", "w_pm_rad_s"]:
            v = t[name][at]
            v = v[np.isfinite(v)]
            assert inst[name]["count"] == len(v)
            if len(v):
                np.testing.assert_allclose(inst[name]["percentiles"], np.percentile(v, s["levels"]), rtol=1e-13)
    # The worst delay margin is the table's smallest, at its run and instant.
    k = int(np.nanargmin(t["delay_margin_ms"]))
    w = s["worst"]["delay_margin_ms"]
    assert (w["run"], w["t_s"], w["value"]) == (t["index"][k], t["t_s"][k], t["delay_margin_ms"][k])
    # Shards stack to the whole table.
    parts = [alv.monte_carlo_margins(short(), "dsm", 5, seed=4, every=6.0, shard=(k, 2)) for k in (1, 2)]
    for n in names:
        if isinstance(t[n], list):
            assert parts[0][n] + parts[1][n] == t[n]
        else:
            assert np.concatenate([p[n] for p in parts]).tobytes() == t[n].tobytes(), n


def test_bad_arguments_are_refused_naming_them():
    for kw, field in [({"every": 0.0}, "every"), ({"every": float("nan")}, "every"), ({"runs": 0}, "runs"),
                      ({"shard": (3, 2)}, "shard"), ({"seed": -1}, "seed"), ({"threads": 0}, "threads")]:
        args = {"runs": 2, **kw}
        runs = args.pop("runs")
        with pytest.raises(vsc.InputError) as e:
            alv.monte_carlo_margins(short(), "dsm", runs, **args)
        assert field in str(e.value), (kw, str(e.value))
    with pytest.raises(vsc.FieldError, match="law"):
        alv.monte_carlo_margins(short(), "both", 2)
