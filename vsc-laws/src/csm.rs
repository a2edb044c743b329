//! Conventional (static, polynomial) sliding manifolds, the paper's eq. 2-5
//! and 11.
//!
//! For a tracking error `e = x - x_d` of relative degree `n`,
//!
//! ```text
//!     S = (d/dt + lambda)^(n-1) e = sum_{k=0}^{n-1} C(n-1, k) lambda^(n-1-k) e^(k)     (eq. 2)
//! ```
//!
//! (`lambda > 0` in 1/s; for `n = 2`, `S = e' + lambda e`, eq. 4; `S` is in the
//! units of `e^(n-1)`). On `S = 0`
//! the error decays as `(s + lambda)^(n-1)`. [`ErrorManifold`] evaluates `S`
//! from the error and its derivatives. [`RegularManifold`] is the
//! regular-form version (Utkin): `sigma = S1 (x1 - x1d) + (x2 - x2d)`, with
//! the equivalent control of eq. 11 following from the model:
//!
//! ```text
//!     sigma' = S1 (A11 x1 + A12 x2 + c1 - x1d') + A21 x1 + A22 x2 + c2 - x2d' + B2 u
//! ```
//!
//! A static manifold rejects matched disturbances (`F2`) once sliding, but
//! an unmatched `F1` enters the sliding dynamics `x1' = (A11 - A12 S1) x1 + F1
//! + ...` and leaves a steady error (for the double integrator,
//! `x1 = F1 / lambda`).

use nalgebra::{SMatrix, SVector};
use vsc_core::controller::{SmcController, Split};
use vsc_core::manifold::{Reference, Regulation, SlidingManifold};
use vsc_core::plant::{mat_vec_by, RegularModel};
use vsc_core::scalar::{Element, Real};

/// The binomial coefficients of `(s + lambda)^(N-1)`, ascending in `s`
/// (the last is 1).
pub fn polynomial_gains<const N: usize>(lambda: f64) -> [f64; N] {
    let mut c = [0.0; N];
    if N == 0 {
        return c;
    }
    c[0] = 1.0;
    // Multiply by (s + lambda) N-1 times.
    for m in 1..N {
        for k in (0..=m).rev() {
            let lower = if k > 0 { c[k - 1] } else { 0.0 };
            c[k] = c[k] * lambda + lower;
        }
    }
    c
}

/// `S = sum_k c_k e^(k)` with `c_{N-1} = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorManifold<const N: usize> {
    /// Coefficients `c_0 .. c_{N-1}` of `e, e', ..., e^(N-1)`.
    pub c: [f64; N],
}

impl<const N: usize> ErrorManifold<N> {
    /// `(d/dt + lambda)^(N-1)`.
    pub fn from_lambda(lambda: f64) -> Self {
        Self {
            c: polynomial_gains::<N>(lambda),
        }
    }

    /// `S` from `[e, e', ..., e^(N-1)]`.
    #[inline(always)]
    pub fn sigma(&self, errors: &[f64; N]) -> f64 {
        self.c.iter().zip(errors).map(|(c, e)| c * e).sum()
    }
}

/// `sigma = S1 (x1 - x1d) + (x2 - x2d)`, tracking a [`Reference`] of the
/// regular-form state (a closure `Fn(f64) -> Setpoint`, or [`Regulation`]).
///
/// `S1` is in the element scalar `E` (`f64` by default); the manifold
/// evaluates in any scalar whose lanes take `E`.
#[derive(Clone, Debug)]
pub struct RegularManifold<R, const N1: usize, const M: usize, E = f64> {
    /// The gain `S1` (M x N1).
    pub s1: SMatrix<E, M, N1>,
    /// The reference.
    pub reference: R,
}

impl<R, E: Element, const N1: usize, const M: usize> RegularManifold<R, N1, M, E> {
    /// `sigma = s1 (x1 - x1d) + (x2 - x2d)` tracking `reference`.
    pub fn new(s1: SMatrix<E, M, N1>, reference: R) -> Self {
        Self { s1, reference }
    }
}

/// A controller on a conventional manifold, by name: the design model `D`,
/// the reaching law `R`, the sizes and the reference (regulation to zero
/// unless given), for `SmcController<D, Split, RegularManifold<Ref, N1, M>,
/// R, N1, M>`. A loop of it is `DirectLoop<RegularPlant<P, N1, M>,
/// ConventionalController<D, R, N1, M>>` (`vsc_core::feedback::DirectLoop`).
pub type ConventionalController<D, R, const N1: usize, const M: usize, Ref = Regulation> =
    SmcController<D, Split, RegularManifold<Ref, N1, M>, R, N1, M>;

impl<R, T: Real, const N1: usize, const M: usize> SlidingManifold<N1, M, T>
    for RegularManifold<R, N1, M, T::Elem>
where
    R: Reference<N1, M, T>,
{
    type State = SVector<T, 0>;
    type Sample = R::Sample;
    type Preview = ();

    #[inline(always)]
    fn sample(&self, t: f64) -> R::Sample {
        self.reference.sample(t)
    }

    #[inline(always)]
    fn preview(&self, _t: f64, _model: &RegularModel<N1, M, T::Elem>) {}

    #[inline(always)]
    fn sigma(
        &self,
        s: &R::Sample,
        x1: &SVector<T, N1>,
        x2: &SVector<T, M>,
        _z: &SVector<T, 0>,
    ) -> SVector<T, M> {
        let r = self.reference.setpoint(s);
        mat_vec_by(&self.s1, &(x1 - r.x1), T::splat) + (x2 - r.x2)
    }

    #[inline(always)]
    fn drift(
        &self,
        s: &R::Sample,
        x1: &SVector<T, N1>,
        x2: &SVector<T, M>,
        _z: &SVector<T, 0>,
        m: &RegularModel<N1, M, T::Elem>,
    ) -> SVector<T, M> {
        let r = self.reference.setpoint(s);
        mat_vec_by(&self.s1, &(m.x1_dot_of(x1, x2) - r.x1_dot), T::splat) + m.x2_drift_of(x1, x2) - r.x2_dot
    }
}
