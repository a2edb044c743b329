//! A catalogue of reference plants shared by tests, examples and benchmarks.
//!
//! - [`DoubleIntegrator`]: `x1' = x2 + F1`, `x2' = u + F2`, the smallest plant
//!   with an unmatched (`F1`) and a matched (`F2`) disturbance input.
//! - [`MassSpringDamper`]: `x1' = x2`, `x2' = (-k x1 - c x2 + u)/m + F2`.
//! - the launch vehicle's pitch plane ([`crate::launch::pitch`]): the truth
//!   [`PitchPlane`], the dynamic manifold's design model [`PitchModel`]
//!   (servo-augmented by [`vsc_core::plant::ServoAugmented`]) and the
//!   conventional manifold's [`AttitudeRateModel`].
//!
//! Disturbances are [`Signal`]s (sums of windowed steps, gusts and sines).

use nalgebra::{Matrix1, SVector, Vector1};
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::scalar::Real;

pub use crate::launch::pitch::{AttitudeRateModel, PitchModel, PitchPlane, PitchRateModel};
use crate::signal::Signal;

/// `x1' = x2 + F1(t)`, `x2' = u + F2(t)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DoubleIntegrator {
    /// Unmatched disturbance `F1`.
    pub f1: Signal,
    /// Matched disturbance `F2`.
    pub f2: Signal,
}

/// In any scalar (`f32` on a flight computer, say): the disturbances are
/// evaluated in `f64` and rounded once.
impl<T: Real> RegularForm<1, 1, T> for DoubleIntegrator {
    fn model(&self, _t: f64) -> RegularModel<1, 1, T> {
        let mut m = RegularModel::zeros();
        m.a12 = Matrix1::new(T::one());
        m
    }
    fn disturbance(&self, t: f64) -> (SVector<T, 1>, SVector<T, 1>) {
        (
            Vector1::new(T::from_f64(self.f1.at(t))),
            Vector1::new(T::from_f64(self.f2.at(t))),
        )
    }
}

/// `m x'' + c x' + k x = u` with a matched disturbance `F2` (acceleration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassSpringDamper {
    /// Mass, kg.
    pub mass: f64,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping, N s/m.
    pub damping: f64,
    /// Matched disturbance, m/s^2.
    pub f2: Signal,
}

impl Default for MassSpringDamper {
    fn default() -> Self {
        Self {
            mass: 1.0,
            stiffness: 4.0,
            damping: 0.4,
            f2: Signal::zero(),
        }
    }
}

impl RegularForm<1, 1> for MassSpringDamper {
    fn model(&self, _t: f64) -> RegularModel<1, 1> {
        RegularModel {
            a11: Matrix1::zeros(),
            a12: Matrix1::new(1.0),
            a21: Matrix1::new(-self.stiffness / self.mass),
            a22: Matrix1::new(-self.damping / self.mass),
            b2: Matrix1::new(1.0 / self.mass),
            c1: Vector1::zeros(),
            c2: Vector1::zeros(),
        }
    }
    fn disturbance(&self, t: f64) -> (SVector<f64, 1>, SVector<f64, 1>) {
        (Vector1::zeros(), Vector1::new(self.f2.at(t)))
    }
}
