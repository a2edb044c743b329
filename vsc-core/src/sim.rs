//! Fixed-step integrators, the zero-order-hold loop, and the simulation
//! driver.
//!
//! # Stage samples
//! A time-varying vector field splits into what depends on time alone (a
//! coefficient schedule, a disturbance, a reference), its
//! [`Dynamics::Sample`], and the derivative given that sample. The
//! integrators take each sample once per distinct stage time (RK4: the
//! start, the midpoint for both middle stages, and the end) and return the
//! end sample, which the next step starts from: a schedule is looked up
//! twice per RK4 step, not four times.
//!
//! # Time grid
//! A [`Span`] is the grid `t_k = t0 + k h`, computed from `k` (never
//! accumulated), and each step integrates from `t_k` to `t_{k+1}` with
//! the step length `t_{k+1} - t_k`.
//!
//! # Zero-order hold
//! A [`ClosedLoop`] computes its control once per step from the state at its
//! start and holds it while the state is integrated, as a sampled autopilot
//! does. The part of the control that depends on time alone (a design model
//! at `t`, an on-line redesign) is its [`ClosedLoop::Preview`]: [`simulate`]
//! computes it for `t_{k+1}` before integrating step `k`, so that it
//! overlaps the integration instead of lengthening the step's chain of
//! dependent operations. [`simulate`] drives it over a span and shows every step to an
//! observer (which may stop the run); [`record`] keeps a trace. The
//! integrators advance a whole closed loop (plant, actuator, sensor and
//! compensator states) as one state vector on the stack: a step allocates
//! nothing.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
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
        _s0: &D::Sample,
        x: &D::State,
        dx0: &D::State,
        t1: f64,
    ) -> (D::State, D::Sample) {
        let h = t1 - t0;
        let h2 = 0.5 * h;
        let sm = f.sample(t0 + h2);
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
    fn held_steps(&self) -> u64 {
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
    fn held_steps(&self) -> u64 {
        (**self).held_steps()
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

/// How a simulation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome<S> {
    /// Time of the last step observed, s.
    pub t: f64,
    /// The state at that time.
    pub x: S,
    /// Number of steps observed.
    pub observed: usize,
    /// Whether the observer stopped the run before the end of the span.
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
    let mut p = sys.preview(t);
    let mut k = 0;
    loop {
        let u = sys.control(t, &s, &p, &x, span.h);
        let flow = observe(&Step {
            k,
            t,
            x: &x,
            u: &u,
            sample: &s,
            system: &*sys,
        });
        if flow == Flow::Stop || k == span.steps {
            return Outcome {
                t,
                x,
                observed: k + 1,
                stopped: flow == Flow::Stop,
            };
        }
        let t1 = span.time(k + 1);
        // The next control's time-only part, ahead of the integration.
        p = sys.preview(t1);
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

/// [`simulate`] keeping every `every`-th step (and the last) in a
/// [`Recorder`] with channels `t`, `x0 .. x{n-1}`, `u0 .. u{m-1}` (as
/// `f64`; for a scalar of several lanes, one channel a lane: `x0@0`,
/// `x0@1`, ...). `every = 0` is taken as 1.
pub fn record<L, I>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    every: usize,
) -> (Outcome<L::State>, Recorder)
where
    L: ClosedLoop + ?Sized,
    L::Control: StateVector,
    I: Integrator,
{
    let every = every.max(1);
    let (n, m) = (L::State::DIM, L::Control::DIM);
    let lanes = <<L::State as StateVector>::Scalar as Real>::LANES;
    let u_lanes = <<L::Control as StateVector>::Scalar as Real>::LANES;
    let name = |prefix: &'static str, i: usize, l: usize, of: usize| {
        if of == 1 {
            format!("{prefix}{i}")
        } else {
            format!("{prefix}{i}@{l}")
        }
    };
    let names = core::iter::once(String::from("t"))
        .chain((0..n).flat_map(move |i| (0..lanes).map(move |l| name("x", i, l, lanes))))
        .chain((0..m).flat_map(move |i| (0..u_lanes).map(move |l| name("u", i, l, u_lanes))));
    let mut rec = Recorder::new(names, span.steps / every + 2);
    let mut row = Vec::with_capacity(1 + n * lanes + m * u_lanes);
    let last = span.steps;
    let out = simulate(sys, integrator, x0, span, |st| {
        if st.k % every == 0 || st.k == last {
            row.clear();
            row.push(st.t);
            for v in st.x.as_slice() {
                row.extend((0..lanes).map(|l| v.lane(l)));
            }
            for v in st.u.as_slice() {
                row.extend((0..u_lanes).map(|l| v.lane(l)));
            }
            rec.push(&row);
        }
        Flow::Continue
    });
    (out, rec)
}

/// A table of named channels sampled at common instants, stored row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recorder {
    names: Vec<String>,
    data: Vec<f64>,
}

impl Recorder {
    /// An empty recorder with the given channel names and room for
    /// `capacity` rows.
    pub fn new<S: Into<String>>(names: impl IntoIterator<Item = S>, capacity: usize) -> Self {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        let data = Vec::with_capacity(capacity * names.len());
        Self { names, data }
    }

    /// Channel names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Appends one row.
    ///
    /// # Panics
    /// If the row does not have one value per channel (a programming error).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.names.len(),
            "row length must equal the number of channels"
        );
        self.data.extend_from_slice(row);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.names.len();
        &self.data[i * w..(i + 1) * w]
    }

    /// Index of a channel by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A channel's values by name.
    pub fn channel(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.index(name)?;
        Some((0..self.len()).map(|i| self.row(i)[j]).collect())
    }

    /// Iterates over rows.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.names.len().max(1))
    }
}

/// A stable text form of a [`Recorder`] for snapshot regression tests
/// (insta, say): chosen columns, every `every`-th row, each value with
/// `digits` significant digits in scientific notation, and values below
/// `floor` in magnitude as `0`, so that a one-ulp change of a libm cannot
/// move the text but a change of behaviour does.
///
/// ```
/// use vsc_core::sim::{Recorder, SnapshotText};
///
/// let mut r = Recorder::new(["t", "x", "u"], 3);
/// r.push(&[0.0, 1.0, 0.25]);
/// r.push(&[0.5, 0.606530659712633, -3e-12]);
/// r.push(&[1.0, 0.36787944117144233, 0.1]);
/// let text = SnapshotText { digits: 4, floor: 1e-9, every: 1, columns: &["t", "x", "u"] }
///     .render(&r)
///     .unwrap();
/// assert_eq!(text, "t x u\n0 1.000e0 2.500e-1\n5.000e-1 6.065e-1 0\n1.000e0 3.679e-1 1.000e-1\n");
/// ```
///
/// In a test of your own plant (with `insta` as a dev-dependency):
///
/// ```ignore
/// let (_, trace) = vsc_core::sim::record(&mut sys, &Rk4, x0, &span, 100);
/// let text = SnapshotText { digits: 5, floor: 1e-9, every: 10, columns: &["t", "x0", "x1", "u0"] };
/// insta::assert_snapshot!(text.render(&trace).unwrap());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnapshotText<'a> {
    /// Significant digits of each value (at least 1).
    pub digits: usize,
    /// Values of smaller magnitude print as `0` (in the channel's unit).
    pub floor: f64,
    /// Every `every`-th row, from the first (0 or 1: every row).
    pub every: usize,
    /// The columns, by channel name, in order.
    pub columns: &'a [&'a str],
}

impl SnapshotText<'_> {
    /// One value: `0` below the floor, else `digits` significant digits.
    pub fn value(&self, v: f64) -> String {
        if v.abs() < self.floor {
            alloc::string::String::from("0")
        } else {
            alloc::format!("{:.*e}", self.digits.max(1) - 1, v)
        }
    }

    /// The text: a header of the column names, then one line a row, values
    /// separated by single spaces, each line ending in a newline.
    ///
    /// # Errors
    /// The name of a column the recorder does not have.
    pub fn render(&self, r: &Recorder) -> Result<String, String> {
        let idx = self
            .columns
            .iter()
            .map(|c| {
                r.index(c)
                    .ok_or_else(|| alloc::format!("no channel {c:?} in the trace"))
            })
            .collect::<Result<Vec<usize>, String>>()?;
        let mut out = self.columns.join(" ");
        out.push('\n');
        for row in r.rows().step_by(self.every.max(1)) {
            let line: Vec<String> = idx.iter().map(|&j| self.value(row[j])).collect();
            out.push_str(&line.join(" "));
            out.push('\n');
        }
        Ok(out)
    }
}
