//! `alv-pitch monte-carlo`: a Monte Carlo campaign over the scenario's dispersions.

use std::path::PathBuf;
use std::time::Instant;

use alv_pitch::error::{Error, Fault};
use alv_pitch::{Autopilot, Study};
use alv_pitch_cli::campaign::{self, parse_shard, Campaign, Shard};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{self, LawSel, ScenarioArgs};
use super::common::{load, not_the_scenario, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct MonteCarloCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// The autopilot(s).
    #[arg(long, value_enum)]
    pub(super) law: LawSel,
    /// Number of dispersed runs.
    #[arg(long, allow_hyphen_values = true, value_parser = args::runs)]
    pub(super) runs: usize,
    /// Seed of the campaign.
    #[arg(long, default_value_t = alv_pitch_cli::campaign::DEFAULT_SEED, allow_hyphen_values = true, value_parser = args::seed)]
    pub(super) seed: u64,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = args::threads)]
    pub(super) threads: usize,
    /// Run only shard k of N ("k/N", 1 <= k <= N).
    #[arg(long)]
    pub(super) shard: Option<String>,
    /// Runs flown at once in the vector lanes of one core: 1 (scalar), 4 or
    /// 8 (4 fly in the 8-lane loop with copies in the spare lanes); the
    /// outputs are the same byte for byte. Default: 8, the fastest measured
    /// (docs/performance.md). A release build flies lanes on AVX2 or
    /// AVX-512; a CPU without them flies the runs one by one.
    #[arg(long, allow_hyphen_values = true, value_parser = args::lanes)]
    pub(super) lanes: Option<alv_pitch_cli::campaign::LaneCount>,
    /// Output directory, written as a set when complete.
    #[arg(long, default_value = "monte-carlo")]
    pub(super) out: PathBuf,
    /// Replace an --out that holds something other than a campaign.
    #[arg(long)]
    pub(super) force: bool,
}

impl MonteCarloCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            law,
            runs,
            seed,
            threads,
            shard,
            lanes,
            out,
            force,
        } = self;
        let sc = top.then(&sc)?;
        let lanes = lanes.unwrap_or_default();
        match law {
            LawSel::Csm => sets_apply(&sc, &["dsm"], "the campaign flies the CSM only")?,
            LawSel::Dsm => sets_apply(&sc, &["csm"], "the campaign flies the DSM only")?,
            LawSel::Both => {}
        }
        let shard = match shard {
            Some(s) => parse_shard(&s)?,
            None => Shard::WHOLE,
        };
        let laws = match law {
            LawSel::Csm => vec![Autopilot::Csm],
            LawSel::Dsm => vec![Autopilot::Dsm],
            LawSel::Both => vec![Autopilot::Csm, Autopilot::Dsm],
        };
        let c = Campaign {
            laws,
            runs,
            seed,
            shard,
        };
        // The arguments first (cheap), then the scenario, then the work.
        campaign::check_arguments(&c, threads)?;
        not_the_scenario(&sc.scenario, "--out", &out)?;
        let study = Study::new(load(&sc)?)?;
        campaign::check(&study, &c, threads)?;
        let n = c.range().len();
        let bar = ProgressBar::new(n as u64);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, ETA {eta}")
                .map_err(|e| Error::Internal(Fault::Progress(e.to_string())))?,
        );
        let start = Instant::now();
        let res = campaign::run_in_lanes(&study, &c, threads, lanes, &out, force, &|| bar.inc(1));
        bar.finish_and_clear();
        let report = res?;
        // A law without a copy in lanes (the rate reading's DSM): say so.
        let rate_one_by_one = report.lanes > 1 && c.laws.iter().any(|&l| !study.flies_in_lanes(l));
        let unit = if rate_one_by_one {
            format!(
                "{}; the rate reading's DSM one by one",
                campaign::dispatch(report.lanes)
            )
        } else {
            campaign::dispatch(report.lanes).to_string()
        };
        let total = start.elapsed().as_secs_f64();
        let flying = report.flying.as_secs_f64();
        note!(
                "alv-pitch: {} flights ({} runs x {} law(s)) in {flying:.2} s on {} thread(s) x {} lane(s) ({}): \
                 {:.1} flights/s; summary and figures {:.2} s; wrote {}",
                report.flights,
                report.runs,
                c.laws.len(),
                report.threads,
                report.lanes,
                unit,
                report.flights_per_second(),
                total - flying,
                alv_pitch::error::shown(&out)
            );
        Ok(())
    }
}
