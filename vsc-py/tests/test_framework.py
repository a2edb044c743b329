"""A plant of the user's own, from numpy matrices, under the framework's laws."""

import threading
import time

import numpy as np
import pytest

import vsc

F1 = 0.5
RHO, EPS, S1 = 2.0, 0.01, 2.0


def lag(f1=F1):
    """x1' = -x1 + x2 + f1 (unmatched), x2' = u."""
    return vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0, f1=f1)


def test_the_csm_keeps_the_offset_the_boundary_layer_predicts():
    c = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS))
    tr = vsc.simulate(lag(), c, [0.3, 0.0], 20.0, 1e-3, every=100)
    assert list(tr) == ["t", "x1[0]", "x2", "u", "sigma", "u_eq", "u_disc"]
    # At rest: u = 0, x1' = 0 gives x2 = x1 - f1, and the law's rate
    # -(rho/eps) sigma balances the unknown -s1 f1: sigma = s1 f1 eps / rho.
    sigma = S1 * F1 * EPS / RHO
    x1 = (sigma + F1) / (1.0 + S1)
    # The recorded parts are the manifold's and the law's: sigma = s1 x1 + x2,
    # u_eq = -(s1 x1' + x2' at u = 0) = -s1 (-x1 + x2), u = u_eq + u_disc.
    np.testing.assert_allclose(tr["sigma"], S1 * tr["x1[0]"] + tr["x2"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(tr["u_eq"], -S1 * (-tr["x1[0]"] + tr["x2"]), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(tr["u"], tr["u_eq"] + tr["u_disc"])
    assert tr["sigma"][-1] == pytest.approx(sigma, abs=1e-9)
    assert tr["x1[0]"][-1] == pytest.approx(x1, abs=1e-9)
    assert tr["x2"][-1] == pytest.approx(x1 - F1, abs=1e-9)
    assert tr["t"][-1] == pytest.approx(20.0)


def test_the_laws_rates_are_their_equations():
    assert vsc.ReachingLaw.smooth(RHO, EPS).rate(EPS) == pytest.approx(-RHO * np.tanh(1.0), rel=1e-15)
    assert vsc.ReachingLaw.saturation(RHO, EPS).rate(-3.0 * EPS) == RHO
    # The twisting law prescribes its integral v, zero before any update.
    assert vsc.ReachingLaw.twisting(3.0, 1.0).rate(0.7) == 0.0


def test_the_twisting_law_removes_the_boundary_layer_offset_of_the_csm():
    # sigma = s1 x1 + x2 sees the unmatched f1 as sigma' = v + s1 f1, a
    # constant: the twisting law drives sigma itself to zero (to O(h^2)), so
    # x1 rests at f1 / (1 + s1), where the layer leaves sigma = s1 f1 eps / rho.
    law = vsc.ReachingLaw.twisting(4.0, 2.0)
    tr = vsc.simulate(lag(), vsc.Controller(vsc.ConventionalManifold([S1]), law), [0.3, 0.0], 20.0, 1e-3, every=100)
    offset = S1 * F1 * EPS / RHO / (1.0 + S1)
    assert tr["x1[0]"][-1] == pytest.approx(F1 / (1.0 + S1), abs=offset / 50)
    sat = vsc.simulate(lag(), vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS)), [0.3, 0.0], 20.0, 1e-3, every=100)
    assert sat["x1[0]"][-1] - F1 / (1.0 + S1) == pytest.approx(offset, rel=1e-6)


def test_the_dsm_removes_the_unmatched_offset():
    c = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS))
    tr = vsc.simulate(lag(), c, [0.3, 0.0], 20.0, 1e-3, every=100)
    assert list(tr) == ["t", "x1[0]", "x2", "z[0]", "u", "sigma", "u_eq", "u_disc"]
    np.testing.assert_array_equal(tr["u"], tr["u_eq"] + tr["u_disc"])
    assert abs(tr["x1[0]"][-1]) < 1e-6
    assert tr["x2"][-1] == pytest.approx(-F1, abs=1e-6)


def lag_at(a):
    """x1' = a x1 + x2, x2' = u: the lag with its pole at a, undisturbed."""
    return vsc.RegularPlant(np.array([[a]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0)


def test_a_scheduled_plant_interpolates_its_samples_and_holds_its_ends():
    t = np.linspace(0.0, 10.0, 11)
    # a(t) = -1 - 0.1 t is linear, so the interpolation is a(t) itself.
    p = vsc.RegularPlant.scheduled(t, [lag_at(-1.0 - 0.1 * ti) for ti in t], f1=F1)
    assert p.is_scheduled and not lag().is_scheduled
    for ti in [0.0, 0.37, 4.5, 9.99]:
        a, b = p.matrices(ti)
        assert a[0, 0] == pytest.approx(-1.0 - 0.1 * ti, abs=1e-12)
        np.testing.assert_array_equal(a[:, 1], [1.0, 0.0])
        np.testing.assert_array_equal(b, [[0.0], [1.0]])
    assert p.matrices(-5.0)[0][0, 0] == -1.0 and p.matrices(50.0)[0][0, 0] == pytest.approx(-2.0, abs=1e-15)
    assert "scheduled" in repr(p)


def test_a_scheduled_plant_flies_the_csm_to_the_offset_of_its_final_pole():
    t = np.linspace(0.0, 10.0, 11)
    p = vsc.RegularPlant.scheduled(t, [lag_at(-1.0 - 0.1 * ti) for ti in t], f1=F1)
    law = vsc.ReachingLaw.saturation(RHO, EPS)
    tr = vsc.simulate(p, vsc.Controller(vsc.ConventionalManifold([S1]), law), [0.3, 0.0], 40.0, 1e-3, every=100)
    # At rest: sigma = s1 f1 eps / rho as for the constant lag, and
    # x1' = (a - s1) x1 + sigma + f1 = 0 with the held a = -2.
    sigma = S1 * F1 * EPS / RHO
    assert tr["x1[0]"][-1] == pytest.approx((sigma + F1) / (S1 + 2.0), abs=1e-9)
    # The constant plant of the first sample rests elsewhere: the schedule is flown.
    const = vsc.simulate(lag(), vsc.Controller(vsc.ConventionalManifold([S1]), law), [0.3, 0.0], 40.0, 1e-3, every=100)
    assert const["x1[0]"][-1] == pytest.approx((sigma + F1) / (S1 + 1.0), abs=1e-9)
    # And the DSM, redesigned on line along the schedule, removes the offset.
    dsm = vsc.simulate(p, vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), law), [0.3, 0.0], 40.0, 1e-3, every=100)
    assert abs(dsm["x1[0]"][-1]) < 1e-6


def test_a_schedule_of_one_plant_is_that_plant_bit_for_bit():
    t = np.linspace(0.0, 5.0, 6)
    p = vsc.RegularPlant.scheduled(t, [lag_at(-1.0)] * len(t), f1=F1)
    for c in [
        vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS)),
        vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS)),
    ]:
        a = vsc.simulate(p, c, [0.3, 0.0], 8.0, 1e-3, every=10)
        b = vsc.simulate(lag(), c, [0.3, 0.0], 8.0, 1e-3, every=10)
        for k in b:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_a_third_order_plant_flies_csm_and_dsm_with_servo_and_gyro():
    # x1 = (position, velocity), x2 = acceleration, u its rate: a triple
    # integrator with an unmatched velocity disturbance from t = 2 s.
    a11 = np.array([[0.0, 1.0], [0.0, 0.0]])
    a12 = np.array([[0.0], [1.0]])
    p = vsc.RegularPlant(a11, a12, np.zeros((1, 2)), 0.0, 1.0, f1=[0.0, vsc.step(0.2, 2.0)])
    assert p.n1 == 2 and p.A.shape == (3, 3)
    np.testing.assert_array_equal(p.disturbance(3.0)[0], [0.0, 0.2])
    servo, gyro = vsc.Servo(0.01, rate_limit=50.0), vsc.Gyro(200.0, 0.7, 1)
    law = vsc.ReachingLaw.saturation(5.0, 0.05)
    csm = vsc.simulate(p, vsc.Controller(vsc.ConventionalManifold([4.0, 4.0]), law), [1.0, 0.0, 0.0], 30.0, 1e-3, servo=servo, gyro=gyro, every=1000)
    dsm = vsc.simulate(p, vsc.Controller(vsc.DynamicManifold([1.0, 0.0], wn=1.0), law), [1.0, 0.0, 0.0], 30.0, 1e-3, servo=servo, gyro=gyro, every=1000)
    assert list(dsm) == ["t", "x1[0]", "x1[1]", "x2", "servo", "gyro", "gyro_rate", "z[0]", "z[1]", "u", "sigma", "u_eq", "u_disc"]
    # The CSM at rest: v = 0, a = -f1_v, u = 0, so the law's rate
    # -(rho/eps) sigma balances 4 a: sigma = 4 f1_v eps / rho, and
    # sigma = 4 p + 4 v + a gives the offset p = (sigma + f1_v) / 4.
    sigma = 4.0 * 0.2 * 0.05 / 5.0
    assert csm["x1[0]"][-1] == pytest.approx((sigma + 0.2) / 4.0, abs=1e-6)
    assert csm["x2"][-1] == pytest.approx(-0.2, abs=1e-6)
    assert abs(dsm["x1[0]"][-1]) < 1e-3


def test_from_statespace_takes_python_control_or_any_object_with_a_and_b():
    control = pytest.importorskip("control")
    sys = control.ss([[0, 1], [0, -2.0]], [[0], [3.0]], [[1, 0]], 0)
    p = vsc.RegularPlant.from_statespace(sys)
    np.testing.assert_array_equal(p.A, [[0, 1], [0, -2.0]])
    np.testing.assert_array_equal(p.B, [[0], [3.0]])

    class Duck:
        A = np.array([[0.0, 1.0], [0.0, -2.0]])
        B = np.array([[0.0], [3.0]])

    np.testing.assert_array_equal(vsc.RegularPlant.from_statespace(Duck()).A, p.A)
    Duck.B = np.array([[1.0], [3.0]])
    with pytest.raises(vsc.FieldError, match="regular form"):
        vsc.RegularPlant.from_statespace(Duck())


def test_disturbances_as_constants_pulses_and_sampled_arrays_agree():
    t = np.linspace(0.0, 10.0, 101)
    ramp = vsc.Sampled(0.0, 0.1, 0.05 * t)
    p = vsc.RegularPlant([[-1.0]], [[1.0]], [[0.0]], 0.0, 1.0, f1=ramp, f2=[vsc.step(1.0, 1.0, 2.0), vsc.gust(0.5, 3.0, 1.0)])
    assert p.disturbance(2.55)[0][0] == pytest.approx(0.05 * 2.55, rel=1e-12)
    assert p.disturbance(50.0)[0][0] == pytest.approx(0.5)  # held after the last sample
    assert p.disturbance(-1.0)[0][0] == 0.0
    assert p.disturbance(1.5)[1] == 1.0 and p.disturbance(2.5)[1] == 0.0
    assert p.disturbance(3.5)[1] == pytest.approx(0.5)  # the gust's peak at mid-window
    # A constant and a constant sampled array fly the same loop to the bit.
    c = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS))
    a = vsc.simulate(lag(0.5), c, [0.3, 0.0], 2.0, 1e-3, every=10)
    b = vsc.simulate(lag(vsc.Sampled(0.0, 1.0, [0.5, 0.5])), c, [0.3, 0.0], 2.0, 1e-3, every=10)
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k


def test_the_frozen_loop_is_the_hand_derived_one_and_its_margins_agree_with_python_control():
    control = pytest.importorskip("control")
    di = vsc.RegularPlant([[0.0]], [[1.0]], [[0.0]], 0.0, 1.0)
    rho, eps, lam, tau = 0.5, 0.01, 2.0, 0.05
    c = vsc.Controller(vsc.ConventionalManifold([lam]), vsc.ReachingLaw.saturation(rho, eps))
    servo = vsc.Servo(tau)
    x0 = [0.001, -0.002]
    A, B, C, D = vsc.linearize(di, c, 0.0, x0, servo=servo)
    np.testing.assert_allclose(A, [[0, 1, 0], [0, 0, 1], [0, 0, -1 / tau]], atol=1e-9)
    np.testing.assert_allclose(B, [[0], [0], [1 / tau]], atol=1e-9)
    k = rho / eps
    # L(s) = C (sI - A)^-1 B with C = -K: the controller's gains, sign flipped.
    np.testing.assert_allclose(C, [[k * lam, lam + k, 0.0]], rtol=1e-9)
    assert D.shape == (1, 1) and D[0, 0] == 0.0
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.ss(A, B, C, D))
    ours = vsc.margins(di, c, 0.0, x0, servo=servo)
    assert ours["pm_deg"] == pytest.approx(pm, rel=1e-6)
    assert ours["w_pm"] == pytest.approx(wgc, rel=1e-6)
    assert ours["stable"] is True
    assert ours["delay_margin_s"] == pytest.approx(np.radians(pm) / wgc, rel=1e-6)
    # No phase crossing: both gain margins infinite (python-control: huge or inf).
    assert ours["gm_high_db"] == float("inf") and (gm > 1e12 or np.isinf(gm))


def test_the_dsm_frozen_loop_margins_agree_with_python_control():
    control = pytest.importorskip("control")
    p = lag(0.0)
    c = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS))
    servo = vsc.Servo(0.02)
    A, B, C, D = vsc.linearize(p, c, 1.0, [0.0, 0.0], servo=servo)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.ss(A, B, C, D))
    ours = vsc.margins(p, c, 1.0, [0.0, 0.0], servo=servo)
    assert ours["pm_deg"] == pytest.approx(pm, rel=1e-6)
    assert ours["w_pm"] == pytest.approx(wgc, rel=1e-6)
    # python-control's gm is the margin at the phase crossing: below 1, a
    # gain-reduction margin.
    assert np.isfinite(gm)
    key, w = ("gm_low_db", "w_gm_low") if gm < 1 else ("gm_high_db", "w_gm_high")
    assert ours[key] == pytest.approx(20 * np.log10(gm), rel=1e-6)
    assert ours[w] == pytest.approx(wpc, rel=1e-6)


def test_the_study_frozen_loop_margins_agree_with_python_control():
    control = pytest.importorskip("control")
    from vsc import alv

    sc = alv.Scenario()
    for law in ["csm", "dsm"]:
        row = alv.analyze(sc, law, at=40.0)
        A, B, C, D = alv.frozen_loop(sc, law, 40.0)
        gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.ss(A, B, C, D), returnall=True)
        # The smallest phase margin among python-control's crossings.
        i = int(np.argmin(np.abs(pm)))
        assert row["pm_deg"][0] == pytest.approx(pm[i], rel=1e-6), law
        assert row["w_pm_rad_s"][0] == pytest.approx(wgc[i], rel=1e-6), law


def longest_stall(work):
    """The longest time this thread could not run Python while `work` ran
    on another thread: about the whole of `work` where it holds the GIL, a
    scheduling slice where it releases it."""
    th = threading.Thread(target=work)
    stall = 0.0
    last = time.perf_counter()
    th.start()
    while th.is_alive():
        now = time.perf_counter()
        stall = max(stall, now - last)
        last = now
    th.join()
    return stall


def timed(work):
    t0 = time.perf_counter()
    work()
    return time.perf_counter() - t0


def test_flights_release_the_gil():
    p = lag()
    c = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS))

    def fly():
        vsc.simulate(p, c, [0.3, 0.0], 60.0, 1e-4, every=100000)

    # The probe sees a call that holds the GIL: `sum` over a range runs in C
    # without releasing it, and this thread stalls for most of it.
    def held():
        sum(range(5_000_000))

    assert max(longest_stall(held) for _ in range(2)) > 0.5 * min(timed(held) for _ in range(3))
    # A flight releases it: this thread runs on while the flight flies (the
    # test asks for one free slice, not for a second free core; measured
    # 0.7 ms of stall in a 0.3 s flight).
    fly()  # warm
    alone = timed(fly)
    stall = min(longest_stall(fly) for _ in range(3))
    assert stall < 0.25 * alone, f"stalled {stall:.3f} s of a {alone:.3f} s flight"


def test_a_base_state_outside_the_boundary_layer_is_refused_naming_sigma():
    # sigma = lam x1 + x2: 2 * 0.3 = 0.6, sixty times eps. There the
    # saturation's rate is constant and the loop linearised would be the
    # open one (a phase margin of 34.7 deg instead of the sliding loop's).
    di = vsc.RegularPlant([[0.0]], [[1.0]], [[0.0]], 0.0, 1.0)
    lam, eps = 2.0, 0.01
    servo = vsc.Servo(0.05)
    for law in [vsc.ReachingLaw.saturation(0.5, eps), vsc.ReachingLaw.smooth(0.5, eps)]:
        c = vsc.Controller(vsc.ConventionalManifold([lam]), law)
        for f in (vsc.linearize, vsc.margins):
            with pytest.raises(vsc.LinearizeError, match=r"outside the boundary layer .* sigma\[0\] = 0\.6 with eps = 0\.01"):
                f(di, c, 0.0, [0.3, 0.0], servo=servo)
            # Just outside (1.2 eps), where the loop is affine again; at
            # the edge itself the differences see the kink.
            with pytest.raises(vsc.LinearizeError, match=r"sigma\[0\] = 0\.012"):
                f(di, c, 0.0, [0.006, 0.0], servo=servo)
            with pytest.raises(vsc.LinearizeError, match="not linear about the base state|outside the boundary layer"):
                f(di, c, 0.0, [0.005, 0.0], servo=servo)
        # Inside, the loop is linear: its margins do not depend on where in
        # the layer it is linearised.
        inside = vsc.margins(di, c, 0.0, [0.001, -0.002], servo=servo)
        origin = vsc.margins(di, c, 0.0, [0.0, 0.0], servo=servo)
        assert inside["stable"] is True
        for k in ("pm_deg", "w_pm", "delay_margin_s"):
            assert inside[k] == pytest.approx(origin[k], rel=1e-9), k
    # The DSM's sigma includes its compensator (at rest): the same check.
    dsm = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(0.5, eps), model=di)
    with pytest.raises(vsc.LinearizeError, match="outside the boundary layer"):
        vsc.margins(di, dsm, 0.0, [0.5, 0.0], servo=servo)


def test_a_matrix_argument_of_text_or_bools_is_refused_as_a_scalar_one_is():
    for kw, field in [({"a22": "-20"}, "a22"), ({"a11": [["-1"]]}, "a11"), ({"b2": True}, "b2"),
                      ({"a12": [[True]]}, "a12"), ({"a21": [[object()]]}, "a21")]:
        args = {"a11": [[-1.0]], "a12": [[1.0]], "a21": [[0.0]], "a22": 0.0, "b2": 1.0, **kw}
        with pytest.raises(vsc.FieldError) as e:
            vsc.RegularPlant(args["a11"], args["a12"], args["a21"], args["a22"], args["b2"])
        assert e.value.field == field, kw
    with pytest.raises(vsc.FieldError, match="x0"):
        vsc.simulate(lag(0.0), vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS)),
                     ["0.3", "0"], 1.0, 1e-3)


def test_a_sampled_layer_that_is_a_relay_warns_with_its_number():
    import warnings

    c = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(2.5, 0.01))
    # rho dt / eps = 2.5 * 0.01 / 0.01 = 2.5 >= 2: the layer's s(k+1) = -1.5 s(k).
    with pytest.warns(vsc.RelayWarning, match=r"rho dt / eps = 2\.5 \* 0\.01 / 0\.01 = 2\.5"):
        vsc.simulate(lag(0.0), c, [0.3, 0.0], 1.0, 0.01)
    with pytest.warns(vsc.RelayWarning):
        vsc.monte_carlo(lag(0.0), c, [0.3, 0.0], 1.0, 0.01, runs=2)
    # Below the threshold, and a law without a layer: no warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        vsc.simulate(lag(0.0), c, [0.3, 0.0], 1.0, 1e-3)
        vsc.simulate(lag(0.0), vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.sign(2.5)),
                     [0.3, 0.0], 1.0, 0.01)
    assert issubclass(vsc.RelayWarning, RuntimeWarning)


def test_a_reference_is_tracked_with_the_rust_apis_setpoint_semantics():
    a11 = -1.0
    p = lag_at(a11)
    t_end, dt = 6.0, 1e-3
    grid = np.linspace(0.0, t_end, 601)
    x1d = 0.5 * np.sin(grid)
    x2d = 0.5 * np.cos(grid) - a11 * x1d  # x1d' = a11 x1d + x2d: the consistent x2
    c = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS))
    tr = vsc.simulate(p, c, [0.0, 0.0], t_end, dt, reference={"t": grid, "x1": x1d, "x2": x2d})
    # sigma = s1 (x1 - x1d) + (x2 - x2d), the reference interpolated linearly.
    ref1, ref2 = np.interp(tr["t"], grid, x1d), np.interp(tr["t"], grid, x2d)
    np.testing.assert_allclose(tr["sigma"], S1 * (tr["x1[0]"] - ref1) + (tr["x2"] - ref2), atol=1e-12)
    late = tr["t"] > 3.0
    assert np.abs(tr["x1[0]"][late] - ref1[late]).max() < 0.01, "the CSM tracks"
    # A callable of the time grid gives the same reference (sampled on the flight's grid).
    tr2 = vsc.simulate(p, c, [0.0, 0.0], t_end, dt,
                       reference=lambda t: (0.5 * np.sin(t), 0.5 * np.cos(t) - a11 * 0.5 * np.sin(t)))
    assert np.abs(tr2["x1[0]"] - tr["x1[0]"]).max() < 1e-4
    # A zero reference is regulation, bit for bit.
    reg = vsc.simulate(p, c, [0.3, 0.0], 2.0, dt)
    zero = vsc.simulate(p, c, [0.3, 0.0], 2.0, dt, reference={"t": [0.0, 2.0], "x1": [0.0, 0.0]})
    for k in reg:
        assert reg[k].tobytes() == zero[k].tobytes(), k
    # The DSM tracks the same reference, its integrator removing the offset of an unmatched f1.
    pf = vsc.RegularPlant([[a11]], [[1.0]], [[0.0]], 0.0, 1.0, f1=0.5)
    dsm = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS), model=p)
    td = vsc.simulate(pf, dsm, [0.0, 0.0], 12.0, dt, reference={"t": np.linspace(0, 12, 13), "x1": np.full(13, 0.4)})
    assert abs(td["x1[0]"][-1] - 0.4) < 1e-3


def test_the_compensator_starts_where_z0_says():
    p = vsc.RegularPlant([[-1.0]], [[1.0]], [[0.0]], 0.0, 1.0)
    dsm = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS), model=p)
    rest = vsc.simulate(p, dsm, [1.0, 0.0], 1.0, 1e-3)
    same = vsc.simulate(p, dsm, [1.0, 0.0], 1.0, 1e-3, z0=[0.0])
    for k in rest:
        assert rest[k].tobytes() == same[k].tobytes(), k
    moved = vsc.simulate(p, dsm, [1.0, 0.0], 1.0, 1e-3, z0=[0.25])
    assert moved["z[0]"][0] == 0.25 and rest["z[0]"][0] == 0.0
    assert moved["sigma"][0] != rest["sigma"][0], "sigma holds the compensator's state"
    # A conventional manifold has no compensator; a DSM of n1 = 1 has one state.
    csm = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS))
    with pytest.raises(vsc.FieldError, match="z0"):
        vsc.simulate(p, csm, [1.0, 0.0], 1.0, 1e-3, z0=[0.1])
    with pytest.raises(vsc.FieldError, match="z0"):
        vsc.simulate(p, dsm, [1.0, 0.0], 1.0, 1e-3, z0=[0.1, 0.2])


def test_a_bad_reference_is_refused_naming_it():
    p = vsc.RegularPlant([[-1.0]], [[1.0]], [[0.0]], 0.0, 1.0)
    c = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS))
    for ref, field in [
        ({"t": [0.0, 1.0, 3.0], "x1": [0, 0, 0]}, "reference.t"),  # not uniform
        ({"t": [0.0], "x1": [0]}, "reference.t"),
        ({"t": [0.0, 1.0], "x1": [0.0, 1.0, 2.0]}, "reference.x1"),
        ({"t": [0.0, 1.0], "x1": [0.0, "1"]}, "reference.x1"),
        ({"t": [0.0, 1.0], "x1": [0.0, float("nan")]}, "reference.x1"),
        ({"t": [0.0, 1.0], "x1": [0.0, 1.0], "x2": [1.0]}, "reference.x2"),
        ({"x1": [0.0, 1.0]}, "reference"),
        ("sine", "reference"),
    ]:
        with pytest.raises(vsc.FieldError) as e:
            vsc.simulate(p, c, [0.0, 0.0], 1.0, 1e-3, reference=ref)
        assert e.value.field == field, ref


def test_campaigns_and_frozen_loops_take_the_reference_and_z0_too():
    p = vsc.RegularPlant([[-1.0]], [[1.0]], [[0.0]], 0.0, 1.0)
    c = vsc.Controller(vsc.ConventionalManifold([S1]), vsc.ReachingLaw.saturation(RHO, EPS))
    ref = {"t": [0.0, 4.0], "x1": [0.3, 0.3], "x2": [0.3, 0.3]}  # a setpoint: x2d = -a11 x1d
    one = vsc.simulate(p, c, [0.0, 0.0], 4.0, 1e-3, reference=ref)
    mc = vsc.monte_carlo(p, c, [0.0, 0.0], 4.0, 1e-3, runs=3, reference=ref)
    k = mc["names"].index("x1[0]")
    # Without dispersion every run is simulate's flight, bit for bit.
    assert (mc["final"][:, k] == one["x1[0]"][-1]).all()
    # On the manifold e' = a11 e - s1 e = -3 e: from 0.3 after about 1 s of
    # reaching, 0.3 exp(-3 * 3) = 3.7e-5 at the most.
    assert abs(one["x1[0]"][-1] - 0.3) < 4e-5
    # About the setpoint the loop is the regulator's about the origin (an LTI
    # error dynamics): the same matrices, where regulation's state is 0.
    A1, B1, C1, D1 = vsc.linearize(p, c, 1.0, [0.3, 0.3], reference=ref)
    A0, B0, C0, D0 = vsc.linearize(p, c, 1.0, [0.0, 0.0])
    np.testing.assert_allclose(A1, A0, atol=1e-9)
    np.testing.assert_allclose(C1, C0, rtol=1e-9)
    # Off the setpoint by 0.3 (sigma = 0.9 = 90 eps), refused; regulation there is fine.
    with pytest.raises(vsc.LinearizeError, match="outside the boundary layer"):
        vsc.linearize(p, c, 1.0, [0.0, 0.0], reference=ref)
    dsm = vsc.Controller(vsc.DynamicManifold([1.0], wn=2.0), vsc.ReachingLaw.saturation(RHO, EPS), model=p)
    with pytest.raises(vsc.FieldError, match="z0"):
        vsc.monte_carlo(p, dsm, [0.0, 0.0], 1.0, 1e-3, runs=2, z0=[0.0, 0.0])
    assert vsc.margins(p, dsm, 0.5, [0.0, 0.0], z0=[0.0])["stable"] is True
