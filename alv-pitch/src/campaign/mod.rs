//! Monte Carlo dispersion campaigns (the parameter sweeps are
//! [`crate::sweep`]).
//!
//! A campaign flies `runs` dispersed truth models (see [`crate::dispersion`]) against
//! each chosen autopilot, which keeps designing from the nominal coefficients. Run `i`
//! depends only on `(seed, i)`; runs execute in parallel (rayon) in chunks, and each
//! chunk's rows are written in index order as it completes, so the outputs do not depend
//! on the thread count and the memory does not grow with the runs.
//!
//! # The directory
//! A campaign directory holds `campaign.json` (the [`Manifest`]: what was run, a SHA-256
//! fingerprint of the scenario, the rows and the SHA-256 of each data file), `runs.csv`
//! (one row per run and law: the metrics and the draw) and `traces.csv` (theta_e in deg
//! every [`TRACE_DT`] s, one named column a sample, see [`traces_header`]), and, once complete, `summary.json`, `envelope.{svg,png}` (p5-p95 of
//! theta_e(t)) and `histogram.{svg,png}` (of max |theta_e|). It is written as a set
//! ([`crate::output::DirectorySet`]): in a temporary sibling under a lock, moved into place
//! when complete.
//!
//! # Shards
//! Shard `k/N` (`1 <= k <= N`, as cargo-nextest's `--partition count:k/N`) holds the runs
//! `[(k-1) n / N, k n / N)` and no summary. [`merge`] verifies every shard (the manifest,
//! each file's checksum, every row: width, index, law, order, no gap or repeat) while it
//! streams the rows in run order into the merged files, and finalizes by the same code as an
//! unsharded campaign, so the result is the same byte for byte.
//!
//! # Memory
//! Nothing is held per run: rows stream to the files in chunks of [`CHUNK_PER_THREAD`]
//! runs a thread; the summary's percentiles are exact order statistics found by a radix
//! selection in a few passes over the written files ([`summary`]), with a fixed memory.

mod files;
pub mod summary;

use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dispersion::Draw;
use crate::error::{Error, InputError};
use crate::output::{push_row, DirectorySet};
use crate::study::{Law, Study};

pub use files::merge;

/// The prefix of the sample columns of `traces.csv`.
const TRACE_COLUMN: &str = "theta_e_deg_at_";

/// The header of `traces.csv` for `samples` samples every [`TRACE_DT`] s:
/// `index,law,theta_e_deg_at_0s,theta_e_deg_at_0.5s,...` (one named column
/// per sample time; a run lost before the end leaves the later fields
/// empty, so that every row has the header's width).
pub fn traces_header(samples: usize) -> String {
    let mut h = String::from("index,law");
    for k in 0..samples {
        let t = k as f64 * TRACE_DT;
        h.push(',');
        h.push_str(TRACE_COLUMN);
        // Shortest form: 0, 0.5, 1, 1.5, ...
        let text = format!("{t:?}");
        h.push_str(text.strip_suffix(".0").unwrap_or(&text));
        h.push('s');
    }
    h.push('\n');
    h
}

/// Whether `line` is a header [`traces_header`] writes (any sample count).
pub(crate) fn is_traces_header(line: &str) -> bool {
    let fields: Vec<&str> = line.trim_end().split(',').collect();
    fields.len() > 2
        && fields[..2] == ["index", "law"]
        && traces_header(fields.len() - 2).trim_end() == line.trim_end()
}

/// The number of trace samples of a flight of `study`.
pub(crate) fn trace_samples(study: &Study) -> usize {
    let every = (TRACE_DT / study.scenario.integrator.dt).round().max(1.0) as usize;
    study.span().steps / every + 1
}

/// Spacing of the recorded theta_e traces, s.
pub const TRACE_DT: f64 = 0.5;

/// The format of `campaign.json` written by this version.
pub const FORMAT: u32 = 2;

/// The largest number of runs of a campaign.
pub const MAX_RUNS: usize = 10_000_000;

/// The most worker threads.
pub const MAX_THREADS: usize = 256;

/// Runs a thread flies between two writes of the rows: the rows of at most
/// `CHUNK_PER_THREAD x threads` runs are in memory at once.
pub const CHUNK_PER_THREAD: usize = 32;

/// What a campaign runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Campaign {
    /// The laws flown, each run once by each, in this order.
    pub laws: Vec<Law>,
    /// Number of runs of the whole campaign.
    pub runs: usize,
    /// The seed.
    pub seed: u64,
    /// This directory's shard `[k, N]`, `1 <= k <= N` (`[1, 1]` for a whole campaign).
    pub shard: [usize; 2],
}

/// The runs `[(k-1) n / N, k n / N)` of shard `k/N` (computed without overflow).
pub fn shard_range(runs: usize, [k, n]: [usize; 2]) -> std::ops::Range<usize> {
    let at = |j: usize| ((j as u128 * runs as u128) / n.max(1) as u128) as usize;
    at(k.saturating_sub(1))..at(k)
}

impl Campaign {
    /// The run indices of this shard.
    pub fn range(&self) -> std::ops::Range<usize> {
        shard_range(self.runs, self.shard)
    }

    /// Whether this is a whole campaign (one shard).
    pub fn is_whole(&self) -> bool {
        self.shard == [1, 1]
    }
}

/// `campaign.json`: what a directory holds and how to check it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: u32,
    /// `"monte-carlo"`.
    pub kind: String,
    /// The laws.
    pub laws: Vec<Law>,
    /// Runs of the whole campaign.
    pub runs: usize,
    /// The seed.
    pub seed: u64,
    /// `[k, N]`, 1-based.
    pub shard: [usize; 2],
    /// The run indices `[first, end)` of this directory.
    pub range: [usize; 2],
    /// SHA-256 of the scenario's canonical TOML.
    pub scenario: String,
    /// Data rows of `runs.csv` and `traces.csv`.
    pub rows: usize,
    /// SHA-256 of `runs.csv`.
    pub runs_sha256: String,
    /// SHA-256 of `traces.csv`.
    pub traces_sha256: String,
}

const KIND: &str = "monte-carlo";

/// The fingerprint of a scenario: the SHA-256 of its canonical TOML.
pub fn fingerprint(s: &crate::Scenario) -> String {
    files::hex(&files::sha256(toml::to_string(s).unwrap_or_default().as_bytes()))
}

/// Parses `k/N` with `1 <= k <= N`.
///
/// # Errors
/// [`InputError::Field`] naming `--shard`.
pub fn parse_shard(s: &str) -> Result<[usize; 2], InputError> {
    let bad = || InputError::Field {
        field: "--shard".into(),
        value: s.into(),
        allowed: "k/N with 1 <= k <= N (shards are numbered from 1)".into(),
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok([k, n])
}

fn laws(c: &Campaign) -> Result<Vec<Law>, InputError> {
    if c.laws.is_empty() {
        return Err(InputError::Field {
            field: "--law".into(),
            value: "none".into(),
            allowed: "csm, dsm or both".into(),
        });
    }
    Ok(c.laws.clone())
}

/// Checks the arguments of a campaign alone (before the scenario is read).
///
/// # Errors
/// [`InputError`] naming `--runs`, `--shard`, `--threads` or `--law`.
pub fn check_arguments(c: &Campaign, threads: usize) -> Result<(), InputError> {
    if c.runs == 0 || c.runs > MAX_RUNS {
        return Err(InputError::Field {
            field: "--runs".into(),
            value: c.runs.to_string(),
            allowed: format!("1 to {MAX_RUNS}"),
        });
    }
    let [k, n] = c.shard;
    if k == 0 || k > n || n > c.runs {
        return Err(InputError::Field {
            field: "--shard".into(),
            value: format!("{k}/{n}"),
            allowed: format!("k/N with 1 <= k <= N <= --runs ({})", c.runs),
        });
    }
    if threads > MAX_THREADS {
        return Err(InputError::Field {
            field: "--threads".into(),
            value: threads.to_string(),
            allowed: format!("0 (one per core) to {MAX_THREADS}"),
        });
    }
    laws(c)?;
    Ok(())
}

/// Checks what a campaign would take before anything is allocated or
/// written: its arguments and the extreme draw of the dispersions (a truth
/// model that cannot be flown is refused here, not at run 9 317).
///
/// # Errors
/// [`InputError`] naming the argument or the dispersion.
pub fn check(study: &Study, c: &Campaign, threads: usize) -> Result<(), InputError> {
    check_arguments(c, threads)?;
    let h = study.scenario.integrator.dt;
    if crate::scenario::whole_steps(TRACE_DT, h).is_none() {
        return Err(InputError::field(
            "integrator.dt",
            h,
            &format!("a whole fraction of the campaign's trace spacing {TRACE_DT:?} s (traces.csv names its columns by the time)"),
        ));
    }
    let d = &study.scenario.dispersions;
    for corner in [d.extreme(), d.lightest()] {
        corner
            .apply(&study.scenario)
            .validate()
            .map_err(|e| InputError::Dispersion {
                draw: corner.describe(),
                source: Box::new(e.renamed(
                    "program.table_dt",
                    "dispersions.truth_table_dt (the dispersed truth's program.table_dt)",
                )),
            })?;
    }
    Ok(())
}

/// The files a campaign directory may hold.
pub const CAMPAIGN_FILES: [&str; 8] = [
    "campaign.json",
    "runs.csv",
    "traces.csv",
    "summary.json",
    "envelope.svg",
    "envelope.png",
    "histogram.svg",
    "histogram.png",
];

/// The manifest of a finished campaign in `dir` (which holds campaign
/// files only), if it holds one.
fn finished(dir: &Path) -> Option<Manifest> {
    if !crate::output::holds_only(dir, &CAMPAIGN_FILES) {
        return None;
    }
    crate::output::read_input("manifest", &dir.join("campaign.json"), files::MAX_MANIFEST)
        .ok()
        .and_then(|text| serde_json::from_str::<Manifest>(&text).ok())
        .filter(|m| m.kind == KIND)
}

/// Whether `dir` holds a finished run of the same campaign as `c` on the
/// scenario of fingerprint `scenario`: the same laws, runs, seed, shard and
/// scenario, and nothing else. Only such a directory is replaced without
/// `--force`: rerunning a campaign into its own directory replaces it, but a
/// typo in `--out` or `--shard` never destroys another campaign.
pub fn is_campaign_of(dir: &Path, c: &Campaign, scenario: &str) -> bool {
    finished(dir).is_some_and(|m| {
        m.laws == c.laws
            && m.runs == c.runs
            && m.seed == c.seed
            && m.shard == c.shard
            && m.scenario == scenario
    })
}

/// What a campaign did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Runs flown (each against every law).
    pub runs: usize,
    /// Flights flown (`runs x laws`).
    pub flights: usize,
    /// Threads that flew them.
    pub threads: usize,
    /// Runs flown at once in the lanes of one register (1: scalar).
    pub lanes: usize,
    /// Wall time of the flights and of writing their rows (the summary and
    /// figures excluded).
    pub flying: Duration,
}

impl Report {
    /// Flights a second over [`Report::flying`].
    pub fn flights_per_second(&self) -> f64 {
        self.flights as f64 / self.flying.as_secs_f64().max(1e-12)
    }
}

/// The rows of one run: its `runs.csv` lines and its `traces.csv` lines
/// (one of each per law).
pub type Rows = (String, String);

/// Flies this campaign's shard with `threads` worker threads (0: one per
/// core), calling `progress` after each run and handing the rows of every
/// run to `sink` in index order. The autopilots are designed once; each run
/// builds only what its draw changes (its truth flight, on the grid
/// `dispersions.truth_table_dt`). This is the engine of [`run`] and of the
/// campaign benchmark.
///
/// # Errors
/// [`InputError`] for bad arguments (checked first) or a run whose
/// dispersed truth cannot be flown (naming the run and its draw); what
/// `sink` returns.
pub fn fly(
    study: &Study,
    c: &Campaign,
    threads: usize,
    progress: &(dyn Fn() + Sync),
    sink: impl FnMut(&Rows) -> Result<(), Error>,
) -> Result<Report, Error> {
    fly_in_lanes(study, c, threads, 0, progress, sink)
}

/// The lane counts a campaign can fly in: 1 (the scalar flight), 4 or 8.
pub const LANE_COUNTS: [usize; 3] = [1, 4, 8];

/// The best lane count for this CPU: 4. Measured on this project's machine
/// (AVX2 and AVX-512), 4 lanes on AVX2 fly a DSM campaign 1.6-1.8x faster
/// than the scalar flight, and 8 lanes on AVX-512 are no faster than 4
/// (the per-lane parts, signals and bookkeeping, grow with the lanes, and
/// the core clocks down under AVX-512); docs/campaigns.md has the figures.
/// Without AVX2, 4 lanes of SSE2 still beat the scalar flight.
pub fn best_lanes() -> usize {
    4
}

/// The environment variable that, set to `baseline`, keeps the lanes on the
/// baseline x86-64 code (for profiling under valgrind 3.19, which does not
/// decode every AVX2 instruction LLVM emits, or to compare), and set to
/// `avx2`, at most on AVX2.
pub const DISPATCH_ENV: &str = "ALV_PITCH_DISPATCH";

/// The vector extension [`fly_in_lanes`] dispatches to on this CPU for
/// `lanes` lanes (`"avx512f"`, `"avx2"` or `"baseline"`; see
/// [`DISPATCH_ENV`]).
pub fn dispatch(lanes: usize) -> &'static str {
    let cap = std::env::var_os(DISPATCH_ENV);
    if cap.as_ref().is_some_and(|v| v == "baseline") {
        return "baseline";
    }
    let no_avx512 = cap.is_some_and(|v| v == "avx2");
    #[cfg(target_arch = "x86_64")]
    {
        if lanes >= 8 && !no_avx512 && std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512f";
        }
        if lanes >= 4 && std::arch::is_x86_feature_detected!("avx2") {
            return "avx2";
        }
    }
    "baseline"
}

/// Checks `--lanes`.
///
/// # Errors
/// [`InputError::Field`] naming `--lanes`.
pub fn check_lanes(lanes: usize) -> Result<(), InputError> {
    if lanes == 0 || LANE_COUNTS.contains(&lanes) {
        Ok(())
    } else {
        Err(InputError::Field {
            field: "--lanes".into(),
            value: lanes.to_string(),
            allowed: "1, 4 or 8 (0 or absent: the best for this CPU)".into(),
        })
    }
}

/// What every group of runs shares.
struct Shared<'a> {
    study: &'a Study,
    autopilots: crate::study::Autopilots<'a>,
    laws: Vec<Law>,
    c: &'a Campaign,
    every: usize,
    samples: usize,
}

impl Shared<'_> {
    /// The draw of run `i`.
    fn draw(&self, i: usize) -> Draw {
        self.study.scenario.dispersions.draw(self.c.seed, i as u64)
    }

    /// Appends the rows of run `i` (of draw `draw`) flown with `law`
    /// (metrics `m`, theta_e samples `te` in rad) to `rows`.
    fn push_rows(
        &self,
        rows: &mut Rows,
        (i, draw): (usize, &Draw),
        law: Law,
        m: &crate::study::Metrics,
        te: &[f64],
    ) {
        let mut row = format!("{i},{},{},", law.name(), m.csv_fields());
        push_row(&mut row, &draw.values());
        rows.0.push_str(&row);
        // One field a sample time; a lost run's later samples are empty.
        let _ = write!(rows.1, "{i},{}", law.name());
        for k in 0..self.samples {
            rows.1.push(',');
            if let Some(v) = te.get(k) {
                let _ = write!(rows.1, "{:?}", v.to_degrees());
            }
        }
        rows.1.push('\n');
    }

    /// The truth of run `i` of draw `draw`, or its error naming the run
    /// and its draw.
    fn truth(&self, (i, draw): (usize, &Draw)) -> Result<crate::study::Truth, InputError> {
        self.study
            .truth(&draw.apply(&self.study.scenario))
            .map_err(|e| in_run((i, draw), e))
    }
}

/// `e` as the error of run `i` of draw `draw`.
fn in_run((i, draw): (usize, &Draw), e: InputError) -> InputError {
    InputError::Run {
        run: i,
        draw: draw.describe(),
        source: Box::new(e),
    }
}

impl Shared<'_> {
    /// Run `i`, each law flown by the scalar flight.
    fn scalar(&self, i: usize) -> Result<Rows, InputError> {
        let draw = self.draw(i);
        let truth = self.truth((i, &draw))?;
        let mut rows = Rows::default();
        for &law in &self.laws {
            let r = self
                .autopilots
                .flight(self.study, law, Some(&truth))
                .map_err(|e| in_run((i, &draw), e))?
                .fly(self.study, self.every);
            let te = r
                .trace
                .as_ref()
                .and_then(|t| t.channel("theta_e"))
                .unwrap_or_default();
            self.push_rows(&mut rows, (i, &draw), law, &r.metrics, &te);
        }
        Ok(rows)
    }

    /// The runs `first..end` (at most `L`), each law flown in the lanes
    /// of one register; a short group fills its spare lanes with copies
    /// of its last run, whose results are dropped.
    #[inline(always)]
    fn group<const L: usize>(&self, first: usize, end: usize) -> Result<Vec<Rows>, InputError> {
        let n = end - first;
        let draws: Vec<Draw> = (first..end).map(|i| self.draw(i)).collect();
        let mut truths = Vec::with_capacity(n);
        for (k, d) in draws.iter().enumerate() {
            truths.push(self.truth((first + k, d))?);
        }
        let refs: [&crate::study::Truth; L] = core::array::from_fn(|k| &truths[k.min(n - 1)]);
        let mut rows = vec![Rows::default(); n];
        for &law in &self.laws {
            let mut traces: [Vec<f64>; L] = core::array::from_fn(|_| Vec::with_capacity(self.samples));
            let metrics = self
                .autopilots
                .fly_lanes(self.study, law, refs, self.every, &mut traces)
                .map_err(|e| in_run((first, &draws[0]), e))?;
            for k in 0..n {
                self.push_rows(&mut rows[k], (first + k, &draws[k]), law, &metrics[k], &traces[k]);
            }
        }
        Ok(rows)
    }

    /// [`Shared::group`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn group_avx2<const L: usize>(&self, first: usize, end: usize) -> Result<Vec<Rows>, InputError> {
        self.group::<L>(first, end)
    }

    /// [`Shared::group`] compiled for AVX-512.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn group_avx512<const L: usize>(&self, first: usize, end: usize) -> Result<Vec<Rows>, InputError> {
        self.group::<L>(first, end)
    }

    /// [`Shared::group`] of `L` lanes on the widest vector unit of this CPU.
    fn dispatched<const L: usize>(&self, first: usize, end: usize) -> Result<Vec<Rows>, InputError> {
        #[cfg(target_arch = "x86_64")]
        match dispatch(L) {
            // SAFETY: the CPU has the extension (detected at run time).
            "avx512f" => return unsafe { self.group_avx512::<L>(first, end) },
            // SAFETY: as above.
            "avx2" => return unsafe { self.group_avx2::<L>(first, end) },
            _ => {}
        }
        self.group::<L>(first, end)
    }
}

/// [`fly`] with the runs flown `lanes` at a time in the lanes of one
/// register (`1`: the scalar flight; `0`: [`best_lanes`]). The rows are the
/// same, byte for byte, for every lane count.
///
/// # Errors
/// As [`fly`]; [`InputError`] naming `--lanes` for a count not in
/// [`LANE_COUNTS`].
pub fn fly_in_lanes(
    study: &Study,
    c: &Campaign,
    threads: usize,
    lanes: usize,
    progress: &(dyn Fn() + Sync),
    mut sink: impl FnMut(&Rows) -> Result<(), Error>,
) -> Result<Report, Error> {
    check(study, c, threads)?;
    check_lanes(lanes)?;
    let lanes = if lanes == 0 { best_lanes() } else { lanes };
    let laws = laws(c)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Internal(format!("cannot start the thread pool: {e}")))?;
    let shared = Shared {
        study,
        autopilots: study.autopilots(&laws)?,
        laws: laws.clone(),
        c,
        every: (TRACE_DT / study.scenario.integrator.dt).round().max(1.0) as usize,
        samples: trace_samples(study),
    };
    let range = c.range();
    let chunk = CHUNK_PER_THREAD * pool.current_num_threads();
    // A chunk holds whole groups of `lanes` runs (but the last).
    let chunk = chunk.div_ceil(lanes) * lanes;
    let start = Instant::now();
    let mut i0 = range.start;
    while i0 < range.end {
        let i1 = (i0 + chunk).min(range.end);
        let groups: Vec<Result<Vec<Rows>, InputError>> = pool.install(|| {
            (i0..i1)
                .step_by(lanes)
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|g| {
                    let end = (g + lanes).min(i1);
                    let rows = match lanes {
                        8 => shared.dispatched::<8>(g, end),
                        4 => shared.dispatched::<4>(g, end),
                        _ => (g..end).map(|i| shared.scalar(i)).collect(),
                    };
                    for _ in g..end {
                        progress();
                    }
                    rows
                })
                .collect()
        });
        for g in groups {
            for r in g? {
                sink(&r)?;
            }
        }
        i0 = i1;
    }
    Ok(Report {
        runs: range.len(),
        flights: range.len() * laws.len(),
        threads: pool.current_num_threads(),
        lanes,
        flying: start.elapsed(),
    })
}

/// Runs this campaign's shard into `out` with `threads` worker threads (0: one per
/// core) and a callback after each run (for a progress bar). Writes the directory as a
/// set, streaming the rows; an existing non-empty `out` must be a finished campaign,
/// unless `force`.
///
/// # Errors
/// [`Error`] for bad input (checked before anything is written) or a failed write; `out`
/// keeps its previous contents then.
pub fn run(
    study: &Study,
    c: &Campaign,
    threads: usize,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Report, Error> {
    run_in_lanes(study, c, threads, 0, out, force, progress)
}

/// [`run`] with the runs flown `lanes` at a time (see [`fly_in_lanes`]);
/// the directory is the same, byte for byte, for every lane count.
///
/// # Errors
/// As [`run`], and [`InputError`] naming `--lanes`.
pub fn run_in_lanes(
    study: &Study,
    c: &Campaign,
    threads: usize,
    lanes: usize,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Report, Error> {
    check(study, c, threads)?;
    check_lanes(lanes)?;
    // Refuse a busy or foreign `out` before the work, not after it.
    let scenario = fingerprint(&study.scenario);
    let set = DirectorySet::open(out, |d| is_campaign_of(d, c, &scenario), force)?;
    let written = (|| {
        let mut w = files::Writers::create(set.path(), &traces_header(trace_samples(study)))?;
        let report = fly_in_lanes(study, c, threads, lanes, progress, |(runs, traces)| {
            w.push(runs, traces)
        })?;
        w.finish(set.path(), c, &scenario)?;
        if c.is_whole() {
            summary::finalize(set.path())?;
        }
        Ok(report)
    })();
    let report = written.map_err(|e| set.shown(e))?;
    set.commit()?;
    Ok(report)
}

/// The header of `runs.csv`.
fn metrics_csv_header() -> String {
    let mut h = vec!["index", "law"];
    h.extend(crate::study::Metrics::CSV_COLUMNS);
    h.extend(crate::dispersion::DRAW_COLUMNS);
    let mut s = h.join(",");
    s.push('\n');
    s
}

/// Sets the numeric scenario parameter at TOML path `param` (e.g. `dsm.wn`).
///
/// # Errors
/// [`InputError`] naming the parameter when it does not exist, is not a number, or the
/// value makes the scenario invalid.
pub fn set_param(s: &crate::Scenario, param: &str, value: f64) -> Result<crate::Scenario, InputError> {
    let out = s.assign("--param", param, toml::Value::Float(value), true)?;
    out.validate()
        .map_err(|e| e.renamed(param, &format!("{param} (--values)")))?;
    Ok(out)
}
