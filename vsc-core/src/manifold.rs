//! The sliding-manifold contract.
//!
//! A manifold maps the plant state (and its own compensator states `z`, if
//! it is dynamic) to the sliding variable `sigma in R^M`. For the control
//! it exposes the two parts of `sigma'` under the plant model:
//!
//! ```text
//!     sigma' = drift(t, x1, x2, z) + G(t) u
//! ```
//!
//! so that a controller can choose `u = G^{-1} (r(sigma) - drift)`: the
//! equivalent control (paper eq. 11 and 13) plus a reaching term `r`
//! (paper eq. 10, `sigma sigma' <= -eta |sigma|`).
//! Dynamic manifolds (paper eq. 12) also give the derivative of their
//! compensator states, which the integrator advances with the plant.

use nalgebra::{SMatrix, SVector};

use crate::plant::RegularModel;

/// A sliding manifold for a regular-form plant with `N1` unmatched and `M`
/// matched states.
pub trait SlidingManifold<const N1: usize, const M: usize> {
    /// Number of compensator states (0 for a static manifold).
    fn state_dim(&self) -> usize {
        0
    }

    /// The sliding variable `sigma`.
    fn sigma(&self, t: f64, x1: &SVector<f64, N1>, x2: &SVector<f64, M>, z: &[f64]) -> SVector<f64, M>;

    /// `sigma'` at `u = 0` under `model` (no disturbance).
    fn drift(
        &self,
        t: f64,
        x1: &SVector<f64, N1>,
        x2: &SVector<f64, M>,
        z: &[f64],
        model: &RegularModel<N1, M>,
    ) -> SVector<f64, M>;

    /// `d sigma' / d u` under `model`.
    fn input_gain(&self, _t: f64, model: &RegularModel<N1, M>) -> SMatrix<f64, M, M> {
        model.b2
    }

    /// Derivative of the compensator states, written into `dz`.
    fn state_derivative(
        &self,
        _t: f64,
        _x1: &SVector<f64, N1>,
        _x2: &SVector<f64, M>,
        _z: &[f64],
        _dz: &mut [f64],
    ) {
    }

    /// Called once per control step before the control is computed, for
    /// on-line redesign. Nothing by default.
    fn update(&mut self, _t: f64, _model: &RegularModel<N1, M>) {}
}
