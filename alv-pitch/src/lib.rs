//! # alv-pitch
//!
//! The launch-vehicle pitch autopilot study of Saniee, "Unmatched perturbation
//! accommodation for an aerospace launch vehicle autopilot using dynamic
//! sliding manifolds", built on the vsc framework: the scenario
//! ([`scenario`]), the conventional and dynamic sliding-manifold autopilots
//! composed from the framework's design models, manifolds and reaching laws
//! ([`autopilot`]), the framework's closed loop flown against a truth plant
//! with servo and gyro, and its metrics ([`study`]), the comparison cases of
//! the reproduction ([`cases`]), one on-line design inspected ([`design_report`]),
//! Monte Carlo campaigns ([`campaign`], [`dispersion`]), parameter sweeps
//! ([`sweep`]), the frozen-time
//! margins and poles along the flight ([`analysis`]), and the texts every
//! output writes ([`output`]). The command-line tool `alv-pitch`, its files,
//! directories and figures are the crate `alv-pitch-cli`.
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod autopilot;
pub mod campaign;
pub mod cases;
pub mod design_report;
pub mod dispersion;
pub mod error;
pub mod flight;
pub mod metrics;
pub mod output;
pub mod scenario;
pub mod study;
pub mod sweep;
pub mod trace;

pub use error::InputError;
pub use scenario::Scenario;
pub use study::{Autopilot, Flight, Metrics, Run, Study};

/// The README's Rust examples (they use every crate of the workspace),
/// compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;

/// The framework guide's Rust examples (docs/framework.md), compiled and run
/// as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../docs/framework.md")]
pub struct FrameworkDoctests;
