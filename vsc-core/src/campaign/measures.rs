//! What each run of a campaign of closed loops yields ([`Measures`]) and
//! the flights ([`fly_loop`], [`fly_loops`]).

use crate::sim::{simulate, ClosedLoop, Dynamics, Flow, Integrator, Span, Step};

use super::{fly, CampaignError, ChaCha8Rng, Plan, Report};

/// A function of one step: a channel of the loop (a state, the control, a
/// signal of the sample or of the controller).
type Probe<L> = Box<dyn Fn(&Step<'_, L>) -> f64 + Send + Sync>;

/// A condition of one step: the loss criterion.
type Criterion<L> = Box<dyn Fn(&Step<'_, L>) -> bool + Send + Sync>;

/// How a measure folds its channel over a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fold {
    /// The largest `|f|` ([`peak`]: NaN once `f` is).
    Peak,
    /// `sqrt(mean f^2)` over the steps observed.
    Rms,
    /// `sum f h` over the steps integrated (left rectangles).
    Integral,
    /// `f` at the last step observed.
    Final,
    /// `f` at the step nearest the instant, s (absent if the run ends first).
    At(f64),
}

impl Fold {
    /// This fold of the series `values`, one value a step from `span.t0`
    /// (the steps observed), as a campaign folds a channel over a flight:
    /// the same operations in the same order, so the same bits. `None` for
    /// an [`Fold::At`] instant the series does not reach.
    pub fn of_series(self, span: &Span, values: impl IntoIterator<Item = f64>) -> Option<f64> {
        let mut acc = Acc::new(self, span);
        let mut steps = 0;
        for (k, v) in values.into_iter().enumerate() {
            if acc.reads(k) {
                acc.step(v, span.h);
            }
            steps = k + 1;
        }
        acc.value(steps)
    }
}

/// One column's running fold.
#[derive(Clone, Copy, Debug)]
pub(super) struct Acc {
    fold: Fold,
    acc: f64,
    last: f64,
    seen: Option<f64>,
    /// The step of an [`Fold::At`] instant.
    at: Option<usize>,
}

impl Acc {
    pub(super) fn new(fold: Fold, span: &Span) -> Self {
        let at = match fold {
            Fold::At(t) if t >= span.t0 => Some(((t - span.t0) / span.h).round() as usize),
            _ => None,
        };
        Acc {
            fold,
            acc: 0.0,
            last: 0.0,
            seen: None,
            at,
        }
    }

    /// Whether the fold reads its channel at step `k`.
    #[inline(always)]
    pub(super) fn reads(&self, k: usize) -> bool {
        !matches!(self.fold, Fold::At(_)) || self.at == Some(k)
    }

    #[inline(always)]
    pub(super) fn step(&mut self, v: f64, h: f64) {
        match self.fold {
            Fold::At(_) => self.seen = Some(v),
            Fold::Peak => self.acc = peak(self.acc, v),
            Fold::Rms => self.acc += v * v,
            // The step before is integrated once this one is observed: the
            // last step observed never is, and the sum holds exactly the
            // terms integrated, in order.
            Fold::Integral => {
                self.acc += self.last;
                self.last = v * h;
            }
            Fold::Final => self.last = v,
        }
    }

    pub(super) fn value(&self, steps: usize) -> Option<f64> {
        match self.fold {
            Fold::At(_) => self.seen,
            Fold::Peak => Some(self.acc),
            Fold::Rms => Some((self.acc / steps.max(1) as f64).sqrt()),
            Fold::Integral => Some(self.acc),
            Fold::Final => Some(self.last),
        }
    }
}

/// Flies `sys` once, `step` folding each observed step into `accs`, until
/// `lost` holds or the span ends: the one flight of [`Measures`] and
/// [`Channels`].
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the flight's and the folds' (private)
fn fly_folding<L: ClosedLoop, I: Integrator>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    run: usize,
    accs: &mut [Acc],
    mut step: impl FnMut(&Step<'_, L>, &mut [Acc]),
    lost: impl Fn(&Step<'_, L>) -> bool,
) -> RunRecord {
    let mut lost_at = None;
    let out = simulate(sys, integrator, x0, span, |s| {
        step(s, accs);
        if lost(s) {
            lost_at = Some(s.t);
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    let values = accs.iter().map(|a| a.value(out.observed)).collect();
    RunRecord { run, lost_at, values }
}

/// What each run of a campaign yields, in columns: folds of channels over
/// the run (peak, RMS, integral, final value), samples at instants, and a
/// loss criterion that stops a run (its measures are then those of the
/// steps up to the loss, and [`RunRecord::lost_at`] says when).
///
/// A channel is a closure of the [`Step`] the flight's observer sees: its
/// time, state, held control, sample and the loop after its control.
pub struct Measures<L: ClosedLoop + ?Sized> {
    cols: Vec<(String, Fold, Probe<L>)>,
    lost: Option<Criterion<L>>,
}

impl<L: ClosedLoop + ?Sized> Default for Measures<L> {
    fn default() -> Self {
        Measures {
            cols: Vec::new(),
            lost: None,
        }
    }
}

impl<L: ClosedLoop + ?Sized> core::fmt::Debug for Measures<L> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Measures")
            .field("names", &self.names())
            .field("lost_when", &self.lost.is_some())
            .finish()
    }
}

impl<L: ClosedLoop + ?Sized> Measures<L> {
    /// No measures yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// No measures yet, for loops of the type of `sys`: the same as
    /// [`Measures::new`], with the loop type taken from a value (so that
    /// the closures' step type is known, even for an `impl ClosedLoop`).
    pub fn of(sys: &L) -> Self {
        let _ = sys;
        Self::default()
    }

    fn with(
        mut self,
        name: &str,
        fold: Fold,
        f: impl Fn(&Step<'_, L>) -> f64 + Send + Sync + 'static,
    ) -> Self {
        self.cols.push((name.to_owned(), fold, Box::new(f)));
        self
    }

    /// The largest `|f|` over the run (NaN if `f` ever is: see [`peak`]).
    pub fn peak(self, name: &str, f: impl Fn(&Step<'_, L>) -> f64 + Send + Sync + 'static) -> Self {
        self.with(name, Fold::Peak, f)
    }

    /// The root mean square of `f` over the steps observed.
    pub fn rms(self, name: &str, f: impl Fn(&Step<'_, L>) -> f64 + Send + Sync + 'static) -> Self {
        self.with(name, Fold::Rms, f)
    }

    /// The integral of `f` over the run, `sum f(t_k) h` over the steps
    /// integrated (the last step observed is not).
    pub fn integral(self, name: &str, f: impl Fn(&Step<'_, L>) -> f64 + Send + Sync + 'static) -> Self {
        self.with(name, Fold::Integral, f)
    }

    /// `f` at the last step observed (the end of the span, or the loss).
    pub fn final_value(self, name: &str, f: impl Fn(&Step<'_, L>) -> f64 + Send + Sync + 'static) -> Self {
        self.with(name, Fold::Final, f)
    }

    /// `f` at the step nearest the instant `t` (s): a trace sampled at
    /// chosen instants, one column each. Absent when the run ends before.
    pub fn at(self, name: &str, t: f64, f: impl Fn(&Step<'_, L>) -> f64 + Send + Sync + 'static) -> Self {
        self.with(name, Fold::At(t), f)
    }

    /// Stops a run at the first step where `lost` holds: its measures are
    /// those of the steps up to that one, and its record says when.
    pub fn lost_when(mut self, lost: impl Fn(&Step<'_, L>) -> bool + Send + Sync + 'static) -> Self {
        self.lost = Some(Box::new(lost));
        self
    }

    /// The names of the columns, in order.
    pub fn names(&self) -> Vec<&str> {
        self.cols.iter().map(|(n, _, _)| n.as_str()).collect()
    }
}

/// The larger of `acc` and `|v|`, NaN once either is (`f64::max` would
/// drop a NaN and hide a run that diverged).
#[inline]
pub fn peak(acc: f64, v: f64) -> f64 {
    let v = v.abs();
    if acc.is_nan() || v.is_nan() {
        f64::NAN
    } else {
        acc.max(v)
    }
}

/// What one run yielded.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    /// The run's index in the campaign.
    pub run: usize,
    /// The time of the step where the loss criterion held, s (`None`: the
    /// run flew the whole span).
    pub lost_at: Option<f64>,
    /// One value a measure, in the order of [`Measures::names`] (`None`:
    /// an instant the run did not reach).
    pub values: Vec<Option<f64>>,
}

/// Flies `sys` from `x0` over `span` once, folding `measures` over its
/// steps (see [`simulate`], which it calls).
pub fn fly_loop<L, I>(
    sys: &mut L,
    integrator: &I,
    x0: L::State,
    span: &Span,
    measures: &Measures<L>,
    run: usize,
) -> RunRecord
where
    L: ClosedLoop,
    I: Integrator,
{
    let mut accs: Vec<Acc> = measures
        .cols
        .iter()
        .map(|(_, fold, _)| Acc::new(*fold, span))
        .collect();
    fly_folding(
        sys,
        integrator,
        x0,
        span,
        run,
        &mut accs,
        |s, accs| {
            for (a, (_, _, f)) in accs.iter_mut().zip(&measures.cols) {
                if a.reads(s.k) {
                    a.step(f(s), span.h);
                }
            }
        },
        |s| measures.lost.as_ref().is_some_and(|lost| lost(s)),
    )
}

/// What each run yields from one typed closure a step: `channels(step)`
/// returns the `K` channels, each folded as its [`Fold`]. The same columns
/// as [`Measures`], compiled into the flight's own loop (no call through a
/// pointer a column a step): the fast form for a campaign whose steps are
/// cheap. A loss criterion stops a run as [`Measures::lost_when`] does.
pub struct Channels<F, G, const K: usize> {
    names: [String; K],
    folds: [Fold; K],
    channels: F,
    lost: G,
}

/// When a run is lost: any `Fn(&Step) -> bool`, or [`Never`].
pub trait LossCriterion<L: ClosedLoop + ?Sized> {
    /// Whether the run is lost at this step.
    fn lost(&self, s: &Step<'_, L>) -> bool;
}

impl<L: ClosedLoop + ?Sized, G: Fn(&Step<'_, L>) -> bool> LossCriterion<L> for G {
    #[inline(always)]
    fn lost(&self, s: &Step<'_, L>) -> bool {
        self(s)
    }
}

/// No loss criterion: every run flies its whole span.
#[derive(Clone, Copy, Debug, Default)]
pub struct Never;

impl<L: ClosedLoop + ?Sized> LossCriterion<L> for Never {
    #[inline(always)]
    fn lost(&self, _: &Step<'_, L>) -> bool {
        false
    }
}

impl<F, const K: usize> Channels<F, Never, K> {
    /// The channels `channels(step)`, named `names`, folded `folds`.
    pub fn new(names: [&str; K], folds: [Fold; K], channels: F) -> Self {
        Channels {
            names: names.map(str::to_owned),
            folds,
            channels,
            lost: Never,
        }
    }
}

impl<F, G, const K: usize> Channels<F, G, K> {
    /// Stops a run at the first step where `lost` holds (see
    /// [`Measures::lost_when`]).
    pub fn lost_when<H>(self, lost: H) -> Channels<F, H, K> {
        Channels {
            names: self.names,
            folds: self.folds,
            channels: self.channels,
            lost,
        }
    }

    /// The names of the columns, in order.
    pub fn names(&self) -> Vec<&str> {
        self.names.iter().map(String::as_str).collect()
    }
}

impl<F, G, const K: usize> core::fmt::Debug for Channels<F, G, K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Channels")
            .field("names", &self.names)
            .field("folds", &self.folds)
            .finish_non_exhaustive()
    }
}

/// What a campaign of loops `L` records of each run: [`Measures`] (boxed
/// columns) or [`Channels`] (one typed closure).
pub trait Measure<L: ClosedLoop>: Sync {
    /// The names of the columns, in order.
    fn columns(&self) -> Vec<&str>;
    /// Flies `sys` from `x0` over `span`, run `run`, folding the columns.
    fn fly<I: Integrator>(
        &self,
        sys: &mut L,
        integrator: &I,
        x0: L::State,
        span: &Span,
        run: usize,
    ) -> RunRecord;
}

impl<L: ClosedLoop> Measure<L> for Measures<L> {
    fn columns(&self) -> Vec<&str> {
        self.names()
    }
    fn fly<I: Integrator>(
        &self,
        sys: &mut L,
        integrator: &I,
        x0: L::State,
        span: &Span,
        run: usize,
    ) -> RunRecord {
        fly_loop(sys, integrator, x0, span, self, run)
    }
}

impl<L, F, G, const K: usize> Measure<L> for Channels<F, G, K>
where
    L: ClosedLoop,
    F: Fn(&Step<'_, L>) -> [f64; K] + Sync,
    G: LossCriterion<L> + Sync,
{
    fn columns(&self) -> Vec<&str> {
        self.names()
    }
    fn fly<I: Integrator>(
        &self,
        sys: &mut L,
        integrator: &I,
        x0: L::State,
        span: &Span,
        run: usize,
    ) -> RunRecord {
        let mut accs = self.folds.map(|f| Acc::new(f, span));
        fly_folding(
            sys,
            integrator,
            x0,
            span,
            run,
            &mut accs,
            |s, accs| {
                for (a, v) in accs.iter_mut().zip((self.channels)(s)) {
                    if a.reads(s.k) {
                        a.step(v, span.h);
                    }
                }
            },
            |s| self.lost.lost(s),
        )
    }
}

/// Flies the runs of `plan`'s shard, each the loop and start that
/// `make(run, rng)` builds from the run's own stream, folding `measures`
/// over its flight ([`fly_loop`]), and hands each run's record to `sink` in
/// run order (see [`fly`](super::fly): threads, constant memory, cancel).
///
/// # Errors
/// As [`fly`](super::fly): a bad plan, the first run whose `make` or
/// `sink` failed, or an interruption.
pub fn fly_loops<L, I, E, M>(
    plan: &Plan,
    span: &Span,
    integrator: &I,
    measures: &impl Measure<L>,
    make: M,
    mut sink: impl FnMut(&RunRecord) -> Result<(), E>,
) -> Result<Report, CampaignError<E>>
where
    L: ClosedLoop,
    I: Integrator + Sync,
    E: Send,
    M: Fn(usize, &mut ChaCha8Rng) -> Result<(L, L::State), E> + Sync,
{
    fly(
        plan,
        |i, rng| {
            let (mut sys, x0) = make(i, rng)?;
            Ok(measures.fly(&mut sys, integrator, x0, span, i))
        },
        |_, r| sink(&r),
    )
}

/// An uncontrolled system as a [`ClosedLoop`] (no control, no preview):
/// a campaign of [`Dynamics`] alone, such as a plant's free response.
#[derive(Clone, Copy, Debug)]
pub struct Autonomous<D>(pub D);

impl<D: Dynamics> ClosedLoop for Autonomous<D> {
    type State = D::State;
    type Control = ();
    type Sample = D::Sample;
    type Preview = ();
    #[inline(always)]
    fn sample(&self, t: f64) -> D::Sample {
        self.0.sample(t)
    }
    #[inline(always)]
    fn sample_between(&self, t: f64, start: &D::Sample) -> D::Sample {
        self.0.sample_between(t, start)
    }
    #[inline(always)]
    fn preview(&self, _t: f64) {}
    #[inline(always)]
    fn control(&mut self, _t: f64, _s: &D::Sample, _p: &(), _x: &D::State, _h: f64) {}
    #[inline(always)]
    fn derivative(&self, s: &D::Sample, x: &D::State, _u: &()) -> D::State {
        self.0.derivative(s, x)
    }
}
