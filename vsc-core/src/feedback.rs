//! The closed loop of a truth plant, an actuator, a sensor and a controller.
//!
//! ```text
//!        +----------------------------------------------------------+
//!        |                                                          |
//!        v          u_c               u                x            |  y
//!   [Controller] -------> [Actuator] ----> [Plant] -------> [Sensor] -+
//!    z' = ...              xa' = ...        x' = f(t, x, u)   xs' = ...
//! ```
//!
//! The controller reads the sensor's measurement `y` and the actuator's
//! applied input (both as signals of the loop), designs on its own model,
//! and commands the actuator once per step (zero-order hold). The truth
//! plant, possibly dispersed from the controller's model, is what is
//! integrated.
//!
//! The closed-loop state is the stack `[x; xa; xs; z]`. Its size is computed
//! at the type level from the blocks' state types (nalgebra's typenum-backed
//! [`DimNameAdd`]), so [`FeedbackLoop`]'s state is a plain `SVector<f64, N>`
//! with `N` inferred: a block whose signals or sizes do not fit does not
//! compile, and no index into the stacked state can be out of range.
//!
//! When the controller cannot form a command
//! ([`ControlError`](crate::controller::ControlError)), the loop holds its
//! last command (zero before the first one) and counts the step
//! ([`FeedbackLoop::held_commands`]).

use nalgebra::{Const, DimNameAdd, SVector};

use crate::blocks::{Actuator, PassThrough, Sensor};
use crate::controller::{ControlInput, Controller};
use crate::plant::Plant;
use crate::sim::ClosedLoop;
use crate::state::{put, take, StateVector};

/// A truth plant, actuator, sensor and controller in one loop.
#[derive(Clone, Debug)]
pub struct FeedbackLoop<P, A: Actuator, S, C> {
    /// The truth plant.
    pub plant: P,
    /// The actuator.
    pub actuator: A,
    /// The sensor.
    pub sensor: S,
    /// The controller.
    pub controller: C,
    command: A::Command,
    held_commands: u64,
}

impl<P: Plant, C> FeedbackLoop<P, PassThrough<P::Input>, PassThrough<P::State>, C> {
    /// `plant` under `controller`, with an ideal actuator and sensor (the
    /// controller reads the plant state and commands its input directly).
    pub fn new(plant: P, controller: C) -> Self {
        Self {
            plant,
            actuator: PassThrough::new(),
            sensor: PassThrough::new(),
            controller,
            command: StateVector::zeros(),
            held_commands: 0,
        }
    }
}

impl<P, A: Actuator, S, C> FeedbackLoop<P, A, S, C> {
    /// The same loop with `actuator` (the held command starts at zero).
    pub fn with_actuator<A2: Actuator>(self, actuator: A2) -> FeedbackLoop<P, A2, S, C> {
        FeedbackLoop {
            plant: self.plant,
            actuator,
            sensor: self.sensor,
            controller: self.controller,
            command: StateVector::zeros(),
            held_commands: self.held_commands,
        }
    }

    /// The same loop with `sensor`.
    pub fn with_sensor<S2>(self, sensor: S2) -> FeedbackLoop<P, A, S2, C> {
        FeedbackLoop {
            plant: self.plant,
            actuator: self.actuator,
            sensor,
            controller: self.controller,
            command: self.command,
            held_commands: self.held_commands,
        }
    }

    /// The command in force (the last one formed, or zero).
    pub fn command(&self) -> &A::Command {
        &self.command
    }

    /// Control steps at which the controller gave no command and the loop
    /// held its last one.
    pub fn held_commands(&self) -> u64 {
        self.held_commands
    }
}

/// The loop's data at one instant: the plant's and the controller's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSample<PS, CS> {
    /// Time, s.
    pub t: f64,
    /// The plant's sample.
    pub plant: PS,
    /// The controller's sample.
    pub controller: CS,
}

/// The parts of a closed-loop state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopState<XP, XA, XS, XZ> {
    /// Plant state.
    pub plant: XP,
    /// Actuator state.
    pub actuator: XA,
    /// Sensor state.
    pub sensor: XS,
    /// Controller state.
    pub controller: XZ,
}

/// A loop with an ideal actuator and sensor, as [`FeedbackLoop::new`]
/// builds it: the controller reads the plant state and commands its input
/// directly. Name such a loop (a field, a function's return type) as
/// `DirectLoop<P, C>` instead of spelling out the pass-through blocks.
pub type DirectLoop<P, C> =
    FeedbackLoop<P, PassThrough<<P as Plant>::Input>, PassThrough<<P as Plant>::State>, C>;

/// The parts of the state of a [`FeedbackLoop`].
pub type PartsOf<P, A, S, C> =
    LoopState<<P as Plant>::State, <A as Actuator>::State, <S as Sensor>::State, <C as Controller>::State>;

/// The scalar of a loop's plant state, which every block of the loop shares.
pub type ScalarOf<P> = <<P as Plant>::State as StateVector>::Scalar;

impl<P, A, S, C> FeedbackLoop<P, A, S, C>
where
    P: Plant,
    A: Actuator,
    S: Sensor,
    C: Controller,
    A::State: StateVector<Scalar = ScalarOf<P>>,
    S::State: StateVector<Scalar = ScalarOf<P>>,
    C::State: StateVector<Scalar = ScalarOf<P>>,
{
    /// Offset of the actuator states in the stacked state.
    pub const ACTUATOR: usize = P::State::DIM;
    /// Offset of the sensor states.
    pub const SENSOR: usize = Self::ACTUATOR + A::State::DIM;
    /// Offset of the controller states.
    pub const CONTROLLER: usize = Self::SENSOR + S::State::DIM;
    /// Size of the stacked state.
    pub const DIM: usize = Self::CONTROLLER + C::State::DIM;

    /// The indices in the stacked state of the idle blocks' states (an
    /// actuator or sensor that says [`Actuator::is_idle`], such as an
    /// `Option` block that is `None`), in order: what
    /// [`FrozenLoop::without_states`](crate::frozen::FrozenLoop::without_states)
    /// and [`Recorder::retain_channels`](crate::sim::Recorder::retain_channels)
    /// drop to give the loop built without them.
    pub fn idle_states(&self) -> alloc::vec::Vec<usize> {
        let mut idle = alloc::vec::Vec::new();
        if self.actuator.is_idle() {
            idle.extend(Self::ACTUATOR..Self::SENSOR);
        }
        if self.sensor.is_idle() {
            idle.extend(Self::SENSOR..Self::CONTROLLER);
        }
        idle
    }

    /// The parts of the stacked state `x = [x; xa; xs; z]` given as a
    /// slice (a row of a recording, say); `None` if `x` is shorter than
    /// [`Self::DIM`]. The loop's own state splits without a check:
    /// [`FeedbackLoop::split`].
    #[inline(always)]
    pub fn try_parts(&self, x: &[ScalarOf<P>]) -> Option<PartsOf<P, A, S, C>> {
        (x.len() >= Self::DIM).then(|| self.parts(x))
    }

    /// The parts of the stacked state `x = [x; xa; xs; z]`.
    ///
    /// # Panics
    /// If `x` is shorter than [`Self::DIM`]: pass the loop's own state to
    /// [`FeedbackLoop::split`] (its type fixes the length), or use
    /// [`FeedbackLoop::try_parts`].
    #[inline(always)]
    pub fn parts(&self, x: &[ScalarOf<P>]) -> PartsOf<P, A, S, C> {
        LoopState {
            plant: take(x, 0),
            actuator: take(x, Self::ACTUATOR),
            sensor: take(x, Self::SENSOR),
            controller: take(x, Self::CONTROLLER),
        }
    }

    /// Writes the parts into the stacked state `out`.
    ///
    /// # Panics
    /// If `out` is shorter than [`Self::DIM`].
    #[inline(always)]
    pub fn write_parts(&self, parts: &PartsOf<P, A, S, C>, out: &mut [ScalarOf<P>]) {
        put(out, 0, &parts.plant);
        put(out, Self::ACTUATOR, &parts.actuator);
        put(out, Self::SENSOR, &parts.sensor);
        put(out, Self::CONTROLLER, &parts.controller);
    }
}

impl<P, A, S, C> FeedbackLoop<P, A, S, C>
where
    P: Plant,
    A: Actuator<Output = P::Input>,
    S: Sensor<Input = P::State>,
    C: Controller,
{
    /// The measurement `y` and the applied input at state `x` with the
    /// command `command` held.
    #[inline(always)]
    pub fn signals(&self, x: &PartsOf<P, A, S, C>, command: &A::Command) -> (S::Output, A::Output) {
        (
            self.sensor.output(&x.sensor, &x.plant),
            self.actuator.output(&x.actuator, command),
        )
    }
}

impl<P, A, S, C, const N2: usize, const N3: usize, const N: usize> FeedbackLoop<P, A, S, C>
where
    P: Plant,
    A: Actuator<Output = P::Input>,
    S: Sensor<Input = P::State>,
    C: Controller<Measurement = S::Output, Applied = A::Output, Command = A::Command>,
    A::State: StateVector<Scalar = ScalarOf<P>>,
    S::State: StateVector<Scalar = ScalarOf<P>>,
    C::State: StateVector<Scalar = ScalarOf<P>>,
    <P::State as StateVector>::Dim: DimNameAdd<<A::State as StateVector>::Dim, Output = Const<N2>>,
    Const<N2>: DimNameAdd<<S::State as StateVector>::Dim, Output = Const<N3>>,
    Const<N3>: DimNameAdd<<C::State as StateVector>::Dim, Output = Const<N>>,
{
    /// The stacked state `[x; xa; xs; z]` of its parts, an `SVector` whose
    /// size the compiler computed from the blocks.
    #[inline(always)]
    pub fn stack(&self, parts: &PartsOf<P, A, S, C>) -> SVector<ScalarOf<P>, N> {
        let mut x = SVector::<ScalarOf<P>, N>::zeros();
        self.write_parts(parts, StateVector::as_mut_slice(&mut x));
        x
    }

    /// The parts of the loop's own state: its type fixes the length, so
    /// nothing is checked and nothing can fail.
    #[inline(always)]
    pub fn split(&self, x: &SVector<ScalarOf<P>, N>) -> PartsOf<P, A, S, C> {
        self.parts(StateVector::as_slice(x))
    }

    /// The state with plant state `x` and every other part zero.
    pub fn state(&self, x: P::State) -> SVector<ScalarOf<P>, N> {
        self.stack(&LoopState {
            plant: x,
            actuator: StateVector::zeros(),
            sensor: StateVector::zeros(),
            controller: StateVector::zeros(),
        })
    }
}

/// The loop reports its controller's parts (see
/// [`record_with`](crate::sim::record_with)).
impl<P, A: Actuator, S, C, T: crate::scalar::Real, const M: usize> crate::controller::ReportsParts<M, T>
    for FeedbackLoop<P, A, S, C>
where
    C: crate::controller::ReportsParts<M, T>,
{
    #[inline]
    fn last_parts(&self) -> Option<crate::controller::ControlParts<M, T>> {
        self.controller.last_parts()
    }
}

impl<P, A, S, C, const N2: usize, const N3: usize, const N: usize> ClosedLoop for FeedbackLoop<P, A, S, C>
where
    P: Plant,
    A: Actuator<Output = P::Input>,
    S: Sensor<Input = P::State>,
    C: Controller<Measurement = S::Output, Applied = A::Output, Command = A::Command>,
    A::State: StateVector<Scalar = ScalarOf<P>>,
    S::State: StateVector<Scalar = ScalarOf<P>>,
    C::State: StateVector<Scalar = ScalarOf<P>>,
    <P::State as StateVector>::Dim: DimNameAdd<<A::State as StateVector>::Dim, Output = Const<N2>>,
    Const<N2>: DimNameAdd<<S::State as StateVector>::Dim, Output = Const<N3>>,
    Const<N3>: DimNameAdd<<C::State as StateVector>::Dim, Output = Const<N>>,
{
    type State = SVector<ScalarOf<P>, N>;
    type Control = A::Command;
    type Sample = LoopSample<P::Sample, C::Sample>;
    type Preview = C::Preview;

    #[inline(always)]
    fn sample(&self, t: f64) -> Self::Sample {
        LoopSample {
            t,
            plant: self.plant.sample(t),
            controller: self.controller.sample(t),
        }
    }

    /// A controller without states (`N == N3`) reads its sample only at the
    /// control instants, so between them the start's is copied instead of
    /// computed (the CSM's command at each RK4 midpoint: 7 instructions a
    /// step of the study's flight on AVX2, 30 on the baseline). Its
    /// derivative is empty either way.
    #[inline(always)]
    fn sample_between(&self, t: f64, start: &Self::Sample) -> Self::Sample {
        LoopSample {
            t,
            plant: self.plant.sample(t),
            controller: if N == N3 {
                start.controller
            } else {
                self.controller.sample(t)
            },
        }
    }

    #[inline(always)]
    fn preview(&self, t: f64) -> C::Preview {
        self.controller.preview(t)
    }

    #[inline(always)]
    fn control(
        &mut self,
        t: f64,
        s: &Self::Sample,
        pv: &C::Preview,
        x: &SVector<ScalarOf<P>, N>,
        h: f64,
    ) -> A::Command {
        let p = self.split(x);
        let (y, applied) = self.signals(&p, &self.command);
        let input = ControlInput {
            t,
            h,
            sample: &s.controller,
            preview: pv,
            y: &y,
            applied: &applied,
            z: &p.controller,
        };
        match self.controller.control(&input) {
            Ok(u) => self.command = u,
            Err(_) => self.held_commands += 1,
        }
        self.command
    }

    #[inline(always)]
    fn derivative(
        &self,
        s: &Self::Sample,
        x: &SVector<ScalarOf<P>, N>,
        u: &A::Command,
    ) -> SVector<ScalarOf<P>, N> {
        let p = self.split(x);
        let (y, applied) = self.signals(&p, u);
        self.stack(&LoopState {
            plant: self.plant.derivative(&s.plant, &p.plant, &applied),
            actuator: self.actuator.derivative(&p.actuator, u),
            sensor: self.sensor.derivative(&p.sensor, &p.plant),
            controller: self
                .controller
                .derivative(&s.controller, &y, &applied, &p.controller),
        })
    }

    fn held_commands(&self) -> u64 {
        self.held_commands
    }
}
