//! The manifolds and reaching laws, in one import:
//! `use vsc_laws::prelude::*;` (with `use vsc_core::prelude::*;` for the
//! contracts, the loop and the driver).
//!
//! Conventional manifolds ([`RegularManifold`], [`ErrorManifold`]), the
//! dynamic manifold and its designers ([`DynamicManifold`],
//! [`PolePlacementDesigner`], [`ClosedFormDesigner`]), the integral and
//! terminal manifolds, and the reaching laws ([`Sign`], [`Saturation`],
//! [`Smooth`], [`ConstantProportional`], [`Exponential`], [`PowerRate`],
//! [`SuperTwisting`], [`Twisting`]).

pub use crate::csm::{ErrorManifold, RegularManifold};
pub use crate::dsm::{ClosedFormDesigner, DynamicManifold, PolePlacementDesigner};
pub use crate::integral::IntegralManifold;
pub use crate::reaching::{
    ConstantProportional, Exponential, PowerRate, Saturation, Sign, Smooth, SuperTwisting, Twisting,
};
pub use crate::terminal::{FastTerminalManifold, NonsingularTerminalManifold, TerminalManifold};
