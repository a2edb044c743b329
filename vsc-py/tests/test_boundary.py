"""The Python boundary as strict as the command line: signals and callback
errors stop a long call at once, a campaign's table grows with its values
only, and the module checks what the tool checks, with the same defaults
and domains."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import vsc
from vsc import alv


def short(horizon=2.0):
    sc = alv.Scenario()
    sc.set("program.horizon", horizon)
    return sc


def lag():
    return vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0)


def csm():
    return vsc.Controller(vsc.ConventionalManifold([2.0]), vsc.ReachingLaw.saturation(2.0, 0.01))


# --- signals and callbacks ------------------------------------------------

# The long calls of the module, each far longer than a test may wait: a
# campaign, one long flight of the study, a long analysis, one long flight
# of a user's plant.
LONG_CALLS = {
    "monte_carlo": "alv.monte_carlo(alv.Scenario(), 'both', 1_000_000)",
    "simulate_study": "sc = alv.Scenario(); sc.set('integrator.dt', 1e-5); alv.simulate(sc, 'dsm', every=0)",
    "analyze": "alv.analyze(alv.Scenario(), 'dsm', every=0.0011)",
    "simulate": (
        "import numpy as np; p = vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0);"
        "c = vsc.Controller(vsc.ConventionalManifold([2.0]), vsc.ReachingLaw.saturation(2.0, 0.01));"
        "vsc.simulate(p, c, [0.3, 0.0], 1e5, 1e-4, every=10**9)"
    ),
    # The framework's campaign: many short flights, the token checked
    # between them as well as in each.
    "monte_carlo_loop": (
        "import numpy as np; p = vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0);"
        "c = vsc.Controller(vsc.ConventionalManifold([2.0]), vsc.ReachingLaw.saturation(2.0, 0.01));"
        "vsc.monte_carlo(p, c, [0.3, 0.0], 10.0, 1e-3, runs=10**8)"
    ),
}

# Sends SIGINT to this process `delay` s after the call starts (0.4 s: well
# into the flight, which the checks of its arguments precede by
# milliseconds), and prints how long after the signal the call raised, and
# what.
PROBE = textwrap.dedent(
    """
    import os, signal, sys, threading, time
    # Python's own handler, whatever this process inherited: a shell runs
    # a background job with SIGINT ignored, and Python then keeps it so.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import vsc
    from vsc import alv
    {warm}
    sent = []
    def send():
        time.sleep({delay})
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=send, daemon=True).start()
    try:
        {call}
        print("RETURNED")
    except KeyboardInterrupt:
        print("INTERRUPTED", time.perf_counter() - sent[0])
    except BaseException as e:
        print("RAISED", type(e).__name__, e)
    """
)


def interrupted_after(call, warm="", delay=0.4):
    code = PROBE.format(call=call, warm=warm, delay=delay)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    words = out.stdout.split()
    assert words and words[0] == "INTERRUPTED", (out.stdout, out.stderr)
    return float(words[1])


@pytest.mark.parametrize("name", list(LONG_CALLS))
def test_ctrl_c_stops_a_long_call_within_half_a_second(name):
    # The first call of a process (numpy's API not yet used), then a call
    # after another one.
    for warm in ["", "alv.simulate(alv.Scenario(), 'csm', every=0)"]:
        took = interrupted_after(LONG_CALLS[name], warm=warm)
        # About half a second: the check every 8192 steps (0.1 s of the
        # tests' build) and the 50 ms poll; 0.75 s allows for a loaded CI.
        assert took < 0.75, f"{name} (warm: {bool(warm)}): KeyboardInterrupt {took:.3f} s after Ctrl-C"


def test_a_raising_progress_callback_stops_the_campaign_at_its_first_error():
    calls = []

    def boom(n):
        calls.append(n)
        if len(calls) == 3:
            raise RuntimeError("stop here")

    t0 = time.perf_counter()
    with pytest.raises(RuntimeError, match="stop here"):
        alv.monte_carlo(alv.Scenario(), "dsm", 200_000, progress=boom)
    assert calls == [1, 1, 1], f"called {len(calls)} times"
    assert time.perf_counter() - t0 < 30.0


def test_a_callback_may_change_the_scenario_for_the_next_call():
    sc = short()
    want = alv.monte_carlo(sc, "csm", 4)

    def change(n):
        sc.set("dsm.wn", 7.0)  # raised "Already borrowed" before

    got = alv.monte_carlo(sc, "csm", 4, progress=change)
    assert sc.get("dsm.wn") == 7.0
    for k in want:
        same = want[k] == got[k] if isinstance(want[k], list) else want[k].tobytes() == got[k].tobytes()
        assert same, k


def test_progress_is_called_on_the_calling_thread_in_run_order():
    seen = []
    alv.monte_carlo(short(), "both", 9, lanes=4, threads=2, progress=lambda n: seen.append(threading.get_ident()))
    assert seen == [threading.get_ident()] * 9


# --- memory ---------------------------------------------------------------

MEMORY = textwrap.dedent(
    """
    import os, resource
    from vsc import alv
    sc = alv.Scenario(); sc.set("program.horizon", 0.1); sc.set("dispersions.truth_table_dt", 0.01)
    t = alv.monte_carlo(sc, "csm", {runs})
    assert len(t["index"]) == {runs}
    # The peak, and what is resident now with the table alive.
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    now = int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    print(peak, now)
    """
)


def memory(runs):
    out = subprocess.run([sys.executable, "-c", MEMORY.format(runs=runs)], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return [int(w) for w in out.stdout.split()]


def test_a_campaign_table_grows_with_its_values_not_its_text():
    # A process holding the table of 100 000 runs against one holding 1 000.
    small, large = 1_000, 100_000
    (peak_s, now_s), (peak_l, now_l) = memory(small), memory(large)
    rows = large - small
    # What the table holds: about 184 bytes a row (19 float64 columns, a
    # flag, two text columns), and the allocator's slack.
    assert 100 < (now_l - now_s) / rows < 400, f"{(now_l - now_s) / rows:.0f} bytes a row"
    # While it is built: the rows' text (about 300 bytes a line, 1.6 kB a
    # run of both laws with their traces) was held on top of the table;
    # now the peak grows by less than the table itself (measured 58 bytes
    # a row: the set-up's freed memory is reused).
    assert (peak_l - peak_s) / rows < 300, f"{(peak_l - peak_s) / rows:.0f} bytes a row at the peak"


def test_a_table_past_what_memory_allows_is_refused_before_any_flight():
    t0 = time.perf_counter()
    with pytest.raises(vsc.FieldError) as e:
        alv.monte_carlo(alv.Scenario(), "both", 6_000_000)
    assert e.value.field == "runs" and "at most 5000000" in str(e.value)
    assert time.perf_counter() - t0 < 5.0


# --- the same checks and defaults as the command line ----------------------


def cli_runs(alv_pitch, tmp_path, *args):
    out = tmp_path / ("mc" + "-".join(args))
    subprocess.run(
        [alv_pitch, "--set", "program.horizon=2", "monte-carlo", "--law", "csm", "--runs", "3", "--out", str(out), *args],
        check=True,
        capture_output=True,
    )
    lines = (out / "runs.csv").read_text().splitlines()
    return [float(r.split(",")[-1]) for r in lines[1:]]  # gust_shift_s, drawn from the seed


def test_the_default_seed_and_every_64_bit_seed_are_the_command_lines(alv_pitch, tmp_path):
    t = alv.monte_carlo(short(), "csm", 3)
    assert list(t["gust_shift_s"]) == cli_runs(alv_pitch, tmp_path)
    for seed in [2**63, 2**64 - 1]:
        t = alv.monte_carlo(short(), "csm", 3, seed=seed)
        assert list(t["gust_shift_s"]) == cli_runs(alv_pitch, tmp_path, "--seed", str(seed)), seed
    for seed in [-1, 2**64, 2**70, True, 1.5, "7"]:
        with pytest.raises(vsc.FieldError) as e:
            alv.monte_carlo(short(), "csm", 3, seed=seed)
        assert e.value.field == "seed", seed


@pytest.mark.parametrize(
    "call,field",
    [
        (lambda: alv.simulate(short(), "csm", every=2**70), "every"),
        (lambda: alv.simulate(short(), "csm", every=-1), "every"),
        (lambda: alv.monte_carlo(short(), "csm", 2**70), "runs"),
        (lambda: alv.monte_carlo(short(), "csm", 2, threads=2**70), "threads"),
        (lambda: alv.monte_carlo(short(), "csm", 2, lanes=2**70), "lanes"),
        (lambda: alv.monte_carlo(short(), "csm", 2, lanes=0), "lanes"),
        (lambda: vsc.simulate(lag(), csm(), [0.3, 0.0], 1.0, 1e-3, every=2**70), "every"),
        (lambda: vsc.Gyro(100.0, 0.5, 2**70), "Gyro.channel"),
    ],
)
def test_a_whole_number_out_of_its_domain_names_its_argument(call, field):
    with pytest.raises(vsc.FieldError) as e:
        call()
    assert e.value.field == field, str(e.value)


@pytest.mark.parametrize(
    "t_end,dt",
    [(1.0, 0.7), (1.0, 5.0), (1.0, 0.3), (0.0, 0.1)],
)
def test_a_step_that_does_not_divide_the_span_is_refused(t_end, dt):
    with pytest.raises(vsc.FieldError) as e:
        vsc.simulate(lag(), csm(), [0.3, 0.0], t_end, dt)
    assert e.value.field in ("dt", "t_end"), str(e.value)
    tr = vsc.simulate(lag(), csm(), [0.3, 0.0], 1.0, 0.25)
    assert tr["t"][-1] == 1.0


def test_a_step_past_rk4s_stability_for_the_servo_or_gyro_is_refused():
    c = csm()
    for servo, gyro, dt in [
        (vsc.Servo(0.01), None, 0.02),  # 1.4 tau = 0.014 s
        (None, vsc.Gyro(1000.0, 0.5, 1), 0.002),  # 1.4 / wn = 0.0014 s
        (None, vsc.Gyro(100.0, 5.0, 1), 0.01),  # overdamped: its fast root is 9.9 wn
    ]:
        with pytest.raises(vsc.FieldError, match="RK4") as e:
            vsc.simulate(lag(), c, [0.3, 0.0], 1.0, dt, servo=servo, gyro=gyro)
        assert e.value.field == "dt"
    tr = vsc.simulate(lag(), c, [0.3, 0.0], 1.0, 0.01, servo=vsc.Servo(0.01))
    assert np.all(np.isfinite(tr["x1[0]"]))


def test_complex_matrices_and_unpaired_poles_are_refused():
    with pytest.raises(vsc.FieldError) as e:
        vsc.RegularPlant(np.array([[-1.0 + 1e-3j]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1.0)
    assert "complex" in str(e.value)
    with pytest.raises(vsc.FieldError):
        vsc.simulate(lag(), csm(), np.array([0.3 + 1j, 0.0]), 1.0, 1e-3)
    with pytest.raises(vsc.DesignError, match="conjugate"):
        vsc.DynamicManifold([1.0], wn=2.0, poles=[-1 + 1j, -2.0])
    vsc.DynamicManifold([1.0], wn=2.0, poles=[-1 + 1j, -1 - 1j])


@pytest.mark.parametrize("var,value", [("VSC_DISPATCH", "AVX2"), ("VSC_DISPATCH", "x"), ("ALV_PITCH_DISPATCH", "Avx512")])
def test_an_unknown_dispatch_value_is_refused_naming_the_variable(monkeypatch, var, value):
    monkeypatch.setenv(var, value)
    calls = [lambda: alv.simulate(short(), "csm")]
    if var == "VSC_DISPATCH":
        calls.append(lambda: vsc.simulate(lag(), csm(), [0.3, 0.0], 1.0, 1e-3))
    for call in calls:
        with pytest.raises(vsc.FieldError) as e:
            call()
        assert e.value.field == var and "baseline, avx2, avx512" in str(e.value)


# --- messages -------------------------------------------------------------


def test_a_wrong_type_is_a_field_error_naming_the_argument():
    with pytest.raises(vsc.FieldError) as e:
        vsc.RegularPlant.from_statespace(5)
    assert e.value.field == "sys"


def test_an_empty_analysis_has_every_column():
    for law in ["csm", "dsm"]:
        empty = alv.analyze(short(), law, at=[])
        full = alv.analyze(short(), law, at=[1.0])
        assert list(empty) == list(full)
        assert len(full) == {"csm": 25 + 12, "dsm": 25 + 16}[law]
        assert all(len(v) == 0 for v in empty.values())


def test_escape_sequences_never_reach_a_message():
    sc = alv.Scenario()
    with pytest.raises(vsc.InputError) as e:
        sc.set("dsm.variant", "\x1b[2J")
    assert "\x1b" not in str(e.value), repr(str(e.value))
    with pytest.raises(vsc.InputError) as e:
        alv.Scenario.from_toml('[dsm]\n"\x1b[31mred" = 1\n')
    assert "\x1b" not in str(e.value), repr(str(e.value))


def test_margins_of_an_absurd_plant_are_refused_not_a_crash():
    p = vsc.RegularPlant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[0.0]]), 0.0, 1e300)
    c = vsc.Controller(vsc.ConventionalManifold([2.0]), vsc.ReachingLaw.saturation(2.0, 0.01))
    t0 = time.perf_counter()
    with pytest.raises(vsc.InputError):
        vsc.margins(p, c, 0.0, [0.0, 0.0])
    assert time.perf_counter() - t0 < 10.0


def test_a_table_whose_runs_complete_then_are_lost_keeps_every_field(alv_pitch, tmp_path):
    # Run 0 completes (an empty lost_reason and lost_at_s), run 1 is lost:
    # the column built as numbers turns to text and keeps its empty fields.
    out = tmp_path / "mix"
    subprocess.run(
        [alv_pitch, "--set", "loss.theta_e_max_deg=0.11", "monte-carlo", "--law", "dsm", "--runs", "8", "--seed", "3", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    lines = (out / "runs.csv").read_text().splitlines()
    names = lines[0].split(",")
    rows = [r.split(",") for r in lines[1:]]
    sc = alv.Scenario()
    sc.set("loss.theta_e_max_deg", 0.11)
    t = alv.monte_carlo(sc, "dsm", 8, seed=3)
    reasons = [r[names.index("lost_reason")] for r in rows]
    assert reasons[0] == "" and "theta_e" in reasons, reasons
    assert t["lost_reason"] == reasons
    lost_at = [float(r[names.index("lost_at_s")]) if r[names.index("lost_at_s")] else np.nan for r in rows]
    np.testing.assert_array_equal(t["lost_at_s"], lost_at)
    np.testing.assert_array_equal(t["completed"], [r[names.index("completed")] == "true" for r in rows])


def test_the_type_stubs_name_every_public_function_and_class_with_its_parameters():
    # A stub missing or out of date misleads an editor and a type checker
    # silently: each public name of the compiled module has one, and each
    # function's parameters (names, order, which have defaults) are the
    # module's own signature.
    import ast
    import inspect
    import pathlib

    import vsc._vsc as m

    stub = pathlib.Path(vsc.__file__).with_name("_vsc.pyi")
    tree = ast.parse(stub.read_text())
    defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = sorted(k for k in dir(m) if not k.startswith("_"))
    assert [k for k in public if k not in defs] == [], "public names without a stub"
    for name in public:
        obj = getattr(m, name)
        node = defs[name]
        if not callable(obj) or isinstance(obj, type) or not isinstance(node, ast.FunctionDef):
            continue
        try:
            want = inspect.signature(obj)
        except (TypeError, ValueError):
            continue
        args = node.args
        got = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
        assert got == list(want.parameters), f"{name}: stub {got}, module {list(want.parameters)}"
        n_default = len(args.defaults) + sum(d is not None for d in args.kw_defaults)
        want_default = sum(p.default is not inspect.Parameter.empty for p in want.parameters.values())
        assert n_default == want_default, f"{name}: {n_default} defaults in the stub, {want_default} in the module"
