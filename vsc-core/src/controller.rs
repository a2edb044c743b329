//! The sliding-mode controller that composes a manifold and a reaching law.
//!
//! With `sigma' = drift + G u` (see [`crate::manifold`]) and the reaching
//! law `sigma' = r(sigma)` (see [`crate::reaching`]), the control is
//!
//! ```text
//!     u = G^{-1} ( r(sigma) - drift ) = u_eq + u_disc
//! ```
//!
//! `u_eq = -G^{-1} drift` is the equivalent control of the paper's eq. 11 and
//! 13, `u_disc = G^{-1} r(sigma)` its discontinuous (or boundary-layer) part.

use nalgebra::{SMatrix, SVector};

use crate::manifold::SlidingManifold;
use crate::plant::RegularModel;
use crate::reaching::ReachingLaw;

/// A manifold and a reaching law, applied to every channel.
#[derive(Clone, Debug)]
pub struct SmcController<S, R> {
    /// The sliding manifold.
    pub manifold: S,
    /// The reaching law.
    pub law: R,
    /// Whether the equivalent control is used (`false` gives the pure
    /// switching law, as in the paper's eq. 25).
    pub equivalent: bool,
}

/// The parts of one control evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlParts<const M: usize> {
    /// The sliding variable.
    pub sigma: SVector<f64, M>,
    /// Equivalent control.
    pub u_eq: SVector<f64, M>,
    /// Reaching (discontinuous) part.
    pub u_disc: SVector<f64, M>,
}

impl<const M: usize> ControlParts<M> {
    /// The total control `u_eq + u_disc`.
    pub fn u(&self) -> SVector<f64, M> {
        self.u_eq + self.u_disc
    }
}

impl<S, R> SmcController<S, R> {
    /// A controller with the equivalent control on.
    pub fn new(manifold: S, law: R) -> Self {
        Self {
            manifold,
            law,
            equivalent: true,
        }
    }

    /// Computes the control at one step; `h` is the control period (s).
    /// Falls back to `u_eq = 0` if `G` is singular.
    pub fn control<const N1: usize, const M: usize>(
        &mut self,
        t: f64,
        x1: &SVector<f64, N1>,
        x2: &SVector<f64, M>,
        z: &[f64],
        model: &RegularModel<N1, M>,
        h: f64,
    ) -> ControlParts<M>
    where
        S: SlidingManifold<N1, M>,
        R: ReachingLaw,
    {
        self.manifold.update(t, model);
        let sigma = self.manifold.sigma(t, x1, x2, z);
        let g = self.manifold.input_gain(t, model);
        let ginv = g.try_inverse().unwrap_or_else(SMatrix::zeros);
        let r = sigma.map(|s| self.law.rate(s));
        for s in sigma.iter() {
            self.law.update(*s, h);
        }
        let u_eq = if self.equivalent {
            -(ginv * self.manifold.drift(t, x1, x2, z, model))
        } else {
            SVector::zeros()
        };
        ControlParts {
            sigma,
            u_eq,
            u_disc: ginv * r,
        }
    }
}
