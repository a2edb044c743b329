//! Actuators and sensors: stateful blocks between the controller and the
//! plant, integrated with the plant by the closed loop.
//!
//! ```text
//!     command u_c --> [Actuator] --> u (applied) --> [Plant] --> x --> [Sensor] --> y (measured)
//! ```
//!
//! An [`Actuator`] turns the controller's command into the input the plant
//! receives (a servo with rate and position limits, say); a [`Sensor`] turns
//! the plant state into what the controller reads (a rate gyro on one
//! channel, say). Both may have states of their own, which sit in the
//! closed-loop state beside the plant's. [`PassThrough`] is the default of
//! both: no states, output equal to input.

use core::marker::PhantomData;
use nalgebra::SVector;

use crate::state::StateVector;

/// An actuator: `xa' = g(xa, u_c)`, applied input `u = h(xa, u_c)`.
pub trait Actuator {
    /// Its states (`SVector<f64, 0>` for none).
    type State: StateVector;
    /// The command it receives.
    type Command: StateVector;
    /// The input it applies to the plant.
    type Output: StateVector;
    /// The applied input for state `x` and command `command`.
    fn output(&self, x: &Self::State, command: &Self::Command) -> Self::Output;
    /// The rate of its states.
    fn derivative(&self, x: &Self::State, command: &Self::Command) -> Self::State;
    /// Whether its states are idle: held at zero and read by nothing (an
    /// `Option` block that is `None`; `false` for any other block).
    /// [`FeedbackLoop::idle_states`](crate::feedback::FeedbackLoop::idle_states)
    /// reads it.
    fn is_idle(&self) -> bool {
        false
    }
}

/// A sensor: `xs' = g(xs, x)`, measurement `y = h(xs, x)` of the plant
/// state `x`.
pub trait Sensor {
    /// Its states (`SVector<f64, 0>` for none).
    type State: StateVector;
    /// What it measures (the plant state).
    type Input: StateVector;
    /// What it reports.
    type Output: StateVector;
    /// The measurement for sensor state `x` and measured input `input`.
    fn output(&self, x: &Self::State, input: &Self::Input) -> Self::Output;
    /// The rate of its states.
    fn derivative(&self, x: &Self::State, input: &Self::Input) -> Self::State;
    /// Whether its states are idle (see [`Actuator::is_idle`]).
    fn is_idle(&self) -> bool {
        false
    }
}

impl<T: Actuator + ?Sized> Actuator for &T {
    type State = T::State;
    type Command = T::Command;
    type Output = T::Output;
    #[inline(always)]
    fn output(&self, x: &Self::State, c: &Self::Command) -> Self::Output {
        (**self).output(x, c)
    }
    #[inline(always)]
    fn derivative(&self, x: &Self::State, c: &Self::Command) -> Self::State {
        (**self).derivative(x, c)
    }
    fn is_idle(&self) -> bool {
        (**self).is_idle()
    }
}

impl<T: Sensor + ?Sized> Sensor for &T {
    type State = T::State;
    type Input = T::Input;
    type Output = T::Output;
    #[inline(always)]
    fn output(&self, x: &Self::State, i: &Self::Input) -> Self::Output {
        (**self).output(x, i)
    }
    #[inline(always)]
    fn derivative(&self, x: &Self::State, i: &Self::Input) -> Self::State {
        (**self).derivative(x, i)
    }
    fn is_idle(&self) -> bool {
        (**self).is_idle()
    }
}

/// The ideal block: no states, output equal to input, for signals of type
/// `V`. The default actuator and sensor of a
/// [`FeedbackLoop`](crate::feedback::FeedbackLoop).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassThrough<V>(PhantomData<V>);

impl<V> PassThrough<V> {
    /// The pass-through block.
    pub fn new() -> Self {
        Self(PhantomData)
    }
}

impl<V> Default for PassThrough<V> {
    fn default() -> Self {
        Self::new()
    }
}

/// The (empty) state of a [`PassThrough`] of signals `V`, in their scalar.
pub type NoState<V> = SVector<<V as StateVector>::Scalar, 0>;

impl<V: StateVector> Actuator for PassThrough<V> {
    type State = NoState<V>;
    type Command = V;
    type Output = V;
    #[inline(always)]
    fn output(&self, _x: &NoState<V>, command: &V) -> V {
        *command
    }
    #[inline(always)]
    fn derivative(&self, x: &NoState<V>, _command: &V) -> NoState<V> {
        *x
    }
}

impl<V: StateVector> Sensor for PassThrough<V> {
    type State = NoState<V>;
    type Input = V;
    type Output = V;
    #[inline(always)]
    fn output(&self, _x: &NoState<V>, input: &V) -> V {
        *input
    }
    #[inline(always)]
    fn derivative(&self, x: &NoState<V>, _input: &V) -> NoState<V> {
        *x
    }
}

/// A block chosen at run time: `Some(block)` is the block, `None` the
/// ideal pass-through, whose states (the block's, held in the loop state
/// all the same) stay at zero and are read by nothing. One loop type then
/// serves both, where `FeedbackLoop<_, A, _, _>` and
/// `FeedbackLoop<_, PassThrough<_>, _, _>` are two loops, each compiled
/// again (a front end that takes blocks as options compiles each
/// combination).
///
/// It is not free in a flight: the idle states are integrated with the
/// others and every call branches. Measured (callgrind, the Python
/// module's loops on a first-order plant, docs/performance.md): a CSM
/// 341 -> 509 instructions a step with a servo and a gyro left out as
/// `None`, 579 -> 620 with both given; a DSM 1297 -> 1458 and 1548 ->
/// 1587. So fly a loop whose step matters as its own type, and take the
/// `Option` blocks where code size matters more than a step: a
/// linearisation (once a call; the Python module's), a design tool, a test
/// of every choice.
///
/// The flight of `None` is bit for bit that of the [`PassThrough`] loop:
/// the command (or measured state) passes unchanged and the idle states'
/// derivative is exactly zero. The loop names its idle states
/// ([`FeedbackLoop::idle_states`](crate::feedback::FeedbackLoop::idle_states));
/// drop them from what it reports
/// ([`Recorder::retain_channels`](crate::sim::Recorder::retain_channels),
/// [`FrozenLoop::without_states`](crate::frozen::FrozenLoop::without_states)).
impl<A> Actuator for Option<A>
where
    A: Actuator<Output = <A as Actuator>::Command>,
{
    type State = A::State;
    type Command = A::Command;
    type Output = A::Output;
    #[inline(always)]
    fn output(&self, x: &A::State, command: &A::Command) -> A::Output {
        match self {
            Some(a) => a.output(x, command),
            None => *command,
        }
    }
    #[inline(always)]
    fn derivative(&self, x: &A::State, command: &A::Command) -> A::State {
        match self {
            Some(a) => a.derivative(x, command),
            None => StateVector::zeros(),
        }
    }
    fn is_idle(&self) -> bool {
        self.is_none()
    }
}

/// A sensor chosen at run time (see the [`Actuator`] of `Option`): `None`
/// measures the plant state itself.
impl<S> Sensor for Option<S>
where
    S: Sensor<Output = <S as Sensor>::Input>,
{
    type State = S::State;
    type Input = S::Input;
    type Output = S::Output;
    #[inline(always)]
    fn output(&self, x: &S::State, input: &S::Input) -> S::Output {
        match self {
            Some(s) => s.output(x, input),
            None => *input,
        }
    }
    #[inline(always)]
    fn derivative(&self, x: &S::State, input: &S::Input) -> S::State {
        match self {
            Some(s) => s.derivative(x, input),
            None => StateVector::zeros(),
        }
    }
    fn is_idle(&self) -> bool {
        self.is_none()
    }
}
