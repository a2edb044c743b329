//! The regular-form plant contract (the paper's eq. 8).
//!
//! ```text
//!     x1' = A11(t) x1 + A12(t) x2 + c1(t) + F1(t)      x1 in R^N1 (unmatched part)
//!     x2' = A21(t) x1 + A22(t) x2 + B2(t) u + c2(t) + F2(t)   x2, u in R^M
//! ```
//!
//! `A_ij`, `B2` (invertible) and the known affine terms `c1`, `c2` form the
//! [`RegularModel`] that a controller may use; `F1` is the unmatched
//! disturbance (it enters where `u` does not) and `F2` the matched one. A
//! plant implements [`RegularForm::model`] and, if it is disturbed,
//! [`RegularForm::disturbance`]; the truth derivative is provided.

use nalgebra::{SMatrix, SVector};

/// The linear (possibly time-varying, frozen at one instant) model of a
/// regular-form plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegularModel<const N1: usize, const M: usize> {
    /// `A11`, N1 x N1.
    pub a11: SMatrix<f64, N1, N1>,
    /// `A12`, N1 x M.
    pub a12: SMatrix<f64, N1, M>,
    /// `A21`, M x N1.
    pub a21: SMatrix<f64, M, N1>,
    /// `A22`, M x M.
    pub a22: SMatrix<f64, M, M>,
    /// `B2`, M x M, invertible.
    pub b2: SMatrix<f64, M, M>,
    /// Known affine term of the `x1` equation.
    pub c1: SVector<f64, N1>,
    /// Known affine term of the `x2` equation.
    pub c2: SVector<f64, M>,
}

impl<const N1: usize, const M: usize> RegularModel<N1, M> {
    /// A model with every block zero except `B2 = I`.
    pub fn zeros() -> Self {
        Self {
            a11: SMatrix::zeros(),
            a12: SMatrix::zeros(),
            a21: SMatrix::zeros(),
            a22: SMatrix::zeros(),
            b2: SMatrix::identity(),
            c1: SVector::zeros(),
            c2: SVector::zeros(),
        }
    }

    /// `x1'` of the model (no disturbance).
    #[inline]
    pub fn x1_dot(&self, x1: &SVector<f64, N1>, x2: &SVector<f64, M>) -> SVector<f64, N1> {
        self.a11 * x1 + self.a12 * x2 + self.c1
    }

    /// `x2'` of the model at `u = 0` (no disturbance).
    #[inline]
    pub fn x2_drift(&self, x1: &SVector<f64, N1>, x2: &SVector<f64, M>) -> SVector<f64, M> {
        self.a21 * x1 + self.a22 * x2 + self.c2
    }
}

/// A plant in regular form.
pub trait RegularForm<const N1: usize, const M: usize> {
    /// The model at time `t` (s).
    fn model(&self, t: f64) -> RegularModel<N1, M>;

    /// The disturbances `(F1, F2)` at time `t`: unknown to the controller,
    /// applied by the truth derivative. Zero unless overridden.
    fn disturbance(&self, _t: f64) -> (SVector<f64, N1>, SVector<f64, M>) {
        (SVector::zeros(), SVector::zeros())
    }

    /// The truth derivative `(x1', x2')`: the model plus the disturbances.
    #[inline]
    fn derivative(
        &self,
        t: f64,
        x1: &SVector<f64, N1>,
        x2: &SVector<f64, M>,
        u: &SVector<f64, M>,
    ) -> (SVector<f64, N1>, SVector<f64, M>) {
        let m = self.model(t);
        let (f1, f2) = self.disturbance(t);
        (m.x1_dot(x1, x2) + f1, m.x2_drift(x1, x2) + m.b2 * u + f2)
    }
}

impl<T: RegularForm<N1, M> + ?Sized, const N1: usize, const M: usize> RegularForm<N1, M> for &T {
    fn model(&self, t: f64) -> RegularModel<N1, M> {
        (**self).model(t)
    }
    fn disturbance(&self, t: f64) -> (SVector<f64, N1>, SVector<f64, M>) {
        (**self).disturbance(t)
    }
}
