//! A campaign of frozen-time analyses: the stability margins of every
//! dispersed run along its own flight, their envelope across the runs and
//! the run that sets each worst case.
//!
//! Run `i` of seed `s` is the campaign's run `i` ([`super::fly_runs`]): the
//! same draw (`dispersions.draw(s, i)`), hence the same truth vehicle, servo
//! and disturbances, and the same autopilot, designed on the nominal as in
//! every flight. The run is flown once (scalar `f64`) to find where it is
//! lost; it is then analysed as `analyze` analyses the nominal
//! ([`crate::analysis::analyse_against`]: the loop frozen at each instant
//! `0, every, 2 every, ...` about the reference, broken at the servo
//! command) at the instants up to its loss (all of them for a run that
//! completes). An instant with no linear loop (lift-off) is skipped, as in
//! `analyze`.
//!
//! Each run yields its rows of `margins.csv` (`index`, then the columns of
//! `analyze --out`), whose [`MEASURES`] (read by [`measures`]) a summary
//! takes the distribution of ([`vsc_core::campaign::Envelope`] in memory,
//! or the tool's passes over the file). Runs are flown on the
//! framework's engine ([`vsc_core::campaign::fly`]): in run order, with the
//! shards and threads of a campaign, the same bytes for any thread or shard
//! count, memory a window of runs.

use vsc_core::campaign::Worse;

use super::{check, Campaign};
use crate::analysis::{analyse_against, csv_header, csv_row, Frozen, Jacobians};
use crate::dispersion::Draw;
use crate::error::{Allowed, Error, Fault, InputError, Param};
use crate::study::{Autopilot, Study};

/// The measures the envelope summarises, as `margins.csv` names them (the
/// last is the largest real part of the closed-loop poles, from the pole
/// columns), and which way each gets worse. The gain-reduction margin is
/// negative (dB below the design gain at which the loop goes unstable) and
/// worse towards 0.
pub const MEASURES: [(&str, Worse); 8] = [
    ("gm_low_db", Worse::Higher),
    ("gm_high_db", Worse::Lower),
    ("pm_deg", Worse::Lower),
    ("delay_margin_ms", Worse::Lower),
    ("w_pm_rad_s", Worse::Neither),
    ("min_damping", Worse::Lower),
    ("max_pole_re_rad_s", Worse::Higher),
    ("cl_unstable_poles", Worse::Higher),
];

/// The percentiles of the summary.
pub const LEVELS: [f64; 7] = [0.0, 1.0, 5.0, 50.0, 95.0, 99.0, 100.0];

/// The most instants a run may be analysed at.
pub const MAX_MARGIN_INSTANTS: usize = 10_000;

/// The values of [`MEASURES`] of one analysed instant.
pub fn measures(f: &Frozen) -> [f64; 8] {
    let s = f.margins.summary();
    let max_re = f.poles.iter().map(|p| p.s.re).fold(f64::NEG_INFINITY, f64::max);
    [
        s.gm_low_db,
        s.gm_high_db,
        s.pm_deg,
        s.delay_margin * 1e3,
        s.w_pm,
        f.least_damped().map_or(f64::NAN, |p| p.zeta),
        max_re,
        f.margins.closed_loop_unstable as f64,
    ]
}

/// One run of a campaign of analyses.
#[derive(Clone, Debug)]
pub struct MarginRun {
    /// The run's index.
    pub run: usize,
    /// Its draw.
    pub draw: Draw,
    /// When its flight was lost, s (`None`: it completed).
    pub lost_at: Option<f64>,
    /// Its rows of `margins.csv` ([`margins_header`]), each with its line
    /// end.
    pub rows: String,
    /// The rows: the instants analysed.
    pub analysed: usize,
    /// The instants with no linear loop (skipped).
    pub skipped: usize,
}

/// The header of `margins.csv` for `law`: `index`, then the columns of
/// `analyze --out`.
pub fn margins_header(law: Autopilot) -> String {
    format!("index,{}", csv_header(law))
}

/// Checks a campaign of analyses: one law, `every` a positive step of at
/// most [`MAX_MARGIN_INSTANTS`] instants over the horizon, and what
/// [`check`] checks of a campaign.
///
/// # Errors
/// [`InputError`] naming [`Param::Autopilot`], [`Param::Every`] or what
/// [`check`] names.
pub fn check_margins(
    study: &Study,
    c: &Campaign,
    every: f64,
    threads: usize,
) -> Result<Vec<f64>, InputError> {
    check(study, c, threads)?;
    if c.laws.len() != 1 {
        return Err(InputError::text_field(
            Param::Autopilot,
            "both",
            "csm or dsm (one law a campaign of analyses: the laws' tables have other pole columns)",
        ));
    }
    let horizon = study.nominal().horizon();
    if !(every.is_finite() && every > 0.0 && horizon / every < MAX_MARGIN_INSTANTS as f64) {
        return Err(InputError::field(
            Param::Every,
            every,
            Allowed::bound(
                "a step > 0 s of at most 10000 instants over the horizon (",
                horizon,
                " s)",
            ),
        ));
    }
    Ok(crate::analysis::instants(study, 0.0, every))
}

/// Analyses run `i` of the campaign `c` (one law) at `instants`, up to its
/// loss.
///
/// # Errors
/// [`InputError::Run`] naming the run and its draw when its truth cannot
/// be flown.
pub fn analyse_run(
    study: &Study,
    autopilots: &crate::study::Autopilots<'_>,
    c: &Campaign,
    instants: &[f64],
    i: usize,
) -> Result<MarginRun, InputError> {
    let law = c.laws[0];
    let draw = study.scenario().dispersions.draw(c.seed, i as u64);
    let in_run = |e: InputError| InputError::Run {
        run: i,
        draw: draw.describe(),
        source: Box::new(e),
    };
    let truth = study.truth(&draw.apply(study.scenario())).map_err(in_run)?;
    let lost_at = autopilots
        .flight(study, law, Some(&truth))
        .map_err(in_run)?
        .fly(study, 0)
        .metrics
        .lost_at;
    let upto: Vec<f64> = instants
        .iter()
        .copied()
        .take_while(|&t| lost_at.is_none_or(|l| t < l))
        .collect();
    let a = analyse_against(
        study,
        autopilots,
        law,
        Some(&truth),
        &upto,
        Jacobians::Differences,
    )
    .map_err(in_run)?;
    let mut rows = String::new();
    for f in &a.rows {
        rows.push_str(&i.to_string());
        rows.push(',');
        rows.push_str(&csv_row(f));
    }
    Ok(MarginRun {
        run: i,
        draw,
        lost_at,
        rows,
        analysed: a.rows.len(),
        skipped: a.skipped.len(),
    })
}

/// Flies and analyses the runs of `c`'s shard (one law) at the instants
/// `0, every, ...` with `threads` worker threads (0: one per core), calling
/// `progress` after each run and handing each run to `sink` in run order.
///
/// # Errors
/// [`InputError`] for bad arguments ([`check_margins`]) or a run that
/// cannot be flown; what `sink` returns; [`Error::Interrupted`].
pub fn fly_margins(
    study: &Study,
    c: &Campaign,
    every: f64,
    threads: usize,
    progress: &(dyn Fn() + Sync),
    mut sink: impl FnMut(&MarginRun) -> Result<(), Error>,
) -> Result<vsc_core::campaign::Report, Error> {
    let instants = check_margins(study, c, every, threads)?;
    let autopilots = study.autopilots(&c.laws)?;
    let plan = vsc_core::campaign::Plan {
        runs: c.runs,
        seed: c.seed,
        shard: c.shard,
        threads,
    };
    vsc_core::campaign::fly(
        &plan,
        |i, _| {
            let r = analyse_run(study, &autopilots, c, &instants, i).map_err(Error::from);
            if !vsc_core::sim::cancel::cancelled() {
                progress();
            }
            r
        },
        |_, r| sink(&r),
    )
    .map_err(|e| {
        use vsc_core::campaign::CampaignError as C;
        match e {
            C::Run { source, .. } => source,
            C::Interrupted => Error::Interrupted,
            C::ThreadPool(e) => Error::Internal(Fault::ThreadPool(e)),
            C::Plan(e) => Error::Internal(Fault::Plan(e)),
        }
    })
}
