//! The sliding-manifold contract, and the reference it tracks.
//!
//! A manifold maps the regular-form state `(x1, x2)` of the controller's
//! design model, and its own compensator states `z` if it is dynamic, to the
//! sliding variable `sigma in R^M`. For the control it exposes the two parts
//! of `sigma'` under the design model:
//!
//! ```text
//!     sigma' = drift(x1, x2, z) + G u
//! ```
//!
//! so that a controller can choose `u = G^{-1} (r(sigma) - drift)`: the
//! equivalent control (paper eq. 11 and 13) plus a reaching term `r`
//! (paper eq. 10, `sigma sigma' <= -eta |sigma|`). Dynamic manifolds (paper
//! eq. 12) also give the derivative of their states `z`, which the
//! integrator advances with the plant.
//!
//! # Time-dependent data
//! What a manifold needs from time alone (its reference, time-varying
//! gains) is its [`SlidingManifold::Sample`], taken once per integrator
//! stage time by [`SlidingManifold::sample`] and handed to every evaluation
//! at that time. What its control-time update needs from time alone (an
//! on-line redesign on the design model at `t`) is its
//! [`SlidingManifold::Preview`], computed by [`SlidingManifold::preview`]
//! from time alone (so a driver may compute it ahead of the state; the
//! framework's computes it at the control instant) and applied by
//! [`SlidingManifold::update`] at `t`. Both manifolds of `vsc-laws` take their reference the same
//! way, as a [`Reference`] of the design model's state: a [`Setpoint`]
//! `(x1d, x1d', x2d, x2d')` at each instant. A closure
//! `Fn(f64) -> Setpoint<N1, M>` is a reference, and so is [`Regulation`]
//! (the origin).

use nalgebra::{SMatrix, SVector};

use crate::plant::RegularModel;
use crate::scalar::Real;
use crate::state::StateVector;

/// The reference of the regular-form state at one instant, in the scalar
/// `T` (`f64` by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint<const N1: usize, const M: usize, T = f64> {
    /// `x1d`.
    pub x1: SVector<T, N1>,
    /// `x1d'`.
    pub x1_dot: SVector<T, N1>,
    /// `x2d`.
    pub x2: SVector<T, M>,
    /// `x2d'`.
    pub x2_dot: SVector<T, M>,
}

impl<T: Real, const N1: usize, const M: usize> Setpoint<N1, M, T> {
    /// The origin, at rest.
    pub fn zero() -> Self {
        Self {
            x1: SVector::zeros(),
            x1_dot: SVector::zeros(),
            x2: SVector::zeros(),
            x2_dot: SVector::zeros(),
        }
    }
}

/// A reference trajectory of the regular-form state.
///
/// Its [`Reference::Sample`] is what is computed once per stage time (a
/// table lookup, say); [`Reference::setpoint`] reads the setpoint from it.
pub trait Reference<const N1: usize, const M: usize, T: Real = f64> {
    /// The reference's data at one instant.
    type Sample: Copy;
    /// The data at `t` (s).
    fn sample(&self, t: f64) -> Self::Sample;
    /// The setpoint at the instant of `s`.
    fn setpoint(&self, s: &Self::Sample) -> Setpoint<N1, M, T>;
}

impl<F, T: Real, const N1: usize, const M: usize> Reference<N1, M, T> for F
where
    F: Fn(f64) -> Setpoint<N1, M, T>,
{
    type Sample = Setpoint<N1, M, T>;
    #[inline(always)]
    fn sample(&self, t: f64) -> Setpoint<N1, M, T> {
        self(t)
    }
    #[inline(always)]
    fn setpoint(&self, s: &Setpoint<N1, M, T>) -> Setpoint<N1, M, T> {
        *s
    }
}

/// Regulation to the origin: the setpoint is zero at all times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Regulation;

impl<T: Real, const N1: usize, const M: usize> Reference<N1, M, T> for Regulation {
    type Sample = ();
    #[inline(always)]
    fn sample(&self, _t: f64) {}
    #[inline(always)]
    fn setpoint(&self, _s: &()) -> Setpoint<N1, M, T> {
        Setpoint::zero()
    }
}

/// A reference sampled on a uniform time grid: `x1d` and `x2d` at
/// `t0 + k dt`, `k = 0 .. len`, linearly interpolated in between, their
/// derivatives the slope of the interval (constant on each), and held at
/// the last sample after the grid (and at the first before it) with zero
/// derivative. With no samples it is [`Regulation`]: one reference type for
/// a loop that regulates and one that tracks (the Python module's loops).
/// The samples are shared ([`alloc::sync::Arc`]): a clone of the loop (a
/// linearisation clones it many times) costs a count.
#[derive(Clone, Debug, PartialEq)]
pub struct GridReference<const N1: usize, const M: usize> {
    t0: f64,
    dt: f64,
    x1: alloc::sync::Arc<[SVector<f64, N1>]>,
    x2: alloc::sync::Arc<[SVector<f64, M>]>,
}

/// Why samples do not make a [`GridReference`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GridError {
    /// `x1` and `x2` of different lengths, or fewer than two samples.
    #[error("a sampled reference needs at least two samples of x1 and of x2, as many of each ({x1} and {x2} given)")]
    Lengths {
        /// Samples of `x1`.
        x1: usize,
        /// Samples of `x2`.
        x2: usize,
    },
    /// A grid whose start or step is not finite, or whose step is not
    /// positive, or a sample that is not finite.
    #[error("a sampled reference needs a finite start, a step > 0 and finite samples")]
    NotFinite,
}

impl<const N1: usize, const M: usize> GridReference<N1, M> {
    /// Regulation: no samples, the origin at all times.
    pub fn regulation() -> Self {
        Self {
            t0: 0.0,
            dt: 1.0,
            x1: alloc::sync::Arc::from(alloc::vec::Vec::new()),
            x2: alloc::sync::Arc::from(alloc::vec::Vec::new()),
        }
    }

    /// The samples `x1[k]`, `x2[k]` at `t0 + k dt`.
    ///
    /// # Errors
    /// [`GridError`] for fewer than two samples, lengths that differ, or a
    /// value that is not finite (a step that is not positive).
    pub fn new(
        t0: f64,
        dt: f64,
        x1: alloc::vec::Vec<SVector<f64, N1>>,
        x2: alloc::vec::Vec<SVector<f64, M>>,
    ) -> Result<Self, GridError> {
        if x1.len() != x2.len() || x1.len() < 2 {
            return Err(GridError::Lengths {
                x1: x1.len(),
                x2: x2.len(),
            });
        }
        let finite = x1.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && x2.iter().all(|v| v.iter().all(|x| x.is_finite()));
        if !(t0.is_finite() && dt.is_finite() && dt > 0.0 && finite) {
            return Err(GridError::NotFinite);
        }
        Ok(Self {
            t0,
            dt,
            x1: x1.into(),
            x2: x2.into(),
        })
    }

    /// Whether it is [`GridReference::regulation`].
    pub fn is_regulation(&self) -> bool {
        self.x1.is_empty()
    }
}

impl<T: Real, const N1: usize, const M: usize> Reference<N1, M, T> for GridReference<N1, M> {
    type Sample = Setpoint<N1, M, T>;

    fn sample(&self, t: f64) -> Setpoint<N1, M, T> {
        let n = self.x1.len();
        if n == 0 {
            return Setpoint::zero();
        }
        let lift1 = |v: SVector<f64, N1>| v.map(T::from_f64);
        let lift2 = |v: SVector<f64, M>| v.map(T::from_f64);
        let u = (t - self.t0) / self.dt;
        if !(u > 0.0) || u >= (n - 1) as f64 {
            // Before the grid (or NaN), the first sample; after it, the last: held.
            let k = if u > 0.0 { n - 1 } else { 0 };
            return Setpoint {
                x1: lift1(self.x1[k]),
                x1_dot: SVector::zeros(),
                x2: lift2(self.x2[k]),
                x2_dot: SVector::zeros(),
            };
        }
        let k = (u as usize).min(n - 2);
        let f = u - k as f64;
        let (a1, b1, a2, b2) = (self.x1[k], self.x1[k + 1], self.x2[k], self.x2[k + 1]);
        Setpoint {
            x1: lift1(a1 + (b1 - a1) * f),
            x1_dot: lift1((b1 - a1) / self.dt),
            x2: lift2(a2 + (b2 - a2) * f),
            x2_dot: lift2((b2 - a2) / self.dt),
        }
    }

    #[inline(always)]
    fn setpoint(&self, s: &Setpoint<N1, M, T>) -> Setpoint<N1, M, T> {
        *s
    }
}

/// A sliding manifold for a regular-form design model with `N1` unmatched
/// and `M` matched states, in the scalar `T` (`f64` by default).
///
/// What depends on time alone (the preview, the input gain, the update) is
/// in `T::Elem`, the scalar of one lane: the lanes of a campaign fly one
/// autopilot, whose design model and on-line redesign are the same in every
/// lane, so they are computed once. What reads the state (`sigma`, the
/// drift, the compensator's rate) is in `T`.
pub trait SlidingManifold<const N1: usize, const M: usize, T: Real = f64> {
    /// Compensator states `z` (`SVector<T, 0>` for a static manifold).
    type State: StateVector<Scalar = T>;
    /// Time-dependent data at one instant (its reference, for example).
    type Sample: Copy;
    /// The time-only part of the update at a control instant (`()` for a
    /// manifold without on-line redesign).
    type Preview: Copy;

    /// The time-dependent data at `t` (s).
    fn sample(&self, t: f64) -> Self::Sample;

    /// The time-only part of the update at the control instant `t`, with the
    /// design model `model` at `t`: it must not depend on the state (an
    /// on-line redesign, say).
    fn preview(&self, t: f64, model: &RegularModel<N1, M, T::Elem>) -> Self::Preview;

    /// The sliding variable `sigma`.
    fn sigma(
        &self,
        s: &Self::Sample,
        x1: &SVector<T, N1>,
        x2: &SVector<T, M>,
        z: &Self::State,
    ) -> SVector<T, M>;

    /// `sigma'` at `u = 0` under `model` (no disturbance; one model for
    /// every lane: [`RegularModel::x1_dot_of`] reads it in `T`).
    fn drift(
        &self,
        s: &Self::Sample,
        x1: &SVector<T, N1>,
        x2: &SVector<T, M>,
        z: &Self::State,
        model: &RegularModel<N1, M, T::Elem>,
    ) -> SVector<T, M>;

    /// `d sigma' / d u` at time `t` under `model` (`B2` unless overridden).
    /// It depends on time alone, so the controller inverts it in its preview.
    fn input_gain(&self, _t: f64, model: &RegularModel<N1, M, T::Elem>) -> SMatrix<T::Elem, M, M> {
        model.b2
    }

    /// The factor `k >= 0` of each channel in `sigma' = k (drift + G u)`:
    /// 1 (the default) for a manifold whose `drift` and `input_gain` are
    /// `sigma'`'s own.
    ///
    /// A manifold whose input gain depends on the state, `sigma' =
    /// k(x) (d(x) + G u)` with `k(x) >= 0` vanishing somewhere (the
    /// nonsingular terminal manifold, where `k` is a power of `|x2|`),
    /// reports `d` as its drift, the time-only `G` as its gain and `k` here.
    /// The controller's `u = G^-1 (r(sigma) - d)` then gives
    /// `sigma' = k r(sigma)`: the reaching law slowed, never reversed, so
    /// `sigma sigma' <= 0` still holds (paper eq. 10 wherever `k > 0`). The
    /// controller does not read it;
    /// [`check_manifold`](crate::testing::check_manifold) holds `k (drift +
    /// G u)` to the finite difference of `sigma`.
    fn rate_scale(
        &self,
        _s: &Self::Sample,
        _x1: &SVector<T, N1>,
        _x2: &SVector<T, M>,
        _z: &Self::State,
    ) -> SVector<T, M> {
        SVector::from_element(T::one())
    }

    /// Derivative of the compensator states (none unless overridden).
    fn state_derivative(
        &self,
        _s: &Self::Sample,
        _x1: &SVector<T, N1>,
        _x2: &SVector<T, M>,
        _z: &Self::State,
    ) -> Self::State {
        Self::State::zeros()
    }

    /// Called once per control step at time `t` before the control is
    /// computed, with the design model at `t` and the preview made for `t`
    /// (for on-line redesign: take the new design, or hold). Nothing by
    /// default.
    fn update(&mut self, _t: f64, _model: &RegularModel<N1, M, T::Elem>, _preview: &Self::Preview) {}
}
