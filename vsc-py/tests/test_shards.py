"""Shards from Python: ``monte_carlo(..., shard=(k, n))``, ``merge`` with the
command line's checks and messages, tables and scenarios that pickle, and
the recipe of docs/campaigns.md on a real Dask cluster."""

import os
import pickle
import random
import re
import subprocess

import numpy as np
import pytest

import vsc
from vsc import alv

RUNS, SEED = 12, 7


def same_table(a, b):
    """The same columns, in order, bit for bit (NaN equal to NaN), and the
    same campaign."""
    assert list(a) == list(b)
    for n in a:
        if isinstance(a[n], list):
            assert a[n] == b[n], n
        else:
            assert a[n].dtype == b[n].dtype and a[n].tobytes() == b[n].tobytes(), n
    assert a.campaign == b.campaign


@pytest.fixture(scope="module")
def whole():
    return alv.monte_carlo(alv.Scenario(), "both", RUNS, seed=SEED)


def shards(n, **kw):
    return [alv.monte_carlo(alv.Scenario(), "both", RUNS, seed=SEED, shard=(k, n), **kw) for k in range(1, n + 1)]


@pytest.mark.parametrize("n", [1, 2, 5, 12])
def test_shards_merged_in_any_order_are_the_unsharded_table(whole, n):
    parts = shards(n, threads=1 + n % 2)
    for k, p in enumerate(parts, start=1):
        lo, hi = (k - 1) * RUNS // n, k * RUNS // n
        np.testing.assert_array_equal(p["index"], np.repeat(np.arange(lo, hi), 2))
        assert p.campaign["shard"] == (k, n) and p.campaign["runs"] == RUNS
    random.Random(n).shuffle(parts)
    same_table(alv.merge(parts), whole)
    same_table(alv.merge(tuple(parts)), whole)


def test_a_text_column_empty_in_one_shard_joins_as_the_unsharded_text(whole):
    # Run 1's CSM flight is lost (its reason is text); runs 2 and 3 are not,
    # so shard 2/6's lost_reason is all empty: a NaN array, as pandas types it.
    assert isinstance(whole["lost_reason"], list) and "alpha" in whole["lost_reason"][:4]
    parts = shards(6)
    assert isinstance(parts[0]["lost_reason"], list)
    assert isinstance(parts[1]["lost_reason"], np.ndarray) and np.isnan(parts[1]["lost_reason"]).all()
    same_table(alv.merge(parts), whole)


def test_tables_and_scenarios_pickle(whole):
    t = pickle.loads(pickle.dumps(whole))
    assert type(t) is alv.Table
    same_table(t, whole)
    sc = alv.Scenario()
    sc.set("dsm.wn", 7.5)
    back = pickle.loads(pickle.dumps(sc))
    assert back == sc and back.to_toml() == sc.to_toml()


def refusal(excinfo):
    return str(excinfo.value)


def test_merge_refuses_what_the_command_line_refuses(alv_pitch, tmp_path):
    """The cases of `alv-pitch merge`, each refused with the same reason in
    the same words (one definition: alv_pitch::campaign::order_shards)."""
    sc = alv.Scenario()
    sc.set("program.horizon", 4.0)
    toml = tmp_path / "sc.toml"
    toml.write_text(sc.to_toml())
    other = alv.Scenario()
    other.set("program.horizon", 4.5)
    toml_other = tmp_path / "other.toml"
    toml_other.write_text(other.to_toml())

    def cli(k, n, seed=3, scenario=toml):
        d = tmp_path / f"s{k}-{n}-{seed}-{scenario.stem}"
        if not d.exists():
            subprocess.run(
                [alv_pitch, "monte-carlo", "--scenario", str(scenario), "--law", "csm", "--runs", "6",
                 "--seed", str(seed), "--shard", f"{k}/{n}", "--out", str(d)],
                check=True, capture_output=True,
            )
        return d

    def cli_merge(*dirs):
        out = subprocess.run([alv_pitch, "merge", *map(str, dirs), "--out", str(tmp_path / "m")],
                             capture_output=True, text=True)
        assert out.returncode != 0
        return out.stderr

    def py(k, n, seed=3, scenario=sc):
        return alv.monte_carlo(scenario, "csm", 6, seed=seed, shard=(k, n))

    # Shards missing: the same list, the same count.
    with pytest.raises(vsc.OptionError) as e:
        alv.merge([py(1, 4), py(3, 4)])
    assert e.value.option == "shards"
    want = "shard(s) 2/4, 4/4 missing (2 of 4)"
    assert want in refusal(e) and want in cli_merge(cli(1, 4), cli(3, 4))
    # A shard given twice, named by where each came from.
    with pytest.raises(vsc.OptionError, match=re.escape("shard 2/2 is given twice (shards[1] and shards[2])")):
        alv.merge([py(1, 2), py(2, 2), py(2, 2)])
    assert "shard 2/2 is given twice" in cli_merge(cli(1, 2), cli(2, 2), cli(2, 2))
    # Another campaign (seed), another shard count, another scenario.
    with pytest.raises(vsc.InputError) as e:
        alv.merge([py(1, 2), py(2, 2, seed=4)])
    reason = "belongs to another campaign ([Csm], 6 runs, seed 4, 2 shards; the first has [Csm], 6 runs, seed 3, 2 shards)"
    assert refusal(e) == "shards[1]: " + reason
    assert reason in cli_merge(cli(1, 2), cli(2, 2, seed=4))
    with pytest.raises(vsc.InputError, match=re.escape("shards[1]: belongs to another campaign")):
        alv.merge([py(1, 2), py(2, 3)])
    with pytest.raises(vsc.InputError) as e:
        alv.merge([py(1, 2), py(2, 2, scenario=other)])
    assert refusal(e) == "shards[1]: was run with another scenario than shards[0] (fingerprints differ)"
    assert "was run with another scenario than" in cli_merge(cli(1, 2), cli(2, 2, scenario=toml_other))
    # Nothing to merge.
    with pytest.raises(vsc.OptionError, match="needs at least one shard"):
        alv.merge([])


def test_merge_refuses_a_table_changed_or_not_of_a_campaign():
    a, b = (alv.monte_carlo(alv.Scenario(), "dsm", 4, seed=2, shard=(k, 2)) for k in (1, 2))
    for change in [
        lambda t: t["max_abs_theta_e_deg"].__setitem__(0, 1.0),  # a value (in place)
        lambda t: t.__setitem__("law", ["csm"] * len(t["law"])),  # a text column
        lambda t: t.pop("gust_shift_s"),  # a column removed
        lambda t: t.campaign.__setitem__("shard", (1, 2)),  # its identity
        lambda t: t.campaign.__setitem__("seed", 3),
    ]:
        c = pickle.loads(pickle.dumps(b))
        change(c)
        with pytest.raises(vsc.FieldError) as e:
            alv.merge([a, c])
        assert e.value.field == "shards[1]"
        assert "changed since monte_carlo returned it" in str(e.value)
    for bad, field in [({**a}, "shards[0]"), (dict(a), "shards[0]"), ("a", "shards"), ({"x": 1}, "shards"), (3, "shards")]:
        with pytest.raises(vsc.FieldError) as e:
            alv.merge(bad if field == "shards" else [bad, b])
        assert e.value.field == field, bad


def test_the_shard_argument_is_checked_as_the_command_line_checks_it():
    for bad in [(0, 2), (3, 2), (1, 0), (1.5, 2), (True, 2), "1/2", (1, 2, 3), 2, (-1, 2), (2**70, 2**71)]:
        with pytest.raises(vsc.FieldError) as e:
            alv.monte_carlo(alv.Scenario(), "csm", 4, shard=bad)
        assert e.value.field == "shard", bad
    # More shards than runs: the command line's refusal.
    with pytest.raises(vsc.FieldError, match=r"k/N with 1 <= k <= N <= the runs \(4\)"):
        alv.monte_carlo(alv.Scenario(), "csm", 4, shard=(1, 5))


def test_the_framework_shards_stack_to_the_whole_campaign():
    plant = vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0, f1=0.5)
    ctl = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(2.0, 0.01), model=plant)
    kw = dict(runs=10, disperse={"b2": ("uniform", 0.8, 1.2), "x0[0]": ("normal", 0.0, 0.2)}, seed=5)
    whole = vsc.monte_carlo(plant, ctl, [0.1, 0.0], 2.0, 1e-3, **kw)
    parts = [vsc.monte_carlo(plant, ctl, [0.1, 0.0], 2.0, 1e-3, shard=(k, 3), **kw) for k in (1, 2, 3)]
    assert sum((p["run"] for p in parts), []) == whole["run"]
    for key in ["final", "peak", "rms", "integral", "drawn", "lost_at"]:
        stacked = np.concatenate([p[key] for p in parts])
        assert stacked.tobytes() == whole[key].tobytes(), key


# --- the recipe of docs/campaigns.md, on a real Dask cluster -------------------


def dask_or_skip():
    """Dask's distributed scheduler: required under CI (the test extras
    install it), skipped with the reason elsewhere."""
    try:
        import dask.distributed as dd
    except ImportError as e:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"dask[distributed] is not installed ({e}); pip install 'dask[distributed]'")
    return dd


def fly_framework_shard(k, n):
    """A user's plant, built in the worker (cloudpickle sends this function)."""
    plant = vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0, f1=0.5)
    ctl = vsc.Controller(vsc.ConventionalManifold([2.0]), vsc.ReachingLaw.saturation(2.0, 0.01))
    return vsc.monte_carlo(plant, ctl, [0.2, 0.0], 2.0, 1e-3, runs=8, disperse={"b2": ("uniform", 0.8, 1.2)},
                           seed=3, shard=(k, n), threads=1)


def test_the_dask_recipe_on_a_local_cluster_of_processes(whole):
    dd = dask_or_skip()
    with dd.LocalCluster(processes=True, n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, \
            dd.Client(cluster) as client:
        # The recipe of docs/campaigns.md: the scenario is pickled to each
        # worker, each shard flies there, the tables come back and merge.
        sc = alv.Scenario()
        n = 4
        futures = [client.submit(alv.monte_carlo, sc, "both", RUNS, seed=SEED, shard=(k, n), threads=1, pure=False)
                   for k in range(1, n + 1)]
        table = alv.merge(client.gather(futures))
        same_table(table, whole)
        # The workers are other processes: the flights did not run here.
        pids = client.run(os.getpid)
        assert len(pids) == 2 and os.getpid() not in pids.values()
        # A user's plant on the framework's engine, the same way.
        parts = client.gather([client.submit(fly_framework_shard, k, 2, pure=False) for k in (1, 2)])
        one = fly_framework_shard(1, 1)
        assert sum((p["run"] for p in parts), []) == one["run"]
        assert np.concatenate([p["final"] for p in parts]).tobytes() == one["final"].tobytes()
