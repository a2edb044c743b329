//! The command line: the top-level options, the scenario options every
//! command reads, and the commands.

use std::path::PathBuf;

use alv_pitch::error::{Name, Refusal};
use alv_pitch::{Autopilot, InputError};
use clap::{Args, Parser, Subcommand, ValueEnum};

use super::{
    analyze, coefficients, design, merge, monte_carlo, monte_carlo_margins, scenario, simulate, sweep,
};

#[derive(Parser, Debug)]
#[command(
    name = "alv-pitch",
    version,
    about = "CSM vs DSM pitch autopilots of a launch vehicle under unmatched disturbances",
    long_about = "CSM vs DSM pitch autopilots of a launch vehicle under unmatched disturbances.\n\n\
                  Every command reads the default scenario, a scenario file over it (--scenario, holding \
                  only what it changes) and --set assignments over both. Units are SI with angles in \
                  radians unless a name ends in _deg or _deg_s. `alv-pitch <command> --help` has an \
                  example and the units of every option.",
    after_long_help = EXIT_CODES
)]
pub(super) struct Cli {
    /// The scenario options given before the command.
    #[command(flatten)]
    pub(super) top: ScenarioArgs,
    #[command(subcommand)]
    pub(super) command: Cmd,
}

/// The scenario a command reads. They may stand before the command, after
/// it, or both: the `--set`s apply in the order written, those before the
/// command first; `--scenario` is given once.
#[derive(Args, Debug, Default, Clone)]
pub(crate) struct ScenarioArgs {
    /// Scenario file (TOML) holding only what it changes; the defaults when
    /// absent.
    #[arg(long, value_name = "FILE")]
    pub(crate) scenario: Option<PathBuf>,
    /// Change one scenario parameter, PATH=VALUE (repeatable, applied in
    /// order after --scenario): --set dsm.wn=8 --set dsm.variant=a. The
    /// same checks and messages as in a file.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub(crate) set: Vec<String>,
}

impl ScenarioArgs {
    /// The options before the command (`self`) and after it, as one.
    ///
    /// # Errors
    /// [`InputError::Option`] for `--scenario` given on both sides.
    pub(crate) fn then(&self, after: &ScenarioArgs) -> Result<ScenarioArgs, InputError> {
        let scenario = match (&self.scenario, &after.scenario) {
            (Some(a), Some(b)) => {
                return Err(InputError::option(
                    Name::Flag("--scenario"),
                    Refusal::ScenarioTwice {
                        before: a.clone(),
                        after: b.clone(),
                    },
                ))
            }
            (a, b) => a.clone().or_else(|| b.clone()),
        };
        Ok(ScenarioArgs {
            scenario,
            set: self.set.iter().chain(&after.set).cloned().collect(),
        })
    }
}

#[derive(Subcommand, Debug)]
pub(super) enum Cmd {
    /// Print a scenario: the effective one (defaults, then --scenario FILE,
    /// then each --set), the commented defaults, or a file checked.
    ///
    /// A scenario file holds only what it changes; every other field keeps
    /// its default, and unknown keys are refused.
    ///
    /// Examples:
    ///
    /// alv-pitch scenario --print-default > my.toml
    ///
    /// alv-pitch scenario --check my.toml --set dsm.wn=8
    ///
    /// alv-pitch --set csm.rho=0.1 scenario
    #[command(after_long_help = EXIT_CODES)]
    Scenario(scenario::ScenarioCmd),
    /// The nominal flight and the pitch coefficients as CSV.
    ///
    /// Columns t (s), V (m/s), h (m), mach, qbar (Pa), theta_c (rad), q_c
    /// (rad/s), qdot_c (rad/s^2), Zv (1/s), Zq (m/s), Ztheta (m/s^2), Zdelta
    /// (m/s^2), Mvz (1/(m s)), Mq (1/s), Mdelta (1/s^2), c (m/s^2)
    /// (docs/outputs.md).
    ///
    /// Example: alv-pitch coefficients --sample-dt 0.5 --out coeffs.csv
    #[command(after_long_help = EXIT_CODES)]
    Coefficients(coefficients::CoefficientsCmd),
    /// The DSM design at one instant, as JSON.
    ///
    /// The frozen plant's coefficients, W(s)'s indices a1 (rad/rad), a2 (1/s),
    /// a3 (1/s^2), b2 (1/s), the free pole p (1/s), the condition number of
    /// the normalised design system and the closed-loop poles (rad/s).
    ///
    /// Example: alv-pitch design --at 40 --wn 5
    #[command(after_long_help = EXIT_CODES)]
    Design(design::DesignCmd),
    /// Frozen-time margins and closed-loop poles along the flight, the loop
    /// broken at the servo command (docs/analysis.md lists the columns).
    ///
    /// At each instant the plant, servo (without its rate limit), gyro,
    /// compensator and the law's boundary-layer gain are frozen and
    /// linearised on the reference. Instants with no linear loop are
    /// skipped with a note on standard error.
    ///
    /// Example: alv-pitch analyze --law dsm --every 1 --out m.csv --loop-at 40 --loop-out l.json
    #[command(after_long_help = EXIT_CODES)]
    Analyze(analyze::AnalyzeCmd),
    /// Simulate one autopilot over the flight.
    ///
    /// Writes the metrics as JSON and, with --out, a trace CSV whose columns
    /// carry their units: t_s, theta_c_rad, theta_rad, q_c_rad_s, q_rad_s,
    /// q_m_rad_s, v_z_m_s, alpha_rad, delta_rad, delta_c_rad, theta_e_rad,
    /// q_e_rad_s, sigma_rad_s (CSM) or sigma_rad (DSM), f11_m_s2,
    /// f12_rad_s2, and for the DSM a1, a2_1_s, a3_1_s2, b2_1_s, p_1_s
    /// (docs/outputs.md). A run that loses control is a result (exit 0,
    /// "completed": false, a warning).
    ///
    /// Example: alv-pitch simulate --law dsm --rho 0.01 --out trace.csv --metrics m.json
    #[command(after_long_help = EXIT_CODES)]
    Simulate(simulate::SimulateCmd),
    /// A Monte Carlo campaign over the scenario's dispersions.
    ///
    /// Writes runs.csv (metrics and draw of each run and law), traces.csv
    /// (theta_e in deg every 0.5 s), summary.json, the histogram and envelope
    /// figures and campaign.json into --out, as a set when complete
    /// (docs/campaigns.md, docs/outputs.md).
    ///
    /// Example: alv-pitch monte-carlo --law both --runs 1000 --seed 7 --out mc
    #[command(after_long_help = EXIT_CODES)]
    MonteCarlo(monte_carlo::MonteCarloCmd),
    /// The frozen-time margins of every dispersed run along its flight.
    ///
    /// Run i is monte-carlo's run i (the same draw of vehicle, servo and
    /// disturbances; the autopilot designed on the nominal), flown once to
    /// find its loss, then analysed as analyze analyses the nominal at 0,
    /// --every, ... up to its loss. Writes margins.csv (index, then
    /// analyze's columns), margins_summary.json (per instant the 0, 1, 5,
    /// 50, 95, 99 and 100 % points of each margin, each margin's worst run
    /// and instant with its draw, the nominal's values, the rank
    /// correlation of each run's worst margin with each drawn parameter),
    /// margins_envelope.{svg,png} and margins.json into --out
    /// (docs/analysis.md). `analyze --run I --seed S` reproduces a run.
    ///
    /// Example: alv-pitch monte-carlo-margins --law dsm --runs 200 --seed 7 --every 5 --out margins
    #[command(after_long_help = EXIT_CODES)]
    MonteCarloMargins(monte_carlo_margins::MonteCarloMarginsCmd),
    /// Merge shard directories into what one campaign would have written.
    ///
    /// Every shard is verified (manifest, scenario fingerprint, checksums,
    /// every row) before the merged set is committed.
    ///
    /// Example: alv-pitch merge shard1 shard2 shard3 --out mc
    #[command(after_long_help = EXIT_CODES)]
    Merge(merge::MergeCmd),
    /// Metrics against one numeric scenario parameter.
    ///
    /// Flies the nominal truth once per value; sweep.csv has the parameter's
    /// value (in its scenario unit) and the metrics, and the figure plots them.
    ///
    /// Example: alv-pitch sweep --param dsm.wn --values 1,2,5,10,20 --law dsm --out sweep-wn
    #[command(after_long_help = EXIT_CODES)]
    Sweep(sweep::SweepCmd),
}

/// A whole number in `lo..=hi`, or the message `must be {domain}`: each
/// option's parser states the option's own domain (clap's would be "invalid
/// digit found in string", and a type's range is not the option's).
fn whole_in(s: &str, lo: u64, hi: u64, domain: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(format!("must be {domain}")),
    }
}

/// `--runs`: 1 to [`alv_pitch_cli::campaign::MAX_RUNS`].
pub(super) fn runs(s: &str) -> Result<usize, String> {
    let max = alv_pitch_cli::campaign::MAX_RUNS as u64;
    whole_in(s, 1, max, &format!("a whole number from 1 to {max}")).map(|n| n as usize)
}

/// `--run`: a run index of a campaign, 0 to
/// [`alv_pitch_cli::campaign::MAX_RUNS`] - 1.
pub(super) fn run_index(s: &str) -> Result<usize, String> {
    let max = alv_pitch_cli::campaign::MAX_RUNS as u64 - 1;
    whole_in(s, 0, max, &format!("a run index from 0 to {max}")).map(|n| n as usize)
}

/// `--seed`: any 64-bit seed.
pub(super) fn seed(s: &str) -> Result<u64, String> {
    whole_in(
        s,
        0,
        u64::MAX,
        "a whole number from 0 to 18446744073709551615 (a 64-bit seed)",
    )
}

/// `--threads`: 0 (one per core) to [`alv_pitch_cli::campaign::MAX_THREADS`].
pub(super) fn threads(s: &str) -> Result<usize, String> {
    let max = alv_pitch_cli::campaign::MAX_THREADS as u64;
    whole_in(
        s,
        0,
        max,
        &format!("a whole number from 0 (one per core) to {max}"),
    )
    .map(|n| n as usize)
}

/// `--lanes`: one of [`alv_pitch_cli::campaign::LANE_COUNTS`], checked by
/// [`LaneCount::new`](alv_pitch_cli::campaign::LaneCount::new) (0, the
/// library's name of the best, is the option left out on the command line).
pub(super) fn lanes(s: &str) -> Result<alv_pitch_cli::campaign::LaneCount, String> {
    whole_in(s, 1, 8, "")
        .ok()
        .and_then(|n| alv_pitch_cli::campaign::LaneCount::new(n as usize).ok())
        .ok_or_else(|| "must be 1, 4 or 8 (absent: the best for this CPU)".into())
}

/// A count of at least 1 (`--every-steps`).
pub(super) fn at_least_one(s: &str) -> Result<usize, String> {
    whole_in(s, 1, usize::MAX as u64, "a whole number of at least 1").map(|n| n as usize)
}

/// A finite number: `1e309` is refused as what it is, not read as `inf`
/// and then refused as a value the user did not write.
pub(super) fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err("must be a finite number (f64 reaches about 1.8e308 in magnitude)".into()),
        Err(_) => Err("must be a number".into()),
    }
}

/// The exit codes, in every command's long help.
pub(super) const EXIT_CODES: &str = "Exit codes:\n  0  done (a run that loses control is a result)\n  \
                          2  bad input: arguments, options that do not apply, the scenario or a --set, \
                          values out of range, a missing input file; the message names the field and the value\n  \
                          1  a fault of the system: a file that cannot be written (with the path and the OS's words)";

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum LawSel {
    Csm,
    Dsm,
    Both,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum LawArg {
    Csm,
    Dsm,
}

impl From<LawArg> for Autopilot {
    fn from(l: LawArg) -> Self {
        match l {
            LawArg::Csm => Autopilot::Csm,
            LawArg::Dsm => Autopilot::Dsm,
        }
    }
}
