//! The integral sliding manifold (Utkin and Shi, "Integral sliding mode in
//! systems operating under uncertainty conditions", Proc. 35th IEEE CDC,
//! 1996, eqs. 3-6), for a single-input regular form.
//!
//! A nominal state feedback `u0 = -(K1 x1 + k2 x2)` is designed for the
//! undisturbed model; the manifold
//!
//! ```text
//! sigma = x2 - z,    z' = A21 x1 + A22 x2 + c2 + B2 u0(x),    z(0) = x2(0)
//! ```
//!
//! has `sigma(0) = 0` by construction, so there is no reaching phase. With
//! the framework's composition `u = B2^-1 (r(sigma) - drift)` and the drift
//! `-B2 u0` (`sigma'` at `u = 0`), the command is `u = u0 + B2^-1 r(sigma)`:
//! `sigma' = r(sigma) + f2` for a matched disturbance `f2`. Under a
//! boundary-layer law `r = -rho sat(sigma / eps)` with `rho > |f2| <= D`,
//! `|sigma(t)| <= eps D / rho` from `t = 0`, and the state follows the
//! nominal closed loop `x' = (A - B K) x` to within that bound: the matched
//! disturbance is rejected from the first instant, the unmatched one is not
//! (what Utkin and Shi's method does not claim).
//!
//! Symbols: `x1` (`N1` states), `x2` and `u` scalars in the model's units,
//! `K1` (`1 x N1`) and `k2` the nominal gains, `z` the manifold's state
//! (the unit of `x2`). Start a loop with [`IntegralManifold::initial_state`]
//! as the controller's state (`FeedbackLoop::stack`), not zero.

use nalgebra::SVector;
use vsc_core::manifold::SlidingManifold;
use vsc_core::plant::{RegularForm, RegularModel};

/// `sigma = x2 - z`, `z' = x2'(u = u0)` of the nominal model (see the module
/// docs). `D` is the design model the manifold integrates (the same the
/// controller designs on).
#[derive(Clone, Debug)]
pub struct IntegralManifold<D, const N1: usize> {
    /// The nominal gain on `x1`.
    pub k1: SVector<f64, N1>,
    /// The nominal gain on `x2`.
    pub k2: f64,
    /// The design model.
    pub model: D,
}

impl<D: RegularForm<N1, 1>, const N1: usize> IntegralManifold<D, N1> {
    /// The manifold of the nominal feedback `u0 = -(k1 x1 + k2 x2)` on the
    /// design model `model`.
    pub fn new(k1: SVector<f64, N1>, k2: f64, model: D) -> Self {
        Self { k1, k2, model }
    }

    /// The nominal command `u0(x)`.
    #[inline]
    pub fn nominal(&self, x1: &SVector<f64, N1>, x2: f64) -> f64 {
        -(self.k1.dot(x1) + self.k2 * x2)
    }

    /// The manifold's state at the start, `z(0) = x2(0)`, so that
    /// `sigma(0) = 0`.
    pub fn initial_state(&self, x2: f64) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(x2)
    }
}

impl<D: RegularForm<N1, 1>, const N1: usize> SlidingManifold<N1, 1> for IntegralManifold<D, N1> {
    type State = SVector<f64, 1>;
    type Sample = RegularModel<N1, 1>;
    type Preview = ();

    #[inline]
    fn sample(&self, t: f64) -> RegularModel<N1, 1> {
        self.model.model(t)
    }

    fn preview(&self, _t: f64, _model: &RegularModel<N1, 1>) {}

    #[inline]
    fn sigma(
        &self,
        _s: &RegularModel<N1, 1>,
        _x1: &SVector<f64, N1>,
        x2: &SVector<f64, 1>,
        z: &SVector<f64, 1>,
    ) -> SVector<f64, 1> {
        x2 - z
    }

    #[inline]
    fn drift(
        &self,
        s: &RegularModel<N1, 1>,
        x1: &SVector<f64, N1>,
        x2: &SVector<f64, 1>,
        z: &SVector<f64, 1>,
        m: &RegularModel<N1, 1>,
    ) -> SVector<f64, 1> {
        m.x2_drift(x1, x2) - self.state_derivative(s, x1, x2, z)
    }

    #[inline]
    fn state_derivative(
        &self,
        s: &RegularModel<N1, 1>,
        x1: &SVector<f64, N1>,
        x2: &SVector<f64, 1>,
        _z: &SVector<f64, 1>,
    ) -> SVector<f64, 1> {
        s.x2_drift(x1, x2) + s.b2 * SVector::<f64, 1>::new(self.nominal(x1, x2[0]))
    }
}
