//! # vsc-plants
//!
//! Plants and the parts around them for the vsc framework:
//!
//! - [`table`]: clamped piecewise-linear tables (and, re-exported from
//!   vsc-core, uniform time series);
//! - [`signal`]: disturbance signals, sums of windowed steps, gusts and sines;
//! - [`ltv`]: time-varying regular-form plants from a schedule;
//! - [`actuator`], [`sensor`]: the servo (rate- and position-limited
//!   first-order lag) and the second-order rate gyro, as the framework's
//!   stateful [`vsc_core::blocks`] that the closed loop integrates with the
//!   plant;
//! - [`atmosphere`]: US Standard Atmosphere 1976;
//! - [`launch`]: the pitch-plane launch vehicle (vehicle data, nominal
//!   trajectory and program, time-varying coefficients, the truth pitch plane
//!   and the autopilots' design models);
//! - [`catalog`]: reference plants used by tests, examples and benches.
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod actuator;
pub mod atmosphere;
pub mod catalog;
pub mod launch;
pub mod ltv;
pub mod sensor;
pub mod signal;
pub mod table;

/// Errors raised when building plants from data.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A parameter is out of its domain.
    #[error("{field} = {value:?}: must be {allowed}")]
    Field {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A table is malformed.
    #[error("bad table: {reason}")]
    Table {
        /// What is wrong.
        reason: String,
    },
    /// The vehicle cannot lift off: its sea-level thrust at t = 0 is not
    /// above its lift-off weight.
    #[error(
        "does not lift off: the sea-level thrust thrust_vac - p0 exit_area = {thrust:?} N \
         is not above the weight mass0 g0 = {weight:?} N"
    )]
    NoLiftOff {
        /// Sea-level thrust at t = 0, N.
        thrust: f64,
        /// Lift-off weight, N.
        weight: f64,
    },
    /// The nominal trajectory left the finite numbers.
    #[error("nominal trajectory is not finite at t = {t:?} s")]
    Trajectory {
        /// Time, s.
        t: f64,
    },
}
