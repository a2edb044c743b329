//! Parameter sweeps: the metrics of the nominal flight against one numeric
//! scenario parameter.
//!
//! A sweep flies the nominal truth once per value of the parameter at the
//! TOML path `param` (`dsm.wn`, `csm.rho`, `vehicle.cmq`, ...) and gives
//! `sweep.csv` ([`Sweep::csv`]: the value in its scenario unit, then the
//! metrics) and the [`Manifest`] of `sweep.json`, which names what was swept
//! (parameter, values, law, the scenario's fingerprint). The tool
//! (`alv-pitch-cli`) writes them into a directory with the figure
//! `sweep.{svg,png}`.
//!
//! A sweep of a disturbance (`disturbances.f12_step`, ...) changes the truth
//! alone: the nominal flight, the autopilot and its designs are the base
//! scenario's. [`fly_values_in_lanes`] then flies 4 or 8 values at a time in
//! the lanes of one register, one autopilot against their truths, as a
//! campaign's runs fly ([`crate::campaign`]); the metrics are those of the
//! values flown one by one, bit for bit. Any other parameter changes what
//! the autopilot is designed on, so its values fly one by one.

use serde::{Deserialize, Serialize};

use crate::campaign::LaneCount;
use crate::campaign::{fingerprint, set_param};
use crate::error::{Error, InputError, Param, Refusal};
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
/// one register ([`LaneCount`]) when they differ in their disturbances
/// alone, and one by one otherwise. The metrics are the same, bit for bit,
/// for every lane count. Returns the sweep and the lanes it flew in (1 when
/// one by one).
///
/// # Errors
/// As [`fly_values`].
pub fn fly_values_in_lanes(
    manifest: Manifest,
    scenarios: Vec<crate::Scenario>,
    lanes: LaneCount,
    mut progress: impl FnMut(usize, f64),
) -> Result<(Sweep, usize), Error> {
    let lanes = lanes.get();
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
                    flight: study.nominal().clone(),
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
