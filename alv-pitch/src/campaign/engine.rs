//! The engine of a campaign: the shard flown on a thread pool, in groups of
//! lanes, its rows handed to a sink in index order.

use std::fmt::Write as _;
use std::time::Duration;

use super::lanes::LaneCount;
use super::{check, laws, trace_samples, Campaign, TRACE_DT};
use crate::dispersion::Draw;
use crate::error::{Error, Fault, InputError};
use crate::output::push_row;
use crate::study::{Autopilot, Study};

/// What a campaign did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Runs flown (each against every law).
    pub runs: usize,
    /// Flights flown (`runs x laws`).
    pub flights: usize,
    /// Threads that flew them.
    pub threads: usize,
    /// Runs flown at once in the lanes of one register (1: scalar).
    pub lanes: usize,
    /// Wall time of the flights and of writing their rows (the summary and
    /// figures excluded).
    pub flying: Duration,
}

impl Report {
    /// Flights a second over [`Report::flying`].
    pub fn flights_per_second(&self) -> f64 {
        self.flights as f64 / self.flying.as_secs_f64().max(1e-12)
    }
}

/// The rows of one run: its `runs.csv` lines and its `traces.csv` lines
/// (one of each per law).
pub type Rows = (String, String);

/// Flies this campaign's shard with `threads` worker threads (0: one per
/// core), calling `progress` after each run and handing the rows of every
/// run to `sink` in index order. The autopilots are designed once; each run
/// builds only what its draw changes (its truth flight, on the grid
/// `dispersions.truth_table_dt`). This is the engine of the tool's campaign directory
/// (`alv_pitch_cli::campaign::run`), of the Python module's campaign and of the
/// campaign benchmark.
///
/// Flown inside a [`Cancel::scope`](vsc_core::sim::cancel::Cancel::scope),
/// the campaign stops at that token's cancellation: every worker's flights
/// stop at their next check, no group starts, and the call returns
/// [`Error::Interrupted`] after the rows written before.
///
/// # Errors
/// [`InputError`] for bad arguments (checked first) or a run whose
/// dispersed truth cannot be flown (naming the run and its draw); what
/// `sink` returns; [`Error::Interrupted`].
pub fn fly_runs(
    study: &Study,
    c: &Campaign,
    threads: usize,
    progress: &(dyn Fn() + Sync),
    sink: impl FnMut(&Rows) -> Result<(), Error>,
) -> Result<Report, Error> {
    fly_runs_in_lanes(study, c, threads, LaneCount::Best, progress, sink)
}

/// What every group of runs shares.
struct Shared<'a> {
    study: &'a Study,
    autopilots: crate::study::Autopilots<'a>,
    laws: Vec<Autopilot>,
    c: &'a Campaign,
    every: usize,
    samples: usize,
}

impl Shared<'_> {
    /// The draw of run `i`.
    fn draw(&self, i: usize) -> Draw {
        self.study.scenario().dispersions.draw(self.c.seed, i as u64)
    }

    /// Appends the rows of run `i` (of draw `draw`) flown with `law`
    /// (metrics `m`, theta_e samples `te` in rad) to `rows`.
    fn push_rows(
        &self,
        rows: &mut Rows,
        (i, draw): (usize, &Draw),
        law: Autopilot,
        m: &crate::study::Metrics,
        te: &[f64],
    ) {
        let mut row = format!("{i},{},{},", law.name(), m.csv_fields());
        push_row(&mut row, &draw.values());
        rows.0.push_str(&row);
        // One field a sample time; a lost run's later samples are empty.
        let _ = write!(rows.1, "{i},{}", law.name());
        for k in 0..self.samples {
            rows.1.push(',');
            if let Some(v) = te.get(k) {
                crate::output::write_number(&mut rows.1, v.to_degrees());
            }
        }
        rows.1.push('\n');
    }

    /// The truth of run `i` of draw `draw`, or its error naming the run
    /// and its draw.
    fn truth(&self, (i, draw): (usize, &Draw)) -> Result<crate::study::Truth, InputError> {
        self.study
            .truth(&draw.apply(self.study.scenario()))
            .map_err(|e| in_run((i, draw), e))
    }
}

/// `e` as the error of run `i` of draw `draw`.
fn in_run((i, draw): (usize, &Draw), e: InputError) -> InputError {
    InputError::Run {
        run: i,
        draw: draw.describe(),
        source: Box::new(e),
    }
}

impl Shared<'_> {
    /// Run `i`, each law flown by the scalar flight.
    fn scalar(&self, i: usize) -> Result<Rows, InputError> {
        let draw = self.draw(i);
        let truth = self.truth((i, &draw))?;
        let mut rows = Rows::default();
        for &law in &self.laws {
            let r = self
                .autopilots
                .flight(self.study, law, Some(&truth))
                .map_err(|e| in_run((i, &draw), e))?
                .fly(self.study, self.every);
            let te = r.channel(crate::trace::Channel::ThetaE).unwrap_or_default();
            self.push_rows(&mut rows, (i, &draw), law, &r.metrics, &te);
        }
        Ok(rows)
    }

    /// The runs `first..end` (at most [`LANES`](vsc_core::sim::LANES)),
    /// each law flown in the lanes of one register
    /// ([`Autopilots::fly_group`](crate::study::Autopilots::fly_group)).
    fn group(&self, first: usize, end: usize) -> Result<Vec<Rows>, InputError> {
        let n = end - first;
        let draws: Vec<Draw> = (first..end).map(|i| self.draw(i)).collect();
        let mut truths = Vec::with_capacity(n);
        for (k, d) in draws.iter().enumerate() {
            truths.push(self.truth((first + k, d))?);
        }
        let refs: Vec<&crate::study::Truth> = truths.iter().collect();
        let mut rows = vec![Rows::default(); n];
        for &law in &self.laws {
            let mut traces = vec![Vec::with_capacity(self.samples); n];
            let metrics = self
                .autopilots
                .fly_group(self.study, law, &refs, self.every, &mut traces)
                .map_err(|e| in_run((first, &draws[0]), e))?;
            for k in 0..n {
                self.push_rows(&mut rows[k], (first + k, &draws[k]), law, &metrics[k], &traces[k]);
            }
        }
        Ok(rows)
    }
}

/// [`fly_runs`] with the runs flown `lanes` at a time in the lanes of one
/// register ([`LaneCount`]). The rows are the same, byte for byte, for
/// every lane count.
///
/// # Errors
/// As [`fly_runs`].
pub fn fly_runs_in_lanes(
    study: &Study,
    c: &Campaign,
    threads: usize,
    lanes: LaneCount,
    progress: &(dyn Fn() + Sync),
    mut sink: impl FnMut(&Rows) -> Result<(), Error>,
) -> Result<Report, Error> {
    check(study, c, threads)?;
    let lanes = lanes.get();
    let laws = laws(c)?;
    let shared = Shared {
        study,
        autopilots: study.autopilots(&laws)?,
        laws: laws.clone(),
        c,
        every: (TRACE_DT / study.scenario().integrator.dt).round().max(1.0) as usize,
        samples: trace_samples(study),
    };
    // The framework's engine (`vsc_core::campaign`): groups of `lanes` runs
    // on the pool, their rows handed to `sink` in run order with at most
    // `CHUNK_PER_THREAD` runs a thread flown ahead (constant memory, no
    // barrier), the caller's cancel token (a Python call that Ctrl-C
    // stops) in every worker's flights.
    let plan = vsc_core::campaign::Plan {
        runs: c.runs,
        seed: c.seed,
        shard: c.shard,
        threads,
    };
    let group = |runs: std::ops::Range<usize>| {
        let rows = match lanes {
            1 => runs.clone().map(|i| shared.scalar(i)).collect(),
            _ => shared.group(runs.start, runs.end),
        };
        if !vsc_core::sim::cancel::cancelled() {
            for _ in runs {
                progress();
            }
        }
        rows.map_err(Error::from)
    };
    let report = vsc_core::campaign::fly_groups(&plan, lanes, group, |_, rows| sink(&rows)).map_err(|e| {
        use vsc_core::campaign::CampaignError as C;
        match e {
            C::Run { source, .. } => source,
            C::Interrupted => Error::Interrupted,
            C::ThreadPool(e) => Error::Internal(Fault::ThreadPool(e)),
            C::Plan(e) => Error::Internal(Fault::Plan(e)),
        }
    })?;
    Ok(Report {
        runs: report.runs,
        flights: report.runs * laws.len(),
        threads: report.threads,
        lanes,
        flying: report.elapsed,
    })
}
