//! `cargo xtask reproduce-figures [--out DIR]`: the nine figures of the
//! study (SVG and PNG), `metrics.md`, `metrics.json`, and the frozen-time
//! margins of both laws (`margins_csm.csv`, `margins_dsm.csv`), and the
//! vsc-laws catalogue's gallery (`gallery.md`, `gallery.svg`).
//!
//! `cargo xtask test`: every test of the workspace, Rust and Python
//! ([`mod@test`]).

mod deploy;
mod test;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use alv_pitch::analysis::{analyse, csv as margins_csv, instants, Frozen};
use alv_pitch::cases::{cases, metrics_json, metrics_markdown, run_case};
use alv_pitch::error::{chain, Error, Fault};
use alv_pitch::{Autopilot, Scenario, Study};
use alv_pitch_cli::output::write_atomic;
use alv_pitch_cli::plot::{register_fonts, write, Figure, Line, Panel, Scatter, ScatterPanel};

const USAGE: &str = "usage: cargo xtask reproduce-figures [--out DIR]\n       cargo xtask test [--rust | --python] [-- PYTEST-ARGS...]";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}

use alv_pitch::cases::channel as column;
use alv_pitch::trace::Channel;

/// A panel with one curve.
fn one<'a>(ylabel: &'a str, label: &'a str, y: &'a [f64]) -> Panel<'a> {
    Panel {
        ylabel,
        lines: vec![Line::new(label, y)],
        log: false,
        min_span: 0.0,
    }
}

/// A time plot with the disturbance windows shaded, each named.
fn timed<'a>(
    title: &'a str,
    t: &'a [f64],
    panels: Vec<Panel<'a>>,
    grid: (usize, usize),
    windows: &'a [(&'a str, f64, f64)],
) -> Figure<'a> {
    Figure {
        shade: windows,
        ..Figure::new(title, "t (s)", t, panels, grid)
    }
}

/// Figure 9: the CSM at the paper's constants and the DSM at the defaults
/// on shared axes: a linear panel where the CSM's ramp shows, a log panel
/// of |theta_e| where the DSM's 0.1 deg shows, and the commands.
fn comparison(
    out: &Path,
    csm: &alv_pitch::Run,
    dsm: &alv_pitch::Run,
    windows: &[(&str, f64, f64)],
) -> Result<(), Error> {
    let c = alv_pitch::cases::Comparison::of(csm, dsm);
    let (t, tc, td, dc, dd) = (
        &c.t,
        &c.theta_e_csm_deg,
        &c.theta_e_dsm_deg,
        &c.delta_c_csm_deg,
        &c.delta_c_dsm_deg,
    );
    let (ac, ad) = (c.abs_theta_e_csm_deg(), c.abs_theta_e_dsm_deg());
    let panels = vec![
        Panel {
            ylabel: "θ_e (deg)",
            lines: vec![
                Line::new("CSM, paper constants (ρ = 0.01 < f12)", tc),
                Line::new("DSM, defaults", td),
            ],
            log: false,
            min_span: 0.0,
        },
        Panel {
            ylabel: "|θ_e| (deg), log scale",
            lines: vec![Line::new("CSM", &ac), Line::new("DSM", &ad)],
            log: true,
            min_span: 0.0,
        },
        Panel {
            ylabel: "δ_c (deg)",
            lines: vec![Line::new("CSM", dc), Line::new("DSM", dd)],
            log: false,
            min_span: 0.0,
        },
    ];
    write(
        &out.join("fig9_csm_vs_dsm"),
        &timed(
            "Figure 9: CSM (paper constants) and DSM (defaults) on shared axes, under the same disturbances",
            t,
            panels,
            (3, 1),
            windows,
        ),
        (1200, 1300),
    )
}

/// Figures 7 and 8 and the margins CSVs: the frozen-time analysis of both
/// laws every second of the flight.
fn margins(out: &Path, study: &Study) -> Result<(), Error> {
    let times = instants(study, 0.0, 1.0);
    let mut rows: Vec<Vec<Frozen>> = Vec::new();
    for law in [Autopilot::Csm, Autopilot::Dsm] {
        let a = analyse(study, law, &times)?;
        for (t, e) in &a.skipped {
            eprintln!("      {} at t = {t:?} s skipped: {}", law.name(), chain(e));
        }
        write_atomic(
            &out.join(format!("margins_{}.csv", law.name())),
            margins_csv(law, &a.rows).as_bytes(),
        )?;
        rows.push(a.rows);
    }
    let col = |r: &[Frozen], f: &dyn Fn(&Frozen) -> f64| r.iter().map(f).collect::<Vec<f64>>();
    let t: Vec<f64> = col(&rows[0], &|f| f.t);
    let same_grid = rows[1].iter().map(|f| f.t).eq(t.iter().copied());
    if !same_grid {
        return Err(Error::Internal(Fault::Grid));
    }
    let get = |f: &dyn Fn(&Frozen) -> f64| [col(&rows[0], f), col(&rows[1], f)];
    let gm_low = get(&|f| {
        f.margins
            .gain_margin_low()
            .map_or(f64::NAN, |p| p.gain_margin_db())
    });
    let gm_high = get(&|f| {
        f.margins
            .gain_margin_high()
            .map_or(f64::NAN, |p| p.gain_margin_db())
    });
    let pm = get(&|f| f.margins.phase_margin().map_or(f64::NAN, |g| g.phase_margin_deg));
    let dm = get(&|f| f.margins.delay_margin().map_or(f64::NAN, |d| d.1 * 1e3));
    let wc = get(&|f| f.margins.phase_margin().map_or(f64::NAN, |g| g.w));
    let hold = vec![0.5 * study.scenario().integrator.dt * 1e3; t.len()];
    fn two<'a>(ylabel: &'a str, v: &'a [Vec<f64>; 2], log: bool) -> Panel<'a> {
        Panel {
            ylabel,
            lines: vec![Line::new("CSM", &v[0]), Line::new("DSM", &v[1])],
            log,
            min_span: 0.0,
        }
    }
    let mut dm_panel = two("delay margin (ms)", &dm, true);
    dm_panel
        .lines
        .push(Line::new("half the control step (the hold's delay)", &hold));
    let windows = study.scenario().disturbances.named_windows();
    write(
        &out.join("fig7_margins"),
        &timed(
            "Figure 7: frozen-time margins along the flight (loop broken at the servo command)",
            &t,
            vec![
                // Spans of at least 6 dB and 20 deg: a margin that barely
                // moves is drawn flat, not magnified.
                two("gain-reduction margin (dB)", &gm_low, false).with_min_span(6.0),
                two("gain-increase margin (dB; DSM: infinite)", &gm_high, false).with_min_span(6.0),
                two("phase margin (deg)", &pm, false).with_min_span(20.0),
                dm_panel,
                two("crossover ωc (rad/s)", &wc, true),
            ],
            (5, 1),
            &windows,
        ),
        (1200, 1700),
    )?;
    let horizon = study.nominal().horizon();
    let pole_data: Vec<[Vec<f64>; 3]> = rows
        .iter()
        .map(|r| {
            let mut v: [Vec<f64>; 3] = Default::default();
            for f in r {
                for p in &f.poles {
                    v[0].push(p.wn);
                    v[1].push(p.zeta);
                    v[2].push(f.t / horizon);
                }
            }
            v
        })
        .collect();
    fn panel<'a>(caption: &'a str, d: &'a [Vec<f64>; 3]) -> ScatterPanel<'a> {
        ScatterPanel {
            caption,
            xlabel: "natural frequency (rad/s)",
            ylabel: "damping ratio",
            x: &d[0],
            y: &d[1],
            c: &d[2],
            y_range: (-0.05, 1.05),
        }
    }
    write(
        &out.join("fig8_poles"),
        &Scatter {
            title: "Figure 8: frozen closed-loop poles along the flight, coloured by time",
            panels: vec![
                panel("CSM (6 states)", &pole_data[0]),
                panel("DSM (8 states)", &pole_data[1]),
            ],
            grid: (1, 2),
            colour_bar: ("t (s)", 0.0, horizon),
        },
        (1700, 700),
    )
}

fn reproduce(out: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io("create", out, e))?;
    register_fonts()?;
    let deg = 180.0 / std::f64::consts::PI;
    let base = Scenario::default();
    let study = Study::new(base.clone())?;
    let nom = study.nominal().points();
    let stride = (0.1 / study.nominal().dt()).round() as usize;
    let pts: Vec<_> = nom.iter().step_by(stride).collect();
    let t: Vec<f64> = pts.iter().map(|p| p.t).collect();
    let get =
        |f: &dyn Fn(&vsc_plants::launch::NominalPoint) -> f64| pts.iter().map(|p| f(p)).collect::<Vec<f64>>();

    eprintln!("[1/6] figures 1-3: coefficients, pitch program, disturbances");
    let (zv, zq, zt, zd) = (
        get(&|p| p.coeffs.zv),
        get(&|p| p.coeffs.zq),
        get(&|p| p.coeffs.ztheta),
        get(&|p| p.coeffs.zdelta),
    );
    let (mvz, mq, md, c) = (
        get(&|p| p.coeffs.mvz),
        get(&|p| p.coeffs.mq),
        get(&|p| p.coeffs.mdelta),
        get(&|p| p.coeffs.c),
    );
    let windows = base.disturbances.named_windows();
    write(
        &out.join("fig1_coefficients"),
        &Figure::new(
            "Figure 1: time-varying pitch coefficients of ALV-1 along the nominal flight",
            "t (s)",
            &t,
            vec![
                one("Z_v (1/s)", "Z_v", &zv),
                one("Z_q (m/s)", "Z_q", &zq),
                one("Z_θ (m/s²)", "Z_θ", &zt),
                one("Z_δ (m/s²)", "Z_δ", &zd),
                one("M_vz (1/(m·s))", "M_vz", &mvz),
                one("M_q (1/s)", "M_q", &mq),
                one("M_δ (1/s²)", "M_δ", &md),
                one("c (m/s²)", "gravity term c", &c),
            ],
            (4, 2),
        ),
        (1400, 1500),
    )?;
    let (thc, qc) = (get(&|p| p.theta_c * deg), get(&|p| p.q_c * deg));
    write(
        &out.join("fig2_pitch_program"),
        &Figure::new(
            "Figure 2: pitch program to be tracked",
            "t (s)",
            &t,
            vec![one("θ_c (deg)", "θ_c", &thc), one("q_c (deg/s)", "q_c", &qc)],
            (2, 1),
        ),
        (1200, 900),
    )?;
    let tf: Vec<f64> = (0..=10_000).map(|k| k as f64 * 0.01).collect();
    let (f11, f12): (Vec<f64>, Vec<f64>) = tf.iter().map(|&t| base.disturbances.at(t)).unzip();
    write(
        &out.join("fig3_disturbances"),
        &timed(
            "Figure 3: unmatched disturbances",
            &tf,
            vec![
                one("f11 (m/s²)", "f11 (v_z equation)", &f11),
                one("f12 (rad/s²)", "f12 (q equation)", &f12),
            ],
            (2, 1),
            &windows,
        ),
        (1200, 900),
    )?;

    eprintln!("[2/6] figures 4-6 and 9: CSM and DSM runs at the defaults");
    let csm = study.simulate(Autopilot::Csm, 10)?;
    let dsm = study.simulate(Autopilot::Dsm, 10)?;
    for (run, name, title) in [
        (
            &csm,
            "fig4_csm",
            "Figure 4: CSM autopilot at the paper's constants (K = 1 1/s, ρ = 0.01 rad/s², ε = 1e-3 rad/s)",
        ),
        (
            &dsm,
            "fig5_dsm",
            "Figure 5: DSM autopilot, variant b (with the equivalent control), ωn = 5 rad/s, ρ = 0.1 rad, ε = 1e-3 rad",
        ),
    ] {
        let tt = column(run, Channel::T, 1.0);
        let (te, qe, dc) = (
            column(run, Channel::ThetaE, deg),
            column(run, Channel::QE, deg),
            column(run, Channel::DeltaC, deg),
        );
        write(
            &out.join(name),
            &timed(
                title,
                &tt,
                vec![
                    one("θ_e (deg)", "pitch angle error θ_e", &te),
                    one("q_e (deg/s)", "pitch rate error q_e", &qe),
                    one("δ_c (deg)", "command δ_c", &dc),
                ],
                (3, 1),
                &windows,
            ),
            (1200, 1200),
        )?;
    }
    let tt = column(&dsm, Channel::T, 1.0);
    let w: Vec<Vec<f64>> = [Channel::A1, Channel::A2, Channel::A3, Channel::B2, Channel::P]
        .iter()
        .map(|&c| column(&dsm, c, 1.0))
        .collect();
    write(
        &out.join("fig6_w_indices"),
        &timed(
            "Figure 6: W(s) = (a1 s² + a2 s + a3)/(s² + b2 s) designed on-line, and the free pole p",
            &tt,
            vec![
                one("a1 (rad/rad)", "a1", &w[0]),
                one("a2 (1/s)", "a2", &w[1]),
                one("a3 (1/s²)", "a3", &w[2]),
                one("b2 (1/s)", "b2", &w[3]),
                one("p (1/s)", "free pole p (closed-loop root -p)", &w[4]),
            ],
            (5, 1),
            &windows,
        ),
        (1200, 1500),
    )?;
    comparison(out, &csm, &dsm, &windows)?;

    eprintln!("[3/6] figures 7-8: frozen-time margins and poles along the flight");
    margins(out, &study)?;

    eprintln!("[4/6] metrics of every case");
    let cs = cases(&base);
    let mut rows = Vec::new();
    for (i, c) in cs.into_iter().enumerate() {
        eprintln!("      case {:2}: {}", i + 1, c.label);
        let m = run_case(&c, 0)?.metrics;
        rows.push((c, m));
    }
    eprintln!("[5/6] writing metrics.md and metrics.json");
    write_atomic(&out.join("metrics.md"), metrics_markdown(&rows).as_bytes())?;
    let j = serde_json::to_string_pretty(&metrics_json(&rows)).map_err(|error| {
        Error::Internal(Fault::Json {
            what: "metrics.json",
            error,
        })
    })?;
    write_atomic(&out.join("metrics.json"), format!("{j}\n").as_bytes())?;
    eprintln!("[6/6] the catalogue's gallery (the example vsc-laws/examples/gallery)");
    gallery(out)?;
    eprintln!("wrote figures and metrics to {}", out.display());
    Ok(())
}

/// The vsc-laws gallery example, compiled into this binary: a `cargo run -p
/// vsc-laws --example gallery` would resolve the features of vsc-laws alone
/// and build two dozen crates a second time (about 200 CPU-seconds of a
/// cold `reproduce-figures`). Its `main` is the example's own entry point.
#[allow(dead_code)]
#[path = "../../vsc-laws/examples/gallery/main.rs"]
mod gallery_example;

/// Writes the vsc-laws gallery (its table and figure) into `out`.
fn gallery(out: &Path) -> Result<(), Error> {
    // Its faults are files that cannot be written or drawn, told as a
    // sentence naming the file.
    gallery_example::run(out).map_err(|e| Error::Io {
        action: "write the gallery into",
        path: out.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut out = root().join("figures");
    match args.first().map(String::as_str) {
        Some("reproduce-figures") => {
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--out" => match it.next() {
                        Some(d) => out = PathBuf::from(d),
                        None => {
                            eprintln!("error: --out needs a directory\n{USAGE}");
                            return ExitCode::from(2);
                        }
                    },
                    other => {
                        eprintln!("error: unknown argument {other}\n{USAGE}");
                        return ExitCode::from(2);
                    }
                }
            }
            match reproduce(&out) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {}", chain(&e));
                    ExitCode::from(e.exit_code())
                }
            }
        }
        Some("test") => match test::main(&root(), &args[1..]) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {}", e.message);
                ExitCode::from(e.code)
            }
        },
        _ => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
    }
}
