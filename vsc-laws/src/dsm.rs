//! Dynamic sliding manifolds with on-line redesign (the paper's eq. 12-15,
//! 21-25).
//!
//! For a regular-form plant with one matched state `x2` and a tracked
//! output `y = h^T x1` (tracking error `e = r - y`), the dynamic manifold is
//!
//! ```text
//!     sigma = x2 + W(s) e,     W(s) = P(s) / Q(s)                      (eq. 12, 21)
//! ```
//!
//! with `W` proper. On `sigma = 0`, `x2 = -W(s) e`: the manifold is a
//! dynamic compensator in the loop `y = G(s) x2`, `G = h^T (sI - A11)^{-1} A12`,
//! whose characteristic polynomial is `D(s) Q(s) - N(s) P(s)` (the paper's
//! eq. 23-24 with `G = N/D`). A pole of `W` at `s = 0` gives integral
//! action and rejects constant unmatched disturbances, which a static
//! manifold cannot.
//!
//! `W` is realised in controllable canonical form ([`Compensator`]), whose
//! states `z` are integrated with the plant, so that time-varying
//! coefficients act on continuous states:
//!
//! ```text
//!     z_k' = z_{k+1},   z_{NQ-1}' = -sum_k q_k z_k + e,   W e = d e + sum_k c_k z_k
//! ```
//!
//! with `Q = s^NQ + sum q_k s^k` and `P = d Q + sum c_k s^k`. The equivalent
//! control of eq. 13 follows from
//!
//! ```text
//!     sigma' = x2' + d e' + sum_k c_k z_k'
//! ```
//!
//! with `e' = r' - h^T x1'` from the model. [`PolePlacementDesigner`]
//! redesigns `W` at every control step from the frozen model by
//! [`vsc_core::design::Problem`]; [`OnlineDesign`] keeps the last good
//! design when a new one is singular or badly conditioned, and counts how
//! often it held.

use nalgebra::SVector;
use vsc_core::design::{DesignError, Feedback, Problem, MAX_LEN};
use vsc_core::linalg::siso_transfer;
use vsc_core::manifold::SlidingManifold;
use vsc_core::plant::RegularModel;

/// A proper SISO compensator `W = P/Q` of order `NQ` in controllable
/// canonical form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compensator<const NQ: usize> {
    /// Lower coefficients `q_0 .. q_{NQ-1}` of the monic `Q`.
    pub den: [f64; NQ],
    /// Output coefficients `c_k` (`P - d Q`, ascending).
    pub c: [f64; NQ],
    /// Feed-through `d` (leading coefficient of `P`).
    pub d: f64,
}

impl<const NQ: usize> Compensator<NQ> {
    /// From ascending coefficients of `P` (at most `NQ + 1`) and of the monic
    /// `Q` (exactly `NQ + 1`, last 1); `None` if the shapes are wrong or a
    /// value is not finite.
    pub fn from_polynomials(num: &[f64], den: &[f64]) -> Option<Self> {
        if den.len() != NQ + 1 || num.len() > NQ + 1 || den[NQ] != 1.0 {
            return None;
        }
        let d = if num.len() == NQ + 1 { num[NQ] } else { 0.0 };
        let mut w = Self {
            den: [0.0; NQ],
            c: [0.0; NQ],
            d,
        };
        for (k, &q) in den[..NQ].iter().enumerate() {
            w.den[k] = q;
            w.c[k] = num.get(k).copied().unwrap_or(0.0) - d * q;
        }
        w.is_finite().then_some(w)
    }

    /// Whether every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.d.is_finite() && self.den.iter().chain(self.c.iter()).all(|v| v.is_finite())
    }

    /// The numerator `P`, ascending (`NQ + 1` values in a buffer of `MAX_LEN`).
    pub fn numerator(&self) -> [f64; MAX_LEN] {
        let mut p = [0.0; MAX_LEN];
        for (pk, (c, q)) in p.iter_mut().zip(self.c.iter().zip(&self.den)) {
            *pk = c + self.d * q;
        }
        p[NQ] = self.d;
        p
    }

    /// `W e` for states `z`.
    #[inline]
    pub fn output(&self, z: &[f64], e: f64) -> f64 {
        self.d * e + self.c.iter().zip(z).map(|(c, z)| c * z).sum::<f64>()
    }

    /// `z'` for states `z` and input `e`, written into `dz`.
    #[inline]
    pub fn state_derivative(&self, z: &[f64], e: f64, dz: &mut [f64]) {
        if NQ == 0 {
            return;
        }
        dz[..NQ - 1].copy_from_slice(&z[1..NQ]);
        dz[NQ - 1] = e - self.den.iter().zip(z).map(|(q, z)| q * z).sum::<f64>();
    }

    /// `d(W e)/dt` with the coefficients frozen: `d e' + sum c_k z_k'`.
    #[inline]
    pub fn output_rate(&self, z: &[f64], e: f64, e_dot: f64) -> f64 {
        let mut dz = [0.0; MAX_LEN];
        self.state_derivative(z, e, &mut dz[..NQ]);
        self.d * e_dot + self.c.iter().zip(&dz[..NQ]).map(|(c, v)| c * v).sum::<f64>()
    }
}

/// The result of one redesign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design<const NQ: usize> {
    /// The compensator.
    pub w: Compensator<NQ>,
    /// Lower coefficients of the monic free factor `R` of the closed loop
    /// (ascending, the first `free_roots` entries are used).
    pub free: [f64; 4],
    /// Condition number of the (normalised) design system.
    pub cond: f64,
}

/// Something that designs `W` from the frozen model at one instant.
pub trait CompensatorDesigner<const N1: usize, const NQ: usize> {
    /// A new design, or why there is none.
    ///
    /// # Errors
    /// [`DesignError`] when the design system is singular or badly
    /// conditioned.
    fn design(&mut self, t: f64, model: &RegularModel<N1, 1>) -> Result<Design<NQ>, DesignError>;

    /// Whether this designer redesigns at all (`false` for [`FixedDesign`]:
    /// its steps are then not counted as held).
    fn redesigns(&self) -> bool {
        true
    }
}

/// No redesign: the compensator given at construction is kept.
#[derive(Clone, Copy, Debug, Default)]
pub struct FixedDesign;

impl<const N1: usize, const NQ: usize> CompensatorDesigner<N1, NQ> for FixedDesign {
    fn design(&mut self, _t: f64, _m: &RegularModel<N1, 1>) -> Result<Design<NQ>, DesignError> {
        Err(DesignError::Degrees {
            reason: "fixed design",
        })
    }
    fn redesigns(&self) -> bool {
        false
    }
}

/// Pole placement at every step: `Q = F Q'`, `deg P = NQ`, closed loop
/// `D Q - N P = T(s) R(s)` with `T` a prototype of order `N1 + NQ - free_roots`
/// and `R` monic with free roots. `NS` is the size of the Sylvester system,
/// `N1 + NQ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolePlacementDesigner<const N1: usize, const NQ: usize, const NS: usize> {
    /// Output row `h` (`y = h^T x1`).
    pub output: SVector<f64, N1>,
    /// Fixed monic factor `F` of `Q`, ascending (for example `[0, 1]` = `s`).
    pub fixed: [f64; 4],
    /// Number of coefficients of `F` in use (degree + 1).
    pub fixed_len: usize,
    /// Target polynomial `T`, ascending, monic.
    pub target: [f64; MAX_LEN],
    /// Number of coefficients of `T` in use.
    pub target_len: usize,
    /// Degree of `R`.
    pub free_roots: usize,
    /// Frequency used to normalise the system (its natural frequency).
    pub scale: f64,
    /// Designs with a larger condition number are rejected (held).
    pub max_cond: f64,
}

impl<const N1: usize, const NQ: usize, const NS: usize> PolePlacementDesigner<N1, NQ, NS> {
    /// A designer for output `h`, fixed factor `fixed` (ascending), target
    /// `target` (ascending, monic) and `free_roots` free roots.
    ///
    /// # Errors
    /// [`DesignError::Degrees`] when the sizes do not add up
    /// (`NS = N1 + NQ`, `deg T + free_roots = NS`, `free_roots <= 4`).
    pub fn new(
        output: SVector<f64, N1>,
        fixed: &[f64],
        target: &[f64],
        free_roots: usize,
        scale: f64,
        max_cond: f64,
    ) -> Result<Self, DesignError> {
        if NS != N1 + NQ
            || fixed.is_empty()
            || fixed.len() > 4
            || fixed.len() - 1 > NQ
            || target.len() > MAX_LEN
        {
            return Err(DesignError::Degrees {
                reason: "NS must be N1 + NQ and deg F <= NQ, deg F < 4",
            });
        }
        if target.len() - 1 + free_roots != NS || free_roots > 4 {
            return Err(DesignError::Degrees {
                reason: "deg T + free roots must equal N1 + NQ (free roots <= 4)",
            });
        }
        if !(scale.is_finite() && scale > 0.0) {
            return Err(DesignError::BadFrequency { wn: scale });
        }
        let mut f = [0.0; 4];
        f[..fixed.len()].copy_from_slice(fixed);
        let mut t = [0.0; MAX_LEN];
        t[..target.len()].copy_from_slice(target);
        Ok(Self {
            output,
            fixed: f,
            fixed_len: fixed.len(),
            target: t,
            target_len: target.len(),
            free_roots,
            scale,
            max_cond,
        })
    }

    /// The plant `G = y / x2 = N / D` of the frozen model, ascending: `N`
    /// has `N1` coefficients and `D` is monic with `N1` lower coefficients.
    pub fn plant(&self, model: &RegularModel<N1, 1>) -> (SVector<f64, N1>, SVector<f64, N1>) {
        siso_transfer(&model.a11, &model.a12.column(0).into_owned(), &self.output)
    }
}

impl<const N1: usize, const NQ: usize, const NS: usize> CompensatorDesigner<N1, NQ>
    for PolePlacementDesigner<N1, NQ, NS>
{
    fn design(&mut self, _t: f64, model: &RegularModel<N1, 1>) -> Result<Design<NQ>, DesignError> {
        let (n, d) = self.plant(model);
        let mut den = [0.0; MAX_LEN];
        den[..N1].copy_from_slice(d.as_slice());
        den[N1] = 1.0;
        let nf = self.fixed_len;
        let prob = Problem {
            num: n.as_slice(),
            den: &den[..N1 + 1],
            fixed: &self.fixed[..nf],
            free_den_degree: NQ + 1 - nf,
            num_degree: NQ,
            target: &self.target[..self.target_len],
            free_roots: self.free_roots,
            feedback: Feedback::Positive,
            scale: self.scale,
        };
        let (x, cond) = prob.solve_fixed::<NS>(self.max_cond)?;
        // Q = F Q', Q' monic with the first unknowns as its lower coefficients.
        let nqf = NQ + 1 - nf;
        let mut qf = [0.0; MAX_LEN];
        qf[..nqf].copy_from_slice(&x.as_slice()[..nqf]);
        qf[nqf] = 1.0;
        let mut q = [0.0; MAX_LEN];
        for i in 0..nf {
            for j in 0..=nqf {
                q[i + j] += self.fixed[i] * qf[j];
            }
        }
        let p = &x.as_slice()[nqf..nqf + NQ + 1];
        let w = Compensator::<NQ>::from_polynomials(p, &q[..NQ + 1])
            .ok_or(DesignError::Singular { cond: f64::INFINITY })?;
        let mut free = [0.0; 4];
        free[..self.free_roots].copy_from_slice(&x.as_slice()[nqf + NQ + 1..]);
        Ok(Design { w, free, cond })
    }
}

/// The compensator in force, with the bookkeeping of held designs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnlineDesign<const NQ: usize> {
    /// The design in force.
    pub current: Design<NQ>,
    /// Control steps at which a redesign was rejected and `current` held.
    pub held_steps: u64,
    /// Control steps at which a redesign was attempted.
    pub attempts: u64,
}

impl<const NQ: usize> OnlineDesign<NQ> {
    /// Starts from `initial`.
    pub fn new(initial: Design<NQ>) -> Self {
        Self {
            current: initial,
            held_steps: 0,
            attempts: 0,
        }
    }

    /// Takes a redesign if it succeeded, else holds and counts. Returns
    /// whether it held.
    #[inline]
    pub fn offer(&mut self, candidate: Result<Design<NQ>, DesignError>) -> bool {
        self.attempts += 1;
        match candidate {
            Ok(d) if d.w.is_finite() => {
                self.current = d;
                false
            }
            _ => {
                self.held_steps += 1;
                true
            }
        }
    }
}

/// `sigma = x2 + W(s) e`, `e = r(t) - h^T x1`, for a regular-form plant with
/// `M = 1`; `reference` gives `(r, r')`.
#[derive(Clone, Debug)]
pub struct DynamicManifold<R, D, const N1: usize, const NQ: usize> {
    /// Output row `h`.
    pub output: SVector<f64, N1>,
    /// `t -> (r, r')`.
    pub reference: R,
    /// The designer run at every control step.
    pub designer: D,
    /// The design in force.
    pub design: OnlineDesign<NQ>,
}

impl<R, D, const N1: usize, const NQ: usize> DynamicManifold<R, D, N1, NQ>
where
    R: Fn(f64) -> (f64, f64),
{
    #[inline]
    fn error(&self, t: f64, x1: &SVector<f64, N1>) -> (f64, f64) {
        let (r, rd) = (self.reference)(t);
        (r - self.output.dot(x1), rd)
    }
}

impl<R, D, const N1: usize, const NQ: usize> SlidingManifold<N1, 1> for DynamicManifold<R, D, N1, NQ>
where
    R: Fn(f64) -> (f64, f64),
    D: CompensatorDesigner<N1, NQ>,
{
    fn state_dim(&self) -> usize {
        NQ
    }

    #[inline]
    fn sigma(&self, t: f64, x1: &SVector<f64, N1>, x2: &SVector<f64, 1>, z: &[f64]) -> SVector<f64, 1> {
        let (e, _) = self.error(t, x1);
        SVector::<f64, 1>::new(x2[0] + self.design.current.w.output(z, e))
    }

    #[inline]
    fn drift(
        &self,
        t: f64,
        x1: &SVector<f64, N1>,
        x2: &SVector<f64, 1>,
        z: &[f64],
        m: &RegularModel<N1, 1>,
    ) -> SVector<f64, 1> {
        let (e, rd) = self.error(t, x1);
        let e_dot = rd - self.output.dot(&m.x1_dot(x1, x2));
        m.x2_drift(x1, x2) + SVector::<f64, 1>::new(self.design.current.w.output_rate(z, e, e_dot))
    }

    #[inline]
    fn state_derivative(
        &self,
        t: f64,
        x1: &SVector<f64, N1>,
        _x2: &SVector<f64, 1>,
        z: &[f64],
        dz: &mut [f64],
    ) {
        let (e, _) = self.error(t, x1);
        self.design.current.w.state_derivative(z, e, dz);
    }

    #[inline]
    fn update(&mut self, t: f64, model: &RegularModel<N1, 1>) {
        if self.designer.redesigns() {
            let d = self.designer.design(t, model);
            self.design.offer(d);
        }
    }
}
