//! The compensator `W(s) = P(s)/Q(s)` in controllable canonical form.
//!
//! ```text
//!     z_k' = z_{k+1},   z_{NQ-1}' = -sum_k q_k z_k + e,   W e = d e + sum_k c_k z_k
//! ```
//!
//! with `Q = s^NQ + sum q_k s^k` (monic) and `P = d Q + sum c_k s^k`: `d` is
//! the feed-through, `c` the strictly proper part. The states `z` are
//! integrated with the plant, so that time-varying coefficients act on
//! continuous states.

use nalgebra::{Complex, SVector};
use vsc_core::design::MAX_LEN;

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

    /// [`Compensator::is_finite`] without branches: `v * 0` is zero for a
    /// finite `v` and NaN otherwise, so their sum is zero exactly when every
    /// coefficient is finite.
    #[inline(always)]
    pub fn is_finite_fast(&self) -> bool {
        let mut probe = self.d * 0.0;
        for k in 0..NQ {
            probe += self.den[k] * 0.0 + self.c[k] * 0.0;
        }
        probe == 0.0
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

    /// `W(s) = P(s)/Q(s)` at a complex `s` (from the coefficients, not the
    /// realisation).
    pub fn transfer(&self, s: Complex<f64>) -> Complex<f64> {
        let p = self.numerator();
        let horner = |c: &[f64]| {
            c.iter()
                .rev()
                .fold(Complex::new(0.0, 0.0), |acc, &ck| acc * s + ck)
        };
        let mut q = [0.0; MAX_LEN];
        q[..NQ].copy_from_slice(&self.den);
        q[NQ] = 1.0;
        horner(&p[..=NQ]) / horner(&q[..=NQ])
    }

    /// `W e` for states `z`.
    #[inline(always)]
    pub fn output(&self, z: &SVector<f64, NQ>, e: f64) -> f64 {
        self.d * e + dot(&self.c, z)
    }

    /// `z'` for states `z` and input `e`.
    #[inline(always)]
    pub fn state_derivative(&self, z: &SVector<f64, NQ>, e: f64) -> SVector<f64, NQ> {
        let mut dz = SVector::<f64, NQ>::zeros();
        if NQ == 0 {
            return dz;
        }
        for k in 0..NQ - 1 {
            dz[k] = z[k + 1];
        }
        dz[NQ - 1] = e - dot(&self.den, z);
        dz
    }

    /// `d(W e)/dt` with the coefficients frozen: `d e' + sum c_k z_k'`.
    #[inline(always)]
    pub fn output_rate(&self, z: &SVector<f64, NQ>, e: f64, e_dot: f64) -> f64 {
        let dz = self.state_derivative(z, e);
        self.d * e_dot + dot(&self.c, &dz)
    }
}

/// `sum_k a_k z_k`, in index order.
#[inline(always)]
fn dot<const NQ: usize>(a: &[f64; NQ], z: &SVector<f64, NQ>) -> f64 {
    let mut s = 0.0;
    for k in 0..NQ {
        s += a[k] * z[k];
    }
    s
}

impl Compensator<2> {
    /// The paper's indices `[a1, a2, a3, b2]` of
    /// `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)` (eq. 22); meaningful when
    /// `Q` has the integrator (`q_0 = 0`).
    #[inline(always)]
    pub fn indices(&self) -> [f64; 4] {
        let (a1, b2) = (self.d, self.den[1]);
        [a1, self.c[1] + a1 * b2, self.c[0], b2]
    }

    /// `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)` in controllable canonical form:
    /// `z1' = z2`, `z2' = -b2 z2 + e`, `W e = a1 e + a3 z1 + (a2 - a1 b2) z2`.
    #[inline(always)]
    pub fn from_indices([a1, a2, a3, b2]: [f64; 4]) -> Self {
        Self {
            den: [0.0, b2],
            c: [a3, a2 - a1 * b2],
            d: a1,
        }
    }
}
