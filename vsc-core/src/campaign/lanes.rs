//! Campaigns flown in lanes: a family of loops generic over the scalar
//! ([`Dispersed`]), flown [`LANES`] runs at a time in one
//! [`Lanes`]`<LANES>` loop on the widest vector unit
//! ([`fly_dispersed`]).
//!
//! IEEE addition, multiplication, division and square root are exact per
//! lane, and Rust fuses no multiply-add, so a lane's numbers are those of
//! its run flown alone in `f64`: a campaign's records are the same, bit for
//! bit, for every lane count, thread count and shard (the tests hold it).
//! A run's own stream draws its parameters ([`run_rng`]), so a group's
//! other runs change nothing of it.
//!
//! ```
//! use vsc_core::campaign::rand::Rng;
//! use vsc_core::campaign::{fly_dispersed, Autonomous, ChaCha8Rng, CsvSink, Dispersed, Fold, Plan};
//! use vsc_core::nalgebra::SVector;
//! use vsc_core::scalar::{convert, Real};
//! use vsc_core::sim::{Dynamics, Rk4, Span, Step};
//!
//! /// x' = -k x + 1 over any scalar: one run in f64, eight in Lanes<8>.
//! struct Lag<T> {
//!     k: T,
//! }
//! impl<T: Real> Dynamics for Lag<T> {
//!     type State = SVector<T, 1>;
//!     type Sample = ();
//!     fn sample(&self, _t: f64) {}
//!     fn derivative(&self, _: &(), x: &SVector<T, 1>) -> SVector<T, 1> {
//!         SVector::<T, 1>::new(-self.k * x[0] + convert::<f64, T>(1.0))
//!     }
//! }
//!
//! /// The runs: k uniform on [1, 2); the final x (1/k) and its peak.
//! struct Lags;
//! impl Dispersed<2> for Lags {
//!     type Draw = f64;
//!     type Error = std::io::Error;
//!     type Loop<T: Real> = Autonomous<Lag<T>>;
//!     fn names(&self) -> [&str; 2] {
//!         ["x_end", "x_peak"]
//!     }
//!     fn folds(&self) -> [Fold; 2] {
//!         [Fold::Final, Fold::Peak]
//!     }
//!     fn draw(&self, _run: usize, rng: &mut ChaCha8Rng) -> std::io::Result<f64> {
//!         Ok(rng.random_range(1.0..2.0))
//!     }
//!     fn build<T: Real>(&self, k: &[&f64]) -> (Autonomous<Lag<T>>, SVector<T, 1>) {
//!         (Autonomous(Lag { k: T::from_lanes(|l| *k[l]) }), SVector::zeros())
//!     }
//!     fn channels<T: Real>(&self, s: &Step<'_, Autonomous<Lag<T>>>) -> [T; 2] {
//!         [s.x[0], s.x[0]]
//!     }
//! }
//!
//! let plan = Plan { runs: 20, seed: 7, ..Plan::default() };
//! let span = Span { t0: 0.0, h: 0.01, steps: 2000 };
//! let csv = |lanes| {
//!     let mut sink = CsvSink::with_columns(Vec::new(), &Lags.names());
//!     fly_dispersed(&plan, &span, &Rk4, &Lags, lanes, |r| sink.write(r)).unwrap();
//!     String::from_utf8(sink.finish().unwrap()).unwrap()
//! };
//! // Eight lanes at a time or one by one: the same bytes.
//! assert_eq!(csv(8), csv(1));
//! ```

use crate::scalar::{Lanes, Mask, Real};
use crate::sim::{on_lanes_unit, simulate, ClosedLoop, Flow, Integrator, Span, Step, LANES};

use super::measures::Acc;
use super::{fly_groups, run_rng, CampaignError, ChaCha8Rng, Fold, Plan, PlanError, Report, RunRecord};

/// A campaign's runs as one family of loops generic over the scalar: each
/// run draws its parameters ([`Dispersed::draw`]), and
/// [`Dispersed::build`] makes the loop of one draw (`T = f64`) or of
/// [`LANES`] draws at once (`T = Lanes<LANES>`, lane `l` from `draws[l]`).
/// Each run yields the `K` channels of [`Dispersed::channels`], folded as
/// [`Dispersed::folds`] says, up to the end of the span or the first step
/// where [`Dispersed::lost`] holds for its lane.
///
/// The loop's arithmetic must act lane by lane (the framework's blocks
/// do: a branch on a value is a [`Real::select`]), so that a lane's flight
/// is its run's.
pub trait Dispersed<const K: usize>: Sync {
    /// One run's drawn parameters.
    type Draw;
    /// Why a run cannot be drawn or built.
    type Error: Send;
    /// The loop of scalar `T`.
    type Loop<T: Real>: ClosedLoop;

    /// The names of the `K` columns, in order.
    fn names(&self) -> [&str; K];

    /// How each column folds its channel over a run.
    fn folds(&self) -> [Fold; K];

    /// Run `run`'s parameters, from its own stream `rng`
    /// ([`run_rng`]`(seed, run)`).
    ///
    /// # Errors
    /// A draw the user's model refuses (the campaign stops at that run,
    /// every run before it handed to the sink).
    fn draw(&self, run: usize, rng: &mut ChaCha8Rng) -> Result<Self::Draw, Self::Error>;

    /// The loop and its start for the draws `draws` (`T::LANES` of them:
    /// lane `l` flies `draws[l]`).
    fn build<T: Real>(&self, draws: &[&Self::Draw]) -> (Self::Loop<T>, <Self::Loop<T> as ClosedLoop>::State);

    /// The `K` channels at one step.
    fn channels<T: Real>(&self, s: &Step<'_, Self::Loop<T>>) -> [T; K];

    /// The lanes lost at this step (default: none; a run then flies its
    /// whole span).
    fn lost<T: Real>(&self, s: &Step<'_, Self::Loop<T>>) -> T::Mask {
        let _ = s;
        T::Mask::splat(false)
    }
}

/// Flies the runs of `plan`'s shard of the family `family`, `lanes` runs at
/// a time (1: one by one in `f64`; 2 to [`LANES`]: in one
/// `Lanes<LANES>` loop, the spare lanes flying copies of the group's last
/// run, whose results are dropped; 0: [`best_lanes`](crate::sim::best_lanes)),
/// and hands each run's record to `sink` in run order (see
/// [`fly`](super::fly): threads, constant memory, cancel). The records
/// are the same, bit for bit, for every `lanes`, thread count and shard.
///
/// On a CPU (or under a [`DISPATCH_ENV`](crate::sim::DISPATCH_ENV) cap)
/// below AVX2, an optimised x86-64 build holds no copy of the lanes
/// ([`on_lanes_unit`]): the groups fly one by one, with the same records.
///
/// # Errors
/// As [`fly`](super::fly): a bad plan or `lanes` ([`CampaignError::Plan`]
/// naming `lanes`), the first run whose draw or sink failed (every run
/// before it handed to the sink), or an interruption.
pub fn fly_dispersed<D, I, E, const K: usize>(
    plan: &Plan,
    span: &Span,
    integrator: &I,
    family: &D,
    lanes: usize,
    mut sink: impl FnMut(&RunRecord) -> Result<(), E>,
) -> Result<Report, CampaignError<E>>
where
    D: Dispersed<K>,
    I: Integrator + Sync,
    E: Send + From<D::Error>,
{
    let lanes = if lanes == 0 {
        crate::sim::best_lanes()
    } else {
        lanes
    };
    if lanes > LANES {
        return Err(PlanError {
            field: "lanes",
            value: lanes.to_string(),
            expected: "0 (the best for this build) or 1 to 8",
        }
        .into());
    }
    fly_groups(
        plan,
        lanes,
        |runs| {
            // Each run's draw from its own stream; a refused draw ends the
            // group at that run (the runs before it fly).
            let mut draws = Vec::with_capacity(runs.len());
            let mut refused = None;
            for i in runs.clone() {
                match family.draw(i, &mut run_rng(plan.seed, i as u64)) {
                    Ok(d) => draws.push(d),
                    Err(e) => {
                        refused = Some(E::from(e));
                        break;
                    }
                }
            }
            let mut out: Vec<Result<RunRecord, E>> = Vec::with_capacity(runs.len());
            if !draws.is_empty() {
                let draws: Vec<&D::Draw> = draws.iter().collect();
                out.extend(
                    fly_group(family, integrator, span, runs.start, &draws)
                        .into_iter()
                        .map(Ok),
                );
            }
            if let Some(e) = refused {
                out.push(Err(e));
            }
            // Runs after a refused one are never handed to the sink (it
            // stops at the refusal): their places hold nothing new.
            while out.len() < runs.len() {
                out.push(Ok(RunRecord {
                    run: runs.start + out.len(),
                    lost_at: None,
                    values: Vec::new(),
                }));
            }
            Ok::<_, E>(out)
        },
        |_, r| sink(&r?),
    )
}

/// The records of the runs `first ..` of `draws`: in lanes where there are
/// several and this build holds a copy of the lanes for this CPU, one by
/// one otherwise. The one call of the lane flight for the family `D` (see
/// [`on_lanes_unit`]).
#[inline(never)]
fn fly_group<D, I, const K: usize>(
    family: &D,
    integrator: &I,
    span: &Span,
    first: usize,
    draws: &[&D::Draw],
) -> Vec<RunRecord>
where
    D: Dispersed<K>,
    I: Integrator,
{
    if draws.len() > 1 {
        let lanes: [&D::Draw; LANES] = core::array::from_fn(|l| draws[l.min(draws.len() - 1)]);
        if let Some(mut records) =
            on_lanes_unit(|| fly_in::<Lanes<LANES>, D, I, K>(family, integrator, span, first, &lanes))
        {
            records.truncate(draws.len());
            return records;
        }
    }
    draws
        .iter()
        .enumerate()
        .flat_map(|(j, d)| fly_in::<f64, D, I, K>(family, integrator, span, first + j, &[*d]))
        .collect()
}

/// Flies one loop of `T::LANES` lanes (lane `l`: run `first + l`, draw
/// `draws[l]`), folding each lane's channels until its loss or the span's
/// end; stops when every lane is lost.
#[inline(always)]
fn fly_in<T: Real, D: Dispersed<K>, I: Integrator, const K: usize>(
    family: &D,
    integrator: &I,
    span: &Span,
    first: usize,
    draws: &[&D::Draw],
) -> Vec<RunRecord> {
    let n = T::LANES;
    debug_assert_eq!(draws.len(), n);
    let (mut sys, x0) = family.build::<T>(draws);
    let folds = family.folds();
    let mut accs: Vec<[Acc; K]> = (0..n).map(|_| folds.map(|f| Acc::new(f, span))).collect();
    let mut lost_at: Vec<Option<f64>> = vec![None; n];
    let mut observed = vec![0usize; n];
    let mut live = n;
    simulate(&mut sys, integrator, x0, span, |s| {
        let values = family.channels(s);
        let lost = family.lost(s);
        for l in 0..n {
            if lost_at[l].is_some() {
                continue;
            }
            observed[l] += 1;
            for (a, v) in accs[l].iter_mut().zip(&values) {
                if a.reads(s.k) {
                    a.step(v.lane(l), span.h);
                }
            }
            if lost.lane(l) {
                lost_at[l] = Some(s.t);
                live -= 1;
            }
        }
        if live == 0 {
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    (0..n)
        .map(|l| RunRecord {
            run: first + l,
            lost_at: lost_at[l],
            values: accs[l].iter().map(|a| a.value(observed[l])).collect(),
        })
        .collect()
}
