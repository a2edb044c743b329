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
use vsc_laws::dsm::{Compensator, CompensatorDesigner, Design, OnlineDesign, PolePlacementDesigner};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::pitch_blocks;
use vsc_plants::launch::{Command, Nominal, PitchCoefficients};
use vsc_plants::table::UniformSeries;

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
    /// The half-width of the law's boundary layer, in the units of sigma.
    fn boundary_layer(&self) -> f64;
    /// `[z1', z2']` at state `x` with the command `cmd` of that instant.
    fn z_rate(&self, x: &SVector<f64, NX>, cmd: &Command) -> [f64; 2];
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
    fn boundary_layer(&self) -> f64 {
        self.law.eps
    }
    #[inline]
    fn z_rate(&self, _x: &SVector<f64, NX>, _cmd: &Command) -> [f64; 2] {
        [0.0, 0.0]
    }
}

/// The attitude design in closed form.
///
/// With `D = s^3 + d1 s^2 + d0 s + e0`, `N = M_delta s + n0` and the target
/// `T4 = s^4 + t3 s^3 + t2 s^2 + t1 s + t0`, matching the coefficients of
/// `D (s^2 + b2 s) - N (a1 s^2 + a2 s + a3) = T4 (s + p)` gives
///
/// ```text
///     b2 = p + t3 - d1
///     M_delta a1 = d1 b2 - t3 p - t2 + d0
///     M_delta a2 = d0 b2 - n0 a1 - t2 p - t1 + e0
///     M_delta a3 = e0 b2 - n0 a2 - t1 p - t0
///     n0 a3 + t0 p = 0
/// ```
///
/// Each unknown is affine in `p`; the last line then gives
/// `p = -n0 a3c / (n0 a3p + t0)` (with `a3 = a3p p + a3c`). The only divisors
/// are `M_delta` (thrust times lever arm, never zero in flight) and
/// `n0 a3p + t0`, which is `t0 = wn^4 > 0` at lift-off where `n0 = 0`: no
/// division by the small plant zero. About 40 flops, no allocation. It is
/// checked against the general Sylvester solver in the tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeDesigner {
    /// `[t0, t1, t2, t3]` of the ITAE-4 target.
    pub target: [f64; 4],
}

impl AttitudeDesigner {
    /// For natural frequency `wn`.
    ///
    /// # Errors
    /// [`DesignError::BadFrequency`].
    pub fn new(wn: f64) -> Result<Self, DesignError> {
        let t = Prototype::Itae(4).polynomial(wn)?;
        Ok(Self {
            target: [t.coeff(0), t.coeff(1), t.coeff(2), t.coeff(3)],
        })
    }

    /// `(b2, a1, a2, a3, p)` for the coefficients `c`; `None` when singular.
    #[inline]
    pub fn solve(&self, c: &PitchCoefficients) -> Option<[f64; 5]> {
        let [t0, t1, t2, t3] = self.target;
        let d1 = -(c.zv + c.mq);
        let d0 = c.zv * c.mq - c.mvz * c.zq;
        let e0 = -c.ztheta * c.mvz;
        let md = c.mdelta;
        let n0 = c.mvz * c.zdelta - md * c.zv;
        if !(md.abs() > 0.0) {
            return None;
        }
        let im = 1.0 / md;
        let c4 = t3 - d1;
        // (slope in p, constant) of each unknown.
        let (a1p, a1c) = ((d1 - t3) * im, (d1 * c4 - t2 + d0) * im);
        let (a2p, a2c) = ((d0 - n0 * a1p - t2) * im, (d0 * c4 - n0 * a1c - t1 + e0) * im);
        let (a3p, a3c) = ((e0 - n0 * a2p - t1) * im, (e0 * c4 - n0 * a2c - t0) * im);
        let piv = n0 * a3p + t0;
        if !(piv.abs() > 1e-12 * t0) {
            return None;
        }
        let p = -n0 * a3c / piv;
        let out = [p + c4, a1p * p + a1c, a2p * p + a2c, a3p * p + a3c, p];
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

/// The on-line designer of either reading.
#[derive(Clone, Copy, Debug)]
pub enum DsmDesigner {
    /// Attitude error, `theta/delta`, ITAE-4 times `(s + p)`: the general
    /// solver (for the condition number) and the closed form (per step).
    Attitude(PolePlacementDesigner<3, 2, 5>, AttitudeDesigner),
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
                AttitudeDesigner::new(p.wn).map_err(bad)?,
            ),
            DsmReading::RateAllPoles => DsmDesigner::Rate(
                PolePlacementDesigner::new(Vector2::new(0.0, 1.0), &s, t4.coeffs(), 0, p.wn, p.max_cond)
                    .map_err(bad)?,
            ),
        })
    }

    /// A design from the coefficients at one instant by the general
    /// Sylvester solver, with the exact condition number of the normalised
    /// system.
    ///
    /// # Errors
    /// [`DesignError`] when the system is singular or badly conditioned.
    #[inline]
    pub fn design(&mut self, t: f64, c: &PitchCoefficients) -> Result<Design<2>, DesignError> {
        match self {
            DsmDesigner::Attitude(d, _) => d.design(t, &attitude_model(c)),
            DsmDesigner::Rate(d) => d.design(t, &rate_model(c)),
        }
    }

    /// The design plant `(N, D)` at coefficients `c`, as polynomials.
    pub fn plant(&self, c: &PitchCoefficients) -> (Polynomial, Polynomial) {
        let (n, mut d): (Vec<f64>, Vec<f64>) = match self {
            DsmDesigner::Attitude(des, _) => {
                let (n, d) = des.plant(&attitude_model(c));
                (n.as_slice().to_vec(), d.as_slice().to_vec())
            }
            DsmDesigner::Rate(des) => {
                let (n, d) = des.plant(&rate_model(c));
                (n.as_slice().to_vec(), d.as_slice().to_vec())
            }
        };
        d.push(1.0);
        (Polynomial::new(n), Polynomial::new(d))
    }
}

/// The frozen three-state design model `(v_z, q, theta)` with input `delta`.
#[inline]
pub fn attitude_model(c: &PitchCoefficients) -> RegularModel<3, 1> {
    let (a11, a12) = pitch_blocks(c);
    let mut m = RegularModel::<3, 1>::zeros();
    m.a11 = a11;
    m.a12 = a12;
    m
}

/// The frozen two-state design model `(v_z, q)` of the rejected reading.
#[inline]
pub fn rate_model(c: &PitchCoefficients) -> RegularModel<2, 1> {
    let (a11, a12) = pitch_blocks(c);
    let mut m = RegularModel::<2, 1>::zeros();
    m.a11 = a11.fixed_view::<2, 2>(0, 0).into_owned();
    m.a12 = a12.fixed_rows::<2>(0).into_owned();
    m
}

/// The paper's indices `[a1, a2, a3, b2]` of `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)`
/// from its controllable canonical form.
#[inline]
pub fn w_indices(w: &Compensator<2>) -> [f64; 4] {
    let (a1, b2) = (w.d, w.den[1]);
    [a1, w.c[1] + a1 * b2, w.c[0], b2]
}

/// The controllable canonical form of `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)`
/// (`z1' = z2`, `z2' = -b2 z2 + e`, `W e = a1 e + a3 z1 + (a2 - a1 b2) z2`).
#[inline]
pub fn w_from_indices([a1, a2, a3, b2]: [f64; 4]) -> Compensator<2> {
    Compensator {
        den: [0.0, b2],
        c: [a3, a2 - a1 * b2],
        d: a1,
    }
}

/// The closed-loop polynomial `D Q - N P` of a design on plant `(N, D)`.
pub fn closed_loop(plant: &(Polynomial, Polynomial), d: &Design<2>) -> Polynomial {
    let w = d.w;
    let q = Polynomial::new(vec![w.den[0], w.den[1], 1.0]);
    let p = Polynomial::new(w.numerator()[..3].to_vec());
    &(&plant.1 * &q) - &(&plant.0 * &p)
}

/// Spacing of the condition-number table of the closed-form path, s.
pub const COND_TABLE_DT: f64 = 1.0;

/// The DSM autopilot.
#[derive(Clone, Debug)]
pub struct DsmAutopilot {
    designer: DsmDesigner,
    /// Exact normalised condition numbers every [`COND_TABLE_DT`] (attitude
    /// reading): the coefficients, hence the conditioning, change slowly
    /// and piecewise linearly, so the per-step hold decision interpolates
    /// this table and checks the closed form's own pivots.
    cond_table: Option<UniformSeries<f64>>,
    max_cond: f64,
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
        let cond_table = match designer {
            DsmDesigner::Attitude(..) => {
                let n = (nominal.horizon() / COND_TABLE_DT).ceil() as usize;
                let conds = (0..=n)
                    .map(|k| {
                        let t = k as f64 * COND_TABLE_DT;
                        designer
                            .design(t, &nominal.coefficients(t))
                            .map_or(f64::INFINITY, |d| d.cond)
                    })
                    .collect();
                Some(
                    UniformSeries::new(0.0, COND_TABLE_DT, conds)
                        .map_err(|e| InputError::Other(e.to_string()))?,
                )
            }
            DsmDesigner::Rate(_) => None,
        };
        Ok(Self {
            designer,
            cond_table,
            max_cond: p.max_cond,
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

    /// One redesign at `(t, c)`: the closed form for the attitude reading,
    /// the general solver otherwise.
    #[inline]
    fn redesign(&mut self, t: f64, c: &PitchCoefficients) -> Result<Design<2>, DesignError> {
        match self.designer {
            DsmDesigner::Attitude(_, cf) => {
                let cond = self.cond_table.as_ref().map_or(f64::INFINITY, |tab| tab.eval(t));
                if !(cond <= self.max_cond) {
                    return Err(DesignError::Singular { cond });
                }
                let [b2, a1, a2, a3, p] = cf.solve(c).ok_or(DesignError::Singular { cond: f64::INFINITY })?;
                let w = w_from_indices([a1, a2, a3, b2]);
                Ok(Design {
                    w,
                    free: [p, 0.0, 0.0, 0.0],
                    cond,
                })
            }
            DsmDesigner::Rate(_) => self.designer.design(t, c),
        }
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
            let d = self.redesign(s.t, s.coeffs);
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
    fn boundary_layer(&self) -> f64 {
        self.law.eps
    }
    #[inline]
    fn z_rate(&self, x: &SVector<f64, NX>, cmd: &Command) -> [f64; 2] {
        let (e, _) = self.error(cmd, x);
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
