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
//! - [`linalg`]: allocation-free small solves with condition numbers;
//! - [`plant`], [`manifold`], [`reaching`], [`controller`]: the regular-form
//!   plant (paper eq. 8), sliding manifold (eq. 2, 12), reaching law (eq. 9,
//!   10) and their composition (eq. 11, 13);
//! - [`sim`]: fixed-step integrators and the zero-order-hold loop.
//!
//! The crate is `no_std` (with `alloc`) when built without its default
//! `std` feature; the per-step path (derivatives, manifolds, reaching laws,
//! integrator steps, [`linalg::solve_fixed`], [`design::Problem::solve_fixed`])
//! allocates nothing and returns no `Result` that a step must unwrap.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

extern crate alloc;

#[cfg(feature = "faer")]
pub mod analysis;
pub mod controller;
pub mod design;
pub mod linalg;
pub mod manifold;
pub mod plant;
pub mod poly;
pub mod reaching;
pub mod sim;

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

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;
