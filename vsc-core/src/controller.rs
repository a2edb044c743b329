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
use crate::plant::{RegularForm, RegularModel};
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

/// A regular-form plant under an [`SmcController`], as one closed loop with
/// state `x = [x1; x2; z]` (`N = N1 + M + nz`, `nz` the manifold's
/// compensator states), sampled with a zero-order hold.
///
/// ```
/// # use nalgebra::{Matrix1, SVector};
/// # use vsc_core::controller::{RegularLoop, SmcController};
/// # use vsc_core::manifold::SlidingManifold;
/// # use vsc_core::plant::{RegularForm, RegularModel};
/// # use vsc_core::reaching::ReachingLaw;
/// # use vsc_core::sim::{zoh_step, Rk4};
/// struct DoubleIntegrator;
/// impl RegularForm<1, 1> for DoubleIntegrator {
///     fn model(&self, _t: f64) -> RegularModel<1, 1> {
///         let mut m = RegularModel::zeros();
///         m.a12 = Matrix1::new(1.0);
///         m
///     }
/// }
/// struct Linear; // sigma = x1 + x2
/// impl SlidingManifold<1, 1> for Linear {
///     fn sigma(&self, _t: f64, x1: &SVector<f64, 1>, x2: &SVector<f64, 1>, _z: &[f64]) -> SVector<f64, 1> { x1 + x2 }
///     fn drift(&self, _t: f64, x1: &SVector<f64, 1>, x2: &SVector<f64, 1>, _z: &[f64], m: &RegularModel<1, 1>) -> SVector<f64, 1> {
///         m.x1_dot(x1, x2) + m.x2_drift(x1, x2)
///     }
/// }
/// struct Rate; // sigma' = -sigma
/// impl ReachingLaw for Rate { fn rate(&self, s: f64) -> f64 { -s } }
/// let mut sys = RegularLoop::<_, _, _, 1, 1>::new::<2>(DoubleIntegrator, SmcController::new(Linear, Rate)).unwrap();
/// let mut x = SVector::<f64, 2>::new(1.0, 0.0);
/// for k in 0..10_000 {
///     x = zoh_step(&mut sys, &Rk4, k as f64 * 1e-3, &x, 1e-3).0;
/// }
/// // sigma = e^-t and x1 = (1 + t) e^-t: about 5e-4 at t = 10 s.
/// assert!(x.norm() < 1e-2);
/// ```
#[derive(Clone, Debug)]
pub struct RegularLoop<P, S, R, const N1: usize, const M: usize> {
    /// The plant.
    pub plant: P,
    /// The controller.
    pub controller: SmcController<S, R>,
    /// The control parts of the last step.
    pub last: Option<ControlParts<M>>,
}

impl<P, S, R, const N1: usize, const M: usize> RegularLoop<P, S, R, N1, M>
where
    P: RegularForm<N1, M>,
    S: SlidingManifold<N1, M>,
{
    /// Composes a plant and a controller; `None` if `N` is not
    /// `N1 + M + nz`.
    pub fn new<const N: usize>(plant: P, controller: SmcController<S, R>) -> Option<Self> {
        (N == N1 + M + controller.manifold.state_dim()).then_some(Self {
            plant,
            controller,
            last: None,
        })
    }
}

/// Splits `[x1; x2; z]`.
#[inline]
pub fn split<const N1: usize, const M: usize, const N: usize>(
    x: &SVector<f64, N>,
) -> (SVector<f64, N1>, SVector<f64, M>, &[f64]) {
    let x1 = x.fixed_rows::<N1>(0).into_owned();
    let x2 = x.fixed_rows::<M>(N1).into_owned();
    (x1, x2, &x.as_slice()[N1 + M..])
}

impl<P, S, R, const N1: usize, const M: usize, const N: usize> crate::sim::ClosedLoop<N>
    for RegularLoop<P, S, R, N1, M>
where
    P: RegularForm<N1, M>,
    S: SlidingManifold<N1, M>,
    R: ReachingLaw,
{
    type Control = SVector<f64, M>;

    fn control(&mut self, t: f64, x: &SVector<f64, N>, h: f64) -> SVector<f64, M> {
        let (x1, x2, z) = split::<N1, M, N>(x);
        let model = self.plant.model(t);
        let parts = self.controller.control(t, &x1, &x2, z, &model, h);
        self.last = Some(parts);
        parts.u()
    }

    fn derivative(&self, t: f64, x: &SVector<f64, N>, u: &SVector<f64, M>) -> SVector<f64, N> {
        let (x1, x2, z) = split::<N1, M, N>(x);
        let (d1, d2) = self.plant.derivative(t, &x1, &x2, u);
        let mut dx = SVector::<f64, N>::zeros();
        dx.fixed_rows_mut::<N1>(0).copy_from(&d1);
        dx.fixed_rows_mut::<M>(N1).copy_from(&d2);
        self.controller
            .manifold
            .state_derivative(t, &x1, &x2, z, &mut dx.as_mut_slice()[N1 + M..]);
        dx
    }
}
