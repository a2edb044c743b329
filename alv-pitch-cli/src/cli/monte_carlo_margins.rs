//! `alv-pitch monte-carlo-margins`: the frozen-time margins of every
//! dispersed run along its flight, their envelope and the worst case.

use std::path::PathBuf;
use std::time::Instant;

use alv_pitch::error::{Error, Fault};
use alv_pitch::{Autopilot, Study};
use alv_pitch_cli::campaign::margins::run_margins;
use alv_pitch_cli::campaign::{self, parse_shard, Campaign, Shard};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::args::{self, finite, LawArg, ScenarioArgs};
use super::common::{load, not_the_scenario, other_law, sets_apply};

// The options of the command (its help is the variant's doc in `Cmd`).
#[derive(Args, Debug)]
pub(crate) struct MonteCarloMarginsCmd {
    #[command(flatten)]
    pub(super) sc: ScenarioArgs,
    /// The autopilot.
    #[arg(long, value_enum)]
    pub(super) law: LawArg,
    /// Number of dispersed runs (the runs of monte-carlo with the same seed).
    #[arg(long, allow_hyphen_values = true, value_parser = args::runs)]
    pub(super) runs: usize,
    /// Seed of the campaign.
    #[arg(long, default_value_t = alv_pitch_cli::campaign::DEFAULT_SEED, allow_hyphen_values = true, value_parser = args::seed)]
    pub(super) seed: u64,
    /// Spacing of the instants 0, DT, 2 DT, ... analysed in each run, s.
    #[arg(long, default_value_t = 5.0, value_parser = finite, allow_hyphen_values = true)]
    pub(super) every: f64,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = args::threads)]
    pub(super) threads: usize,
    /// Run only shard k of N ("k/N", 1 <= k <= N).
    #[arg(long)]
    pub(super) shard: Option<String>,
    /// Output directory, written as a set when complete.
    #[arg(long, default_value = "margins")]
    pub(super) out: PathBuf,
    /// Replace an --out that holds something other than this campaign.
    #[arg(long)]
    pub(super) force: bool,
}

impl MonteCarloMarginsCmd {
    /// Runs the command, with `top` the scenario options given before it.
    pub(super) fn run(self, top: &ScenarioArgs) -> Result<(), Error> {
        let Self {
            sc,
            law,
            runs,
            seed,
            every,
            threads,
            shard,
            out,
            force,
        } = self;
        let sc = top.then(&sc)?;
        let law = Autopilot::from(law);
        sets_apply(&sc, &[other_law(law)], "the campaign analyses one law")?;
        let shard = match shard {
            Some(s) => parse_shard(&s)?,
            None => Shard::WHOLE,
        };
        let c = Campaign {
            laws: vec![law],
            runs,
            seed,
            shard,
        };
        campaign::check_arguments(&c, threads)?;
        not_the_scenario(&sc.scenario, "--out", &out)?;
        let study = Study::new(load(&sc)?)?;
        let n = c.range().len();
        let bar = ProgressBar::new(n as u64);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, ETA {eta}")
                .map_err(|e| Error::Internal(Fault::Progress(e.to_string())))?,
        );
        let start = Instant::now();
        let res = run_margins(&study, &c, every, threads, &out, force, &|| bar.inc(1));
        bar.finish_and_clear();
        let report = res?;
        note!(
            "alv-pitch: {} runs of the {} analysed every {every} s in {:.2} s on {} thread(s) ({:.1} ms a run); wrote {}",
            report.runs,
            law.name(),
            start.elapsed().as_secs_f64(),
            report.threads,
            start.elapsed().as_secs_f64() * 1e3 / report.runs.max(1) as f64,
            alv_pitch::error::shown(&out)
        );
        Ok(())
    }
}
