//! The campaign directory: the study's Monte Carlo campaign
//! ([`alv_pitch::campaign`]) written to files.
//!
//! # The directory
//! A campaign directory holds `campaign.json` (the [`Manifest`]: what was run, a SHA-256
//! fingerprint of the scenario, the rows and the SHA-256 of each data file), `runs.csv`
//! (one row per run and law: the metrics and the draw) and `traces.csv` (theta_e in deg
//! every [`TRACE_DT`] s, one named column a sample, see [`traces_header`]), and, once
//! complete, `summary.json`, `envelope.{svg,png}` (p5-p95 of theta_e(t)) and
//! `histogram.{svg,png}` (of max |theta_e|). It is written as a set
//! ([`crate::output::DirectorySet`]): in a temporary sibling under a lock, moved into place
//! when complete.
//!
//! # Shards
//! Shard `k/N` holds the runs `[(k-1) n / N, k n / N)` ([`Shard::range`]) and no summary.
//! [`merge`] verifies every shard (the manifest, each file's checksum, every row: width,
//! index, law, order, no gap or repeat) while it streams the rows in run order into the
//! merged files, and finalizes by the same code as an unsharded campaign, so the result is
//! the same byte for byte.
//!
//! # Memory
//! Nothing is held per run: rows stream to the files in index order, at most
//! [`alv_pitch::campaign::CHUNK_PER_THREAD`] runs a thread ahead of the last written; the
//! summary's percentiles are exact order statistics found by a radix selection in a few
//! passes over the written files ([`summary`]), with a fixed memory.

mod files;
pub mod margins;
pub mod summary;

use std::path::Path;

use serde::{Deserialize, Serialize};

use alv_pitch::error::Error;
use alv_pitch::study::{Autopilot, Study};

use crate::output::DirectorySet;

pub use alv_pitch::campaign::*;
pub use files::merge;

/// The format of `campaign.json` written by this version.
pub const FORMAT: u32 = 2;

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

/// The `kind` of a campaign manifest.
pub const KIND: &str = "monte-carlo";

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
            && m.shard == <[usize; 2]>::from(c.shard)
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
    run_in_lanes(study, c, threads, LaneCount::Best, out, force, progress)
}

/// [`run`] with the runs flown `lanes` at a time (see [`fly_runs_in_lanes`]);
/// the directory is the same, byte for byte, for every lane count.
///
/// # Errors
/// As [`run`].
pub fn run_in_lanes(
    study: &Study,
    c: &Campaign,
    threads: usize,
    lanes: LaneCount,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Report, Error> {
    check(study, c, threads)?;
    // Refuse a busy or foreign `out` before the work, not after it.
    let scenario = fingerprint(study.scenario());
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
