//! Monte Carlo dispersion campaigns (the parameter sweeps are
//! [`crate::sweep`]).
//!
//! A campaign flies `runs` dispersed truth models (see [`crate::dispersion`]) against
//! each chosen autopilot, which keeps designing from the nominal coefficients. Run `i`
//! depends only on `(seed, i)`; runs execute in parallel (rayon) in groups of lanes, and
//! the rows are written in index order as they complete, no group starting a window of
//! [`CHUNK_PER_THREAD`] runs a thread past the last row written, so the outputs do not
//! depend on the thread count and the memory does not grow with the runs.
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
//! Nothing is held per run: rows stream to the files in index order, at most
//! [`CHUNK_PER_THREAD`] runs a thread ahead of the last written; the summary's percentiles are exact order statistics found by a radix
//! selection in a few passes over the written files ([`summary`]), with a fixed memory.

mod engine;
mod files;
mod lanes;
pub mod summary;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Allowed, Error, InputError, Name, Param};
use crate::output::DirectorySet;
use crate::study::{Autopilot, Study};

pub use engine::{fly_runs, fly_runs_in_lanes, Report, Rows};
pub use files::merge;
pub use lanes::{
    best_lanes, check_environment, check_lanes, dispatch, dispatch_refused, LANES, LANE_COUNTS, RAYON_ENV,
    RETIRED_DISPATCH_ENV, VECTOR_CLONES,
};
/// The framework's scheduler, which the engine flies on.
pub use vsc_core::campaign::in_order;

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

/// The seed of a campaign when none is given (the command line's
/// `--seed` and the Python module's `seed` default alike).
pub const DEFAULT_SEED: u64 = 1;

/// The largest number of runs of a campaign.
pub const MAX_RUNS: usize = 10_000_000;

/// The most worker threads.
pub const MAX_THREADS: usize = 256;

/// Runs a thread may fly ahead of the last row written: no group of runs
/// starts `CHUNK_PER_THREAD x threads` runs or more past the first run not
/// yet written, so the rows of at most that many runs (and the groups in
/// flight) are in memory at once. The workers do not wait for each other:
/// a window, not a barrier. The framework engine's (`vsc_core::campaign`),
/// which the campaign flies on.
pub use vsc_core::campaign::CHUNK_PER_THREAD;

/// What a campaign runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Campaign {
    /// The laws flown, each run once by each, in this order.
    pub laws: Vec<Autopilot>,
    /// Number of runs of the whole campaign.
    pub runs: usize,
    /// The seed.
    pub seed: u64,
    /// This directory's shard `[k, N]`, `1 <= k <= N` (`[1, 1]` for a whole campaign).
    pub shard: [usize; 2],
}

/// The runs `[(k-1) n / N, k n / N)` of shard `k/N`, the framework's
/// [`vsc_core::campaign::Shard::range`]; no runs for a shard that is not
/// one (`k` of 0 or past `N`), which the checks refuse before.
pub fn shard_range(runs: usize, [k, n]: [usize; 2]) -> std::ops::Range<usize> {
    vsc_core::campaign::Shard::new(k, n).map_or(0..0, |s| s.range(runs))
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
    pub laws: Vec<Autopilot>,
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

pub(crate) const KIND: &str = "monte-carlo";

/// The fingerprint of a scenario: the SHA-256 of its canonical TOML.
pub fn fingerprint(s: &crate::Scenario) -> String {
    files::hex(&files::sha256(toml::to_string(s).unwrap_or_default().as_bytes()))
}

/// Parses `k/N` with `1 <= k <= N`.
///
/// # Errors
/// [`InputError::Field`] naming [`Param::Shard`].
pub fn parse_shard(s: &str) -> Result<[usize; 2], InputError> {
    let bad = || {
        InputError::text_field(
            Param::Shard,
            s,
            "k/N with 1 <= k <= N (shards are numbered from 1)",
        )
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

fn laws(c: &Campaign) -> Result<Vec<Autopilot>, InputError> {
    // Each law once, csm before dsm: the order of the rows, which merge
    // checks in every manifest.
    if c.laws.is_empty() || !c.laws.windows(2).all(|w| w[0] < w[1]) {
        let given: Vec<&str> = c.laws.iter().map(|l| l.name()).collect();
        return Err(InputError::text_field(
            Param::Autopilot,
            &format!("[{}]", given.join(", ")),
            "csm, dsm or both (each law once, csm before dsm)",
        ));
    }
    Ok(c.laws.clone())
}

/// Checks the arguments of a campaign alone (before the scenario is read).
///
/// # Errors
/// [`InputError`] naming [`Param::Runs`], [`Param::Shard`],
/// [`Param::Threads`] or [`Param::Autopilot`].
pub fn check_arguments(c: &Campaign, threads: usize) -> Result<(), InputError> {
    if c.runs == 0 || c.runs > MAX_RUNS {
        return Err(InputError::count(
            Param::Runs,
            c.runs as u64,
            Allowed::count("1 to ", MAX_RUNS as u64, ""),
        ));
    }
    let [k, n] = c.shard;
    if k == 0 || k > n || n > c.runs {
        return Err(InputError::text_field(
            Param::Shard,
            &format!("{k}/{n}"),
            Allowed::count("k/N with 1 <= k <= N <= the runs (", c.runs as u64, ")"),
        ));
    }
    if threads > MAX_THREADS {
        return Err(InputError::count(
            Param::Threads,
            threads as u64,
            Allowed::count("0 (one per core) to ", MAX_THREADS as u64, ""),
        ));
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
            Allowed::bound(
                "a whole fraction of the campaign's trace spacing ",
                TRACE_DT,
                " s (traces.csv names its columns by the time)",
            ),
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

/// [`run`] with the runs flown `lanes` at a time (see [`fly_runs_in_lanes`]);
/// the directory is the same, byte for byte, for every lane count.
///
/// # Errors
/// As [`run`], and [`InputError`] naming [`Param::Lanes`].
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
        let report = fly_runs_in_lanes(study, c, threads, lanes, progress, |(runs, traces)| {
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

/// The header of `runs.csv`, with its line end (the rows of the engine,
/// [`fly_runs`], are in its columns).
pub fn metrics_csv_header() -> String {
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
    let out = s.assign(
        Param::SweepParam,
        param,
        toml::Value::Float(value),
        crate::scenario::Accept::NumberOnly,
    )?;
    out.validate()
        .map_err(|e| e.renamed(param, Name::Through(param.to_string().into(), Param::Values)))?;
    Ok(out)
}
