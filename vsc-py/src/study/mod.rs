//! `vsc.alv`: the launch-vehicle pitch study (the crate `alv-pitch`) from
//! Python, with the command-line tool's checks, messages and outputs.

use alv_pitch::campaign::{self, Campaign};
use alv_pitch::error::{Name, Param};
use alv_pitch::{analysis, Autopilot, Study};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert;
use crate::errors;
use crate::framework::{shown, whole};
use crate::interrupt;

mod scenario;
mod shards;

pub use scenario::PyScenario;

/// The largest trace `simulate` returns, rows (as the command-line tool).
const MAX_TRACE_ROWS: f64 = 1e6;

/// The law named `law` (`"csm"` or `"dsm"`).
pub fn law(law: &str) -> PyResult<Autopilot> {
    match law {
        "csm" => Ok(Autopilot::Csm),
        "dsm" => Ok(Autopilot::Dsm),
        other => Err(errors::text_field("law", other, "\"csm\" or \"dsm\"")),
    }
}

/// The study of a scenario, built without the GIL, after the environment
/// the flights read is checked (the dispatch variables).
fn study(py: Python<'_>, sc: &PyScenario) -> PyResult<Study> {
    campaign::check_environment().map_err(errors::input)?;
    let s = sc.inner.clone();
    py.detach(move || Study::new(s)).map_err(errors::input)
}

/// The scenario of `sc`, copied: the call holds no borrow of it, so that a
/// callback may change it (the change applies to the next call).
fn copied(sc: &Bound<'_, PyScenario>) -> PyScenario {
    sc.borrow().clone()
}

/// One flight of ``law`` over the scenario's horizon against its nominal
/// truth, as ``alv-pitch simulate``.
///
/// Parameters
/// ----------
/// scenario : Scenario
/// law : {"csm", "dsm"}
/// every : int, default 10
///     Record every ``every``-th integration step in the trace (``0``: no
///     trace).
///
/// Returns
/// -------
/// metrics : dict
///     The metrics, equal to the command's JSON (``--metrics``) to the
///     last bit.
/// trace : dict of str to numpy.ndarray
///     The trace by column, in the columns and units of the command's
///     ``trace.csv`` (``t_s``, ``theta_c_rad``, ...): ``pandas.DataFrame(trace)``
///     is the table. Empty when ``every == 0``.
///
/// Raises
/// ------
/// FieldError
///     A bad ``law`` or ``every``.
/// DesignError
///     A DSM with no good design.
///
/// Notes
/// -----
/// The flight runs without the GIL.
#[pyfunction(name = "simulate_study")]
#[pyo3(signature = (scenario, law, every = None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    law: &str,
    every: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    let law = self::law(law)?;
    let every = match every {
        Some(e) => whole("every", e, 0, u64::MAX, "0 (no trace) or more steps")? as usize,
        None => 10,
    };
    let study = study(py, &copied(scenario))?;
    let steps = study.span().steps as f64;
    if every > 0 && steps / every as f64 > MAX_TRACE_ROWS {
        return Err(errors::field(
            "every",
            every as f64,
            alv_pitch::error::Allowed::bound(
                "at least ",
                (steps / MAX_TRACE_ROWS).ceil(),
                " for a trace of at most 1e6 rows",
            ),
        ));
    }
    let run = interrupt::call(py, || study.simulate(law, every))?.map_err(errors::input)?;
    let text = alv_pitch::output::json_text(&run.metrics, false, "the metrics").map_err(errors::tool)?;
    let metrics = convert::json(py, &text)?;
    let trace = match &run.trace {
        Some(r) => convert::recorder(py, r)?,
        None => PyDict::new(py),
    };
    Ok((metrics, trace))
}

/// The DSM's on-line design at one instant, as ``alv-pitch design``:
/// the frozen design model, ``W(s)``, the closed loop and its conditioning.
///
/// Parameters
/// ----------
/// scenario : Scenario
/// t : float
///     The instant, s, in [0, horizon].
/// wn : float, optional
///     The closed loop's natural frequency, rad/s (``dsm.wn`` when absent).
///
/// Returns
/// -------
/// dict
///     The command's JSON, with numeric lists as numpy arrays.
///
/// Raises
/// ------
/// FieldError
///     ``t`` outside the flight, a bad ``wn``.
/// DesignError
///     No design at ``t``.
#[pyfunction]
#[pyo3(signature = (scenario, t, wn = None))]
pub fn design<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    t: f64,
    wn: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut sc = copied(scenario);
    if let Some(wn) = wn {
        sc.inner.dsm.wn = wn;
    }
    let s = sc.inner.clone();
    let study = py.detach(move || Study::new(s)).map_err(|e| {
        errors::input(if wn.is_some() {
            e.renamed("dsm.wn", Name::Flag("wn"))
        } else {
            e
        })
    })?;
    let h = study.scenario().program.horizon;
    if !(t.is_finite() && (0.0..=h).contains(&t)) {
        return Err(errors::field("t", t, "a time in [0, horizon] s"));
    }
    let d = py
        .detach(|| alv_pitch::design_report::design_at(&study, t))
        .map_err(errors::tool)?;
    let text = alv_pitch::output::json_text(&d, false, "the design").map_err(errors::tool)?;
    convert::json_arrays(py, &text)
}

/// The instants of an analysis: `at`, or `0, every, 2 every, ...`, or every
/// second (as `alv-pitch analyze`).
fn instants(study: &Study, at: Option<&Bound<'_, PyAny>>, every: Option<f64>) -> PyResult<Vec<f64>> {
    match (at, every) {
        (Some(_), Some(_)) => Err(errors::input(alv_pitch::InputError::option(
            "every",
            "give `at` or `every`, not both",
        ))),
        (Some(at), None) => {
            let times: Vec<f64> = match at.extract::<f64>() {
                Ok(t) => vec![t],
                Err(_) => at
                    .try_iter()
                    .map_err(|_| {
                        errors::text_field("at", &at.to_string(), "a time or a sequence of times, s")
                    })?
                    .map(|x| x.and_then(|x| x.extract::<f64>()))
                    .collect::<PyResult<_>>()
                    .map_err(|_| {
                        errors::text_field("at", &at.to_string(), "a time or a sequence of times, s")
                    })?,
            };
            if times.len() > analysis::MAX_INSTANTS {
                return Err(errors::field("at", times.len() as f64, "at most 100000 instants"));
            }
            Ok(times)
        }
        (None, every) => {
            let dt = every.unwrap_or(1.0);
            if !(dt.is_finite() && dt > 0.0) {
                return Err(errors::field("every", dt, "a spacing > 0 s"));
            }
            let h = study.nominal().horizon();
            if h / dt + 1.0 > analysis::MAX_INSTANTS as f64 {
                return Err(errors::field(
                    "every",
                    dt,
                    alv_pitch::error::Allowed::bound(
                        "at least ",
                        h / (analysis::MAX_INSTANTS as f64 - 1.0),
                        " s for at most 100000 instants",
                    ),
                ));
            }
            Ok(analysis::instants(study, 0.0, dt))
        }
    }
}

/// The frozen-time margins and poles of ``law`` along the flight, as
/// ``alv-pitch analyze`` (the loop broken at the servo command).
///
/// Parameters
/// ----------
/// scenario : Scenario
/// law : {"csm", "dsm"}
/// at : float or sequence of float, optional
///     The instants, s.
/// every : float, optional
///     The spacing of the instants ``0, every, ...`` up to the horizon, s
///     (1 s when neither is given).
/// jacobians : {"differences", "exact"}, optional
///     How the frozen matrices are taken: central differences (the
///     figures' way, refusing a kink within their step) or dual numbers
///     (exact to rounding), as ``alv-pitch analyze --jacobians``.
///
/// Returns
/// -------
/// dict of str to numpy.ndarray
///     The margins table by column, the columns of the command's CSV
///     (``t_s``, ``law``, ``gm_low_db``, ...; docs/analysis.md); ``law`` is
///     a list of str. Instants with no linear loop are left out, as in the
///     CSV.
///
/// Raises
/// ------
/// FieldError
///     An instant outside the flight, a bad spacing, an unknown
///     ``jacobians``.
#[pyfunction]
#[pyo3(signature = (scenario, law, at = None, every = None, jacobians = "differences"))]
pub fn analyze<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    law: &str,
    at: Option<&Bound<'py, PyAny>>,
    every: Option<f64>,
    jacobians: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = &copied(scenario);
    let law = self::law(law)?;
    let jacobians = match jacobians {
        "differences" => analysis::Jacobians::Differences,
        "exact" => analysis::Jacobians::Exact,
        other => {
            return Err(errors::text_field(
                "jacobians",
                other,
                "\"differences\" or \"exact\"",
            ))
        }
    };
    let study = study(py, scenario)?;
    let at_given = at.is_some();
    let times = instants(&study, at, every)?;
    let a = interrupt::call(py, || analysis::analyse_with(&study, law, &times, jacobians))?.map_err(|e| {
        let source = if at_given { "at" } else { "every" };
        errors::input_named(e, &|p| {
            if p == Param::At {
                source
            } else {
                errors::argument(p)
            }
        })
    })?;
    let text = analysis::csv(law, &a.rows);
    let (header, rows) = text.split_once('\n').unwrap_or((&text, ""));
    let mut table = convert::Table::new(header);
    table.push_lines(rows);
    table.into_dict(py)
}

/// The loop of ``law`` frozen at instant ``t`` and broken at the servo
/// command, as ``alv-pitch analyze --loop-at``: ``L(s) = C (sI - A)^-1 B + D``
/// with the negative-feedback sign, so that ``control.ss(A, B, C, D)`` and
/// ``control.stability_margins`` take it as it is.
///
/// Parameters
/// ----------
/// scenario : Scenario
/// law : {"csm", "dsm"}
/// t : float
///     The instant, s.
///
/// Returns
/// -------
/// A, B, C, D : numpy.ndarray
///     2-D arrays, ``n x n``, ``n x 1``, ``1 x n`` and ``1 x 1``.
///
/// Raises
/// ------
/// FieldError
///     ``t`` outside the flight.
/// LinearizeError
///     No linear loop at ``t`` (lift-off, a kink of the law).
#[pyfunction]
pub fn frozen_loop<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    law: &str,
    t: f64,
) -> PyResult<convert::Abcd<'py>> {
    let law = self::law(law)?;
    let study = study(py, &copied(scenario))?;
    let mut a = interrupt::call(py, || analysis::analyse(&study, law, &[t]))?
        .map_err(|e| errors::input_named(e, &|p| if p == Param::At { "t" } else { errors::argument(p) }))?;
    if let Some((_, e)) = a.skipped.pop() {
        return Err(errors::input(e));
    }
    let f = a
        .rows
        .pop()
        .ok_or_else(|| errors::field("t", t, "an instant of the flight"))?;
    let l = f
        .frozen
        .loop_at_input(0)
        .expect("the pitch loop has one command channel");
    Ok(crate::framework::abcd(py, &l))
}

/// The arguments both campaigns take: `runs` (1 to 1e7), `seed` (any
/// 64-bit seed, [`campaign::DEFAULT_SEED`] when absent) and `threads` (1 to
/// 256, 0 for one per core when absent).
fn campaign_args(
    runs: &Bound<'_, PyAny>,
    seed: Option<&Bound<'_, PyAny>>,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<(usize, u64, usize)> {
    let runs = whole(
        "runs",
        runs,
        1,
        campaign::MAX_RUNS as u64,
        "a whole number from 1 to 10000000",
    )? as usize;
    let seed = match seed {
        None => campaign::DEFAULT_SEED,
        Some(s) => whole(
            "seed",
            s,
            0,
            u64::MAX,
            "a whole number from 0 to 18446744073709551615 (a 64-bit seed)",
        )?,
    };
    let threads = match threads {
        None => 0,
        Some(n) => whole(
            "threads",
            n,
            1,
            campaign::MAX_THREADS as u64,
            "a whole number from 1 to 256 (absent: one per core)",
        )? as usize,
    };
    Ok((runs, seed, threads))
}

/// Builds `table` from the rows `fly` hands to its `push` (the CSV lines
/// of a run, in run order) without the GIL, calling `progress` with `1` a
/// run on the calling thread, which checks for signals (Ctrl-C stops the
/// flights within about half a second).
fn fly_table(
    py: Python<'_>,
    mut table: convert::Table,
    progress: Option<&Bound<'_, PyAny>>,
    fly: impl FnOnce(&mut dyn FnMut(&str)) -> Result<(), alv_pitch::error::Error> + Send,
) -> PyResult<convert::Table> {
    let ticking = progress.is_some();
    let (result, table) = interrupt::run(
        py,
        |ticks: &std::sync::mpsc::Sender<()>| {
            let r = fly(&mut |rows: &str| {
                table.push_lines(rows);
                if ticking {
                    let _ = ticks.send(());
                }
            });
            (r, table)
        },
        |_, ()| progress.map_or(Ok(()), |cb| cb.call1((1,)).map(drop)),
    )?;
    result.map_err(errors::tool)?;
    Ok(table)
}

/// The most rows (runs x laws) a campaign's table in memory may have: a
/// row of the table (`convert::Table`) holds 8 bytes a number column (20 in
/// `runs.csv`), 1 a flag and 4 a text column (8 more once returned as a
/// list of str): about 184 bytes, so 1.8 GB at most. The command-line tool
/// streams any campaign to files in constant memory.
pub const MAX_TABLE_ROWS: usize = 10_000_000;

/// A Monte Carlo campaign of dispersed flights, as ``alv-pitch
/// monte-carlo`` and on its engine (the same draws, the same lanes, the
/// same rows), without writing files.
///
/// Parameters
/// ----------
/// scenario : Scenario
/// law : {"csm", "dsm", "both"}
/// runs : int
///     The number of runs (each flown by every law asked), 1 to 1e7, with
///     at most 1e7 rows (runs x laws) in the table.
/// seed : int, default 1
///     Any 64-bit seed, 0 to 2**64 - 1 (the command line's default, 1).
/// threads : int, optional
///     Worker threads, 1 to 256 (one per core when absent).
/// lanes : {1, 4, 8}, optional
///     Runs flown at once in the vector unit (absent: the best for this
///     build and CPU, 8 in a release build such as the wheel, 1 in the dev
///     build of the tests); the table is the same, bit for bit, for every
///     count.
/// progress : callable, optional
///     Called with ``1`` after each run, in run order, on the calling
///     thread: ``tqdm(total=runs).update`` is a progress bar. An exception
///     it raises stops the campaign and is raised at once.
/// shard : (int, int), optional
///     ``(k, n)``: fly only the runs ``[(k-1) runs / n, k runs / n)``, as
///     the command line's ``--shard k/n`` (``1 <= k <= n <= runs``); each
///     run is the one the whole campaign flies, bit for bit, and
///     :func:`merge` joins the ``n`` tables into the whole campaign's.
///
/// Returns
/// -------
/// Table
///     A dict of str to numpy.ndarray: the command's ``runs.csv`` by
///     column (``index``, ``law``, the metrics and the draw; a text column
///     such as ``law`` is a list of str). The columns are built as the runs
///     arrive: about 184 bytes a row (a float64 a numeric column), never
///     the rows' text. Its ``campaign`` attribute names the campaign and
///     shard it is, for :func:`merge`.
///
/// Raises
/// ------
/// FieldError, OptionError
///     Bad arguments (checked before any flight).
/// InputError
///     A run whose dispersed truth cannot be flown (names the run and its
///     draw).
/// KeyboardInterrupt
///     Ctrl-C: the flights stop within about half a second and nothing is
///     returned.
#[pyfunction]
#[pyo3(signature = (scenario, law, runs, seed = None, threads = None, lanes = None, progress = None, shard = None))]
#[allow(clippy::too_many_arguments)] // one per option of the command
pub fn monte_carlo<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    law: &str,
    runs: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    lanes: Option<&Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
    shard: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let laws =
        match law {
            "both" => vec![Autopilot::Csm, Autopilot::Dsm],
            other => vec![self::law(other)
                .map_err(|_| errors::text_field("law", other, "\"csm\", \"dsm\" or \"both\""))?],
        };
    let (runs, seed, threads) = campaign_args(runs, seed, threads)?;
    const LANES: &str = "1, 4 or 8 (absent: the best for this CPU)";
    let lanes = match lanes {
        None => campaign::LaneCount::Best,
        Some(n) => campaign::LaneCount::new(whole("lanes", n, 1, 8, LANES)? as usize)
            .map_err(|_| errors::text_field("lanes", &shown(n), LANES))?,
    };
    let c = Campaign {
        laws,
        runs,
        seed,
        shard: crate::framework::shard(shard)?,
    };
    campaign::check_arguments(&c, threads).map_err(errors::input)?;
    let rows = c.range().len() * c.laws.len();
    if rows > MAX_TABLE_ROWS {
        return Err(errors::input(alv_pitch::InputError::count(
            Name::Flag("runs"),
            c.runs as u64,
            alv_pitch::error::Allowed::count(
                "at most ",
                (MAX_TABLE_ROWS / c.laws.len()) as u64,
                " a shard, for a table of at most 1e7 rows in memory (about 184 bytes a row; shard=(k, n) flies a part); the command line streams any campaign to files",
            ),
        )));
    }
    let sc = copied(scenario);
    let fingerprint = campaign::fingerprint(&sc.inner);
    let study = study(py, &sc)?;
    campaign::check(&study, &c, threads).map_err(errors::input)?;
    let header = campaign::metrics_csv_header();
    let table = convert::Table::new(&header);
    // The workers fly; the campaign's thread builds the table in run order
    // and, for a `progress`, sends a tick a run; the calling thread calls
    // `progress` with each and checks for signals.
    let table = fly_table(py, table, progress.as_ref(), |push| {
        campaign::fly_runs_in_lanes(&study, &c, threads, lanes, &|| {}, |(r, _)| {
            push(r);
            Ok(())
        })
        .map(drop)
    })?;
    shards::table(py, table.into_dict(py)?, &c, &fingerprint)
}

/// The frozen-time margins of every dispersed run of a campaign along its
/// flight, as ``alv-pitch monte-carlo-margins`` (its ``margins.csv``, by
/// column).
///
/// Run ``i`` is :func:`monte_carlo`'s run ``i`` (the same draw; the
/// autopilot designed on the nominal), flown once to find where it is lost,
/// then analysed as :func:`analyze` analyses the nominal at the instants
/// ``0, every, 2 every, ...`` up to its loss.
///
/// Parameters
/// ----------
/// scenario : Scenario
/// law : {"csm", "dsm"}
/// runs : int
///     The number of runs, 1 to 1e7.
/// seed : int, default 1
///     The campaign's seed (0 to 2**64 - 1).
/// every : float, default 5.0
///     The spacing of the instants, s (> 0, at most 1e4 instants).
/// threads : int, optional
///     Worker threads, 1 to 256 (one per core when absent).
/// shard : (int, int), optional
///     ``(k, n)``: only the runs of shard ``k`` of ``n``; the shards'
///     tables, stacked in order, are the whole campaign's.
/// progress : callable, optional
///     Called with ``1`` after each run, on the calling thread.
///
/// Returns
/// -------
/// dict of str to numpy.ndarray
///     ``index`` (the run), then :func:`analyze`'s columns, one row a run
///     and instant. ``numpy.percentile`` of a column over the rows of one
///     instant is the command's ``margins_summary.json``.
///
/// Raises
/// ------
/// FieldError, OptionError
///     Bad arguments (checked before any flight).
/// InputError
///     A run whose dispersed truth cannot be flown.
#[pyfunction]
#[pyo3(signature = (scenario, law, runs, seed = None, every = 5.0, threads = None, shard = None, progress = None))]
#[allow(clippy::too_many_arguments)] // one per option of the command
pub fn monte_carlo_margins<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    law: &str,
    runs: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    every: f64,
    threads: Option<&Bound<'py, PyAny>>,
    shard: Option<&Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let law = self::law(law)?;
    let (runs, seed, threads) = campaign_args(runs, seed, threads)?;
    let c = Campaign {
        laws: vec![law],
        runs,
        seed,
        shard: crate::framework::shard(shard)?,
    };
    campaign::check_arguments(&c, threads).map_err(errors::input)?;
    let study = study(py, &copied(scenario))?;
    campaign::margins::check_margins(&study, &c, every, threads).map_err(errors::input)?;
    let table = convert::Table::new(&campaign::margins::margins_header(law));
    let table = fly_table(py, table, progress.as_ref(), |push| {
        campaign::margins::fly_margins(&study, &c, every, threads, &|| {}, |r| {
            push(&r.rows);
            Ok(())
        })
        .map(drop)
    })?;
    table.into_dict(py)
}

/// Registers the study's class and functions (`vsc._vsc.alv_*`; the package
/// `vsc.alv` names them).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(frozen_loop, m)?)?;
    m.add_function(wrap_pyfunction!(monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(shards::merge, m)?)?;
    m.add_function(wrap_pyfunction!(monte_carlo_margins, m)?)?;
    Ok(())
}
