//! The driver: a [`ClosedLoop`] flown over a [`Span`] with its command held
//! over each step ([`simulate`], [`zoh_step`]).

use crate::state::StateVector;

use super::integrate::{Dynamics, Integrator};

/// A closed loop sampled with a zero-order hold: the control is computed
/// at the start of each step and held while the state is integrated.
pub trait ClosedLoop {
    /// The closed-loop state.
    type State: StateVector;
    /// What the controller hands to the plant side (held over a step).
    type Control: Copy;
    /// What depends on time alone, at one instant.
    type Sample: Copy;
    /// The part of the control at one control instant that depends on time
    /// alone.
    type Preview: Copy;
    /// The sample at `t`.
    fn sample(&self, t: f64) -> Self::Sample;
    /// The sample at a stage time `t` between two control instants, in a
    /// step that began with the sample `start` ([`Dynamics::sample_between`]):
    /// what [`ClosedLoop::sample`] gives, except that a loop may copy from
    /// `start` the parts its derivative does not read. The default is
    /// `sample(t)`.
    #[inline(always)]
    fn sample_between(&self, t: f64, start: &Self::Sample) -> Self::Sample {
        let _ = start;
        self.sample(t)
    }
    /// The preview of the control at `t` (must not depend on the state).
    fn preview(&self, t: f64) -> Self::Preview;
    /// The control at the start of a step of length `h`, with the sample
    /// `s` and the preview `p` at `t` (may update controller memory such as
    /// on-line designs or reaching-law states).
    fn control(
        &mut self,
        t: f64,
        s: &Self::Sample,
        p: &Self::Preview,
        x: &Self::State,
        h: f64,
    ) -> Self::Control;
    /// The closed-loop derivative with the held control `u`.
    fn derivative(&self, s: &Self::Sample, x: &Self::State, u: &Self::Control) -> Self::State;
    /// Control steps at which no command could be formed and the last one
    /// was held (0 for a loop that always forms one). The frozen-time
    /// analysis ([`crate::frozen`]) reads it to refuse a held command.
    fn held_commands(&self) -> u64 {
        0
    }
}

impl<T: ClosedLoop + ?Sized> ClosedLoop for &mut T {
    type State = T::State;
    type Control = T::Control;
    type Sample = T::Sample;
    type Preview = T::Preview;
    #[inline(always)]
    fn sample(&self, t: f64) -> Self::Sample {
        (**self).sample(t)
    }
    #[inline(always)]
    fn sample_between(&self, t: f64, start: &Self::Sample) -> Self::Sample {
        (**self).sample_between(t, start)
    }
    #[inline(always)]
    fn preview(&self, t: f64) -> Self::Preview {
        (**self).preview(t)
    }
    #[inline(always)]
    fn control(
        &mut self,
        t: f64,
        s: &Self::Sample,
        p: &Self::Preview,
        x: &Self::State,
        h: f64,
    ) -> Self::Control {
        (**self).control(t, s, p, x, h)
    }
    #[inline(always)]
    fn derivative(&self, s: &Self::Sample, x: &Self::State, u: &Self::Control) -> Self::State {
        (**self).derivative(s, x, u)
    }
    fn held_commands(&self) -> u64 {
        (**self).held_commands()
    }
}

/// A closed loop with its control held: the vector field of one step.
#[derive(Debug)]
pub struct Held<'a, L: ClosedLoop + ?Sized> {
    /// The loop.
    pub system: &'a L,
    /// The held control.
    pub control: L::Control,
}

impl<L: ClosedLoop + ?Sized> Dynamics for Held<'_, L> {
    type State = L::State;
    type Sample = L::Sample;
    #[inline(always)]
    fn sample(&self, t: f64) -> L::Sample {
        self.system.sample(t)
    }
    #[inline(always)]
    fn sample_between(&self, t: f64, start: &L::Sample) -> L::Sample {
        self.system.sample_between(t, start)
    }
    #[inline(always)]
    fn derivative(&self, s: &L::Sample, x: &L::State) -> L::State {
        self.system.derivative(s, x, &self.control)
    }
}

/// One zero-order-hold step from `t0` (sample `s0`) to `t1`: the control at
/// `t0` (previewed here), then the integrator. Returns the new state, the
/// sample at `t1` and the control that was held.
#[inline(always)]
pub fn zoh_step<L: ClosedLoop + ?Sized, I: Integrator>(
    sys: &mut L,
    integrator: &I,
    t0: f64,
    s0: &L::Sample,
    x: &L::State,
    t1: f64,
) -> (L::State, L::Sample, L::Control) {
    let p = sys.preview(t0);
    let u = sys.control(t0, s0, &p, x, t1 - t0);
    let held = Held {
        system: &*sys,
        control: u,
    };
    let (x1, s1) = integrator.step(&held, t0, s0, x, t1);
    (x1, s1, u)
}

/// Why a span is not valid.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SpanError {
    /// The step is not finite and positive.
    #[error("step h = {h:?} s must be finite and > 0")]
    Step {
        /// The step given.
        h: f64,
    },
    /// The interval is not finite, or ends before it starts.
    #[error("interval [{t0:?}, {t_end:?}] s must be finite with t_end >= t0")]
    Interval {
        /// Start given.
        t0: f64,
        /// End given.
        t_end: f64,
    },
    /// A step that does not divide the interval into a whole number of
    /// steps ([`Span::exact`]).
    #[error(
        "step h = {h:?} s is not a whole fraction of the interval of {span:?} s (the nearest are {:?} and {:?} s)",
        nearest[0],
        nearest[1]
    )]
    NotWhole {
        /// The interval's length, s.
        span: f64,
        /// The step given.
        h: f64,
        /// The two nearest steps that divide it, s.
        nearest: [f64; 2],
    },
    /// More steps than [`Span::MAX_STEPS`].
    #[error("{steps:e} steps of h = {h:?} s exceed the limit of {max:e}", max = Span::MAX_STEPS as f64)]
    TooLong {
        /// Steps asked for.
        steps: f64,
        /// The step given.
        h: f64,
    },
}

/// The time grid `t_k = t0 + k h`, `k = 0..=steps`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Start, s.
    pub t0: f64,
    /// Step, s.
    pub h: f64,
    /// Number of steps (the grid has `steps + 1` instants).
    pub steps: usize,
}

impl Span {
    /// The largest number of steps accepted (10^10).
    pub const MAX_STEPS: usize = 10_000_000_000;

    /// From `t0` to (the grid point nearest to) `t_end` with step `h`.
    ///
    /// # Errors
    /// [`SpanError`] for a step or interval that is not finite, or too many
    /// steps.
    pub fn new(t0: f64, t_end: f64, h: f64) -> Result<Self, SpanError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SpanError::Step { h });
        }
        if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
            return Err(SpanError::Interval { t0, t_end });
        }
        let n = num_traits::Float::round((t_end - t0) / h);
        if !(n <= Self::MAX_STEPS as f64) {
            return Err(SpanError::TooLong { steps: n, h });
        }
        Ok(Self {
            t0,
            h,
            steps: n as usize,
        })
    }

    /// From `t0` to `t_end` with step `h`, which must divide the interval
    /// into a whole number of at least one step (to 1e-9 relative,
    /// [`whole_steps`]): a step that does not is refused, never rounded to
    /// the nearest grid behind the caller's back (what every front end of
    /// this workspace uses).
    ///
    /// # Errors
    /// As [`Span::new`], and [`SpanError::NotWhole`].
    pub fn exact(t0: f64, t_end: f64, h: f64) -> Result<Self, SpanError> {
        let span = Self::new(t0, t_end, h)?;
        let len = t_end - t0;
        match whole_steps(len, h) {
            Some(_) => Ok(span),
            None => Err(SpanError::NotWhole {
                span: len,
                h,
                nearest: nearest_steps(len, h),
            }),
        }
    }

    /// The instant `t_k`.
    #[inline(always)]
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.h
    }

    /// The last instant.
    pub fn t_end(&self) -> f64 {
        self.time(self.steps)
    }
}

/// What an observer of [`simulate`] sees of one step, at its start.
#[derive(Debug)]
pub struct Step<'a, L: ClosedLoop + ?Sized> {
    /// Index `k` of the step.
    pub k: usize,
    /// Its time `t_k`, s.
    pub t: f64,
    /// The state at `t_k`.
    pub x: &'a L::State,
    /// The control computed at `t_k` (held over the step).
    pub u: &'a L::Control,
    /// The loop's sample at `t_k`.
    pub sample: &'a L::Sample,
    /// The loop, after its control at `t_k`.
    pub system: &'a L,
}

/// Whether a simulation goes on after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Integrate the step and go on.
    Continue,
    /// Stop here (the step was observed, not integrated).
    Stop,
}

/// The number of steps `step` makes of `span`, when it is a whole number
/// (to 1e-9 relative) of at least one: the one test of "a whole fraction"
/// behind every step and grid the front ends accept ([`Span::exact`]).
pub fn whole_steps(span: f64, step: f64) -> Option<usize> {
    let n = num_traits::Float::round(span / step);
    (n >= 1.0 && n <= Span::MAX_STEPS as f64 && num_traits::Float::abs(n * step - span) <= 1e-9 * span)
        .then_some(n as usize)
}

/// The two steps nearest to `step` that divide `span` into a whole number
/// of steps (the longer first): what a refusal of a step that does not
/// offers instead.
pub fn nearest_steps(span: f64, step: f64) -> [f64; 2] {
    let n = num_traits::Float::round(span / step).max(1.0);
    [span / n, span / (n + 1.0)]
}

/// The largest `h |lambda|` a front end accepts for the fastest mode
/// `lambda` of a loop flown by [`Rk4`](super::Rk4): explicit RK4 is stable
/// on the negative real axis for `h |lambda| < 2.785`; 1.4 keeps a margin
/// of two (and resolves the mode with a few steps a time constant).
pub const RK4_STEP_BOUND: f64 = 1.4;

/// Why a step is refused for a loop's fastest mode ([`check_rk4_step`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("step h = {h:?} s exceeds {bound:?} s, RK4's stability bound 1.4 / {fastest:?} rad/s of the loop's fastest mode (with a margin of two)")]
pub struct StepBoundError {
    /// The step given, s.
    pub h: f64,
    /// The largest step accepted, s.
    pub bound: f64,
    /// The fastest mode's rate, rad/s.
    pub fastest: f64,
}

/// Checks a step `h` against the fastest known modes of a loop, `rates`
/// (rad/s; a first-order lag's `1/tau`, a second-order sensor's `wn`):
/// `h max(rates) <= RK4_STEP_BOUND`.
///
/// # Errors
/// [`StepBoundError`] with the bound.
pub fn check_rk4_step(h: f64, rates: &[f64]) -> Result<(), StepBoundError> {
    let fastest = rates.iter().copied().fold(0.0f64, f64::max);
    if fastest > 0.0 && !(h * fastest <= RK4_STEP_BOUND) {
        return Err(StepBoundError {
            h,
            bound: RK4_STEP_BOUND / fastest,
            fastest,
        });
    }
    Ok(())
}

/// How a simulation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome<S> {
    /// Time of the last step observed, s.
    pub t: f64,
    /// The state at that time.
    pub x: S,
    /// Number of steps observed.
    pub observed: usize,
    /// Whether the observer stopped the run before the end of the span, or
    /// the thread's cancel token did ([`cancel`](super::cancel)).
    pub stopped: bool,
}

/// Flies `sys` from `x0` over `span` with zero-order hold: at each instant
/// `t_k` the control is computed, the observer sees the step, and the state
/// is integrated to `t_{k+1}` (the last instant is observed, not
/// integrated). Allocates nothing.
///
/// It is never inlined: one flight is one function, which profiles name
/// (`vsc_core::sim::simulate`); [`simulate_inlined`] is the same loop for
/// callers that need it inlined.
///
/// # The AVX2 clone
/// In a release build with `std` on x86-64, the loop (everything inlined
/// into it) is also compiled for AVX2, and a CPU that has AVX2 flies that
/// copy ([`simulate_unit`](super::simulate_unit) says which; [`dispatch`](super::dispatch) lists every copy the framework compiles). It is the same source: IEEE add,
/// multiply, divide and square root are exact, and Rust fuses no
/// multiply-add, so it gives the same bits. Its gain is not the width but
/// the three-operand instruction forms, which save the register copies of
/// SSE2's two-operand ones: on the launch-vehicle study's flight, 16 % fewer
/// instructions a step (docs/performance.md). Calls the loop does not
/// inline run their baseline code either way. Set the environment variable
/// [`DISPATCH_ENV`](super::DISPATCH_ENV) to `baseline` to keep the baseline copy
/// ([`vector_unit`](super::vector_unit)); builds with debug assertions hold only the baseline
/// copy, so that the tests do not compile every loop twice.
#[inline(never)]
pub fn simulate<L, I, F>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    observe: F,
) -> Outcome<L::State>
where
    L: ClosedLoop + ?Sized,
    I: Integrator,
    F: FnMut(&Step<'_, L>) -> Flow,
{
    #[cfg(all(feature = "std", target_arch = "x86_64", not(debug_assertions)))]
    if super::simulate_unit() == super::VectorUnit::Avx2 {
        // SAFETY: the CPU has AVX2 (detected at run time).
        return unsafe { simulate_avx2(sys, integrator, x0, span, observe) };
    }
    simulate_inlined(sys, integrator, x0, span, observe)
}

/// [`simulate_inlined`] compiled for AVX2 (see [`simulate`]).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(all(feature = "std", target_arch = "x86_64", not(debug_assertions)))]
#[target_feature(enable = "avx2")]
#[inline(never)]
unsafe fn simulate_avx2<L, I, F>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    observe: F,
) -> Outcome<L::State>
where
    L: ClosedLoop + ?Sized,
    I: Integrator,
    F: FnMut(&Step<'_, L>) -> Flow,
{
    simulate_inlined(sys, integrator, x0, span, observe)
}

/// [`simulate`], inlined into its caller: a caller compiled for a vector
/// extension (`#[target_feature(enable = "avx2")]`, by run-time dispatch)
/// flies the whole loop with it, which a call to [`simulate`] (compiled
/// for the baseline) would not.
#[inline(always)]
pub fn simulate_inlined<L, I, F>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    mut observe: F,
) -> Outcome<L::State>
where
    L: ClosedLoop + ?Sized,
    I: Integrator,
    F: FnMut(&Step<'_, L>) -> Flow,
{
    let mut x = x0;
    let mut t = span.time(0);
    let mut s = sys.sample(t);
    let mut k = 0;
    // The step at which the run ends or, every `CHECK_EVERY` steps before
    // that, the thread's cancel token is read: one compare a step, the one
    // that ended the span before (its local bound costs about 3
    // instructions a step of register allocation, docs/performance.md).
    let mut check = span.steps.min(super::cancel::CHECK_EVERY);
    loop {
        // The control's time-only part, at the instant itself. Computed
        // ahead of the integration before, it was carried across the step
        // (60 instructions a DSM step of spills; docs/performance.md).
        let p = sys.preview(t);
        let u = sys.control(t, &s, &p, &x, span.h);
        let flow = observe(&Step {
            k,
            t,
            x: &x,
            u: &u,
            sample: &s,
            system: &*sys,
        });
        if flow == Flow::Stop || k == check {
            let stopped = flow == Flow::Stop || k < span.steps && super::cancel::cancelled();
            if stopped || k == span.steps {
                return Outcome {
                    t,
                    x,
                    observed: k + 1,
                    stopped,
                };
            }
            check = span.steps.min(check + super::cancel::CHECK_EVERY);
        }
        let t1 = span.time(k + 1);
        let held = Held {
            system: &*sys,
            control: u,
        };
        let (x1, s1) = integrator.step(&held, t, &s, &x, t1);
        x = x1;
        s = s1;
        t = t1;
        k += 1;
    }
}
