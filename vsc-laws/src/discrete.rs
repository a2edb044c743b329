//! Discrete-time sliding: a linear manifold seen by a sampled controller,
//! and Gao's discrete reaching law (Gao, Wang and Homaifa, "Discrete-time
//! variable structure control systems", IEEE Trans. Industrial
//! Electronics 42(2), 1995, eq. 9).
//!
//! A controller that samples `x(k)` every `T` seconds and holds `u(k)`
//! (the loop's zero-order hold) sees the plant `x' = A x + B u + c` as
//! `x(k+1) = Phi x(k) + Gamma u(k) + gamma`, with `Phi = e^(A T)`,
//! `Gamma = int_0^T e^(A s) ds B` and `gamma` the same integral of `c`. Gao's
//! law prescribes the step of `s = C x`:
//!
//! ```text
//!     s(k+1) - s(k) = -q T s(k) - eps T sign(s(k)),    q > 0, eps > 0, 1 - q T > 0     (eq. 9)
//! ```
//!
//! which makes the state (i) approach the manifold monotonically, (ii) cross
//! it in finite steps, and (iii) then cross it at every step, within the
//! quasi-sliding band `|s| <= eps T` (entered at the first crossing; every
//! `|s| < eps T / (1 - q T)` crosses at the next step). Under a disturbance
//! whose share of a step is `|w(k)| <= W`, the law with `eps T` raised to
//! `eps T + W` keeps `|s| <= eps T + 2 W` (see [`gao_band`]).
//!
//! **In this framework** the law is not a new kind of block. Divide the
//! step by `T`: with the difference quotient of the discretised manifold
//! as its drift and input gain,
//!
//! ```text
//!     d_T(x) = (C Phi x + C gamma - C x) / T,    G_T = C Gamma / T,
//! ```
//!
//! the controller's `u = G_T^-1 (r(s) - d_T(x))` with the constant plus
//! proportional law `r(s) = -q s - eps sign(s)`
//! ([`ConstantProportional`](crate::reaching::ConstantProportional) with
//! `k = q`, `rho = eps`) is Gao's controller, exactly. [`SampledManifold`]
//! is that manifold: `sigma = S1 x1 + x2` as
//! [`RegularManifold`](crate::csm::RegularManifold) (regulation to the
//! origin), whose drift and input gain are those of the sampled plant at the
//! control period `T`, recomputed from the design model at each control
//! instant (so a scheduled model is discretised along its schedule). Any
//! other reaching law on it is that law's discrete-time form, and a
//! continuous law's in-layer gain `q` (`rho / eps` for the saturation law)
//! must keep `q T < 2` for the layer to be stable, `< 1` for it to be
//! monotone (`vsc-laws/tests/suite/discrete.rs`).
//!
//! Symbols: `T` the control period (s); `s`, `sigma` in the unit of `x2`;
//! `q` in 1/s; `eps` in the unit of `x2` per second.
//!
//! The drift is a difference quotient, not `sigma'`: it differs from the
//! continuous drift by `O(|A| T)`, and
//! [`check_manifold`](vsc_core::testing::check_manifold) holds it to the
//! continuous one within that.

use nalgebra::{SMatrix, SVector};
use vsc_core::manifold::SlidingManifold;
use vsc_core::plant::{mat_vec_by, RegularModel};
use vsc_core::scalar::{Element, Real};

/// The most terms of the series of `Phi` and `Gamma` (it stops earlier
/// when a term no longer changes the sum).
const MAX_TERMS: usize = 64;

/// Why a sampled manifold cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampledError {
    /// The control period is not finite and positive.
    Period {
        /// The value given, s.
        value: f64,
    },
}

impl core::fmt::Display for SampledError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let Self::Period { value } = self;
        write!(
            f,
            "period = {value:?}: must be finite and > 0 (the control period, s)"
        )
    }
}

/// The difference quotients of the sampled manifold at one instant:
/// `d_T(x) = p1 x1 + p2 x2 + offset`, `G_T = gain`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discretised<const N1: usize, const M: usize, E = f64> {
    /// `((C Phi)_x1 - S1) / T`.
    pub p1: SMatrix<E, M, N1>,
    /// `((C Phi)_x2 - I) / T`.
    pub p2: SMatrix<E, M, M>,
    /// `C gamma / T`.
    pub offset: SVector<E, M>,
    /// `C Gamma / T`.
    pub gain: SMatrix<E, M, M>,
}

/// `Discretised` of `C = [s1, I]` for `model` at the period `period`, by the
/// series `C Phi - C = sum_(k>=0) C A^(k+1) T^(k+1) / (k+1)!` (and the
/// same for `Gamma`, `gamma`), carried on the row block `C A^k` alone so that
/// no `(N1 + M)`-square matrix is formed. Its rounding grows as
/// `e^(|A| T)`: accurate for `|A| T` up to a few units.
pub fn discretise<E: Element, const N1: usize, const M: usize>(
    s1: &SMatrix<E, M, N1>,
    model: &RegularModel<N1, M, E>,
    period: E,
) -> Discretised<N1, M, E> {
    // Row block C A^k = [p, q], and d_k = T^k / (k+1)!.
    let mut p = *s1;
    let mut q = SMatrix::<E, M, M>::identity();
    let mut d = E::one();
    let mut out = Discretised {
        p1: SMatrix::zeros(),
        p2: SMatrix::zeros(),
        offset: SVector::zeros(),
        gain: SMatrix::zeros(),
    };
    for k in 0..MAX_TERMS {
        // C Gamma / T and C gamma / T take C A^k d_k; (C Phi - C) / T takes
        // C A^(k+1) d_k.
        let gain = q * model.b2 * d;
        let offset = (p * model.c1 + q * model.c2) * d;
        let (pn, qn) = (p * model.a11 + q * model.a21, p * model.a12 + q * model.a22);
        let (t1, t2) = (pn * d, qn * d);
        let before = (out.p1, out.p2, out.gain, out.offset);
        out.gain += gain;
        out.offset += offset;
        out.p1 += t1;
        out.p2 += t2;
        p = pn;
        q = qn;
        d = d * period / <E as Real>::from_f64((k + 2) as f64);
        if k > 0 && before == (out.p1, out.p2, out.gain, out.offset) {
            break;
        }
    }
    out
}

/// The quasi-sliding band of Gao's law with a disturbance share `W` per
/// step (`|w(k)| <= W`, in the unit of `s`) and the switching step raised
/// to `eps T + W`: `|s| <= eps T + 2 W` once the state has crossed the
/// manifold (`W = 0`: Gao's `eps T`).
///
/// With `s(k) in (0, eps T + 2 W]`, `s(k+1) = (1 - q T) s(k) - eps T - W + w(k)`
/// lies in `[-(eps T + 2 W), (1 - q T) s(k) - eps T]`, inside the band again
/// for `0 < q T < 1`; the same holds for negative `s`.
pub fn gao_band(eps: f64, period: f64, w: f64) -> f64 {
    eps * period + 2.0 * w
}

/// `sigma = S1 x1 + x2`, regulated to the origin by a controller sampled at
/// the period `T`: its drift and input gain are the difference quotients of
/// the sampled plant (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledManifold<const N1: usize, const M: usize, E = f64> {
    s1: SMatrix<E, M, N1>,
    period: E,
    /// The quotients in force (set at each control instant by `update`).
    now: Discretised<N1, M, E>,
}

impl<E: Element, const N1: usize, const M: usize> SampledManifold<N1, M, E> {
    /// The manifold of gain `s1` for a controller of period `period` (s),
    /// first discretised on `model` (the design model at the start).
    ///
    /// # Errors
    /// [`SampledError::Period`] unless `period` is finite and positive.
    pub fn new(
        s1: SMatrix<E, M, N1>,
        period: f64,
        model: &RegularModel<N1, M, E>,
    ) -> Result<Self, SampledError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(SampledError::Period { value: period });
        }
        let period = <E as Real>::from_f64(period);
        Ok(Self {
            s1,
            period,
            now: discretise(&s1, model, period),
        })
    }

    /// The gain `S1`.
    pub fn s1(&self) -> &SMatrix<E, M, N1> {
        &self.s1
    }

    /// The quotients in force.
    pub fn discretised(&self) -> &Discretised<N1, M, E> {
        &self.now
    }
}

impl<T: Real, const N1: usize, const M: usize> SlidingManifold<N1, M, T> for SampledManifold<N1, M, T::Elem> {
    type State = SVector<T, 0>;
    type Sample = ();
    type Preview = Discretised<N1, M, T::Elem>;

    #[inline(always)]
    fn sample(&self, _t: f64) {}

    /// The sampled plant's quotients at `t`, one step ahead.
    fn preview(&self, _t: f64, model: &RegularModel<N1, M, T::Elem>) -> Self::Preview {
        discretise(&self.s1, model, self.period)
    }

    #[inline(always)]
    fn sigma(&self, _s: &(), x1: &SVector<T, N1>, x2: &SVector<T, M>, _z: &SVector<T, 0>) -> SVector<T, M> {
        mat_vec_by(&self.s1, x1, T::splat) + x2
    }

    /// `d_T(x) = (C Phi x + C gamma - C x) / T`.
    #[inline(always)]
    fn drift(
        &self,
        _s: &(),
        x1: &SVector<T, N1>,
        x2: &SVector<T, M>,
        _z: &SVector<T, 0>,
        _model: &RegularModel<N1, M, T::Elem>,
    ) -> SVector<T, M> {
        mat_vec_by(&self.now.p1, x1, T::splat)
            + mat_vec_by(&self.now.p2, x2, T::splat)
            + self.now.offset.map(T::splat)
    }

    /// `G_T = C Gamma / T` of the model at `t`.
    fn input_gain(&self, _t: f64, model: &RegularModel<N1, M, T::Elem>) -> SMatrix<T::Elem, M, M> {
        discretise(&self.s1, model, self.period).gain
    }

    fn update(&mut self, _t: f64, _model: &RegularModel<N1, M, T::Elem>, preview: &Self::Preview) {
        self.now = *preview;
    }
}
