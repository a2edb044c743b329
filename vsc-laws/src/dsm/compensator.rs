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
use vsc_core::poly::Polynomial;
use vsc_core::scalar::{Element, Real};

/// A proper SISO compensator `W = P/Q` of order `NQ` in controllable
/// canonical form, with coefficients in the element scalar `E` (`f64` by
/// default); its states and input may be in any scalar whose lanes take
/// `E` (every lane filtered by the same `W`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compensator<const NQ: usize, E = f64> {
    /// Lower coefficients `q_0 .. q_{NQ-1}` of the monic `Q`.
    pub den: [E; NQ],
    /// Output coefficients `c_k` (`P - d Q`, ascending).
    pub c: [E; NQ],
    /// Feed-through `d` (leading coefficient of `P`).
    pub d: E,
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

    /// The characteristic polynomial `D Q - N P` of the loop this
    /// compensator closes around the plant `G = N / D` (ascending; the
    /// positive feedback of the dynamic manifold, paper eq. 23-24): its
    /// roots are the closed-loop poles the design placed.
    pub fn closed_loop(&self, num: &Polynomial, den: &Polynomial) -> Polynomial {
        let mut q = self.den.to_vec();
        q.push(1.0);
        let p = Polynomial::new(self.numerator()[..=NQ].to_vec());
        &(den * &Polynomial::new(q)) - &(num * &p)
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
}

impl<E: Element, const NQ: usize> Compensator<NQ, E> {
    /// Whether every coefficient is finite, without branches: `v * 0` is
    /// zero for a finite `v` and NaN otherwise, so their sum is zero exactly
    /// when every coefficient is finite.
    #[inline(always)]
    pub fn is_finite_fast(&self) -> bool {
        let mut probe = self.d * E::zero();
        for k in 0..NQ {
            probe += self.den[k] * E::zero() + self.c[k] * E::zero();
        }
        probe == E::zero()
    }

    /// `W e` for states `z`.
    #[inline(always)]
    pub fn output<T: Real<Elem = E>>(&self, z: &SVector<T, NQ>, e: T) -> T {
        T::splat(self.d) * e + dot(&self.c, z)
    }

    /// `z'` for states `z` and input `e`.
    #[inline(always)]
    pub fn state_derivative<T: Real<Elem = E>>(&self, z: &SVector<T, NQ>, e: T) -> SVector<T, NQ> {
        let mut dz = SVector::<T, NQ>::zeros();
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
    pub fn output_rate<T: Real<Elem = E>>(&self, z: &SVector<T, NQ>, e: T, e_dot: T) -> T {
        let dz = self.state_derivative(z, e);
        T::splat(self.d) * e_dot + dot(&self.c, &dz)
    }
}

/// `sum_k a_k z_k`, in index order.
#[inline(always)]
fn dot<T: Real, const NQ: usize>(a: &[T::Elem; NQ], z: &SVector<T, NQ>) -> T {
    let mut s = T::zero();
    for k in 0..NQ {
        s += T::splat(a[k]) * z[k];
    }
    s
}

impl<E: Element, const NQ: usize> Compensator<NQ, E> {
    /// The same compensator in the element scalar `E2` (each coefficient
    /// through `f64`: exact from `f32` to `f64`, rounded once the other way).
    pub fn cast<E2: Element>(&self) -> Compensator<NQ, E2> {
        let e = |v: E| <E2 as Real>::from_f64(v.to_f64());
        Compensator {
            den: self.den.map(e),
            c: self.c.map(e),
            d: e(self.d),
        }
    }
}

impl<E: Element> Compensator<2, E> {
    /// The paper's indices `[a1, a2, a3, b2]` of
    /// `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)` (eq. 22); meaningful when
    /// `Q` has the integrator (`q_0 = 0`).
    #[inline(always)]
    pub fn indices(&self) -> [E; 4] {
        let (a1, b2) = (self.d, self.den[1]);
        [a1, self.c[1] + a1 * b2, self.c[0], b2]
    }

    /// `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)` in controllable canonical form:
    /// `z1' = z2`, `z2' = -b2 z2 + e`, `W e = a1 e + a3 z1 + (a2 - a1 b2) z2`.
    #[inline(always)]
    pub fn from_indices([a1, a2, a3, b2]: [E; 4]) -> Self {
        Self {
            den: [E::zero(), b2],
            c: [a3, a2 - a1 * b2],
            d: a1,
        }
    }
}
