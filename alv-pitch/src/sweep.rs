//! Parameter sweeps: the metrics of the nominal flight against one numeric
//! scenario parameter.
//!
//! A sweep flies the nominal truth once per value of the parameter at the
//! TOML path `param` (`dsm.wn`, `csm.rho`, `vehicle.cmq`, ...). Its
//! directory holds `sweep.csv` (the value in its scenario unit, then the
//! metrics), the figure `sweep.{svg,png}` and `sweep.json`, which names what
//! was swept (parameter, values, law, the scenario's fingerprint) so that a
//! rerun of the same sweep may replace the directory and nothing else may
//! without `--force`.
//!
//! A sweep of a disturbance (`disturbances.f12_step`, ...) changes the truth
//! alone: the nominal flight, the autopilot and its designs are the base
//! scenario's. [`fly_values_in_lanes`] then flies 4 or 8 values at a time in
//! the lanes of one register, one autopilot against their truths, as a
//! campaign's runs fly ([`crate::campaign`]); the metrics are those of the
//! values flown one by one, bit for bit. Any other parameter changes what
//! the autopilot is designed on, so its values fly one by one.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::campaign::{best_lanes, check_lanes};
use crate::campaign::{fingerprint, set_param};
use crate::error::{Error, Fault, InputError, Param, Refusal};
use crate::output::{read_input, write_atomic, DirectorySet};
use crate::plot;
use crate::study::{Autopilot, Metrics, Study, Truth};

/// The most values of one sweep (each is a whole flight).
pub const MAX_VALUES: usize = 10_000;

/// The files a sweep directory holds.
pub const SWEEP_FILES: [&str; 4] = ["sweep.csv", "sweep.svg", "sweep.png", "sweep.json"];

/// `sweep.json`: what a sweep directory holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// `"sweep"`.
    pub kind: String,
    /// The TOML path swept.
    pub param: String,
    /// The values, in order.
    pub values: Vec<f64>,
    /// The law flown.
    pub law: Autopilot,
    /// SHA-256 of the scenario's canonical TOML (before the parameter is set).
    pub scenario: String,
}

/// A finished sweep: its CSV and the metrics of each value.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// What was swept.
    pub manifest: Manifest,
    /// The metrics of each value, in order.
    pub metrics: Vec<Metrics>,
}

impl Sweep {
    /// `sweep.csv`: the parameter's value (named by its path), then the
    /// metrics.
    pub fn csv(&self) -> String {
        let mut csv = format!("{},{}\n", self.manifest.param, Metrics::CSV_COLUMNS.join(","));
        for (v, m) in self.manifest.values.iter().zip(&self.metrics) {
            csv.push_str(&format!("{},{}\n", crate::output::number(*v), m.csv_fields()));
        }
        csv
    }
}

/// Checks a sweep of `param` over `values` with `law` on `base` and returns
/// the scenario of each value, before any flight.
///
/// # Errors
/// [`InputError`] naming [`Param::SweepParam`] or [`Param::Values`]: too many values, a
/// parameter of the other law or of the dispersions (every row would be the
/// same), an unknown or non-numeric parameter, or a value out of range.
pub fn scenarios(
    base: &crate::Scenario,
    param: &str,
    values: &[f64],
    law: Autopilot,
) -> Result<Vec<crate::Scenario>, InputError> {
    let other = match law {
        Autopilot::Csm => "dsm.",
        Autopilot::Dsm => "csm.",
    };
    if values.len() > MAX_VALUES {
        return Err(InputError::count(
            Param::Values,
            values.len() as u64,
            "at most 10000 values",
        ));
    }
    if param.starts_with("dispersions.") {
        return Err(InputError::option(
            Param::SweepParam,
            Refusal::DispersionsOnly {
                param: param.to_string(),
            },
        ));
    }
    if param.starts_with(other) {
        return Err(InputError::option(
            Param::SweepParam,
            Refusal::OtherAutopilot {
                param: param.to_string(),
                law,
            },
        ));
    }
    values.iter().map(|&v| set_param(base, param, v)).collect()
}

/// Flies the sweep `manifest` over its `scenarios` (from [`scenarios`]:
/// one a value, checked before the first flight), calling `progress` with
/// the index and value before each flight.
///
/// # Errors
/// A scenario that cannot be flown.
pub fn fly_values(
    manifest: Manifest,
    scenarios: Vec<crate::Scenario>,
    mut progress: impl FnMut(usize, f64),
) -> Result<Sweep, Error> {
    let mut metrics = Vec::with_capacity(scenarios.len());
    for (i, (sc, &v)) in scenarios.into_iter().zip(&manifest.values).enumerate() {
        progress(i, v);
        metrics.push(Study::new(sc)?.simulate(manifest.law, 0)?.metrics);
    }
    Ok(Sweep { manifest, metrics })
}

/// Whether `scenarios` differ in their disturbances alone, so that they
/// share the nominal flight and the autopilot and fly in lanes (see the
/// [module](self)): a sweep of a `disturbances.` parameter.
fn only_disturbances_differ(scenarios: &[crate::Scenario]) -> bool {
    scenarios.first().is_some_and(|first| {
        scenarios.iter().all(|sc| {
            crate::Scenario {
                disturbances: first.disturbances,
                ..sc.clone()
            } == *first
        })
    })
}

/// [`fly_values`] with the values flown `lanes` at a time in the lanes of
/// one register when they differ in their disturbances alone (`0`: the
/// [`best_lanes`]; `1`: one by one), and one by one otherwise. The metrics
/// are the same, bit for bit, for every lane count. Returns the sweep and
/// the lanes it flew in (1 when one by one).
///
/// # Errors
/// As [`fly_values`]; [`InputError`] naming
/// [`Param::Lanes`] for a count not in
/// [`LANE_COUNTS`](crate::campaign::LANE_COUNTS).
pub fn fly_values_in_lanes(
    manifest: Manifest,
    scenarios: Vec<crate::Scenario>,
    lanes: usize,
    mut progress: impl FnMut(usize, f64),
) -> Result<(Sweep, usize), Error> {
    check_lanes(lanes)?;
    let lanes = if lanes == 0 { best_lanes() } else { lanes };
    if lanes == 1 || !only_disturbances_differ(&scenarios) {
        return Ok((fly_values(manifest, scenarios, progress)?, 1));
    }
    let law = manifest.law;
    // Every value's nominal flight and autopilot are the first's: designed
    // once.
    let study = Study::new(scenarios[0].clone())?;
    let autopilots = study.autopilots(&[law])?;
    let mut metrics = Vec::with_capacity(scenarios.len());
    for (g, group) in scenarios.chunks(lanes).enumerate() {
        // The truths of one group at a time: memory stays that of `lanes`
        // flights whatever the number of values.
        let truths: Vec<Truth> = group
            .iter()
            .enumerate()
            .map(|(k, sc)| {
                let i = g * lanes + k;
                progress(i, manifest.values[i]);
                Truth {
                    flight: study.nominal.clone(),
                    servo: sc.servo,
                    disturbances: sc.disturbances,
                }
            })
            .collect();
        let refs: Vec<&Truth> = truths.iter().collect();
        metrics.extend(autopilots.fly_group(&study, law, &refs, 0, &mut [])?);
    }
    Ok((Sweep { manifest, metrics }, lanes))
}

/// The manifest of a sweep.
pub fn manifest(base: &crate::Scenario, param: &str, values: &[f64], law: Autopilot) -> Manifest {
    Manifest {
        kind: "sweep".into(),
        param: param.into(),
        values: values.to_vec(),
        law,
        scenario: fingerprint(base),
    }
}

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
    let xlabel = match crate::scenario::unit_of(param) {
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
