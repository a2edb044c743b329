//! Controllers: the contract the closed loop drives, and the sliding-mode
//! controller that composes a design model, a manifold and reaching laws.
//!
//! # The sliding-mode control (paper eq. 11, 13)
//! With `sigma' = drift + G u` under the design model (see
//! [`crate::manifold`]) and the reaching law `sigma_i' = r_i(sigma_i)` on
//! every channel (see [`crate::reaching`]), the control is
//!
//! ```text
//!     u = G^{-1} ( r(sigma) - drift ) = u_eq + u_disc
//! ```
//!
//! `u_eq = -G^{-1} drift` is the equivalent control of the paper's eq. 11 and
//! 13, `u_disc = G^{-1} r(sigma)` its discontinuous (or boundary-layer)
//! part. Without the equivalent control (the paper's eq. 25), `u = u_disc`.
//! A singular `G` is a typed error, [`ControlError::SingularInputGain`],
//! which the closed loop turns into holding its last command.
//!
//! # What the controller reads
//! The controller designs on its own [`RegularForm`] model, which need not
//! be the truth plant: [`Coordinates`] say how its regular-form state
//! `(x1, x2)` is read from the loop's measurement `y` (the sensor's output)
//! and the applied input (the actuator's output): [`Split`] reads
//! `y = [x1; x2]`, [`Augmented`] reads `x1 = y` and `x2` = the applied input
//! (the servo-augmented form of [`crate::plant::ServoAugmented`]).
//!
//! # The scalar
//! The controller is generic over the scalar `T` of its signals (`f64` by
//! default, `f32` on a flight computer, [`Lanes`](crate::scalar::Lanes) for
//! the runs of a campaign). Its design model, the inverse of `G` and the
//! manifold's on-line redesign depend on time alone and are computed in
//! `T::Elem`, once for all lanes (see [`SlidingManifold`]); `sigma`, the
//! drift and `u` are computed lane by lane. A singular `G` is a function
//! of time alone too, so all lanes hold together.

use alloc::string::String;
use alloc::vec::Vec;
use nalgebra::{Const, DimNameAdd, SMatrix, SVector};

use crate::scalar::{Element, Real};

use crate::manifold::SlidingManifold;
use crate::plant::{mat_vec, RegularForm, RegularModel};
use crate::reaching::ReachingLaw;
use crate::state::{take, StateVector};

/// Why a controller gave no command at one step; the closed loop holds its
/// last command and counts the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ControlError {
    /// The input gain `G = d sigma' / d u` is singular (or its inverse is
    /// not finite).
    #[error("the input gain G = d sigma'/du is singular")]
    SingularInputGain,
}

/// A controller in a closed loop: reads the measurement `y`, the applied
/// input and its own states `z` once per control step, and gives the command.
pub trait Controller {
    /// The measurement it reads (the sensor's output).
    type Measurement: StateVector;
    /// The applied input it reads (the actuator's output, as measured).
    type Applied: StateVector;
    /// The command it gives (the actuator's command).
    type Command: StateVector;
    /// Its own states `z` (compensators; `SVector<f64, 0>` for none).
    type State: StateVector;
    /// Time-dependent data at one instant that its state derivative needs
    /// (a reference, say).
    type Sample: Copy;
    /// The time-only part of the control at one control instant (its design
    /// model, an on-line redesign).
    type Preview: Copy;

    /// The time-dependent data at `t` (s), taken once per stage time (and
    /// handed to [`Controller::control`] at the control instants).
    fn sample(&self, t: f64) -> Self::Sample;

    /// The time-only part of the control at the control instant `t` (it
    /// must not depend on the state, so that a driver may compute it ahead
    /// of the state; [`simulate`](crate::sim::simulate) computes it at the
    /// instant, just before the control).
    fn preview(&self, t: f64) -> Self::Preview;

    /// The command at the start of a control step (see [`ControlInput`]).
    /// May update memory (on-line designs, reaching-law states).
    ///
    /// # Errors
    /// [`ControlError`] when no command can be formed; the loop holds.
    fn control(&mut self, input: &ControlInput<'_, Self>) -> Result<Self::Command, ControlError>;

    /// The rate of its states.
    fn derivative(
        &self,
        s: &Self::Sample,
        y: &Self::Measurement,
        applied: &Self::Applied,
        z: &Self::State,
    ) -> Self::State;
}

/// What a controller reads at one control instant.
#[derive(Debug)]
pub struct ControlInput<'a, C: Controller + ?Sized> {
    /// Time, s.
    pub t: f64,
    /// The control period, s.
    pub h: f64,
    /// The controller's sample at `t`.
    pub sample: &'a C::Sample,
    /// Its preview for `t`.
    pub preview: &'a C::Preview,
    /// The measurement `y`.
    pub y: &'a C::Measurement,
    /// The applied input (the actuator's output).
    pub applied: &'a C::Applied,
    /// Its own states `z`.
    pub z: &'a C::State,
}

/// How a controller reads its design model's regular-form state from the
/// measurement `y` and the applied input, in the scalar `T`.
pub trait Coordinates<const N1: usize, const M: usize, T: Real = f64> {
    /// The measurement read.
    type Measurement: StateVector<Scalar = T>;
    /// The applied input read.
    type Applied: StateVector<Scalar = T>;
    /// `(x1, x2)`.
    fn regular(&self, y: &Self::Measurement, applied: &Self::Applied) -> (SVector<T, N1>, SVector<T, M>);
}

/// `y = [x1; x2]` (the applied input is not read).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Split;

impl<T: Real, const N1: usize, const M: usize, const N: usize> Coordinates<N1, M, T> for Split
where
    Const<N1>: DimNameAdd<Const<M>, Output = Const<N>>,
{
    type Measurement = SVector<T, N>;
    type Applied = SVector<T, M>;
    #[inline(always)]
    fn regular(&self, y: &SVector<T, N>, _applied: &SVector<T, M>) -> (SVector<T, N1>, SVector<T, M>) {
        let s = StateVector::as_slice(y);
        (take(s, 0), take(s, N1))
    }
}

/// `x1 = y` and `x2` = the applied input: the servo-augmented regular form,
/// whose matched states are the actuator positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Augmented;

impl<T: Real, const N1: usize, const M: usize> Coordinates<N1, M, T> for Augmented {
    type Measurement = SVector<T, N1>;
    type Applied = SVector<T, M>;
    #[inline(always)]
    fn regular(&self, y: &SVector<T, N1>, applied: &SVector<T, M>) -> (SVector<T, N1>, SVector<T, M>) {
        (*y, *applied)
    }
}

/// The parts of one control evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlParts<const M: usize, T = f64> {
    /// The sliding variable.
    pub sigma: SVector<T, M>,
    /// Equivalent control.
    pub u_eq: SVector<T, M>,
    /// Reaching (discontinuous) part.
    pub u_disc: SVector<T, M>,
}

impl<T: Real, const M: usize> ControlParts<M, T> {
    /// The total control `u_eq + u_disc`.
    #[inline(always)]
    pub fn u(&self) -> SVector<T, M> {
        self.u_eq + self.u_disc
    }

    /// The channel names of the parts for
    /// [`record_with`](crate::sim::record_with): `sigma0 .. sigma{M-1}`,
    /// `u_eq0 ..`, `u_disc0 ..` (for a scalar of several lanes, one a lane:
    /// `sigma0@0`, `sigma0@1`, ...), in the order [`ControlParts::append`]
    /// writes them.
    pub fn channels() -> Vec<String> {
        let lanes = T::LANES;
        let mut names = Vec::with_capacity(3 * M * lanes);
        for prefix in ["sigma", "u_eq", "u_disc"] {
            for i in 0..M {
                for l in 0..lanes {
                    names.push(crate::sim::lane_channel(prefix, i, l, lanes));
                }
            }
        }
        names
    }

    /// Appends the parts to `row` as `f64`, in [`ControlParts::channels`]'
    /// order; NaN for each when there are none (before the first control).
    pub fn append(parts: Option<&Self>, row: &mut Vec<f64>) {
        match parts {
            Some(p) => {
                for v in [&p.sigma, &p.u_eq, &p.u_disc] {
                    for x in v.iter() {
                        row.extend((0..T::LANES).map(|l| x.lane(l)));
                    }
                }
            }
            None => row.extend(core::iter::repeat_n(f64::NAN, 3 * M * T::LANES)),
        }
    }
}

/// A controller (or a loop around one) that reports the parts of its last
/// control: what [`record_with`](crate::sim::record_with) records beside the
/// state with [`ControlParts::channels`] and [`ControlParts::append`].
pub trait ReportsParts<const M: usize, T: Real = f64> {
    /// The parts of the last control computed (`None` before the first).
    fn last_parts(&self) -> Option<ControlParts<M, T>>;
}

impl<D, K, S, R, const N1: usize, const M: usize, T: Real> ReportsParts<M, T>
    for SmcController<D, K, S, R, N1, M, T>
{
    #[inline]
    fn last_parts(&self) -> Option<ControlParts<M, T>> {
        self.last
    }
}

/// The preview of a [`SmcController`] at one control instant, in the
/// element scalar `E` (shared by the lanes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcPreview<const N1: usize, const M: usize, P, E = f64> {
    /// The design model at the instant.
    pub model: RegularModel<N1, M, E>,
    /// The inverse of the input gain `G` (`None` when singular).
    pub gain_inverse: Option<SMatrix<E, M, M>>,
    /// The manifold's preview (its on-line redesign).
    pub manifold: P,
}

/// A sliding-mode controller: a design model, a manifold, and one reaching
/// law per channel, each with its own state (see the module docs), in the
/// scalar `T` (`f64` by default).
///
/// # Its type parameters
/// `D` the design model, `K` how its state is read from the loop, `S` the
/// manifold, `R` the reaching law, `T` the scalar; `N1` and `M` are the
/// design model's sizes (`x1` and the inputs). `D` fixes them already
/// (`D: RegularForm<N1, M>`), but they stay parameters: they size the
/// controller's own arrays (`[R; M]`, the parts it reports), and stable Rust
/// cannot use a trait's associated constant as a const-generic argument
/// (that needs the unstable `generic_const_exprs`). They are inferred where
/// a controller is built, so code names them only to name the type; name it
/// once with an alias:
///
/// ```
/// use vsc_core::controller::{SmcController, Split};
/// use vsc_core::plant::RegularPlant;
/// // A CSM on a plant with x1 of size 1 and one input.
/// type Autopilot<P, S, R> = SmcController<RegularPlant<P, 1, 1>, Split, S, R, 1, 1>;
/// ```
#[derive(Clone, Debug)]
pub struct SmcController<D, K, S, R, const N1: usize, const M: usize, T = f64> {
    /// The design model the control is computed on (in `T::Elem`).
    pub model: D,
    /// How the design model's state is read from the loop.
    pub coordinates: K,
    /// The sliding manifold.
    pub manifold: S,
    laws: [R; M],
    equivalent: Equivalent,
    last: Option<ControlParts<M, T>>,
}

/// Whether a controller adds the equivalent control `u_eq = -G^{-1} drift`
/// to its switching part.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Equivalent {
    /// `u = u_eq + u_disc` (the paper's eq. 11 and 13).
    #[default]
    Used,
    /// `u = u_disc`, the pure switching law (the paper's eq. 25).
    Omitted,
}

impl<D, K, S, R, const N1: usize, const M: usize, T: Real> SmcController<D, K, S, R, N1, M, T> {
    /// The reaching law of each channel (with its state).
    pub fn laws(&self) -> &[R; M] {
        &self.laws
    }

    /// Whether the equivalent control is used.
    pub fn equivalent(&self) -> Equivalent {
        self.equivalent
    }

    /// The parts of the last control computed (`None` before the first, or
    /// after [`SmcController::with_laws`]).
    pub fn last(&self) -> Option<ControlParts<M, T>> {
        self.last
    }
}

impl<D, K, S, R: ReachingLaw<T>, const N1: usize, const M: usize, T: Real> crate::frozen::InLayer
    for SmcController<D, K, S, R, N1, M, T>
{
    /// The first channel whose last sliding variable (lane 0) lies outside
    /// its law's boundary layer ([`ReachingLaw::layer_width`]), with that
    /// `sigma` and the layer's `eps`.
    fn outside_layer(&self) -> Option<(usize, f64, f64)> {
        let last = self.last?;
        self.laws.iter().enumerate().find_map(|(i, law)| {
            let eps = law.layer_width()?;
            let sigma = last.sigma[i].lane(0);
            (!(sigma.abs() < eps)).then_some((i, sigma, eps))
        })
    }
}

impl<D, S, R, T, const N1: usize, const M: usize> SmcController<D, Split, S, R, N1, M, T>
where
    T: Real,
    D: RegularForm<N1, M, T::Elem>,
    S: SlidingManifold<N1, M, T>,
    R: ReachingLaw<T> + Clone,
{
    /// A controller with design model `model`, manifold `manifold` and a copy
    /// of `law` on every channel; equivalent control on; the measurement
    /// read as `[x1; x2]` (change it with [`SmcController::with_coordinates`]).
    pub fn new(model: D, manifold: S, law: R) -> Self {
        Self {
            model,
            coordinates: Split,
            manifold,
            laws: core::array::from_fn(|_| law.clone()),
            equivalent: Equivalent::Used,
            last: None,
        }
    }
}

impl<D, K, S, R, T, const N1: usize, const M: usize> SmcController<D, K, S, R, N1, M, T>
where
    T: Real,
    D: RegularForm<N1, M, T::Elem>,
    S: SlidingManifold<N1, M, T>,
    R: ReachingLaw<T>,
{
    /// The same controller reading its state through `coordinates`.
    pub fn with_coordinates<K2: Coordinates<N1, M, T>>(
        self,
        coordinates: K2,
    ) -> SmcController<D, K2, S, R, N1, M, T> {
        SmcController {
            model: self.model,
            coordinates,
            manifold: self.manifold,
            laws: self.laws,
            equivalent: self.equivalent,
            last: self.last,
        }
    }

    /// The same controller with the reaching laws `f` makes of its own, in
    /// the scalar `U` (the lanes of a campaign, say): the design model,
    /// coordinates and manifold (with its design in force) are kept; the
    /// parts of the last control are dropped.
    pub fn with_laws<R2, U>(self, f: impl FnMut(R) -> R2) -> SmcController<D, K, S, R2, N1, M, U>
    where
        U: Real<Elem = T::Elem>,
        S: SlidingManifold<N1, M, U>,
        R2: ReachingLaw<U>,
    {
        SmcController {
            model: self.model,
            coordinates: self.coordinates,
            manifold: self.manifold,
            laws: self.laws.map(f),
            equivalent: self.equivalent,
            last: None,
        }
    }

    /// The same controller with the manifold `f` makes of its own (the same
    /// manifold in another representation, say): the design model,
    /// coordinates, reaching laws and the parts of the last control are
    /// kept.
    pub fn map_manifold<S2: SlidingManifold<N1, M, T>>(
        self,
        f: impl FnOnce(S) -> S2,
    ) -> SmcController<D, K, S2, R, N1, M, T> {
        SmcController {
            model: self.model,
            coordinates: self.coordinates,
            manifold: f(self.manifold),
            laws: self.laws,
            equivalent: self.equivalent,
            last: self.last,
        }
    }

    /// The same controller without the equivalent control (`u = u_disc`).
    pub fn without_equivalent(mut self) -> Self {
        self.equivalent = Equivalent::Omitted;
        self
    }

    /// The preview at the control instant `t`: the design model at `t`, the
    /// inverse of the input gain, and the manifold's preview on it.
    #[inline(always)]
    pub fn preview_at(&self, t: f64) -> SmcPreview<N1, M, S::Preview, T::Elem> {
        let model = self.model.model(t);
        SmcPreview {
            gain_inverse: invert(&self.manifold.input_gain(t, &model)),
            manifold: self.manifold.preview(t, &model),
            model,
        }
    }

    /// One control evaluation at time `t` (manifold sample `s`, preview `p`)
    /// for the regular-form state `(x1, x2)` and compensator states `z`; `h`
    /// is the control period (s). Runs the manifold's on-line update first,
    /// then advances every reaching law's state by `h`.
    #[allow(clippy::too_many_arguments)] // each is one signal of the step
    ///
    /// # Errors
    /// [`ControlError::SingularInputGain`] when `G` cannot be inverted (the
    /// reaching laws are advanced all the same).
    #[inline(always)]
    pub fn evaluate(
        &mut self,
        t: f64,
        s: &S::Sample,
        p: &SmcPreview<N1, M, S::Preview, T::Elem>,
        x1: &SVector<T, N1>,
        x2: &SVector<T, M>,
        z: &S::State,
        h: f64,
    ) -> Result<ControlParts<M, T>, ControlError> {
        self.manifold.update(t, &p.model, &p.manifold);
        let sigma = self.manifold.sigma(s, x1, x2, z);
        let mut r = SVector::<T, M>::zeros();
        for (i, law) in self.laws.iter_mut().enumerate() {
            r[i] = law.rate(sigma[i]);
            law.update(sigma[i], h);
        }
        let ginv = p
            .gain_inverse
            .ok_or(ControlError::SingularInputGain)?
            .map(T::splat);
        let u_eq = if self.equivalent == Equivalent::Used {
            -mat_vec(&ginv, &self.manifold.drift(s, x1, x2, z, &p.model))
        } else {
            SVector::zeros()
        };
        Ok(ControlParts {
            sigma,
            u_eq,
            u_disc: mat_vec(&ginv, &r),
        })
    }
}

/// `G^{-1}`, or `None` when `G` is singular or its inverse is not finite.
#[inline(always)]
fn invert<E: Element, const M: usize>(g: &SMatrix<E, M, M>) -> Option<SMatrix<E, M, M>> {
    let inv = g.try_inverse()?;
    inv.iter().all(|v| Real::is_finite(*v)).then_some(inv)
}

impl<D, K, S, R, T, const N1: usize, const M: usize> Controller for SmcController<D, K, S, R, N1, M, T>
where
    T: Real,
    D: RegularForm<N1, M, T::Elem>,
    K: Coordinates<N1, M, T>,
    S: SlidingManifold<N1, M, T>,
    R: ReachingLaw<T>,
{
    type Measurement = K::Measurement;
    type Applied = K::Applied;
    type Command = SVector<T, M>;
    type State = S::State;
    type Sample = S::Sample;
    type Preview = SmcPreview<N1, M, S::Preview, T::Elem>;

    #[inline(always)]
    fn sample(&self, t: f64) -> S::Sample {
        self.manifold.sample(t)
    }

    #[inline(always)]
    fn preview(&self, t: f64) -> Self::Preview {
        self.preview_at(t)
    }

    #[inline(always)]
    fn control(&mut self, i: &ControlInput<'_, Self>) -> Result<SVector<T, M>, ControlError> {
        let (x1, x2) = self.coordinates.regular(i.y, i.applied);
        let parts = self.evaluate(i.t, i.sample, i.preview, &x1, &x2, i.z, i.h)?;
        self.last = Some(parts);
        Ok(parts.u())
    }

    #[inline(always)]
    fn derivative(
        &self,
        s: &Self::Sample,
        y: &K::Measurement,
        applied: &K::Applied,
        z: &S::State,
    ) -> S::State {
        let (x1, x2) = self.coordinates.regular(y, applied);
        self.manifold.state_derivative(s, &x1, &x2, z)
    }
}
