//! The scenario: every parameter of the study in one serde type.
//!
//! Units are SI with angles in radians, except where a name ends in `_deg`
//! or `_deg_s`. [`DEFAULT_TOML`] is the commented default that
//! `alv-pitch scenario --print-default` prints; it parses to
//! [`Scenario::default`] (a test checks it). Unknown keys are rejected.

//!
//! The module is cut by reason to change: `model` holds the sections
//! (one type per TOML table), `set` the changes by TOML path (`--set`,
//! the sweep's `--param`), and `validate` the domain of every field.

mod model;
mod set;
mod validate;

pub use model::*;
pub use set::{unit_of, Accept};
/// The number of steps `step` makes of `span`, when it is a whole number
/// (to 1e-9 relative) of at least one: the one test of "a whole fraction"
/// behind every step, spacing and grid the tool accepts (the framework's).
pub use vsc_core::sim::whole_steps;

use serde::{Deserialize, Serialize};
use vsc_plants::launch::{PitchProgram, Vehicle};

use crate::error::InputError;

/// Every parameter of a run.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The vehicle.
    pub vehicle: Vehicle,
    /// The pitch program and horizon.
    pub program: PitchProgram,
    /// The unmatched disturbances.
    pub disturbances: Disturbances,
    /// The servo.
    pub servo: Servo,
    /// The rate gyro.
    pub gyro: Gyro,
    /// The integrator.
    pub integrator: Integrator,
    /// The CSM autopilot.
    pub csm: Csm,
    /// The DSM autopilot.
    pub dsm: Dsm,
    /// Loss-of-control thresholds.
    pub loss: Loss,
    /// Dispersions of the truth model for Monte Carlo campaigns.
    pub dispersions: crate::dispersion::Dispersions,
}

/// Most integration steps of one flight (`program.horizon / integrator.dt`):
/// bounds the work of a run (about 10 s a flight at this size).
pub const MAX_STEPS: f64 = 1e8;

/// Most points of the nominal tables (`program.horizon / program.table_dt`):
/// bounds their memory (about 0.2 GB).
pub const MAX_TABLE_POINTS: f64 = 1e6;

/// Largest switching gain `rho` of either law (rad/s^2 for the CSM, rad
/// for the DSM): far beyond anything the servo's rate limit can follow, and
/// small enough that every product in the law stays finite.
pub const MAX_GAIN: f64 = 1e6;

/// The default scenario as commented TOML.
pub const DEFAULT_TOML: &str = include_str!("default_scenario.toml");

impl Scenario {
    /// Parses TOML and validates.
    ///
    /// # Errors
    /// [`InputError`] naming the TOML path of the bad field.
    pub fn from_toml(text: &str) -> Result<Self, InputError> {
        Self::from_toml_named(text, "text")
    }

    /// Parses TOML read from `origin` (a file name, for messages) and
    /// validates.
    ///
    /// # Errors
    /// [`InputError::Parse`] naming `origin` and the key, or the first bad
    /// field.
    pub fn from_toml_named(text: &str, origin: &str) -> Result<Self, InputError> {
        let s: Scenario = toml::from_str(text).map_err(|e| InputError::parse(origin, Some(text), e))?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario parsed from `text` (reported as `origin`), not yet
    /// validated: fields it does not hold keep their defaults.
    ///
    /// # Errors
    /// [`InputError::Parse`] with the line, column and table of the error.
    pub fn parse_toml_named(text: &str, origin: &str) -> Result<Self, InputError> {
        toml::from_str(text).map_err(|e| InputError::parse(origin, Some(text), e))
    }
}
