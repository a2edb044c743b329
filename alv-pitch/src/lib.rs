//! # alv-pitch
//!
//! The launch-vehicle pitch autopilot study of Saniee, "Unmatched perturbation
//! accommodation for an aerospace launch vehicle autopilot using dynamic
//! sliding manifolds", built on the vsc framework: the scenario
//! ([`scenario`]), the conventional and dynamic sliding-manifold autopilots
//! ([`autopilot`]), the closed loop and its metrics ([`study`]), and the
//! outputs of the command-line tool ([`output`]).
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod autopilot;
pub mod campaign;
pub mod dispersion;
pub mod error;
pub mod output;
pub mod plot;
pub mod scenario;
pub mod study;

pub use error::InputError;
pub use scenario::Scenario;
pub use study::{Law, Metrics, Run, Study};
