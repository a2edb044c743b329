//! # vsc-core
//!
//! The mathematics and contracts of a variable-structure (sliding-mode)
//! control framework, knowing no particular plant:
//!
//! - [`poly`]: real polynomials and SISO transfer functions (roots,
//!   realisation in controllable canonical form);
//! - [`design`]: ITAE, Butterworth and binomial prototypes, and Diophantine
//!   (Sylvester) pole placement with fixed compensator factors and free
//!   closed-loop roots;
//! - [`linalg`]: allocation-free small solves with condition numbers, small
//!   state-space to transfer-function conversions;
//! - [`state`]: fixed-size state vectors and their type-level stacking;
//! - [`plant`]: the regular-form model (paper eq. 8), the truth plant a
//!   loop integrates, the servo-augmented form of a linear plant (eq. 13);
//! - [`blocks`]: actuator and sensor contracts, and the ideal pass-through;
//! - [`manifold`], [`reaching`], [`controller`]: sliding manifold (eq. 2,
//!   12) with its reference, reaching law (eq. 9, 10), and the sliding-mode
//!   controller that composes them (eq. 11, 13);
//! - [`feedback`]: the closed loop of plant, actuator, sensor and controller;
//! - [`sim`]: fixed-step integrators with stage samples, the
//!   zero-order-hold driver, traces, and their stable text form for
//!   snapshot tests ([`sim::SnapshotText`]);
//! - [`table`]: uniform time series for coefficient schedules;
//! - `testing` (feature `std`): a counting global allocator, to check that
//!   a per-step path allocates nothing;
//! - [`frozen`]: the loop frozen at an instant and linearised in its linear
//!   regime (boundary layer, limits inactive), and broken at the command;
//! - `margins` (feature `faer`): gain, phase and delay margins and the
//!   Nyquist count of a SISO loop; `eigen` (feature `faer`):
//!   eigenvalues, poles, singular values of any size;
//! - `campaign` (feature `campaign`): dispersion campaigns of any loop, on
//!   threads (and in SIMD lanes), one random stream a run, in shards, into
//!   streaming sinks;
//! - [`input`]: the vocabulary of bad input (the value, what a field
//!   allows, a field error) and the rules that keep a message one line;
//! - [`scalar`]: the scalar a loop computes in (`f64`, `f32`, lanes of
//!   either), [`dual`]: dual numbers for exact derivatives of a loop,
//!   [`onboard`]: an `f32` controller flown against an `f64` truth;
//! - [`prelude`]: the names a loop of one's own needs, in one import.
//!
//! ## Flying a plant in a few lines
//! ```
//! use nalgebra::{Matrix1, SVector};
//! use vsc_core::controller::SmcController;
//! use vsc_core::feedback::FeedbackLoop;
//! use vsc_core::manifold::{Regulation, SlidingManifold, Setpoint};
//! use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
//! use vsc_core::reaching::ReachingLaw;
//! use vsc_core::sim::{record, Rk4, Span};
//!
//! /// x1' = x2, x2' = u.
//! struct DoubleIntegrator;
//! impl RegularForm<1, 1> for DoubleIntegrator {
//!     fn model(&self, _t: f64) -> RegularModel<1, 1> {
//!         let mut m = RegularModel::zeros();
//!         m.a12 = Matrix1::new(1.0);
//!         m
//!     }
//! }
//! /// sigma = x1 + x2 (static: no states, no time-dependent data, no redesign).
//! struct Linear;
//! impl SlidingManifold<1, 1> for Linear {
//!     type State = SVector<f64, 0>;
//!     type Sample = ();
//!     type Preview = ();
//!     fn sample(&self, _t: f64) {}
//!     fn preview(&self, _t: f64, _m: &RegularModel<1, 1>) {}
//!     fn sigma(&self, _: &(), x1: &SVector<f64, 1>, x2: &SVector<f64, 1>, _z: &SVector<f64, 0>) -> SVector<f64, 1> {
//!         x1 + x2
//!     }
//!     fn drift(&self, _: &(), x1: &SVector<f64, 1>, x2: &SVector<f64, 1>, _z: &SVector<f64, 0>, m: &RegularModel<1, 1>) -> SVector<f64, 1> {
//!         m.x1_dot(x1, x2) + m.x2_drift(x1, x2)
//!     }
//! }
//! /// sigma' = -sigma.
//! #[derive(Clone)]
//! struct Rate;
//! impl ReachingLaw for Rate {
//!     fn rate(&self, s: f64) -> f64 { -s }
//! }
//! let controller = SmcController::new(DoubleIntegrator, Linear, Rate);
//! let mut sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator), controller);
//! let x0 = sys.state(SVector::<f64, 2>::new(1.0, 0.0));
//! let (end, trace) = record(&mut sys, &Rk4, x0, &Span::new(0.0, 10.0, 1e-3).unwrap(), 100);
//! // sigma = e^-t and x1 = (1 + t) e^-t: about 5e-4 at t = 10 s.
//! assert!(end.x.norm() < 1e-2);
//! assert_eq!(trace.len(), 101);
//! # let _ = (Regulation, Setpoint::<1, 1>::zero());
//! ```
//!
//! The crate is `no_std` (with `alloc`) when built without its default
//! `std` feature; the per-step path (derivatives, manifolds, reaching laws,
//! integrator steps, [`linalg::solve_fixed`], [`design::SquareProblem::solve`])
//! allocates nothing and does no I/O; numerical failure is a value that the
//! loop turns into "hold".
#![cfg_attr(not(feature = "std"), no_std)]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

extern crate alloc;

pub mod blocks;
#[cfg(feature = "campaign")]
#[cfg_attr(docsrs, doc(cfg(feature = "campaign")))]
pub mod campaign;
pub mod controller;
pub mod design;
pub mod dual;
#[cfg(feature = "faer")]
#[cfg_attr(docsrs, doc(cfg(feature = "faer")))]
pub mod eigen;
pub mod feedback;
pub mod frozen;
pub mod input;
pub mod linalg;
pub mod manifold;
#[cfg(feature = "faer")]
#[cfg_attr(docsrs, doc(cfg(feature = "faer")))]
pub mod margins;
pub mod onboard;
pub mod plant;
pub mod poly;
pub mod prelude;
pub mod reaching;
pub mod scalar;
pub mod sim;
pub mod state;
pub mod table;
#[cfg(feature = "std")]
#[cfg_attr(docsrs, doc(cfg(feature = "std")))]
pub mod testing;

pub use nalgebra;

/// Errors of the polynomial layer.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CoreError {
    /// An operation needs a non-zero polynomial.
    #[error("the zero polynomial has no degree, roots or leading coefficient")]
    ZeroPolynomial,
    /// A realisation needs a proper transfer function.
    #[error("transfer function is improper (deg N > deg D)")]
    Improper,
    /// An eigenvalue iteration did not converge.
    #[error("eigenvalue iteration did not converge")]
    NoConvergence,
}
