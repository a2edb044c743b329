//! The integrators and what they integrate: [`Dynamics`], [`Euler`], [`Rk4`].

use nalgebra::SVector;

use crate::scalar::Real;
use crate::state::StateVector;

/// The scalar of a dynamics' state.
type ScalarOf<D> = <<D as Dynamics>::State as StateVector>::Scalar;

/// A time-varying vector field `x' = f(t, x)`, its time-dependent part
/// sampled once per stage time.
pub trait Dynamics {
    /// The state.
    type State: StateVector;
    /// What depends on time alone, at one instant.
    type Sample: Copy;
    /// The sample at `t`.
    fn sample(&self, t: f64) -> Self::Sample;
    /// The sample at a stage time `t` inside a step that began with the
    /// sample `start` (a multi-stage integrator's midpoint): what
    /// [`Dynamics::sample`] gives, except that a system may copy from
    /// `start` the parts its derivative does not read. The default is
    /// `sample(t)`.
    #[inline(always)]
    fn sample_between(&self, t: f64, start: &Self::Sample) -> Self::Sample {
        let _ = start;
        self.sample(t)
    }
    /// The derivative at the instant of `s`.
    fn derivative(&self, s: &Self::Sample, x: &Self::State) -> Self::State;
}

/// A closure `f(t, x)` as [`Dynamics`] of `f64` states (its sample is the
/// time); [`FnDynamicsOf`] takes any scalar.
#[derive(Clone, Copy, Debug)]
pub struct FnDynamics<F, const N: usize>(pub F);

impl<F, const N: usize> Dynamics for FnDynamics<F, N>
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    type State = SVector<f64, N>;
    type Sample = f64;
    #[inline(always)]
    fn sample(&self, t: f64) -> f64 {
        t
    }
    #[inline(always)]
    fn derivative(&self, t: &f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        (self.0)(*t, x)
    }
}

/// A closure `f(t, x)` as [`Dynamics`] of `SVector<T, N>` states, for any
/// [`Real`] `T` (`f32`, or [`Lanes`](crate::scalar::Lanes) of several
/// runs): `FnDynamicsOf::new(|t, x: &SVector<f32, 2>| ...)`.
#[derive(Clone, Copy, Debug)]
pub struct FnDynamicsOf<F, T, const N: usize> {
    f: F,
    scalar: core::marker::PhantomData<fn() -> T>,
}

impl<F, T: Real, const N: usize> FnDynamicsOf<F, T, N>
where
    F: Fn(f64, &SVector<T, N>) -> SVector<T, N>,
{
    /// The closure as dynamics.
    pub fn new(f: F) -> Self {
        Self {
            f,
            scalar: core::marker::PhantomData,
        }
    }
}

impl<F, T: Real, const N: usize> Dynamics for FnDynamicsOf<F, T, N>
where
    F: Fn(f64, &SVector<T, N>) -> SVector<T, N>,
{
    type State = SVector<T, N>;
    type Sample = f64;
    #[inline(always)]
    fn sample(&self, t: f64) -> f64 {
        t
    }
    #[inline(always)]
    fn derivative(&self, t: &f64, x: &SVector<T, N>) -> SVector<T, N> {
        (self.f)(*t, x)
    }
}

/// A one-step method.
pub trait Integrator {
    /// Order of accuracy (global error `O(h^ORDER)`).
    const ORDER: usize;

    /// Advances `x` from `t0` (sample `s0`, derivative `dx0` there) to `t1`;
    /// returns the state at `t1` and the sample at `t1`, which the next step
    /// starts from.
    fn step_from<D: Dynamics + ?Sized>(
        &self,
        f: &D,
        t0: f64,
        s0: &D::Sample,
        x: &D::State,
        dx0: &D::State,
        t1: f64,
    ) -> (D::State, D::Sample);

    /// [`Integrator::step_from`] with the derivative at the start computed here.
    #[inline(always)]
    fn step<D: Dynamics + ?Sized>(
        &self,
        f: &D,
        t0: f64,
        s0: &D::Sample,
        x: &D::State,
        t1: f64,
    ) -> (D::State, D::Sample) {
        let dx0 = f.derivative(s0, x);
        self.step_from(f, t0, s0, x, &dx0, t1)
    }

    /// One step of length `h` from `t`, sampling the start itself.
    #[inline]
    fn advance<D: Dynamics + ?Sized>(&self, f: &D, t: f64, x: &D::State, h: f64) -> D::State {
        let s0 = f.sample(t);
        self.step(f, t, &s0, x, t + h).0
    }
}

/// Explicit Euler, first order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Euler;

impl Integrator for Euler {
    const ORDER: usize = 1;
    #[inline(always)]
    fn step_from<D: Dynamics + ?Sized>(
        &self,
        f: &D,
        t0: f64,
        _s0: &D::Sample,
        x: &D::State,
        dx0: &D::State,
        t1: f64,
    ) -> (D::State, D::Sample) {
        (*x + dx0.scale(ScalarOf::<D>::from_f64(t1 - t0)), f.sample(t1))
    }
}

/// Classic fourth-order Runge-Kutta; the midpoint sample serves both middle
/// stages.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rk4;

impl Integrator for Rk4 {
    const ORDER: usize = 4;
    #[inline(always)]
    fn step_from<D: Dynamics + ?Sized>(
        &self,
        f: &D,
        t0: f64,
        s0: &D::Sample,
        x: &D::State,
        dx0: &D::State,
        t1: f64,
    ) -> (D::State, D::Sample) {
        let h = t1 - t0;
        let h2 = 0.5 * h;
        let sm = f.sample_between(t0 + h2, s0);
        let s1 = f.sample(t1);
        // The step's constants in the state's scalar (exact for f64; in
        // every lane for lanes), the operations in the same order.
        let c = ScalarOf::<D>::from_f64;
        let k1 = *dx0;
        let k2 = f.derivative(&sm, &(*x + k1.scale(c(h2))));
        let k3 = f.derivative(&sm, &(*x + k2.scale(c(h2))));
        let k4 = f.derivative(&s1, &(*x + k3.scale(c(h))));
        (*x + (k1 + (k2 + k3).scale(c(2.0)) + k4).scale(c(h / 6.0)), s1)
    }
}
