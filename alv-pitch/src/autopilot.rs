//! The two autopilots of the study.
//!
//! # CSM (the paper's eq. 18-20)
//!
//! ```text
//!     theta_e = theta_c - theta,   q_e = q_c - q_m,   S = q_e + K theta_e          (eq. 18)
//!     delta_c = (1/M_delta) [ q_c' + K q_e - M_vz v_z - M_q q_m + rho sat(S/eps) ]  (eq. 20)
//! ```
//!
//! `K` in 1/s, `rho` in rad/s^2, `eps` in rad/s, angles in rad. `q_m` is the
//! gyro's measurement. With the servo ignored, `S' = -rho sat(S/eps) - f12`:
//! `f12` enters the same equation as `delta`, so a CSM whose `rho` exceeds
//! `|f12|` rejects it; `f11` is cancelled in `S` through the measured `v_z`
//! but drives `v_z` (the angle of attack), which no manifold of this form
//! contains.
//!
//! # DSM (the paper's eq. 21-25)
//!
//! ```text
//!     Im = delta + W(s) e,   W(s) = (a1 s^2 + a2 s + a3) / (s^2 + b2 s)          (eq. 21, 22)
//! ```
//!
//! with `e = theta_c - theta` (reading "attitude"). `W` is redesigned at
//! every control step by pole placement on the frozen plant
//! `G = theta/delta = N/D` of the three-state model, so that
//! `D (s^2 + b2 s) - N (a1 s^2 + a2 s + a3) = ITAE_4(wn) (s + p)` (eq. 23-24,
//! with the free pole `p`). `W e` is realised in controllable canonical
//! form with states `z1' = z2`, `z2' = -b2 z2 + e`,
//! `W e = a1 e + a3 z1 + (a2 - a1 b2) z2`. The control is
//!
//! ```text
//!     (a) delta_c = -rho sat(Im/eps)                                              (eq. 25)
//!     (b) delta_c = delta - tau_s d(W e)/dt - rho sat(Im/eps)                     (eq. 13)
//! ```
//!
//! `rho`, `eps` in rad, `tau_s` the servo time constant in s; in (b)
//! `d(W e)/dt = a1 e' + a3 z2 + (a2 - a1 b2)(e - b2 z2)`, `e' = q_c - q_m`.
//! The rejected reading "rate_all_poles" uses `e = q_c - q_m`, the two-state
//! plant `q/delta` and all four poles at ITAE-4.

use nalgebra::{SVector, Vector2, Vector3};
use vsc_core::design::DesignError;
use vsc_core::design::Prototype;
use vsc_core::plant::RegularModel;
use vsc_core::poly::Polynomial;
use vsc_core::reaching::ReachingLaw;
use vsc_laws::csm::ErrorManifold;
use vsc_laws::dsm::{CompensatorDesigner, Design, OnlineDesign, PolePlacementDesigner};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::pitch_blocks;
use vsc_plants::launch::{Command, Nominal, PitchCoefficients};

use crate::error::InputError;
use crate::scenario::{Csm, Dsm, DsmReading, DsmVariant};

/// Number of closed-loop states: `v_z, q, theta, delta, q_m, q_m', z1, z2`.
pub const NX: usize = 8;

/// Indices into the closed-loop state.
pub mod idx {
    /// `v_z`, m/s.
    pub const VZ: usize = 0;
    /// `q`, rad/s.
    pub const Q: usize = 1;
    /// `theta`, rad.
    pub const THETA: usize = 2;
    /// `delta`, rad.
    pub const DELTA: usize = 3;
    /// `q_m`, rad/s.
    pub const QM: usize = 4;
    /// `q_m'`, rad/s^2.
    pub const QMD: usize = 5;
    /// First compensator state.
    pub const Z1: usize = 6;
}

/// What an autopilot reads at one control step.
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// Time, s.
    pub t: f64,
    /// The closed-loop state (the autopilot reads `q_m`, `theta`, `v_z`, `delta` and its own `z`).
    pub x: &'a SVector<f64, NX>,
    /// Coefficients at `t`.
    pub coeffs: &'a PitchCoefficients,
    /// Command at `t`.
    pub cmd: &'a Command,
    /// Control step, s.
    pub h: f64,
}

/// An autopilot: the control at each step and the rate of its states.
pub trait Autopilot {
    /// `delta_c` (rad) at one control step; may redesign.
    fn command(&mut self, s: &Sample<'_>) -> f64;
    /// The sliding variable of the last command.
    fn sigma(&self) -> f64;
    /// `[z1', z2']` at `(t, x)`.
    fn z_rate(&self, t: f64, x: &SVector<f64, NX>, nominal: &Nominal) -> [f64; 2];
    /// The design in force, if the law has one.
    fn design(&self) -> Option<&OnlineDesign<2>> {
        None
    }
}

/// The CSM autopilot.
#[derive(Clone, Debug)]
pub struct CsmAutopilot {
    manifold: ErrorManifold<2>,
    k: f64,
    law: Saturation,
    sigma: f64,
}

impl CsmAutopilot {
    /// From the scenario's parameters.
    pub fn new(p: &Csm) -> Self {
        Self {
            manifold: ErrorManifold::from_lambda(p.k),
            k: p.k,
            law: Saturation {
                rho: p.rho,
                eps: p.eps,
            },
            sigma: 0.0,
        }
    }
}

impl Autopilot for CsmAutopilot {
    #[inline]
    fn command(&mut self, s: &Sample<'_>) -> f64 {
        let (c, x) = (s.coeffs, s.x);
        let theta_e = s.cmd.theta - x[idx::THETA];
        let q_e = s.cmd.q - x[idx::QM];
        let sigma = self.manifold.sigma(&[theta_e, q_e]);
        self.sigma = sigma;
        // rate(S) = -rho sat(S/eps), so "+ rho sat" is "- rate".
        (s.cmd.qdot + self.k * q_e - c.mvz * x[idx::VZ] - c.mq * x[idx::QM] - self.law.rate(sigma)) / c.mdelta
    }
    fn sigma(&self) -> f64 {
        self.sigma
    }
    fn z_rate(&self, _t: f64, _x: &SVector<f64, NX>, _n: &Nominal) -> [f64; 2] {
        [0.0, 0.0]
    }
}

/// The on-line designer of either reading.
#[derive(Clone, Copy, Debug)]
pub enum DsmDesigner {
    /// Attitude error, `theta/delta`, ITAE-4 times `(s + p)`.
    Attitude(PolePlacementDesigner<3, 2, 5>),
    /// Rate error, `q/delta`, ITAE-4.
    Rate(PolePlacementDesigner<2, 2, 4>),
}

impl DsmDesigner {
    /// The designer for `p`.
    ///
    /// # Errors
    /// [`InputError`] for a bad `wn`.
    pub fn new(p: &Dsm) -> Result<Self, InputError> {
        let bad = |e: DesignError| InputError::field("dsm.wn", p.wn, &e.to_string());
        let t4 = Prototype::Itae(4).polynomial(p.wn).map_err(bad)?;
        let s = [0.0, 1.0];
        Ok(match p.reading {
            DsmReading::Attitude => DsmDesigner::Attitude(
                PolePlacementDesigner::new(Vector3::new(0.0, 0.0, 1.0), &s, t4.coeffs(), 1, p.wn, p.max_cond)
                    .map_err(bad)?,
            ),
            DsmReading::RateAllPoles => DsmDesigner::Rate(
                PolePlacementDesigner::new(Vector2::new(0.0, 1.0), &s, t4.coeffs(), 0, p.wn, p.max_cond)
                    .map_err(bad)?,
            ),
        })
    }

    /// A design from the coefficients at one instant.
    ///
    /// # Errors
    /// [`DesignError`] when the system is singular or badly conditioned.
    #[inline]
    pub fn design(&mut self, t: f64, c: &PitchCoefficients) -> Result<Design<2>, DesignError> {
        let (a11, a12) = pitch_blocks(c);
        match self {
            DsmDesigner::Attitude(d) => {
                let mut m = RegularModel::<3, 1>::zeros();
                m.a11 = a11;
                m.a12 = a12;
                d.design(t, &m)
            }
            DsmDesigner::Rate(d) => {
                let mut m = RegularModel::<2, 1>::zeros();
                m.a11 = a11.fixed_view::<2, 2>(0, 0).into_owned();
                m.a12 = a12.fixed_rows::<2>(0).into_owned();
                d.design(t, &m)
            }
        }
    }

    /// The design plant `(N, D)` at coefficients `c`, as polynomials.
    pub fn plant(&self, c: &PitchCoefficients) -> (Polynomial, Polynomial) {
        let (a11, a12) = pitch_blocks(c);
        let (n, d): (Vec<f64>, Vec<f64>) = match self {
            DsmDesigner::Attitude(des) => {
                let mut m = RegularModel::<3, 1>::zeros();
                m.a11 = a11;
                m.a12 = a12;
                let (n, d) = des.plant(&m);
                (n.as_slice().to_vec(), d.as_slice().to_vec())
            }
            DsmDesigner::Rate(des) => {
                let mut m = RegularModel::<2, 1>::zeros();
                m.a11 = a11.fixed_view::<2, 2>(0, 0).into_owned();
                m.a12 = a12.fixed_rows::<2>(0).into_owned();
                let (n, d) = des.plant(&m);
                (n.as_slice().to_vec(), d.as_slice().to_vec())
            }
        };
        let mut d = d;
        d.push(1.0);
        (Polynomial::new(n), Polynomial::new(d))
    }
}

/// The closed-loop polynomial `D Q - N P` of a design on plant `(N, D)`.
pub fn closed_loop(plant: &(Polynomial, Polynomial), d: &Design<2>) -> Polynomial {
    let w = d.w;
    let q = Polynomial::new(vec![w.den[0], w.den[1], 1.0]);
    let p = Polynomial::new(w.numerator()[..3].to_vec());
    &(&plant.1 * &q) - &(&plant.0 * &p)
}

/// The DSM autopilot.
#[derive(Clone, Debug)]
pub struct DsmAutopilot {
    designer: DsmDesigner,
    design: OnlineDesign<2>,
    variant: DsmVariant,
    reading: DsmReading,
    law: Saturation,
    tau: f64,
    redesign: bool,
    sigma: f64,
}

impl DsmAutopilot {
    /// From the scenario's parameters and the servo time constant; the
    /// initial design is the first good one on the nominal grid (at `t = 0`
    /// unless that one is singular).
    ///
    /// # Errors
    /// [`InputError`] if no instant of the flight gives a good design.
    pub fn new(p: &Dsm, servo_tau: f64, nominal: &Nominal) -> Result<Self, InputError> {
        let mut designer = DsmDesigner::new(p)?;
        let initial = nominal
            .points()
            .iter()
            .find_map(|pt| designer.design(pt.t, &pt.coeffs).ok())
            .ok_or_else(|| {
                InputError::Other(format!(
                    "dsm: no instant of the flight gives a good design at wn = {}",
                    p.wn
                ))
            })?;
        Ok(Self {
            designer,
            design: OnlineDesign::new(initial),
            variant: p.variant,
            reading: p.reading,
            law: Saturation {
                rho: p.rho,
                eps: p.eps,
            },
            tau: servo_tau,
            redesign: true,
            sigma: 0.0,
        })
    }

    /// Turns the on-line redesign off (the initial design is kept): for
    /// benchmarks and ablations.
    pub fn without_redesign(mut self) -> Self {
        self.redesign = false;
        self
    }

    /// The error `e` and its rate `e'` of the reading at `(t, x)`.
    #[inline]
    fn error(&self, cmd: &Command, x: &SVector<f64, NX>) -> (f64, f64) {
        match self.reading {
            DsmReading::Attitude => (cmd.theta - x[idx::THETA], cmd.q - x[idx::QM]),
            DsmReading::RateAllPoles => (cmd.q - x[idx::QM], cmd.qdot - x[idx::QMD]),
        }
    }
}

impl Autopilot for DsmAutopilot {
    #[inline]
    fn command(&mut self, s: &Sample<'_>) -> f64 {
        if self.redesign {
            let d = self.designer.design(s.t, s.coeffs);
            self.design.offer(d);
        }
        let w = &self.design.current.w;
        let z = &s.x.as_slice()[idx::Z1..idx::Z1 + 2];
        let (e, e_dot) = self.error(s.cmd, s.x);
        let delta = s.x[idx::DELTA];
        let im = delta + w.output(z, e);
        self.sigma = im;
        let reach = self.law.rate(im);
        match self.variant {
            DsmVariant::A => reach,
            DsmVariant::B => delta - self.tau * w.output_rate(z, e, e_dot) + reach,
        }
    }
    fn sigma(&self) -> f64 {
        self.sigma
    }
    #[inline]
    fn z_rate(&self, t: f64, x: &SVector<f64, NX>, nominal: &Nominal) -> [f64; 2] {
        let cmd = nominal.command(t);
        let (e, _) = self.error(&cmd, x);
        let mut dz = [0.0; 2];
        self.design
            .current
            .w
            .state_derivative(&x.as_slice()[idx::Z1..idx::Z1 + 2], e, &mut dz);
        dz
    }
    fn design(&self) -> Option<&OnlineDesign<2>> {
        Some(&self.design)
    }
}
