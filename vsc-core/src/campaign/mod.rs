//! Dispersion campaigns for any loop (feature `campaign`): many runs of a
//! closed loop, each with its own draw of the uncertain parameters, flown
//! on threads and handed to a streaming sink in run order.
//!
//! A campaign of `runs` runs with seed `s` is the runs `0 .. runs`; run `i`
//! draws its parameters from its own random stream, [`run_rng`]`(s, i)`
//! (ChaCha8 seeded by `s`, on stream `i`), so that its numbers depend on
//! `(s, i)` only: not on the threads, on the shards, nor on the runs before
//! it. A [`Shard`] `k/N` flies the runs `[(k-1) runs / N, k runs / N)`; the
//! shards' outputs, joined in shard order, are the whole campaign's.
//!
//! Three layers, each usable alone:
//! - [`in_order`]: the scheduler. Work items flown on a rayon pool, their
//!   results handed to a writer in item order on the calling thread, with
//!   at most a window of items held ahead of the writer: constant memory in
//!   the runs, and no barrier.
//! - [`fly`]: a [`Plan`] (runs, seed, shard, threads) and a closure
//!   `(run, rng) -> result`; results reach `sink(run, result)` in run order.
//!   A cancel token around the call ([`Cancel::scope`]) stops it
//!   ([`CampaignError::Interrupted`]).
//! - [`fly_loops`]: the same for closed loops: `make(run, rng)` builds run
//!   `i`'s loop and start, [`Measures`] says what each run yields (peaks,
//!   RMS, integrals, final values, samples at instants, and a loss
//!   criterion that stops a run and keeps its measures up to the loss), and
//!   [`CsvSink`] writes one row a run as it comes.
//! - [`fly_dispersed`]: the same for a family of loops generic over the
//!   scalar ([`Dispersed`]: a draw a run, the loop of one draw or of
//!   [`LANES`](crate::sim::LANES) draws, typed channels and a loss
//!   criterion a lane), flown eight runs at a time in one
//!   [`Lanes`](crate::scalar::Lanes) loop on the widest vector unit, with the
//!   bytes of its runs flown one by one.
//! - [`Envelope`]: measures of the runs at a set of instants (the margins
//!   of each dispersed run along its flight, say), summarised as their
//!   percentiles at each instant and the run and instant of each worst case.
//! - [`Manifest`] and [`merge`]: each shard's table described (campaign,
//!   shard, header, rows, SHA-256, the caller's fingerprint) and a set of
//!   shards verified and joined into the whole campaign's table.
//!
//! ```
//! use vsc_core::campaign::rand::Rng;
//! use vsc_core::campaign::{fly_loops, Autonomous, CsvSink, Measures, Plan};
//! use vsc_core::nalgebra::SVector;
//! use vsc_core::sim::{Dynamics, Rk4, Span};
//!
//! /// x' = -k x + 1: the final x is 1/k.
//! struct Lag {
//!     k: f64,
//! }
//! impl Dynamics for Lag {
//!     type State = SVector<f64, 1>;
//!     type Sample = ();
//!     fn sample(&self, _t: f64) {}
//!     fn derivative(&self, _: &(), x: &SVector<f64, 1>) -> SVector<f64, 1> {
//!         SVector::<f64, 1>::new(-self.k * x[0] + 1.0)
//!     }
//! }
//!
//! let plan = Plan { runs: 100, seed: 7, ..Plan::default() };
//! let span = Span { t0: 0.0, h: 0.01, steps: 1000 };
//! let measures = Measures::<Autonomous<Lag>>::new()
//!     .final_value("x_end", |s| s.x[0])
//!     .at("x_at_1s", 1.0, |s| s.x[0]);
//! let mut csv = CsvSink::new(Vec::new(), &measures);
//! let report = fly_loops(&plan, &span, &Rk4, &measures, |_run, rng| {
//!     let k = rng.random_range(1.0..2.0);
//!     Ok::<_, std::io::Error>((Autonomous(Lag { k }), SVector::<f64, 1>::zeros()))
//! }, |r| csv.write(r))
//! .unwrap();
//! assert_eq!(report.runs, 100);
//! let text = String::from_utf8(csv.finish().unwrap()).unwrap();
//! assert_eq!(text.lines().count(), 101);
//! assert!(text.starts_with("run,lost_at,x_end,x_at_1s\n0,,"));
//! ```

mod envelope;
mod lanes;
mod measures;
mod schedule;
mod shards;
mod sink;

pub use envelope::{
    percentile, rank_correlation, Distribution, Envelope, EnvelopeError, InstantSummary, Summary, Worse,
    WorstCase,
};
pub use lanes::{fly_dispersed, Dispersed};
pub use measures::{
    fly_loop, fly_loops, peak, Autonomous, Channels, Fold, LossCriterion, Measure, Measures, Never, RunRecord,
};
pub use schedule::in_order;
pub use shards::{hex, merge, sha256_hex, Manifest, MergeError, MANIFEST_FORMAT};
pub use sink::CsvSink;

/// The random-number crate the draws use (`rng.random_range(a..b)` needs
/// its [`Rng`](rand::Rng) trait in scope).
pub use rand;
/// The generator of every run's stream.
pub use rand_chacha::ChaCha8Rng;

use core::ops::Range;
use std::time::{Duration, Instant};

use rand::SeedableRng;

use crate::sim::cancel::Cancel;

/// The most runs a campaign takes (so that every index fits the streams
/// and the counts the front ends print).
pub const MAX_RUNS: usize = 1_000_000_000;

/// The most worker threads a campaign takes.
pub const MAX_THREADS: usize = 256;

/// Runs a worker may fly ahead of the first run not yet handed to the
/// sink, per thread: the window of [`in_order`] that [`fly`] uses.
pub const CHUNK_PER_THREAD: usize = 32;

/// The random stream of run `run` of a campaign of seed `seed`: ChaCha8
/// seeded by `seed` (`seed_from_u64`), on stream `run`. A run draws only
/// from its own stream, so its draw is the same in any shard, thread or
/// order.
pub fn run_rng(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// Shard `k` of `n` (1-based, as `k/N` on a command line): the runs
/// `[(k-1) runs / n, k runs / n)`. The shards `1/n .. n/n` cover every run
/// once, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Shard {
    k: usize,
    n: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Shard::WHOLE
    }
}

impl Shard {
    /// The whole campaign, `1/1`.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Shard `k` of `n`.
    ///
    /// # Errors
    /// [`PlanError`] naming `shard` unless `1 <= k <= n`.
    pub fn new(k: usize, n: usize) -> Result<Self, PlanError> {
        if n == 0 || k == 0 || k > n {
            return Err(PlanError {
                field: "shard",
                value: format!("{k}/{n}"),
                expected: "k/N with 1 <= k <= N",
            });
        }
        Ok(Shard { k, n })
    }

    /// Its number `k` (1-based).
    pub fn k(&self) -> usize {
        self.k
    }

    /// The number of shards `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The runs of this shard of a campaign of `runs` runs (computed
    /// without overflow).
    pub fn range(&self, runs: usize) -> Range<usize> {
        let at = |j: usize| ((j as u128 * runs as u128) / self.n as u128) as usize;
        at(self.k - 1)..at(self.k)
    }
}

/// `[k, N]`, as a manifest stores a shard.
impl From<Shard> for [usize; 2] {
    fn from(s: Shard) -> Self {
        [s.k, s.n]
    }
}

impl core::str::FromStr for Shard {
    type Err = PlanError;

    /// Parses `k/N`.
    fn from_str(s: &str) -> Result<Self, PlanError> {
        let bad = || PlanError {
            field: "shard",
            value: s.to_owned(),
            expected: "k/N with 1 <= k <= N, e.g. 2/8",
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(k, n).map_err(|_| bad())
    }
}

impl core::fmt::Display for Shard {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// What a campaign flies: its runs, seed, shard and threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// Runs of the whole campaign (1 to [`MAX_RUNS`]).
    pub runs: usize,
    /// The seed of every run's stream ([`run_rng`]).
    pub seed: u64,
    /// The shard this call flies.
    pub shard: Shard,
    /// Worker threads (0: one per core; at most [`MAX_THREADS`]).
    pub threads: usize,
}

impl Default for Plan {
    /// One run, seed 0, the whole campaign, one thread per core.
    fn default() -> Self {
        Plan {
            runs: 1,
            seed: 0,
            shard: Shard::WHOLE,
            threads: 0,
        }
    }
}

impl Plan {
    /// Checks the plan.
    ///
    /// # Errors
    /// [`PlanError`] naming `runs` or `threads` out of range.
    pub fn check(&self) -> Result<(), PlanError> {
        if self.runs == 0 || self.runs > MAX_RUNS {
            return Err(PlanError {
                field: "runs",
                value: self.runs.to_string(),
                expected: "1 to 1 000 000 000",
            });
        }
        check_threads(self.threads)
    }

    /// The runs this plan's shard flies.
    pub fn range(&self) -> Range<usize> {
        self.shard.range(self.runs)
    }
}

/// `threads` within 0 to [`MAX_THREADS`].
fn check_threads(threads: usize) -> Result<(), PlanError> {
    if threads > MAX_THREADS {
        return Err(PlanError {
            field: "threads",
            value: threads.to_string(),
            expected: "0 (one per core) to 256",
        });
    }
    Ok(())
}

/// A [`Plan`] field out of range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the campaign's {field} = {value}: must be {expected}")]
pub struct PlanError {
    /// The field (`runs`, `threads`, `shard`).
    pub field: &'static str,
    /// Its value, as given.
    pub value: String,
    /// What it takes.
    pub expected: &'static str,
}

/// Why a campaign stopped.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError<E> {
    /// A plan field out of range (nothing was flown).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Run `run` (or the sink, handed it) failed; the runs before it were
    /// handed to the sink.
    #[error("run {run}: {source}")]
    Run {
        /// The run.
        run: usize,
        /// What its closure or the sink returned.
        source: E,
    },
    /// The caller's cancel token was cancelled; the runs before were
    /// handed to the sink.
    #[error("the campaign was interrupted")]
    Interrupted,
    /// The thread pool could not be built.
    #[error("cannot start the campaign's threads: {0}")]
    ThreadPool(rayon::ThreadPoolBuildError),
}

/// What a campaign flew.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Runs flown (this shard's).
    pub runs: usize,
    /// Worker threads.
    pub threads: usize,
    /// Time from the first run started to the last handed to the sink.
    pub elapsed: Duration,
}

/// The rayon pool of `threads` workers (0: one per core).
///
/// # Errors
/// [`CampaignError::Plan`] for more than [`MAX_THREADS`];
/// [`CampaignError::ThreadPool`] if it cannot be built.
pub fn pool<E>(threads: usize) -> Result<rayon::ThreadPool, CampaignError<E>> {
    check_threads(threads)?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(CampaignError::ThreadPool)
}

/// Flies the runs of `plan`'s shard on its threads: `fly(i, rng)` gives run
/// `i`'s result from its own stream `rng` = [`run_rng`]`(seed, i)`, and
/// `sink(i, result)` gets them in run order on the calling thread, while
/// the workers fly on (at most [`CHUNK_PER_THREAD`] runs a thread ahead of
/// the sink: constant memory in the runs). The results do not depend on
/// the threads or the shards.
///
/// Flown inside a [`Cancel::scope`], the campaign stops at that token's
/// cancellation (every flight of the framework checks it): no run starts,
/// the runs being flown are dropped.
///
/// # Errors
/// [`CampaignError::Plan`] for a bad plan (nothing flown);
/// [`CampaignError::Run`] for the first run, in run order, whose closure or
/// sink failed (the runs before it were handed to the sink);
/// [`CampaignError::Interrupted`].
///
/// # Panics
/// A panic of `fly` is resumed on the calling thread once every worker
/// has stopped.
pub fn fly<R: Send, E: Send>(
    plan: &Plan,
    fly: impl Fn(usize, &mut ChaCha8Rng) -> Result<R, E> + Sync,
    sink: impl FnMut(usize, R) -> Result<(), E>,
) -> Result<Report, CampaignError<E>> {
    fly_groups(
        plan,
        1,
        |runs| runs.map(|i| fly(i, &mut run_rng(plan.seed, i as u64))).collect(),
        sink,
    )
}

/// [`fly`] in groups of `size` consecutive runs (the last may be
/// shorter), for a caller that flies several runs at once, such as in
/// the lanes of one register: `fly_group(runs)` gives the results of the
/// runs `runs`, in order (drawing each from its own [`run_rng`]), and
/// `sink(i, result)` gets them in run order. A group's error is reported
/// as that of its first run.
///
/// # Errors
/// As [`fly`]; [`CampaignError::Plan`] naming `size` for 0.
///
/// # Panics
/// A panic of `fly_group` is resumed on the calling thread once every
/// worker has stopped; a group that gives other than one result a run is
/// a programming error, which panics.
pub fn fly_groups<R: Send, E: Send>(
    plan: &Plan,
    size: usize,
    fly_group: impl Fn(Range<usize>) -> Result<Vec<R>, E> + Sync,
    mut sink: impl FnMut(usize, R) -> Result<(), E>,
) -> Result<Report, CampaignError<E>> {
    plan.check()?;
    if size == 0 {
        return Err(PlanError {
            field: "group size",
            value: "0".into(),
            expected: "at least 1 run a group",
        }
        .into());
    }
    let pool = pool(plan.threads)?;
    let range = plan.range();
    let cancel = Cancel::current().unwrap_or_default();
    // At most a window of runs flown ahead of the first one not yet in the
    // sink: constant memory, and no barrier.
    let window = (CHUNK_PER_THREAD * pool.current_num_threads()).div_ceil(size) * size;
    let first = |g: usize| range.start + g * size;
    let start = Instant::now();
    let one = |g: usize| {
        let runs = first(g)..(first(g) + size).min(range.end);
        if cancel.is_cancelled() {
            return Err(CampaignError::Interrupted);
        }
        let r = cancel.scope(|| fly_group(runs.clone()));
        if cancel.is_cancelled() {
            return Err(CampaignError::Interrupted);
        }
        let r = r.map_err(|source| CampaignError::Run {
            run: runs.start,
            source,
        })?;
        assert_eq!(
            r.len(),
            runs.len(),
            "fly_groups: one result a run of the group {runs:?}"
        );
        Ok((runs.start, r))
    };
    in_order(
        &pool,
        range.len().div_ceil(size),
        first,
        window,
        one,
        |(start, rs)| {
            rs.into_iter().enumerate().try_for_each(|(k, r)| {
                sink(start + k, r).map_err(|source| CampaignError::Run {
                    run: start + k,
                    source,
                })
            })
        },
    )?;
    Ok(Report {
        runs: range.len(),
        threads: pool.current_num_threads(),
        elapsed: start.elapsed(),
    })
}
