//! `vsc.monte_carlo`: a dispersion campaign of a user's loop on the
//! framework's engine (`vsc_core::campaign`), each run the flight
//! `vsc.simulate` flies, with the run's own matrices and start.

use numpy::{PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vsc_core::campaign::{fly, CampaignError, Fold, Plan};
use vsc_core::sim::Span;

use super::{
    dispatch, environment, named, span_error, step_bound, whole, Done, Op, PyController, PyGyro, PyPlant,
    PyServo,
};
use crate::{errors, interrupt};

use super::dispersion::{dispersion, stack_arg, Entry};

/// What one run of the campaign gave: its channels' last values, largest
/// magnitudes, root mean squares and integrals, and the rows at the
/// instants.
struct RunOut {
    lost_at: f64,
    drawn: Vec<f64>,
    last: Vec<f64>,
    peak: Vec<f64>,
    rms: Vec<f64>,
    integral: Vec<f64>,
    at: Vec<Vec<f64>>,
}

/// A dispersion campaign of a loop: ``runs`` flights of
/// :func:`simulate`, each with its own plant matrix ``a[i]``, input gain
/// ``b2[i]`` and start ``x0[i]`` (where given; the plant's and ``x0``
/// otherwise), flown on threads without the GIL. Each run is the flight
/// that :func:`simulate` flies with the same arguments, bit for bit, and
/// yields its channels (the columns :func:`simulate` returns, but ``t``)
/// at the end, their largest magnitude, root mean square and integral,
/// and their values at the instants ``at``. Memory is that of the results and one flight per thread.
///
/// Parameters
/// ----------
/// plant, controller, servo, gyro, t_end, dt
///     As :func:`simulate`; the controller designs on its ``model`` when it
///     has one (the nominal plant), else on each run's plant.
/// x0 : array_like, (n,) or (runs, n)
///     The plant state at rest, for every run or one row a run.
/// runs : int, optional
///     The number of runs (1 to 1e9); taken from the per-run arrays when
///     absent, which must then agree.
/// a : array_like, (runs, n, n), optional
///     Each run's plant matrix, the blocks ``[[a11, a12], [a21, a22]]``
///     of :class:`Plant` (not for a scheduled plant).
/// b2 : array_like, (runs,), optional
///     Each run's input gain (non-zero).
/// disperse : dict, optional
///     Entries drawn for each run from its own random stream (ChaCha8 of
///     ``seed`` on the run's stream, as the study's campaigns: a run's draw
///     does not depend on threads or shards), after ``a``, ``b2`` and
///     ``x0``: keys ``"a[i, j]"``, ``"b2"``, ``"x0[i]"`` (0-based), values
///     ``("uniform", lo, hi)`` or ``("normal", mean, sd)`` (Box-Muller),
///     drawn in the dict's order.
/// seed : int, default 0
///     The seed of the draws.
/// at : sequence of float, optional
///     Instants (s, within the span): the rows at the nearest steps.
/// lost : dict, optional
///     A loss criterion, channel name to bound: a run is lost at the first
///     step where a channel's magnitude passes its bound (or is not
///     finite); its ``final``, ``peak``, ``rms``, ``integral`` and ``at``
///     are then those of the steps up to that one (``at`` past it NaN), and
///     ``lost_at`` says when.
/// threads : int, default 0
///     Worker threads, 0 for one per core (at most 256).
/// reference, z0 : optional
///     As :func:`simulate`: the reference every run tracks and the
///     compensator's initial state of every run.
/// shard : (int, int), optional
///     ``(k, n)``: fly only the runs ``[(k-1) runs / n, k runs / n)``, as
///     the command line's ``--shard k/n``; the shards' tables, stacked in
///     order, are the whole campaign's.
///
/// Returns
/// -------
/// dict
///     ``names`` (the channels), ``run`` (the indices flown), ``final``,
///     ``peak`` (the largest magnitude, NaN once a value is), ``rms``
///     (``sqrt(mean v^2)`` over the steps observed) and ``integral``
///     (``sum v dt`` over the steps integrated: every step observed but the
///     last), each of shape (runs flown, channels), ``t`` (the instants of
///     ``at`` on the step grid), ``at`` of shape (runs flown, instants,
///     channels), ``drawn_names`` (the keys of ``disperse``) and ``drawn``
///     of shape (runs flown, entries): each run's draws, and ``lost_at``
///     (runs flown,): the time of each run's loss, NaN for none.
///
/// Raises
/// ------
/// FieldError
///     A bad argument, named (``a``, ``b2``, ``x0``, ``runs``, ``at``,
///     ``threads``, ``shard``, and :func:`simulate`'s), or the first run
///     whose plant cannot be flown (``run`` and its index).
/// KeyboardInterrupt
///     Ctrl-C: the campaign stops within about half a second.
#[pyfunction]
#[pyo3(name = "monte_carlo_loop")] // `vsc.monte_carlo`; `monte_carlo` is the study's
#[pyo3(signature = (plant, controller, x0, t_end, dt, runs = None, a = None, b2 = None, disperse = None, seed = 0, at = None, lost = None, servo = None, gyro = None, threads = None, shard = None, reference = None, z0 = None))]
#[allow(clippy::too_many_arguments)] // simulate's arguments and the dispersion
pub(super) fn monte_carlo<'py>(
    py: Python<'py>,
    plant: &PyPlant,
    controller: &PyController,
    x0: &Bound<'py, PyAny>,
    t_end: f64,
    dt: f64,
    runs: Option<&Bound<'py, PyAny>>,
    a: Option<&Bound<'py, PyAny>>,
    b2: Option<&Bound<'py, PyAny>>,
    disperse: Option<&Bound<'py, PyDict>>,
    seed: u64,
    at: Option<Vec<f64>>,
    lost: Option<&Bound<'py, PyDict>>,
    servo: Option<PyServo>,
    gyro: Option<PyGyro>,
    threads: Option<&Bound<'py, PyAny>>,
    shard: Option<&Bound<'py, PyAny>>,
    reference: Option<&Bound<'py, PyAny>>,
    z0: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    environment()?;
    let n = plant.n1 + 1;
    let span = Span::exact(0.0, t_end, dt).map_err(|e| span_error(e, t_end, dt))?;
    step_bound(dt, servo.as_ref(), gyro.as_ref())?;
    super::relay_warning(py, controller, dt)?;
    let a = a.map(|a| stack_arg(a, "a", n, n)).transpose()?;
    if a.is_some() && plant.schedule.is_some() {
        return Err(errors::text_field(
            "a",
            "given for a scheduled plant",
            "a plant of constant matrices (a scheduled plant's samples are its own)",
        ));
    }
    let b2 = b2.map(|b| stack_arg(b, "b2", 1, 1)).transpose()?;
    if let Some(b) = b2.iter().flatten().position(|b| b[0] == 0.0) {
        return Err(errors::field(
            format!("b2[{b}]"),
            0.0,
            "non-zero (the input must reach x2)",
        ));
    }
    // One start for every run, (n,), or one row a run, (runs, n).
    let ndim = x0
        .py()
        .import("numpy")?
        .call_method1("ndim", (x0,))?
        .extract::<usize>()
        .unwrap_or(0);
    let x0s = if ndim == 2 {
        (None, Some(stack_arg(x0, "x0", n, 1)?))
    } else {
        (Some(super::matrix_arg(x0, "x0", Some(n), Some(1))?), None)
    };
    let disperse = disperse
        .map(|d| dispersion(d, n))
        .transpose()?
        .unwrap_or_default();
    if plant.schedule.is_some()
        && disperse
            .iter()
            .any(|(_, e, _)| matches!(e, Entry::A(..) | Entry::B2))
    {
        return Err(errors::text_field(
            "disperse",
            "a or b2 of a scheduled plant",
            "x0 entries only (a scheduled plant's samples are its own)",
        ));
    }
    // The runs: given, or the per-run arrays' length, which must agree.
    let lengths = [
        ("a", a.as_ref().map(Vec::len)),
        ("b2", b2.as_ref().map(Vec::len)),
        ("x0", x0s.1.as_ref().map(Vec::len)),
    ];
    let runs = match runs {
        Some(r) => whole(
            "runs",
            r,
            1,
            vsc_core::campaign::MAX_RUNS as u64,
            "a whole number from 1 to 1e9",
        )? as usize,
        None => lengths.iter().find_map(|(_, l)| *l).unwrap_or(1),
    };
    for (name, l) in lengths {
        if let Some(l) = l.filter(|l| *l != runs) {
            return Err(errors::field(
                name,
                l as f64,
                vsc_core::input::Allowed::count("one row a run: ", runs as u64, " rows"),
            ));
        }
    }
    let at = at.unwrap_or_default();
    let mut steps_at = Vec::with_capacity(at.len());
    for &t in &at {
        if !t.is_finite() || t < span.t0 || t > t_end {
            return Err(errors::field("at", t, "instants within the span, 0 to t_end s"));
        }
        steps_at.push(((t - span.t0) / span.h).round() as usize);
    }
    // The loss criterion: channel name -> bound.
    let mut watch: Vec<(String, f64)> = Vec::new();
    for (k, v) in lost.iter().flat_map(|d| d.iter()) {
        let key: String = k
            .extract()
            .map_err(|_| errors::text_field("lost", &k.to_string(), "channel names (str)"))?;
        let bound: f64 = v
            .extract()
            .ok()
            .filter(|b: &f64| b.is_finite() && *b > 0.0)
            .ok_or_else(|| {
                errors::text_field(format!("lost[{key:?}]"), &v.to_string(), "a finite bound > 0")
            })?;
        watch.push((key, bound));
    }
    let threads = match threads {
        Some(t) => whole(
            "threads",
            t,
            0,
            vsc_core::campaign::MAX_THREADS as u64,
            "0 (one per core) to 256",
        )? as usize,
        None => 0,
    };
    let shard = super::inputs::shard(shard)?;
    let plan = Plan {
        runs,
        seed,
        shard,
        threads,
    };
    // Run `i`'s plant and start.
    let run_plant = |i: usize| {
        let mut p = plant.clone();
        if let Some(a) = &a {
            p.model.copy_from(&a[i]);
        }
        if let Some(b) = &b2 {
            p.b2 = b[i][0];
        }
        p
    };
    let start = |i: usize| -> Vec<f64> {
        match (&x0s.0, &x0s.1) {
            (_, Some(s)) => s[i].iter().copied().collect(),
            (Some(m), None) => m.iter().copied().collect(),
            (None, None) => unreachable!("x0 is one of the two"),
        }
    };
    // Every run tracks the same reference from the same compensator state.
    let op = Op::Fly {
        span,
        every: 1,
        start: std::sync::Arc::new(super::Start::of(reference, z0, plant.n1, &span)?),
    };
    // Each worker reduces its run's trace to the run's row before handing
    // it on: the scheduler's window holds rows, not traces, and memory is
    // one trace a thread.
    let summary = |r: &vsc_core::sim::Recorder, watched: &[(usize, f64)]| {
        let k = r.names().len() - 1;
        // The first row where a watched channel is past its bound (or not
        // finite) ends the run: what follows is what a flight stopped there
        // would give.
        let hit = r
            .rows()
            .position(|row| watched.iter().any(|&(c, b)| !(row[c].abs() <= b)));
        let end = hit.map_or(r.len(), |e| e + 1);
        let lost_at = hit.map_or(f64::NAN, |e| r.row(e)[0]);
        // The framework's folds, over the rows observed.
        let fold = |f: Fold| -> Vec<f64> {
            (1..=k)
                .map(|c| {
                    f.of_series(&span, r.rows().take(end).map(|row| row[c]))
                        .unwrap_or(f64::NAN)
                })
                .collect()
        };
        let (peak, rms, integral) = (fold(Fold::Peak), fold(Fold::Rms), fold(Fold::Integral));
        let last = r.row(end - 1)[1..].to_vec();
        let at = steps_at
            .iter()
            .map(|&s| {
                if s < end {
                    r.row(s)[1..].to_vec()
                } else {
                    vec![f64::NAN; k]
                }
            })
            .collect();
        RunOut {
            lost_at,
            drawn: Vec::new(),
            last,
            peak,
            rms,
            integral,
            at,
        }
    };
    let flown = interrupt::call(py, || {
        let mut names = None;
        let mut out: Vec<RunOut> = Vec::with_capacity(plan.range().len().min(1 << 16));
        let r = fly(
            &plan,
            |i, rng| {
                let (mut p, mut x) = (run_plant(i), start(i));
                let mut drawn = Vec::with_capacity(disperse.len());
                for (_, e, d) in &disperse {
                    let v = d.draw(rng);
                    match *e {
                        Entry::A(r, c) => p.model[(r, c)] = v,
                        Entry::B2 => p.b2 = v,
                        Entry::X0(r) => x[r] = v,
                    }
                    drawn.push(v);
                }
                if p.b2 == 0.0 {
                    return Err((i, Ok("b2 drawn 0: the input must reach x2".to_owned())));
                }
                let done = dispatch(&p, controller, servo, gyro, &x, op.clone()).map_err(|e| (i, Err(e)))?;
                match done {
                    Ok(Done::Flown(r, ch)) => {
                        let r = named(r, ch).map_err(|e| (i, Err(e)))?;
                        let mut watched = Vec::with_capacity(watch.len());
                        for (key, b) in &watch {
                            let c = r
                                .names()
                                .iter()
                                .position(|n| n == key)
                                .filter(|&c| c > 0)
                                .ok_or_else(|| {
                                    let all = r.names()[1..].join(", ");
                                    (
                                        i,
                                        Err(errors::text_field(
                                            "lost",
                                            &format!("{key:?} (the channels: {all})"),
                                            "a channel of the flight",
                                        )),
                                    )
                                })?;
                            watched.push((c, *b));
                        }
                        let mut row = summary(&r, &watched);
                        row.drawn = drawn;
                        Ok((r.names()[1..].to_vec(), row))
                    }
                    Ok(Done::Frozen(_)) => unreachable!("a flight records"),
                    Err(e) => Err((i, Ok(e))),
                }
            },
            |_, (ch, row)| {
                names.get_or_insert(ch);
                out.push(row);
                Ok(())
            },
        );
        r.map(|_| (names, out))
    })?;
    let (names, out) = match flown {
        Ok(v) => v,
        Err(CampaignError::Interrupted) => {
            return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                "the campaign was interrupted",
            ))
        }
        Err(CampaignError::Run {
            source: (_, Err(e)), ..
        }) => return Err(e),
        Err(CampaignError::Run {
            run,
            source: (_, Ok(e)),
        }) => {
            return Err(errors::text_field(
                format!("run {run}"),
                &e,
                "a loop that can be flown",
            ))
        }
        Err(CampaignError::Plan(e)) => return Err(errors::text_field(e.field, &e.value, e.expected)),
        Err(CampaignError::ThreadPool(e)) => {
            return Err(errors::text_field(
                "threads",
                &e.to_string(),
                "threads the system can start",
            ))
        }
    };
    let names = names.unwrap_or_default();
    let k = names.len();
    let m = out.len();
    let d = PyDict::new(py);
    d.set_item("names", names)?;
    d.set_item("run", plan.range().collect::<Vec<usize>>())?;
    let table = |f: &dyn Fn(&RunOut) -> &Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = out.iter().flat_map(|r| f(r).iter().copied()).collect();
        numpy::PyArray1::from_vec(py, flat).reshape([m, k])
    };
    d.set_item("final", table(&|r| &r.last)?)?;
    d.set_item("peak", table(&|r| &r.peak)?)?;
    d.set_item("rms", table(&|r| &r.rms)?)?;
    d.set_item("integral", table(&|r| &r.integral)?)?;
    let t: Vec<f64> = steps_at.iter().map(|&s| span.t0 + s as f64 * span.h).collect();
    d.set_item("t", t)?;
    let flat: Vec<f64> = out.iter().flat_map(|r| r.at.iter().flatten().copied()).collect();
    let at3: Bound<'py, PyArray3<f64>> =
        numpy::PyArray1::from_vec(py, flat).reshape([m, steps_at.len(), k])?;
    d.set_item("at", at3)?;
    d.set_item(
        "lost_at",
        numpy::PyArray1::from_vec(py, out.iter().map(|r| r.lost_at).collect()),
    )?;
    d.set_item(
        "drawn_names",
        disperse.iter().map(|(k, _, _)| k.clone()).collect::<Vec<_>>(),
    )?;
    let flat: Vec<f64> = out.iter().flat_map(|r| r.drawn.iter().copied()).collect();
    d.set_item(
        "drawn",
        numpy::PyArray1::from_vec(py, flat).reshape([m, disperse.len()])?,
    )?;
    Ok(d)
}
