//! The names a loop of one's own needs, in one import:
//! `use vsc_core::prelude::*;` (with `use vsc_laws::prelude::*;` for the
//! manifolds and reaching laws).
//!
//! It holds the contracts a user implements ([`RegularForm`], [`Plant`],
//! [`SlidingManifold`], [`ReachingLaw`], [`Actuator`], [`Sensor`]), the
//! blocks that compose them ([`RegularPlant`], [`SmcController`],
//! [`FeedbackLoop`]), the references ([`Regulation`], [`Setpoint`]), the
//! design prototypes ([`Prototype`]), the integrators and the driver
//! ([`Rk4`], [`Euler`], [`Span`], [`record`], [`simulate`], [`SnapshotText`]),
//! and nalgebra's stack vectors and matrices. A name imported explicitly
//! shadows a glob import, so the prelude never conflicts with a user's own
//! names.

pub use crate::blocks::{Actuator, PassThrough, Sensor};
pub use crate::controller::SmcController;
pub use crate::design::Prototype;
pub use crate::feedback::FeedbackLoop;
pub use crate::manifold::{Regulation, Setpoint, SlidingManifold};
pub use crate::plant::{Plant, RegularForm, RegularModel, RegularPlant};
pub use crate::reaching::ReachingLaw;
pub use crate::sim::{record, simulate, Euler, Rk4, SnapshotText, Span};
pub use nalgebra::{Matrix1, Matrix2, Matrix3, SMatrix, SVector, Vector1, Vector2, Vector3};
