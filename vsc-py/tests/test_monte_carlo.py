"""vsc.monte_carlo: a dispersion campaign of a user's loop on the framework's engine."""

import numpy as np
import pytest

import vsc

RHO, EPS, S1, F1 = 2.0, 0.01, 2.0, 0.5


def plant(a11=-1.0, b2=1.0, f1=F1):
    """x1' = a11 x1 + x2 + f1 (unmatched), x2' = b2 u."""
    return vsc.RegularPlant(np.array([[a11]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, b2, f1=f1)


def controllers():
    law = vsc.ReachingLaw.saturation(RHO, EPS)
    return {
        "csm": vsc.Controller(vsc.ConventionalManifold([S1]), law),
        "dsm": vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), law, model=plant()),
    }


def dispersion(runs, seed=4):
    g = np.random.default_rng(seed)
    a11 = g.uniform(-1.5, -0.5, runs)
    b2 = g.uniform(0.8, 1.2, runs)
    x0 = np.column_stack([g.uniform(-0.5, 0.5, runs), np.zeros(runs)])
    a = np.zeros((runs, 2, 2))
    a[:, 0, 0], a[:, 0, 1] = a11, 1.0
    return a11, b2, x0, a


def folds(rows, dt):
    """The RMS over the rows and the integral by left rectangles (every row
    but the last), summed in order (``cumsum`` adds one by one, as the
    engine does; ``sum`` would add pairwise)."""
    rms = np.sqrt(np.cumsum(rows * rows, axis=0)[-1] / len(rows))
    integral = np.cumsum(rows[:-1] * dt, axis=0)[-1] if len(rows) > 1 else np.zeros(rows.shape[1])
    return rms, integral


@pytest.mark.parametrize("law", ["csm", "dsm"])
def test_each_run_is_the_flight_of_simulate_bit_for_bit(law):
    runs, t_end, dt = 12, 6.0, 1e-3
    a11, b2, x0, a = dispersion(runs)
    c = controllers()[law]
    mc = vsc.monte_carlo(plant(), c, x0, t_end, dt, a=a, b2=b2, at=[0.5, 2.0, t_end], threads=2)
    assert mc["run"] == list(range(runs))
    assert mc["final"].shape == (runs, len(mc["names"]))
    assert mc["at"].shape == (runs, 3, len(mc["names"]))
    np.testing.assert_array_equal(mc["t"], [0.5, 2.0, t_end])
    for i in range(runs):
        tr = vsc.simulate(plant(a11[i], b2[i]), c, x0[i], t_end, dt)
        assert list(tr)[1:] == mc["names"]
        rows = np.column_stack([tr[n] for n in mc["names"]])
        np.testing.assert_array_equal(mc["final"][i], rows[-1])
        np.testing.assert_array_equal(mc["peak"][i], np.abs(rows).max(axis=0))
        rms, integral = folds(rows, dt)
        np.testing.assert_array_equal(mc["rms"][i], rms)
        np.testing.assert_array_equal(mc["integral"][i], integral)
        for j, t in enumerate(mc["t"]):
            np.testing.assert_array_equal(mc["at"][i, j], rows[int(round(t / dt))])


def test_the_csm_keeps_each_runs_offset_and_the_dsm_removes_it():
    # At rest the CSM's x1 = (sigma + f1) / (1 - a11 + s1 ... ): with
    # x1' = a11 x1 + x2 + f1 = 0 and sigma = s1 x1 + x2 = s1 f1 eps / (rho b2)
    # (the law's rate -(rho/eps) b2 sigma balancing -s1 f1), x1 = (f1 - sigma) / (s1 + a11)
    # up to the sign conventions checked by the framework's test of one plant.
    runs = 40
    a11, b2, x0, a = dispersion(runs, seed=9)
    csm = vsc.monte_carlo(plant(), controllers()["csm"], x0, 30.0, 1e-3, a=a, b2=b2)
    dsm = vsc.monte_carlo(plant(), controllers()["dsm"], x0, 30.0, 1e-3, a=a, b2=b2)
    k = csm["names"].index("x1[0]")
    x1_csm, x1_dsm = np.abs(csm["final"][:, k]), np.abs(dsm["final"][:, k])
    assert x1_csm.min() > 0.1, "the unmatched f1 leaves an offset under the CSM"
    assert x1_dsm.max() < 1e-4, "the DSM's integrator removes it in every run"
    # The offset moves with each run's own a11: the dispersion is each run's.
    assert np.corrcoef(a11, x1_csm)[0, 1] ** 2 > 0.9


def test_shards_stack_to_the_whole_campaign_and_threads_do_not_matter():
    runs = 10
    _, b2, x0, a = dispersion(runs)
    c = controllers()["csm"]
    whole = vsc.monte_carlo(plant(), c, x0, 2.0, 1e-3, a=a, b2=b2, threads=1)
    two = vsc.monte_carlo(plant(), c, x0, 2.0, 1e-3, a=a, b2=b2, threads=2)
    np.testing.assert_array_equal(whole["final"], two["final"])
    parts = [vsc.monte_carlo(plant(), c, x0, 2.0, 1e-3, a=a, b2=b2, shard=(k, 3)) for k in (1, 2, 3)]
    assert sum((p["run"] for p in parts), []) == list(range(runs))
    np.testing.assert_array_equal(np.vstack([p["final"] for p in parts]), whole["final"])
    np.testing.assert_array_equal(np.vstack([p["peak"] for p in parts]), whole["peak"])


def test_one_start_for_every_run_and_runs_by_count():
    c = controllers()["csm"]
    mc = vsc.monte_carlo(plant(), c, [0.3, 0.0], 1.0, 1e-3, runs=3)
    assert mc["final"].shape[0] == 3
    assert (mc["final"] == mc["final"][0]).all(), "no dispersion: three equal runs"


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(a=np.zeros((3, 3, 3))), "a"),
        (dict(a=np.full((3, 2, 2), np.nan)), "a"),
        (dict(b2=np.array([1.0, 0.0, 1.0])), "b2[1]"),
        (dict(b2=np.ones(3), runs=4), "b2"),
        (dict(b2=np.ones((3, 2))), "b2"),
        (dict(runs=0), "runs"),
        (dict(threads=300), "threads"),
        (dict(shard=(0, 2)), "shard"),
        (dict(shard=(3, 2)), "shard"),
        (dict(at=[5.0]), "at"),
    ],
)
def test_a_bad_argument_is_refused_naming_it(kwargs, field):
    with pytest.raises(vsc.FieldError) as e:
        vsc.monte_carlo(plant(), controllers()["csm"], [0.3, 0.0], 1.0, 1e-3, **kwargs)
    assert e.value.field == field, str(e.value)


def test_named_entries_are_drawn_from_each_runs_stream_and_flown_as_simulate_would():
    c = controllers()["csm"]
    spec = {"a[0, 0]": ("uniform", -1.5, -0.5), "b2": ("normal", 1.0, 0.05), "x0[0]": ("uniform", -0.5, 0.5)}
    mc = vsc.monte_carlo(plant(), c, [0.0, 0.0], 3.0, 1e-3, runs=9, disperse=spec, seed=11, threads=2)
    assert mc["drawn_names"] == list(spec)
    d = mc["drawn"]
    assert d.shape == (9, 3)
    for i in range(9):
        tr = vsc.simulate(plant(d[i, 0], d[i, 1]), c, [d[i, 2], 0.0], 3.0, 1e-3)
        np.testing.assert_array_equal(mc["final"][i], [tr[n][-1] for n in mc["names"]])
    # The same draws for any threads and shards; another seed, others.
    one = vsc.monte_carlo(plant(), c, [0.0, 0.0], 3.0, 1e-3, runs=9, disperse=spec, seed=11, threads=1)
    np.testing.assert_array_equal(one["drawn"], d)
    parts = [vsc.monte_carlo(plant(), c, [0.0, 0.0], 3.0, 1e-3, runs=9, disperse=spec, seed=11, shard=(k, 2)) for k in (1, 2)]
    np.testing.assert_array_equal(np.vstack([p["drawn"] for p in parts]), d)
    np.testing.assert_array_equal(np.vstack([p["final"] for p in parts]), mc["final"])
    other = vsc.monte_carlo(plant(), c, [0.0, 0.0], 3.0, 1e-3, runs=9, disperse=spec, seed=12)
    assert not np.array_equal(other["drawn"], d)


def test_the_draws_have_their_distributions():
    c = controllers()["csm"]
    n = 4000
    spec = {"a[0, 0]": ("uniform", -2.0, -1.0), "a[1, 1]": ("normal", 0.5, 0.2), "x0[1]": ("uniform", 0.3, 0.3)}
    d = vsc.monte_carlo(plant(), c, [0.0, 0.0], 1e-3, 1e-3, runs=n, disperse=spec, seed=3)["drawn"]
    u, g, k = d[:, 0], d[:, 1], d[:, 2]
    assert u.min() >= -2.0 and u.max() < -1.0
    assert abs(u.mean() + 1.5) < 4 * (1 / np.sqrt(12)) / np.sqrt(n)
    assert abs(g.mean() - 0.5) < 4 * 0.2 / np.sqrt(n)
    assert abs(g.std() - 0.2) < 0.01
    assert (k == 0.3).all(), "lo == hi: the value itself"


@pytest.mark.parametrize(
    "spec, field",
    [
        ({"a[2, 0]": ("uniform", 0, 1)}, "disperse"),
        ({"a[0]": ("uniform", 0, 1)}, "disperse"),
        ({"c": ("uniform", 0, 1)}, "disperse"),
        ({"b2": ("uniform", 2, 1)}, 'disperse["b2"]'),
        ({"b2": ("normal", 1, -1)}, 'disperse["b2"]'),
        ({"b2": ("cauchy", 0, 1)}, 'disperse["b2"]'),
        ({"b2": ("uniform", 0, float("nan"))}, 'disperse["b2"]'),
        ({"b2": 1.0}, 'disperse["b2"]'),
    ],
)
def test_a_bad_dispersion_is_refused_naming_the_entry(spec, field):
    with pytest.raises(vsc.FieldError) as e:
        vsc.monte_carlo(plant(), controllers()["csm"], [0.3, 0.0], 1.0, 1e-3, runs=2, disperse=spec)
    assert e.value.field == field, str(e.value)


def test_a_loss_ends_each_run_where_its_flight_crosses_the_bound():
    runs, t_end, dt, bound = 10, 6.0, 1e-3, 0.35
    a11, b2, x0, a = dispersion(runs, seed=5)
    c = controllers()["csm"]
    mc = vsc.monte_carlo(plant(), c, x0, t_end, dt, a=a, b2=b2, at=[0.5, 5.0], lost={"x1[0]": bound})
    lost = 0
    for i in range(runs):
        tr = vsc.simulate(plant(a11[i], b2[i]), c, x0[i], t_end, dt)
        rows = np.column_stack([tr[n] for n in mc["names"]])
        over = np.nonzero(~(np.abs(tr["x1[0]"]) <= bound))[0]
        end = over[0] + 1 if len(over) else len(rows)
        if len(over):
            lost += 1
            assert mc["lost_at"][i] == tr["t"][over[0]]
        else:
            assert np.isnan(mc["lost_at"][i])
        np.testing.assert_array_equal(mc["final"][i], rows[end - 1])
        np.testing.assert_array_equal(mc["peak"][i], np.abs(rows[:end]).max(axis=0))
        rms, integral = folds(rows[:end], dt)
        np.testing.assert_array_equal(mc["rms"][i], rms)
        np.testing.assert_array_equal(mc["integral"][i], integral)
        for j, t in enumerate(mc["t"]):
            s = int(round(t / dt))
            if s < end:
                np.testing.assert_array_equal(mc["at"][i, j], rows[s])
            else:
                assert np.isnan(mc["at"][i, j]).all()
    assert 0 < lost < runs, f"{lost} of {runs} lost: the bound cuts some runs, not all"


@pytest.mark.parametrize(
    "lost, field",
    [({"x9": 1.0}, "lost"), ({"x1[0]": 0.0}, 'lost["x1[0]"]'), ({"x1[0]": float("inf")}, 'lost["x1[0]"]'), ({"x2": "a"}, 'lost["x2"]')],
)
def test_a_bad_loss_is_refused_naming_it(lost, field):
    with pytest.raises(vsc.FieldError) as e:
        vsc.monte_carlo(plant(), controllers()["csm"], [0.3, 0.0], 1.0, 1e-3, runs=2, lost=lost)
    assert e.value.field == field, str(e.value)
