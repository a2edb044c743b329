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
//!   exponential, power rate, super-twisting and twisting reaching laws;
//! - [`integral`]: the integral sliding manifold (Utkin and Shi 1996),
//!   `sigma(0) = 0` by construction;
//! - [`terminal`]: terminal and fast terminal sliding manifolds (Man,
//!   Paplinski and Wu 1994; Yu and Man 2002) and the nonsingular terminal
//!   manifold (Feng, Yu and Man 2002), finite-time on the manifold;
//! - [`discrete`]: a linear manifold seen by a sampled controller, on which
//!   the constant plus proportional law is Gao, Wang and Homaifa's (1995)
//!   discrete reaching law;
//! - [`differentiator`]: Levant's robust exact differentiator (2003) of
//!   order 1 to 3, as a block and as a sensor of the loop;
//! - [`prelude`]: the manifolds and reaching laws in one import.
//!
//! `no_std` (with `alloc`) without the default `std` feature; nothing here
//! allocates per step.
//!
//! ## Quick start: a CSM on a double integrator, flown and snapshotted
//! `sigma = 2 x1 + x2` with a boundary-layer law: the state reaches the
//! manifold, then slides on it with `x1' = -2 x1`. The last lines guard the
//! trajectory against drift with an insta snapshot of its stable text form
//! ([`vsc_core::sim::SnapshotText`]; `cargo insta review` accepts a change).
//!
//! ```
//! use vsc_core::controller::SmcController;
//! use vsc_core::feedback::FeedbackLoop;
//! use vsc_core::manifold::Regulation;
//! use vsc_core::nalgebra::{Matrix1, SVector};
//! use vsc_core::plant::RegularPlant;
//! use vsc_core::sim::{record, Rk4, SnapshotText, Span};
//! use vsc_laws::csm::RegularManifold;
//! use vsc_laws::reaching::Saturation;
//! use vsc_plants::catalog::DoubleIntegrator;
//!
//! let manifold = RegularManifold::new(Matrix1::new(2.0), Regulation);
//! let law = Saturation { rho: 1.0, eps: 0.01 };
//! let controller = SmcController::new(DoubleIntegrator::default(), manifold, law);
//! let mut sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), controller);
//! let x0 = sys.state(SVector::<f64, 2>::new(1.0, 0.0));
//! let (end, trace) = record(&mut sys, &Rk4, x0, &Span::new(0.0, 3.0, 1e-3).unwrap(), 500);
//! // On the manifold: x2 = -2 x1.
//! assert!((end.x[1] + 2.0 * end.x[0]).abs() < 1e-3);
//!
//! let text = SnapshotText { digits: 4, floor: 1e-9, every: 1, columns: &["t", "x0", "x1"] };
//! insta::assert_snapshot!(text.render(&trace).unwrap(), @r"
//! t x0 x1
//! 0 1.000e0 0
//! 5.000e-1 9.080e-1 -3.162e-1
//! 1.000e0 7.160e-1 -4.325e-1
//! 1.500e0 4.874e-1 -4.752e-1
//! 2.000e0 2.452e-1 -4.871e-1
//! 2.500e0 9.022e-2 -1.804e-1
//! 3.000e0 3.319e-2 -6.638e-2
//! ");
//! ```
//!
//! ## The catalogue, and its gallery
//! vsc-laws holds the published manifolds, laws and differentiators, each with its paper in its
//! module doc and a test of the property that defines it (`vsc-laws/tests/<module>.rs`):
//!
//! | block | from | held to |
//! |---|---|---|
//! | `csm::RegularManifold` | Utkin; the paper's eq. 4 | the hand-derived steady error under an unmatched offset |
//! | `dsm::DynamicManifold` | the paper's eq. 12-15 | the placed roots; the unmatched offset integrated away |
//! | `integral::IntegralManifold` | Utkin and Shi 1996 | `|sigma| <= eps D / rho` from `t = 0`, the nominal response kept |
//! | `terminal::{TerminalManifold, FastTerminalManifold}` | Man, Paplinski and Wu 1994; Yu and Man 2002 | the analytic settling time on the manifold |
//! | `terminal::NonsingularTerminalManifold` | Feng, Yu and Man 2002 | the settling time, and a command bounded where the plain terminal one is not |
//! | `discrete::SampledManifold` + `reaching::ConstantProportional` | Gao, Wang and Homaifa 1995 | the discrete recursion to 1e-12, the quasi-sliding band `eps T` (`eps T + 2 W` disturbed) |
//! | `reaching::Twisting` | Levant 1993 | the contraction `(r1 - r2)/(r1 + r2)` per half turn, the convergence time, `|sigma| = O(h^2)` sampled |
//! | `reaching::{Sign, Saturation, ..., SuperTwisting}` | Gao and Hung 1993; Fallaha et al. 2011; Levant 1993 | their reaching times |
//! | `differentiator::Levant` (orders 1-3) | Levant 2003 | exactness on polynomials, and the noise exponents `(n+1-i)/(n+1)` fitted |
//!
//! The gallery flies every manifold on one benchmark plant, the double integrator with a matched
//! `f2 = 0.3 + 0.5 sin 3t` and an unmatched `f1 = 0.2` from 5 s, with the same boundary-layer law
//! (`rho` 2, `eps` 0.01) unless the row names another. It uses only the public API:
//!
//! ```sh
//! cargo run --release -p vsc-laws --example gallery   # prints the table; writes target/gallery/gallery.{md,svg}
//! ```
//!
//! The gallery's figure is `figures/gallery.svg` in the repository.
//!
//! Its table (`figures/gallery.md`, which a snapshot test holds) reads: the dynamic manifold alone
//! rejects the unmatched `f1` (7.7e-4 against the static manifolds' 0.1); the terminal forms pull
//! `x1` to 0.025-0.027, but `f1` enters a terminal `sigma'` through the slope
//! `beta gamma |x1|^(gamma-1)`, which grows without bound at the origin: near `x1 = 0.01` it is as
//! large as `rho`, and the plain terminal manifold leaves its layer at every period of `f2`
//! (`|sigma|` up to 0.14, so no frozen margins at its end); the nonsingular form's reaching is
//! slowed by its factor `|x2|^(2/3)` (4.3 s), and it too leaves its layer; Gao's law holds a 3e-3 band at the price of
//! a command that switches at every step (total variation 4.3e4 against 18). Where a row has no
//! margins the table says why.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// `!(x > limit)` is written on purpose: unlike `x <= limit` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod csm;
pub mod differentiator;
pub mod discrete;
pub mod dsm;
pub mod integral;
pub mod prelude;
pub mod reaching;
pub mod terminal;
