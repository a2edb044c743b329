//! # vsc-laws
//!
//! Control laws on the vsc-core contracts, generic over plants:
//!
//! - [`csm`]: conventional (static, polynomial) sliding manifolds, the
//!   paper's eq. 2-5 and 11;
//! - [`dsm`]: dynamic sliding manifolds `x2 + W(s) e` with a compensator in
//!   controllable canonical form and on-line redesign by pole placement,
//!   eq. 12-15 and 21-25;
//! - [`reaching`]: sign, saturation, smooth, constant plus proportional,
//!   exponential, power rate and super-twisting reaching laws.
//!
//! `no_std` (with `alloc`) without the default `std` feature; nothing here
//! allocates per step.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod csm;
pub mod dsm;
pub mod reaching;
