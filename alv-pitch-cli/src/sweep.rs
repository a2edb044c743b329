//! The sweep directory: a study's parameter sweep
//! ([`alv_pitch::sweep`]) written as `sweep.csv`, `sweep.json` and the
//! figure `sweep.{svg,png}`. A rerun of the same sweep may replace its
//! directory, and nothing else may without `--force`.

use std::path::Path;

pub use alv_pitch::sweep::*;

use alv_pitch::error::{Error, Fault};

use crate::output::{read_input, write_atomic, DirectorySet};
use crate::plot;

/// Whether `dir` holds a finished sweep of identity `m` and nothing else.
pub fn is_sweep_of(dir: &Path, m: &Manifest) -> bool {
    crate::output::holds_only(dir, &SWEEP_FILES)
        && read_input("sweep manifest", &dir.join("sweep.json"), 1 << 24)
            .ok()
            .and_then(|t| serde_json::from_str::<Manifest>(&t).ok())
            .is_some_and(|found| {
                // Values compared bit for bit (the manifest round-trips).
                found.kind == m.kind
                    && found.param == m.param
                    && found.law == m.law
                    && found.scenario == m.scenario
                    && found.values.len() == m.values.len()
                    && found
                        .values
                        .iter()
                        .zip(&m.values)
                        .all(|(a, b)| a.to_bits() == b.to_bits())
            })
}

/// Opens the directory of sweep `m` as a set (see [`DirectorySet::open`]):
/// only a finished sweep of the same identity is replaced without `force`.
///
/// # Errors
/// As [`DirectorySet::open`].
pub fn open(out: &Path, m: &Manifest, force: bool) -> Result<DirectorySet, Error> {
    DirectorySet::open(out, |d| is_sweep_of(d, m), force)
}

/// Writes `sweep.csv`, `sweep.json` and the figure of `sweep` into `dir`.
///
/// # Errors
/// A file that cannot be written, a figure that cannot be drawn.
pub fn write(dir: &Path, sweep: &Sweep) -> Result<(), Error> {
    write_atomic(&dir.join("sweep.csv"), sweep.csv().as_bytes())?;
    let j = serde_json::to_string_pretty(&sweep.manifest).map_err(|error| {
        Error::Internal(Fault::Json {
            what: "sweep.json",
            error,
        })
    })?;
    write_atomic(&dir.join("sweep.json"), format!("{j}\n").as_bytes())?;
    figure(dir, sweep)
}

/// Draws `sweep.{svg,png}` into `dir`.
fn figure(dir: &Path, sweep: &Sweep) -> Result<(), Error> {
    let (param, values) = (&sweep.manifest.param, &sweep.manifest.values);
    plot::register_fonts()?;
    let title = format!(
        "{} metrics against {param}",
        sweep.manifest.law.name().to_uppercase()
    );
    let xlabel = match alv_pitch::scenario::unit_of(param) {
        Some(u) => format!("{param} ({u})"),
        None => param.to_string(),
    };
    // A log axis where the values span decades.
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let log_x = lo > 0.0 && hi / lo >= 30.0;
    let names = [
        ("max |θ_e| (deg)", "max |θ_e|"),
        ("RMS θ_e (deg)", "RMS θ_e"),
        ("max |α| (deg)", "max |α|"),
        ("TV δ_c (deg)", "total variation of δ_c"),
    ];
    let cols: [Vec<f64>; 4] = [
        sweep.metrics.iter().map(|m| m.max_abs_theta_e_deg).collect(),
        sweep.metrics.iter().map(|m| m.rms_theta_e_deg).collect(),
        sweep.metrics.iter().map(|m| m.max_abs_alpha_deg).collect(),
        sweep.metrics.iter().map(|m| m.tv_delta_c_deg).collect(),
    ];
    let lost: Vec<bool> = sweep.metrics.iter().map(|m| !m.completed).collect();
    // The metrics of lost runs (over the flight up to the loss), marked.
    let marked: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| {
            c.iter()
                .zip(&lost)
                .map(|(&v, &l)| if l { v } else { f64::NAN })
                .collect()
        })
        .collect();
    let any_lost = lost.iter().any(|&l| l);
    let panels = names
        .iter()
        .zip(&cols)
        .zip(&marked)
        .map(|(((yl, l), v), m)| {
            let mut lines = vec![plot::Line::new(l, v).styled(plot::Style::LineMarkers)];
            if any_lost {
                lines.push(
                    plot::Line::new("lost control (metrics up to the loss)", m).styled(plot::Style::Crosses),
                );
            }
            // A log axis where the positive values span decades (a lost run
            // would flatten every other on a linear one).
            let (lo, hi) = v
                .iter()
                .filter(|x| x.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            plot::Panel {
                ylabel: yl,
                lines,
                log: lo > 0.0 && hi / lo >= 30.0,
                min_span: 0.0,
            }
        })
        .collect();
    plot::write(
        &dir.join("sweep"),
        &plot::Figure {
            log_x,
            ..plot::Figure::new(&title, &xlabel, values, panels, (2, 2))
        },
        (1400, 1000),
    )
}
