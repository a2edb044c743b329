//! A catalogue of reference plants shared by tests, examples and benchmarks.
//!
//! - [`DoubleIntegrator`]: `x1' = x2 + F1`, `x2' = u + F2`, the smallest plant
//!   with an unmatched (`F1`) and a matched (`F2`) disturbance input.
//! - [`MassSpringDamper`]: `x1' = x2`, `x2' = (-k x1 - c x2 + u)/m + F2`.
//! - [`AlvPitchPlant`]: the launch-vehicle pitch plane of the reproduction
//!   spec with its servo, in regular form with `x1 = (v_z, q, theta)`,
//!   `x2 = delta`, `u = delta_c` (the design model of the dynamic sliding
//!   manifold; no rate limit, no gyro: those are in the case study's truth
//!   model).

use nalgebra::{Matrix1, Matrix3, SVector, Vector1, Vector3};
use vsc_core::plant::{RegularForm, RegularModel};

use crate::launch::{Nominal, PitchCoefficients};

/// A scalar disturbance signal.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Disturbance {
    /// None.
    #[default]
    None,
    /// `value` from time `from` on.
    Step {
        /// Amplitude.
        value: f64,
        /// Onset time, s.
        from: f64,
    },
    /// `amplitude sin(omega t)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency, rad/s.
        omega: f64,
    },
}

impl Disturbance {
    /// Value at `t`.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            Disturbance::None => 0.0,
            Disturbance::Step { value, from } => {
                if t >= from {
                    value
                } else {
                    0.0
                }
            }
            Disturbance::Sine { amplitude, omega } => amplitude * (omega * t).sin(),
        }
    }
}

/// `x1' = x2 + F1(t)`, `x2' = u + F2(t)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DoubleIntegrator {
    /// Unmatched disturbance `F1`.
    pub f1: Disturbance,
    /// Matched disturbance `F2`.
    pub f2: Disturbance,
}

impl RegularForm<1, 1> for DoubleIntegrator {
    fn model(&self, _t: f64) -> RegularModel<1, 1> {
        let mut m = RegularModel::zeros();
        m.a12 = Matrix1::new(1.0);
        m
    }
    fn disturbance(&self, t: f64) -> (SVector<f64, 1>, SVector<f64, 1>) {
        (Vector1::new(self.f1.at(t)), Vector1::new(self.f2.at(t)))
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
    pub f2: Disturbance,
}

impl Default for MassSpringDamper {
    fn default() -> Self {
        Self {
            mass: 1.0,
            stiffness: 4.0,
            damping: 0.4,
            f2: Disturbance::None,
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

/// The ALV pitch plane with a linear servo, in regular form.
///
/// ```text
///     v_z'   = Z_v v_z + Z_q q + Z_theta theta + Z_delta delta + c + f11
///     q'     = M_vz v_z + M_q q + M_delta delta + f12
///     theta' = q
///     delta' = (delta_c - delta) / tau_s
/// ```
#[derive(Clone, Debug)]
pub struct AlvPitchPlant<'a, F> {
    /// The nominal flight that schedules the coefficients.
    pub nominal: &'a Nominal,
    /// Servo time constant `tau_s`, s.
    pub servo_tau: f64,
    /// `t -> (f11, f12)`.
    pub disturbance: F,
}

/// The `x1` blocks of the pitch plane for frozen coefficients.
pub fn pitch_blocks(c: &PitchCoefficients) -> (Matrix3<f64>, Vector3<f64>) {
    (
        Matrix3::new(c.zv, c.zq, c.ztheta, c.mvz, c.mq, 0.0, 0.0, 1.0, 0.0),
        Vector3::new(c.zdelta, c.mdelta, 0.0),
    )
}

impl<F: Fn(f64) -> (f64, f64)> RegularForm<3, 1> for AlvPitchPlant<'_, F> {
    fn model(&self, t: f64) -> RegularModel<3, 1> {
        let c = self.nominal.coefficients(t);
        let (a11, a12) = pitch_blocks(&c);
        RegularModel {
            a11,
            a12,
            a21: SVector::<f64, 3>::zeros().transpose(),
            a22: Matrix1::new(-1.0 / self.servo_tau),
            b2: Matrix1::new(1.0 / self.servo_tau),
            c1: Vector3::new(c.c, 0.0, 0.0),
            c2: Vector1::zeros(),
        }
    }
    fn disturbance(&self, t: f64) -> (SVector<f64, 3>, SVector<f64, 1>) {
        let (f11, f12) = (self.disturbance)(t);
        (Vector3::new(f11, f12, 0.0), Vector1::zeros())
    }
}
