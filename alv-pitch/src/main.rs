//! `alv-pitch`: the command-line tool of the ALV pitch autopilot study.
//!
//! Exit codes: 0 done, 2 bad input (arguments, scenario, values out of
//! range), 1 anything else (for example a file that cannot be written).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use alv_pitch::campaign::{self, parse_shard, set_param, Campaign, CampaignError};
use alv_pitch::design::{design_at, DesignReportError};
use alv_pitch::output::{coefficients_csv, recorder_csv, write_atomic};
use alv_pitch::plot;
use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::{InputError, Law, Scenario, Study};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser, Debug)]
#[command(
    name = "alv-pitch",
    version,
    about = "CSM vs DSM pitch autopilots of a launch vehicle under unmatched disturbances"
)]
struct Cli {
    /// Scenario file (TOML); the defaults when absent.
    #[arg(long, global = true, value_name = "FILE")]
    scenario: Option<PathBuf>,
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Print the default scenario as commented TOML.
    Scenario {
        /// Print the defaults (the only action of this command).
        #[arg(long)]
        print_default: bool,
    },
    /// The nominal flight and the pitch coefficients as CSV.
    Coefficients {
        /// Sampling interval, s.
        #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
        dt: f64,
        /// Output file (stdout when absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The DSM design at one instant, as JSON.
    Design {
        /// Time, s.
        #[arg(long, allow_negative_numbers = true)]
        at: f64,
        /// ITAE natural frequency, rad/s (the scenario's when absent).
        #[arg(long, allow_negative_numbers = true)]
        wn: Option<f64>,
    },
    /// Simulate one autopilot over the flight.
    Simulate {
        /// The autopilot.
        #[arg(long, value_enum)]
        law: LawArg,
        /// DSM natural frequency, rad/s.
        #[arg(long, allow_negative_numbers = true)]
        wn: Option<f64>,
        /// Switching gain of the chosen law.
        #[arg(long, allow_negative_numbers = true)]
        rho: Option<f64>,
        /// Integration and control step, s.
        #[arg(long, allow_negative_numbers = true)]
        dt: Option<f64>,
        /// Trace CSV.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Metrics JSON.
        #[arg(long)]
        metrics: Option<PathBuf>,
        /// Record every N-th step in the trace.
        #[arg(long, default_value_t = 10)]
        every: usize,
    },
    /// A Monte Carlo campaign over the scenario's dispersions.
    MonteCarlo {
        /// The autopilot(s).
        #[arg(long, value_enum)]
        law: LawSel,
        /// Number of dispersed runs.
        #[arg(long)]
        runs: usize,
        /// Seed of the campaign.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Run only the k-th of N slices of the campaign ("k/N").
        #[arg(long)]
        shard: Option<String>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "monte-carlo")]
        out: PathBuf,
    },
    /// Merge shard directories into what one campaign would have written.
    Merge {
        /// The shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Metrics against one numeric scenario parameter.
    Sweep {
        /// TOML path of the parameter, e.g. dsm.wn, csm.rho, csm.k, dsm.eps, vehicle.cmq.
        #[arg(long)]
        param: String,
        /// Comma-separated values.
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true, required = true)]
        values: Vec<f64>,
        /// The autopilot.
        #[arg(long, value_enum)]
        law: LawArg,
        /// Output directory for sweep.csv and the figure (CSV on stdout when absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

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

enum AppError {
    Input(InputError),
    Other(String),
}

impl From<InputError> for AppError {
    fn from(e: InputError) -> Self {
        AppError::Input(e)
    }
}

fn load(path: &Option<PathBuf>) -> Result<Scenario, AppError> {
    match path {
        None => Ok(Scenario::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                AppError::Input(InputError::Other(format!(
                    "cannot read scenario {}: {e}",
                    p.display()
                )))
            })?;
            Ok(Scenario::from_toml(&text)?)
        }
    }
}

fn write_or_print(out: &Option<PathBuf>, text: &str) -> Result<(), AppError> {
    match out {
        Some(p) => write_atomic(p, text.as_bytes()).map_err(|e| AppError::Other(e.to_string())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn finite_arg(name: &str, v: f64, ok: bool, allowed: &str) -> Result<(), AppError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(InputError::field(name, v, allowed).into())
    }
}

impl From<DesignReportError> for AppError {
    fn from(e: DesignReportError) -> Self {
        match e {
            DesignReportError::Input(i) => AppError::Input(i),
            DesignReportError::Other(o) => AppError::Other(o),
        }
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

impl From<CampaignError> for AppError {
    fn from(e: CampaignError) -> Self {
        match e {
            CampaignError::Input(i) => AppError::Input(i),
            other => AppError::Other(other.to_string()),
        }
    }
}

fn make_dir(p: &PathBuf) -> Result<(), AppError> {
    std::fs::create_dir_all(p).map_err(|e| AppError::Other(format!("cannot create {}: {e}", p.display())))
}

fn sweep(
    study_base: Scenario,
    param: &str,
    values: &[f64],
    law: Law,
    out: &Option<PathBuf>,
) -> Result<(), AppError> {
    let mut csv = format!("value,{}\n", alv_pitch::Metrics::CSV_COLUMNS.join(","));
    let mut cols: [Vec<f64>; 4] = Default::default();
    for (i, &v) in values.iter().enumerate() {
        eprintln!("alv-pitch: sweep {param} = {v:?} ({}/{})", i + 1, values.len());
        let sc = set_param(&study_base, param, v)?;
        let m = Study::new(sc)?.simulate(law, 0)?.metrics;
        csv.push_str(&format!("{v:?},{}\n", m.csv_fields()));
        for (c, x) in cols.iter_mut().zip([
            m.max_abs_theta_e_deg,
            m.rms_theta_e_deg,
            m.max_abs_alpha_deg,
            m.tv_delta_c_deg,
        ]) {
            c.push(x);
        }
    }
    let Some(dir) = out else {
        print!("{csv}");
        return Ok(());
    };
    make_dir(dir)?;
    write_atomic(&dir.join("sweep.csv"), csv.as_bytes()).map_err(|e| AppError::Other(e.to_string()))?;
    plot::register_fonts().map_err(AppError::Other)?;
    let title = format!("{} metrics against {param}", law.name().to_uppercase());
    let one = |ylabel: &'static str, y: &'static str, v: &'_ [f64]| (ylabel, y, v.to_vec());
    let data = [
        one("max |theta_e| (deg)", "max |theta_e|", &cols[0]),
        one("RMS theta_e (deg)", "RMS theta_e", &cols[1]),
        one("max |alpha| (deg)", "max |alpha|", &cols[2]),
        one("TV delta_c (deg)", "total variation of delta_c", &cols[3]),
    ];
    let panels = data
        .iter()
        .map(|(yl, l, v)| plot::Panel {
            ylabel: yl,
            lines: vec![plot::Line { label: l, y: v }],
        })
        .collect();
    plot::write(
        &dir.join("sweep"),
        &plot::Figure {
            title: &title,
            xlabel: param,
            x: values,
            panels,
            grid: (2, 2),
        },
        (1400, 1000),
    )
    .map_err(AppError::Other)
}

fn run(cli: Cli) -> Result<(), AppError> {
    match cli.command {
        Cmd::MonteCarlo {
            law,
            runs,
            seed,
            threads,
            shard,
            out,
        } => {
            if runs == 0 {
                return Err(InputError::field("--runs", 0.0, "at least 1").into());
            }
            let shard = match shard {
                Some(s) => parse_shard(&s)?,
                None => [0, 1],
            };
            let laws = match law {
                LawSel::Csm => vec!["csm".to_string()],
                LawSel::Dsm => vec!["dsm".to_string()],
                LawSel::Both => vec!["csm".to_string(), "dsm".to_string()],
            };
            let study = Study::new(load(&cli.scenario)?)?;
            make_dir(&out)?;
            let c = Campaign {
                laws,
                runs,
                seed,
                shard,
            };
            let n = c.range().len();
            let bar = ProgressBar::new(n as u64);
            bar.set_style(
                ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, ETA {eta}")
                    .map_err(|e| AppError::Other(e.to_string()))?,
            );
            let start = Instant::now();
            campaign::run(&study, &c, threads, &out, &|| bar.inc(1))?;
            bar.finish_and_clear();
            let secs = start.elapsed().as_secs_f64();
            let flights = n * c.laws.len();
            eprintln!(
                "alv-pitch: {flights} flights ({n} runs x {} law(s)) in {secs:.2} s, {:.1} flights/s, {} thread(s); wrote {}",
                c.laws.len(),
                flights as f64 / secs,
                if threads == 0 { rayon::current_num_threads() } else { threads },
                out.display()
            );
            Ok(())
        }
        Cmd::Merge { dirs, out } => {
            make_dir(&out)?;
            let d: Vec<&std::path::Path> = dirs.iter().map(|p| p.as_path()).collect();
            campaign::merge(&d, &out)?;
            Ok(())
        }
        Cmd::Sweep {
            param,
            values,
            law,
            out,
        } => {
            let law = match law {
                LawArg::Csm => Law::Csm,
                LawArg::Dsm => Law::Dsm,
            };
            sweep(load(&cli.scenario)?, &param, &values, law, &out)
        }
        Cmd::Scenario { print_default } => {
            if !print_default {
                return Err(InputError::Other("scenario: nothing to do (use --print-default)".into()).into());
            }
            print!("{DEFAULT_TOML}");
            Ok(())
        }
        Cmd::Coefficients { dt, out } => {
            let study = Study::new(load(&cli.scenario)?)?;
            finite_arg(
                "--dt",
                dt,
                dt > 0.0 && dt <= study.scenario.program.horizon,
                "in (0, horizon] s",
            )?;
            write_or_print(&out, &coefficients_csv(&study.nominal, dt))
        }
        Cmd::Design { at, wn } => {
            let mut sc = load(&cli.scenario)?;
            if let Some(wn) = wn {
                sc.dsm.wn = wn;
            }
            // A bad value given as --wn is reported under that name.
            let study = Study::new(sc).map_err(|e| {
                if wn.is_some() {
                    e.renamed("dsm.wn", "--wn")
                } else {
                    e
                }
            })?;
            let h = study.scenario.program.horizon;
            finite_arg("--at", at, (0.0..=h).contains(&at), "a time in [0, horizon] s")?;
            println!("{}", design_at(&study, at)?);
            Ok(())
        }
        Cmd::Simulate {
            law,
            wn,
            rho,
            dt,
            out,
            metrics,
            every,
        } => {
            let mut sc = load(&cli.scenario)?;
            let law = match law {
                LawArg::Csm => Law::Csm,
                LawArg::Dsm => Law::Dsm,
            };
            if let Some(wn) = wn {
                finite_arg("--wn", wn, wn > 0.0 && wn <= 200.0, "in (0, 200] rad/s")?;
                sc.dsm.wn = wn;
            }
            if let Some(rho) = rho {
                finite_arg("--rho", rho, rho >= 0.0, "a finite number >= 0")?;
                match law {
                    Law::Csm => sc.csm.rho = rho,
                    Law::Dsm => sc.dsm.rho = rho,
                }
            }
            if let Some(dt) = dt {
                finite_arg("--dt", dt, dt > 0.0, "a finite step > 0 s")?;
                sc.integrator.dt = dt;
            }
            if every == 0 {
                return Err(InputError::Other("--every = 0: must be at least 1".into()).into());
            }
            // A bad value given as --dt is reported under that name.
            let start = Instant::now();
            let study = Study::new(sc).map_err(|e| {
                if dt.is_some() {
                    e.renamed("integrator.dt", "--dt")
                } else {
                    e
                }
            })?;
            let nominal_time = start.elapsed();
            let every = if out.is_some() { every } else { 0 };
            let mut flight = study.prepare(law, None)?;
            let setup_time = start.elapsed();
            let run = flight.fly(&study, every);
            eprintln!(
                "alv-pitch: {} over {} s: set-up {} ms (nominal flight {} ms), flight {} ms ({} steps)",
                law.name(),
                study.scenario.program.horizon,
                ms(setup_time),
                ms(nominal_time),
                ms(run.flight_time),
                run.metrics.steps
            );
            if let Some(t) = run.metrics.lost_at {
                eprintln!(
                    "warning: {} lost control at t = {t} s (completed: false)",
                    law.name()
                );
            }
            if let (Some(p), Some(tr)) = (&out, &run.trace) {
                write_atomic(p, recorder_csv(tr).as_bytes()).map_err(|e| AppError::Other(e.to_string()))?;
            }
            let m = serde_json::to_string(&run.metrics).map_err(|e| AppError::Other(e.to_string()))?;
            match metrics {
                Some(p) => write_atomic(&p, format!("{m}\n").as_bytes())
                    .map_err(|e| AppError::Other(e.to_string()))?,
                None => println!("{m}"),
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = e.exit_code();
            let _ = e.print();
            return ExitCode::from(code as u8);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(AppError::Input(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(AppError::Other(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
