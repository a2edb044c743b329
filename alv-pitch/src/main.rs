//! `alv-pitch`: the command-line tool of the ALV pitch autopilot study.
//!
//! Exit codes: 0 done, 2 bad input (arguments, scenario, values out of
//! range, options that do not apply, campaign directories that do not fit),
//! 1 a fault of the system (a file that cannot be written, say). Errors are
//! printed on one line with their causes.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use alv_pitch::campaign::{self, parse_shard, Campaign};
use alv_pitch::design::design_at;
use alv_pitch::error::{chain, Error};
use alv_pitch::output::{absolute, coefficients_csv, read_input, recorder_csv, Destination};
use alv_pitch::scenario::{DEFAULT_TOML, MAX_TABLE_POINTS};
use alv_pitch::sweep;
use alv_pitch::{InputError, Law, Scenario, Study};
use clap::{Args, CommandFactory, Parser, Subcommand, ValueEnum};
use std::io::Write as _;

/// Writes a line to standard error, and carries on if it cannot: a
/// diagnostic that cannot be shown (`2>/dev/full`) must not lose the
/// results, nor turn a success into a panic.
macro_rules! note {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
use indicatif::{ProgressBar, ProgressStyle};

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
struct Cli {
    /// The scenario options given before the command.
    #[command(flatten)]
    top: ScenarioArgs,
    #[command(subcommand)]
    command: Cmd,
}

/// The scenario a command reads. They may stand before the command, after
/// it, or both: the `--set`s apply in the order written, those before the
/// command first; `--scenario` is given once.
#[derive(Args, Debug, Default, Clone)]
struct ScenarioArgs {
    /// Scenario file (TOML) holding only what it changes; the defaults when
    /// absent.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Change one scenario parameter, PATH=VALUE (repeatable, applied in
    /// order after --scenario): --set dsm.wn=8 --set dsm.variant=a. The
    /// same checks and messages as in a file.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
}

impl ScenarioArgs {
    /// The options before the command (`self`) and after it, as one.
    ///
    /// # Errors
    /// [`InputError::Option`] for `--scenario` given on both sides.
    fn then(&self, after: &ScenarioArgs) -> Result<ScenarioArgs, InputError> {
        let scenario = match (&self.scenario, &after.scenario) {
            (Some(a), Some(b)) => {
                return Err(InputError::option(
                    "--scenario",
                    &format!(
                        "given twice ({} before the command, {} after it); give one scenario file",
                        a.display(),
                        b.display()
                    ),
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
enum Cmd {
    /// Print a scenario: the effective one (defaults, then --scenario FILE,
    /// then each --set), the commented defaults, or a file checked.
    ///
    /// A scenario file holds only what it changes; every other field keeps
    /// its default, and unknown keys are refused.
    ///
    /// Examples:
    ///   alv-pitch scenario --print-default > my.toml
    ///   alv-pitch scenario --check my.toml --set dsm.wn=8
    ///   alv-pitch --set csm.rho=0.1 scenario
    #[command(after_long_help = EXIT_CODES)]
    Scenario {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// Print the defaults as commented TOML (every parameter, with units).
        #[arg(long, conflicts_with = "check")]
        print_default: bool,
        /// Check FILE (with any --set) and print the effective scenario, or
        /// the error (exit 2).
        #[arg(long, value_name = "FILE")]
        check: Option<PathBuf>,
    },
    /// The nominal flight and the pitch coefficients as CSV.
    ///
    /// Columns t (s), V (m/s), h (m), mach, qbar (Pa), theta_c (rad), q_c
    /// (rad/s), qdot_c (rad/s^2), Zv (1/s), Zq (m/s), Ztheta (m/s^2), Zdelta
    /// (m/s^2), Mvz (1/(m s)), Mq (1/s), Mdelta (1/s^2), c (m/s^2)
    /// (docs/outputs.md).
    ///
    /// Example: alv-pitch coefficients --dt 0.5 --out coeffs.csv
    #[command(after_long_help = EXIT_CODES)]
    Coefficients {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// Sampling interval, s (on the nominal's 10 ms grid).
        #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
        dt: f64,
        /// Output file (`-` or absent: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The DSM design at one instant, as JSON.
    ///
    /// The frozen plant's coefficients, W(s)'s indices a1 (rad/rad), a2 (1/s),
    /// a3 (1/s^2), b2 (1/s), the free pole p (1/s), the condition number of
    /// the normalised design system and the closed-loop poles (rad/s).
    ///
    /// Example: alv-pitch design --at 40 --wn 5
    #[command(after_long_help = EXIT_CODES)]
    Design {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// Time, s.
        #[arg(long, allow_hyphen_values = true)]
        at: f64,
        /// ITAE natural frequency, rad/s (the scenario's when absent).
        #[arg(long, allow_hyphen_values = true)]
        wn: Option<f64>,
    },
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
    Analyze {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// The autopilot.
        #[arg(long, value_enum)]
        law: LawArg,
        /// One instant, s.
        #[arg(long, allow_hyphen_values = true, conflicts_with = "every")]
        at: Option<f64>,
        /// Spacing of the instants 0, DT, 2 DT, ... up to the horizon, s (1
        /// when neither --at nor --every is given).
        #[arg(long, allow_hyphen_values = true)]
        every: Option<f64>,
        /// Margins and poles CSV (`-` or absent: standard output; not
        /// written when only --loop-at/--loop-out are given).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The instant of the exported broken loop, s.
        #[arg(long, allow_hyphen_values = true, requires = "loop_out")]
        loop_at: Option<f64>,
        /// The broken loop at --loop-at as JSON {t, law, states, a, b, c, d,
        /// margins, closed_loop_poles}, row-major (`-`: standard output).
        #[arg(long, requires = "loop_at")]
        loop_out: Option<PathBuf>,
    },
    /// Simulate one autopilot over the flight.
    ///
    /// Writes the metrics as JSON and, with --out, a trace CSV with the
    /// columns t (s), theta_c, theta (rad), q_c, q, q_m (rad/s), vz (m/s),
    /// alpha, delta, delta_c, theta_e (rad), q_e (rad/s), sigma (rad/s for
    /// the CSM, rad for the DSM), f11 (m/s^2), f12 (rad/s^2), and for the DSM
    /// a1, a2, a3, b2, p (docs/outputs.md). A run that loses control is a
    /// result (exit 0, "completed": false, a warning).
    ///
    /// Example: alv-pitch simulate --law dsm --rho 0.01 --out trace.csv --metrics m.json
    #[command(after_long_help = EXIT_CODES)]
    Simulate {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// The autopilot.
        #[arg(long, value_enum)]
        law: LawArg,
        /// DSM natural frequency, rad/s (with --law dsm only).
        #[arg(long, allow_hyphen_values = true)]
        wn: Option<f64>,
        /// Switching gain of the chosen law: rad/s^2 for the CSM, rad for the
        /// DSM.
        #[arg(long, allow_hyphen_values = true)]
        rho: Option<f64>,
        /// Integration and control step, s.
        #[arg(long, allow_hyphen_values = true)]
        dt: Option<f64>,
        /// Trace CSV (`-`: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Metrics JSON (`-` or absent: standard output).
        #[arg(long)]
        metrics: Option<PathBuf>,
        /// Record every N-th step in the trace (with --out only; 10 when absent).
        #[arg(long, allow_hyphen_values = true, value_parser = whole::<usize>)]
        every: Option<usize>,
    },
    /// A Monte Carlo campaign over the scenario's dispersions.
    ///
    /// Writes runs.csv (metrics and draw of each run and law), traces.csv
    /// (theta_e in deg every 0.5 s), summary.json, the histogram and envelope
    /// figures and campaign.json into --out, as a set when complete
    /// (docs/campaigns.md, docs/outputs.md).
    ///
    /// Example: alv-pitch monte-carlo --law both --runs 1000 --seed 7 --out mc
    #[command(after_long_help = EXIT_CODES)]
    MonteCarlo {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// The autopilot(s).
        #[arg(long, value_enum)]
        law: LawSel,
        /// Number of dispersed runs.
        #[arg(long, allow_hyphen_values = true, value_parser = whole::<usize>)]
        runs: usize,
        /// Seed of the campaign.
        #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = whole::<u64>)]
        seed: u64,
        /// Worker threads (0: one per core).
        #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = whole::<usize>)]
        threads: usize,
        /// Run only shard k of N ("k/N", 1 <= k <= N).
        #[arg(long)]
        shard: Option<String>,
        /// Runs flown at once in the vector lanes of one core: 1 (scalar), 4 or
        /// 8; the outputs are the same byte for byte. Default: 4, the fastest
        /// measured (on AVX2; 8 lanes on AVX-512 are no faster).
        #[arg(long, allow_hyphen_values = true, value_parser = whole::<usize>)]
        lanes: Option<usize>,
        /// Output directory, written as a set when complete.
        #[arg(long, default_value = "monte-carlo")]
        out: PathBuf,
        /// Replace an --out that holds something other than a campaign.
        #[arg(long)]
        force: bool,
    },
    /// Merge shard directories into what one campaign would have written.
    ///
    /// Every shard is verified (manifest, scenario fingerprint, checksums,
    /// every row) before the merged set is committed.
    ///
    /// Example: alv-pitch merge shard1 shard2 shard3 --out mc
    #[command(after_long_help = EXIT_CODES)]
    Merge {
        /// The shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory, written as a set when complete.
        #[arg(long)]
        out: PathBuf,
        /// Replace an --out that holds something other than a campaign.
        #[arg(long)]
        force: bool,
    },
    /// Metrics against one numeric scenario parameter.
    ///
    /// Flies the nominal truth once per value; sweep.csv has the parameter's
    /// value (in its scenario unit) and the metrics, and the figure plots them.
    ///
    /// Example: alv-pitch sweep --param dsm.wn --values 1,2,5,10,20 --law dsm --out sweep-wn
    #[command(after_long_help = EXIT_CODES)]
    Sweep {
        #[command(flatten)]
        sc: ScenarioArgs,
        /// TOML path of the parameter, e.g. dsm.wn, csm.rho, csm.k, dsm.eps, vehicle.cmq.
        #[arg(long)]
        param: String,
        /// Comma-separated values.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
        values: Vec<f64>,
        /// The autopilot.
        #[arg(long, value_enum)]
        law: LawArg,
        /// Output directory for sweep.csv and the figure (CSV on stdout when absent).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an --out that holds something other than a sweep.
        #[arg(long)]
        force: bool,
    },
}

/// A whole number of the type `T`, with a message that says so (clap's
/// own would be "invalid digit found in string").
fn whole<T: std::str::FromStr>(s: &str) -> Result<T, String> {
    s.trim().parse().map_err(|_| {
        format!(
            "must be a whole number 0, 1, 2, ... (of at most {} bits)",
            8 * std::mem::size_of::<T>()
        )
    })
}

/// The exit codes, in every command's long help.
const EXIT_CODES: &str = "Exit codes:\n  0  done (a run that loses control is a result)\n  \
                          2  bad input: arguments, options that do not apply, the scenario or a --set, \
                          values out of range, a missing input file; the message names the field and the value\n  \
                          1  a fault of the system: a file that cannot be written (with the path and the OS's words)";

#[derive(Clone, Copy, Debug, ValueEnum)]
enum LawSel {
    Csm,
    Dsm,
    Both,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum LawArg {
    Csm,
    Dsm,
}

/// The largest scenario file read, bytes (the commented default is about
/// 5 kB; a table of a thousand points is about 40 kB).
const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The largest trace `simulate` records (rows), about 160 MB.
const MAX_TRACE_ROWS: f64 = 1e6;

impl From<LawArg> for Law {
    fn from(l: LawArg) -> Self {
        match l {
            LawArg::Csm => Law::Csm,
            LawArg::Dsm => Law::Dsm,
        }
    }
}

/// The scenario of a command: the defaults, the `--scenario` file over
/// them, then each `--set` in order, validated once.
fn load(args: &ScenarioArgs) -> Result<Scenario, Error> {
    let mut sc = match &args.scenario {
        None => Scenario::default(),
        Some(p) => {
            let text = read_input("scenario", p, MAX_SCENARIO_BYTES)?;
            Scenario::parse_toml_named(&text, &p.display().to_string())?
        }
    };
    for s in &args.set {
        sc = sc.with_set(s)?;
    }
    sc.validate()?;
    Ok(sc)
}

/// Writes `text` to `out` (a file, `-` or absent for standard output).
fn write_or_print(out: &Option<PathBuf>, text: &str) -> Result<(), Error> {
    out.as_deref()
        .map_or(Destination::Stdout, Destination::of)
        .write(text.as_bytes())
}

fn finite_arg(name: &str, v: f64, ok: bool, allowed: &str) -> Result<(), Error> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(InputError::field(name, v, allowed).into())
    }
}

/// `d` in ms with three significant digits.
fn ms(d: std::time::Duration) -> String {
    let v = d.as_secs_f64() * 1e3;
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Refuses an output that would overwrite, or replace the directory of,
/// the scenario file the command reads.
fn not_the_scenario(cli_scenario: &Option<PathBuf>, option: &str, out: &Path) -> Result<(), Error> {
    if let Some(sc) = cli_scenario {
        let (o, s) = (absolute(out), absolute(sc));
        if s == o || s.starts_with(&o) {
            return Err(InputError::option(
                option,
                &format!(
                    "{} is (or holds) the scenario file {}; give another path",
                    out.display(),
                    sc.display()
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// Checks the single-file outputs of a command, `(destination, option)`,
/// before any work: no two name the same destination (standard output
/// counts as one), none is or holds the scenario file, and each can take a
/// file.
fn check_outputs(scenario: &Option<PathBuf>, outputs: &[(&Destination, &str)]) -> Result<(), Error> {
    for (i, &(a, first)) in outputs.iter().enumerate() {
        for &(b, second) in &outputs[i + 1..] {
            let same = match (a, b) {
                (Destination::Stdout, Destination::Stdout) => true,
                (Destination::File(x), Destination::File(y)) => absolute(x) == absolute(y),
                _ => false,
            };
            if same {
                return Err(InputError::option(
                    second,
                    &format!("names the same destination as {first}; give two different files"),
                )
                .into());
            }
        }
    }
    for &(d, option) in outputs {
        if let Destination::File(p) = d {
            not_the_scenario(scenario, option, p)?;
        }
        d.check()?;
    }
    Ok(())
}

/// `analyze`: margins and poles at the instants asked, and the broken loop
/// at one instant.
#[allow(clippy::too_many_arguments)] // one per option of the command
fn analyze(
    sc: &ScenarioArgs,
    law: Law,
    at: Option<f64>,
    every: Option<f64>,
    out: Option<PathBuf>,
    loop_at: Option<f64>,
    loop_out: Option<PathBuf>,
) -> Result<(), Error> {
    use alv_pitch::analysis;
    let table = out.is_some() || at.is_some() || every.is_some() || loop_out.is_none();
    let csv_to = table.then(|| out.as_deref().map_or(Destination::Stdout, Destination::of));
    let json_to = loop_out.as_deref().map(Destination::of);
    if let Some(dt) = every {
        finite_arg("--every", dt, dt > 0.0, "a spacing > 0 s")?;
    }
    let outputs: Vec<(&Destination, &str)> = csv_to
        .iter()
        .map(|d| (d, "--out"))
        .chain(json_to.iter().map(|d| (d, "--loop-out")))
        .collect();
    check_outputs(&sc.scenario, &outputs)?;
    let study = Study::new(load(sc)?)?;
    let horizon = study.nominal.horizon();
    let times = match (at, every) {
        (Some(t), _) => {
            finite_arg(
                "--at",
                t,
                (0.0..=horizon).contains(&t),
                "a time in [0, horizon] s",
            )?;
            vec![t]
        }
        (None, dt) => {
            let dt = dt.unwrap_or(1.0);
            if horizon / dt + 1.0 > analysis::MAX_INSTANTS as f64 {
                return Err(InputError::field(
                    "--every",
                    dt,
                    &format!(
                        "at least {:?} s for at most 100000 instants",
                        horizon / (analysis::MAX_INSTANTS - 1) as f64
                    ),
                )
                .into());
            }
            analysis::instants(&study, 0.0, dt)
        }
    };
    if let Some(t) = loop_at {
        finite_arg(
            "--loop-at",
            t,
            (0.0..=horizon).contains(&t),
            "a time in [0, horizon] s",
        )?;
    }
    let start = Instant::now();
    if let Some(to) = &csv_to {
        let a = analysis::analyse(&study, law, &times)?;
        for (t, e) in &a.skipped {
            note!("alv-pitch: t = {t:?} s skipped: {}", chain(e));
        }
        if a.rows.is_empty() {
            // Nothing to write: the (first) reason is the error.
            return Err(a
                .skipped
                .into_iter()
                .next()
                .expect("at least one instant")
                .1
                .into());
        }
        to.write(analysis::csv(&a.rows).as_bytes())?;
        if let Destination::File(p) = to {
            note!(
                "alv-pitch: wrote {} instants of the {} loop to {} in {} ms",
                a.rows.len(),
                law.name(),
                p.display(),
                ms(start.elapsed())
            );
        }
    }
    if let (Some(t), Some(to)) = (loop_at, &json_to) {
        let mut a = analysis::analyse(&study, law, &[t])?;
        let f = match a.rows.pop() {
            Some(f) => f,
            None => return Err(a.skipped.remove(0).1.into()),
        };
        let text = serde_json::to_string_pretty(&analysis::loop_json(&f))
            .map_err(|e| Error::Internal(format!("loop JSON: {e}")))?;
        to.write(format!("{text}\n").as_bytes())?;
        if let Destination::File(p) = to {
            note!(
                "alv-pitch: wrote the {} loop at t = {t:?} s to {}",
                law.name(),
                p.display()
            );
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<(), Error> {
    let top = &cli.top;
    match cli.command {
        Cmd::Merge { dirs, out, force } => {
            let why = "merge uses the scenario the shards were run with";
            if top.scenario.is_some() {
                return Err(InputError::option("--scenario", why).into());
            }
            if !top.set.is_empty() {
                return Err(InputError::option("--set", why).into());
            }
            let d: Vec<&Path> = dirs.iter().map(|p| p.as_path()).collect();
            campaign::merge(&d, &out, force)?;
            note!("alv-pitch: merged {} shard(s) into {}", d.len(), out.display());
            Ok(())
        }
        Cmd::MonteCarlo {
            sc,
            law,
            runs,
            seed,
            threads,
            shard,
            lanes,
            out,
            force,
        } => {
            let sc = top.then(&sc)?;
            // 0 is the default's internal name, not a count to give.
            if let Some(n @ 0) = lanes {
                return Err(InputError::text_field(
                    "--lanes",
                    &n.to_string(),
                    "1, 4 or 8 (absent: the best for this CPU)",
                )
                .into());
            }
            let lanes = lanes.unwrap_or(0);
            match law {
                LawSel::Csm => sets_apply(&sc, &["dsm"], "the campaign flies the CSM only")?,
                LawSel::Dsm => sets_apply(&sc, &["csm"], "the campaign flies the DSM only")?,
                LawSel::Both => {}
            }
            let shard = match shard {
                Some(s) => parse_shard(&s)?,
                None => [1, 1],
            };
            let laws = match law {
                LawSel::Csm => vec!["csm".to_string()],
                LawSel::Dsm => vec!["dsm".to_string()],
                LawSel::Both => vec!["csm".to_string(), "dsm".to_string()],
            };
            let c = Campaign {
                laws,
                runs,
                seed,
                shard,
            };
            // The arguments first (cheap), then the scenario, then the work.
            campaign::check_arguments(&c, threads)?;
            campaign::check_lanes(lanes)?;
            not_the_scenario(&sc.scenario, "--out", &out)?;
            let study = Study::new(load(&sc)?)?;
            campaign::check(&study, &c, threads)?;
            let n = c.range().len();
            let bar = ProgressBar::new(n as u64);
            bar.set_style(
                ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, ETA {eta}")
                    .map_err(|e| Error::Internal(format!("progress bar: {e}")))?,
            );
            let start = Instant::now();
            let res = campaign::run_in_lanes(&study, &c, threads, lanes, &out, force, &|| bar.inc(1));
            bar.finish_and_clear();
            let report = res?;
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
                campaign::dispatch(report.lanes),
                report.flights_per_second(),
                total - flying,
                out.display()
            );
            Ok(())
        }
        Cmd::Sweep {
            sc,
            param,
            values,
            law,
            out,
            force,
        } => {
            let sc = top.then(&sc)?;
            if force && out.is_none() {
                return Err(InputError::option("--force", "applies with --out only").into());
            }
            let flown = Law::from(law);
            sets_apply(
                &sc,
                &["dispersions", other_law(flown)],
                "a sweep flies the nominal truth with one law",
            )?;
            one_source(&sc, &param, "--param", true)?;
            if let Some(o) = &out {
                not_the_scenario(&sc.scenario, "--out", o)?;
            }
            let base = load(&sc)?;
            let law = Law::from(law);
            // Every value is checked before the first flight, and the
            // directory before the work.
            let scenarios = sweep::scenarios(&base, &param, &values, law)?;
            let m = sweep::manifest(&base, &param, &values, law);
            let set = match &out {
                Some(dir) => Some(sweep::open(dir, &m, force)?),
                None => None,
            };
            let n = values.len();
            let result = sweep::fly(m, scenarios, |i, v| {
                note!("alv-pitch: sweep {param} = {v:?} ({}/{n})", i + 1)
            })?;
            let Some(set) = set else {
                return Destination::Stdout.write(result.csv().as_bytes());
            };
            sweep::write(set.path(), &result).map_err(|e| set.shown(e))?;
            set.commit()?;
            note!(
                "alv-pitch: wrote sweep.csv ({n} rows), sweep.json and sweep.svg/png to {}",
                out.as_deref().map_or(String::new(), |p| p.display().to_string())
            );
            Ok(())
        }
        Cmd::Scenario {
            sc,
            print_default,
            check,
        } => {
            let sc = top.then(&sc)?;
            if print_default {
                if sc.scenario.is_some() {
                    return Err(InputError::option(
                        "--scenario",
                        "--print-default prints the defaults and reads no file",
                    )
                    .into());
                }
                if !sc.set.is_empty() {
                    return Err(InputError::option(
                        "--set",
                        "does not apply to --print-default (the defaults are printed as they are)",
                    )
                    .into());
                }
                return Destination::Stdout.write(DEFAULT_TOML.as_bytes());
            }
            if check.is_some() && sc.scenario.is_some() {
                return Err(
                    InputError::option("--scenario", "give the file to check once, with --check").into(),
                );
            }
            let sc = ScenarioArgs {
                scenario: check.or(sc.scenario),
                set: sc.set,
            };
            let scenario = load(&sc)?;
            let text = toml::to_string(&scenario)
                .map_err(|e| Error::Internal(format!("the scenario as TOML: {e}")))?;
            let origin = sc
                .scenario
                .as_ref()
                .map_or("the defaults".to_string(), |p| p.display().to_string());
            let sets = if sc.set.is_empty() {
                String::new()
            } else {
                format!(" with --set {}", sc.set.join(" --set "))
            };
            let origin = alv_pitch::error::clip(&format!("{origin}{sets}"), 1000).replace('\n', " ");
            Destination::Stdout.write(format!("# the effective scenario: {origin}\n{text}").as_bytes())
        }
        Cmd::Coefficients { sc, dt, out } => {
            let sc = top.then(&sc)?;
            sets_apply(
                &sc,
                &[
                    "disturbances",
                    "servo",
                    "gyro",
                    "integrator",
                    "csm",
                    "dsm",
                    "loss",
                    "dispersions",
                ],
                "the coefficients depend on the vehicle and the program only",
            )?;
            if let Some(p) = &out {
                check_outputs(&sc.scenario, &[(&Destination::of(p), "--out")])?;
            }
            let study = Study::new(load(&sc)?)?;
            let h = study.scenario.program.horizon;
            finite_arg(
                "--dt",
                dt,
                dt > 0.0 && dt <= h && h / dt <= MAX_TABLE_POINTS,
                "in [horizon/1e6, horizon] s (at most 1e6 rows)",
            )?;
            // Rows are the nominal's grid points: a spacing off that grid
            // is refused, never rounded to it.
            let grid = study.nominal.dt();
            if alv_pitch::scenario::whole_steps(dt, grid).is_none() {
                return Err(InputError::field(
                    "--dt",
                    dt,
                    &format!(
                        "a whole multiple of the nominal's grid program.table_dt = {grid:?} s (rows are its points)"
                    ),
                )
                .into());
            }
            let csv = coefficients_csv(&study.nominal, dt);
            write_or_print(&out, &csv)?;
            if let Some(p) = out.as_deref().filter(|p| p.as_os_str() != "-") {
                note!(
                    "alv-pitch: wrote {} rows of the coefficients to {}",
                    csv.lines().count() - 1,
                    p.display()
                );
            }
            Ok(())
        }
        Cmd::Analyze {
            sc,
            law,
            at,
            every,
            out,
            loop_at,
            loop_out,
        } => {
            let sc = top.then(&sc)?;
            let law = Law::from(law);
            sets_apply(
                &sc,
                &["dispersions", other_law(law)],
                "the analysis linearises the nominal loop of one law",
            )?;
            analyze(&sc, law, at, every, out, loop_at, loop_out)
        }
        Cmd::Design { sc, at, wn } => {
            let sc = top.then(&sc)?;
            sets_apply(
                &sc,
                &["csm", "dispersions", "disturbances", "loss"],
                "the DSM design depends on the nominal flight, the servo and the dsm table",
            )?;
            one_source(&sc, "dsm.wn", "--wn", wn.is_some())?;
            let mut scenario = load(&sc)?;
            if let Some(wn) = wn {
                scenario.dsm.wn = wn;
            }
            // A bad value given as --wn is reported under that name.
            let study = Study::new(scenario).map_err(|e| {
                if wn.is_some() {
                    e.renamed("dsm.wn", "--wn")
                } else {
                    e
                }
            })?;
            let h = study.scenario.program.horizon;
            finite_arg("--at", at, (0.0..=h).contains(&at), "a time in [0, horizon] s")?;
            let j = design_at(&study, at)?;
            Destination::Stdout.write(format!("{j}\n").as_bytes())
        }
        Cmd::Simulate {
            sc,
            law,
            wn,
            rho,
            dt,
            out,
            metrics,
            every,
        } => simulate(&top.then(&sc)?, law.into(), wn, rho, dt, out, metrics, every),
    }
}

/// The TOML path of a `--set PATH=VALUE` (the whole text without `=`).
fn set_path(assignment: &str) -> &str {
    assignment.split_once('=').map_or(assignment, |(p, _)| p).trim()
}

/// Refuses a `--set` whose table the command does not read (its value
/// would change nothing the command reports): `ignored` lists the tables
/// (`dispersions`, the other law's `csm`/`dsm`) and `why` says why.
fn sets_apply(sc: &ScenarioArgs, ignored: &[&str], why: &str) -> Result<(), Error> {
    for s in &sc.set {
        let path = set_path(s);
        let table = path.split('.').next().unwrap_or("");
        if ignored.contains(&table) {
            return Err(InputError::option("--set", &format!("{path} changes nothing here: {why}")).into());
        }
    }
    Ok(())
}

/// The table of the other law than `law`.
fn other_law(law: Law) -> &'static str {
    match law {
        Law::Csm => "dsm",
        Law::Dsm => "csm",
    }
}

/// Refuses an option that sets the scenario field `path` (`--wn` sets
/// `dsm.wn`) given together with a `--set` of that field: one of the two
/// would be dropped without a word.
fn one_source(sc: &ScenarioArgs, path: &str, option: &str, given: bool) -> Result<(), Error> {
    let set_too = sc.set.iter().any(|s| set_path(s) == path);
    if given && set_too {
        return Err(InputError::option(
            option,
            &format!("and --set {path}=... both set {path}; give one of them"),
        )
        .into());
    }
    Ok(())
}

/// `simulate`: one flight, its metrics and (with `out`) its trace.
#[allow(clippy::too_many_arguments)] // one per option of the command
fn simulate(
    sc: &ScenarioArgs,
    law: Law,
    wn: Option<f64>,
    rho: Option<f64>,
    dt: Option<f64>,
    out: Option<PathBuf>,
    metrics: Option<PathBuf>,
    every: Option<usize>,
) -> Result<(), Error> {
    sets_apply(
        sc,
        &["dispersions", other_law(law)],
        "simulate flies the nominal truth with one law",
    )?;
    if wn.is_some() && law == Law::Csm {
        return Err(InputError::option(
            "--wn",
            "applies to --law dsm only (the CSM has no natural frequency)",
        )
        .into());
    }
    if every.is_some() && out.is_none() {
        return Err(InputError::option(
            "--every",
            "applies with --out only (no trace is written without it)",
        )
        .into());
    }
    let every = every.unwrap_or(10);
    if every == 0 {
        return Err(InputError::field("--every", 0.0, "at least 1").into());
    }
    let trace_to = out.as_deref().map(Destination::of);
    let metrics_to = metrics.as_deref().map_or(Destination::Stdout, Destination::of);
    let outputs: Vec<(&Destination, &str)> = trace_to
        .iter()
        .map(|d| (d, "--out"))
        .chain([(&metrics_to, "--metrics")])
        .collect();
    check_outputs(&sc.scenario, &outputs)?;
    one_source(sc, "dsm.wn", "--wn", wn.is_some())?;
    let rho_path = match law {
        Law::Csm => "csm.rho",
        Law::Dsm => "dsm.rho",
    };
    one_source(sc, rho_path, "--rho", rho.is_some())?;
    one_source(sc, "integrator.dt", "--dt", dt.is_some())?;
    let mut scenario = load(sc)?;
    if let Some(wn) = wn {
        scenario.dsm.wn = wn;
    }
    if let Some(rho) = rho {
        match law {
            Law::Csm => scenario.csm.rho = rho,
            Law::Dsm => scenario.dsm.rho = rho,
        }
    }
    if let Some(dt) = dt {
        scenario.integrator.dt = dt;
    }
    // A bad value given as an argument is reported under its name.
    let start = Instant::now();
    let study = Study::new(scenario).map_err(|e| {
        let e = if dt.is_some() {
            e.renamed("integrator.dt", "--dt")
        } else {
            e
        };
        let e = if wn.is_some() {
            e.renamed("dsm.wn", "--wn")
        } else {
            e
        };
        match (rho, law) {
            (Some(_), Law::Csm) => e.renamed("csm.rho", "--rho"),
            (Some(_), Law::Dsm) => e.renamed("dsm.rho", "--rho"),
            _ => e,
        }
    })?;
    let steps = study.span().steps as f64;
    if trace_to.is_some() && steps / every as f64 > MAX_TRACE_ROWS {
        return Err(InputError::field(
            "--every",
            every as f64,
            &format!(
                "at least {:?} for a trace of at most 1e6 rows",
                (steps / MAX_TRACE_ROWS).ceil()
            ),
        )
        .into());
    }
    let nominal_time = start.elapsed();
    let every = if trace_to.is_some() { every } else { 0 };
    let mut flight = study.prepare(law, None)?;
    let setup_time = start.elapsed();
    let run = flight.fly(&study, every);
    note!(
        "alv-pitch: {} over {:?} s: set-up {} ms (nominal flight {} ms), flight {} ms ({} steps)",
        law.name(),
        study.scenario.program.horizon,
        ms(setup_time),
        ms(nominal_time),
        ms(run.flight_time),
        run.metrics.steps
    );
    if let (Some(t), Some(r)) = (run.metrics.lost_at, run.metrics.lost_reason) {
        note!(
            "warning: {} lost control at t = {t:?} s ({}; completed: false)",
            law.name(),
            r.name()
        );
    }
    if let (Some(to), Some(tr)) = (&trace_to, &run.trace) {
        to.write(recorder_csv(tr).as_bytes())?;
        if let Destination::File(p) = to {
            note!(
                "alv-pitch: wrote the trace ({} rows, every {every} steps) to {}",
                tr.rows().count(),
                p.display()
            );
        }
    }
    let m = serde_json::to_string(&run.metrics).map_err(|e| Error::Internal(format!("metrics: {e}")))?;
    metrics_to.write(format!("{m}\n").as_bytes())?;
    if let Destination::File(p) = &metrics_to {
        note!("alv-pitch: wrote the metrics to {}", p.display());
    }
    Ok(())
}

/// A clap error (or help) in the tool's terms: help and version go to
/// standard output (exit 0, or 1 when it cannot be written), an error to
/// standard error on one line (exit 2).
fn clap_exit(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind as K;
    if matches!(e.kind(), K::DisplayHelp | K::DisplayVersion) {
        let text = e.render().to_string();
        let mut out = std::io::stdout().lock();
        return match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(err) => {
                let what = if e.kind() == K::DisplayHelp {
                    "help"
                } else {
                    "version"
                };
                note!("error: cannot write the {what} to standard output: {err}");
                ExitCode::from(1)
            }
        };
    }
    let text = e.render().to_string();
    let mut parts: Vec<String> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .map(|l| l.strip_prefix("error: ").unwrap_or(l).to_string())
        .collect();
    if e.kind() == K::DisplayHelpOnMissingArgumentOrSubcommand {
        parts = vec![format!(
            "a command is needed: {}",
            Cli::command()
                .get_subcommands()
                .map(|c| c.get_name().to_string())
                .filter(|n| n != "help")
                .collect::<Vec<_>>()
                .join(", ")
        )];
    }
    let line = alv_pitch::error::clip(&parts.join("; "), alv_pitch::error::MAX_MESSAGE);
    note!("error: {line} (see --help)");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    // A write past a file-size limit (ulimit -f) fails with EFBIG and is
    // reported, instead of killing the process with SIGXFSZ and leaving
    // its temporary files behind.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore" before any thread
    // starts; no handler runs.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return clap_exit(e),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            note!("error: {}", chain(&e));
            ExitCode::from(e.exit_code())
        }
    }
}
