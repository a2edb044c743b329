//! An on-board computer in the loop: a controller that computes in its own
//! element scalar (`f32`, as a flight computer does) inside an `f64` loop.
//!
//! ```text
//!   y (f64) --[round to E]--> [controller in E] --[widen to f64]--> u_c (f64)
//! ```
//!
//! [`OnBoard`] wraps a [`Controller`] whose measurement, applied input,
//! command and states are `SVector`s of an [`Element`] `E` and shows the
//! loop the same signals in `f64`. The conversion is the sensor's and the
//! actuator's interface of the on-board computer: the measurement and the
//! applied input are rounded to `E` once per read (`f64` to `f32`: a
//! relative error of at most `2^-24`), the command is widened exactly.
//!
//! The controller's own states (a compensator's `z`) are part of the loop
//! state, which the loop's integrator advances in `f64`: every read of them
//! is rounded to `E` and every rate of them is computed in `E`, but the
//! integrator's sums of the stages are `f64`. That is the model of an
//! on-board computer whose compensator is a continuous filter; a discrete
//! filter stored in `E` would round its states once per step as well (an
//! error of the same order, `2^-24` relative a step, which the filter's
//! decay keeps bounded).

use nalgebra::SVector;

use crate::controller::{ControlError, ControlInput, Controller};
use crate::scalar::{Element, Real};

/// The controller `inner`, computing in the element scalar `E`, as a
/// controller of an `f64` loop (see the module docs).
#[derive(Clone, Debug)]
pub struct OnBoard<C> {
    /// The controller on the on-board computer.
    pub inner: C,
}

impl<C> OnBoard<C> {
    /// `inner` behind the conversions to and from its scalar.
    pub fn new(inner: C) -> Self {
        Self { inner }
    }
}

/// `v` rounded into `E`.
#[inline(always)]
fn narrow<E: Element, const N: usize>(v: &SVector<f64, N>) -> SVector<E, N> {
    v.map(<E as Real>::from_f64)
}

/// `v` widened to `f64` (exact).
#[inline(always)]
fn widen<E: Element, const N: usize>(v: &SVector<E, N>) -> SVector<f64, N> {
    v.map(|x| x.to_f64())
}

impl<C, E, const NY: usize, const NA: usize, const NU: usize, const NZ: usize> Controller for OnBoard<C>
where
    E: Element,
    C: Controller<
        Measurement = SVector<E, NY>,
        Applied = SVector<E, NA>,
        Command = SVector<E, NU>,
        State = SVector<E, NZ>,
    >,
{
    type Measurement = SVector<f64, NY>;
    type Applied = SVector<f64, NA>;
    type Command = SVector<f64, NU>;
    type State = SVector<f64, NZ>;
    type Sample = C::Sample;
    type Preview = C::Preview;

    #[inline(always)]
    fn sample(&self, t: f64) -> C::Sample {
        self.inner.sample(t)
    }

    #[inline(always)]
    fn preview(&self, t: f64) -> C::Preview {
        self.inner.preview(t)
    }

    #[inline(always)]
    fn control(&mut self, input: &ControlInput<'_, Self>) -> Result<SVector<f64, NU>, ControlError> {
        let (y, applied, z) = (narrow(input.y), narrow(input.applied), narrow(input.z));
        let on_board = ControlInput {
            t: input.t,
            h: input.h,
            sample: input.sample,
            preview: input.preview,
            y: &y,
            applied: &applied,
            z: &z,
        };
        self.inner.control(&on_board).map(|u| widen(&u))
    }

    #[inline(always)]
    fn derivative(
        &self,
        s: &C::Sample,
        y: &SVector<f64, NY>,
        applied: &SVector<f64, NA>,
        z: &SVector<f64, NZ>,
    ) -> SVector<f64, NZ> {
        widen(&self.inner.derivative(s, &narrow(y), &narrow(applied), &narrow(z)))
    }
}
