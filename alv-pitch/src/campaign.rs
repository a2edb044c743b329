//! Monte Carlo dispersion campaigns and parameter sweeps.
//!
//! A campaign flies `runs` dispersed truth models (see [`crate::dispersion`]) against
//! each chosen autopilot, which keeps designing from the nominal coefficients. Run `i`
//! depends only on `(seed, i)`; runs execute in parallel (rayon) and are collected in
//! index order, so the outputs do not depend on the thread count.
//!
//! # The directory
//! A campaign directory holds `campaign.json` (the [`Manifest`]: what was run, a SHA-256
//! fingerprint of the scenario, the rows and the SHA-256 of each data file), `runs.csv`
//! (one row per run and law: the metrics and the draw) and `traces.csv` (theta_e every
//! [`TRACE_DT`] s), and, once complete, `summary.json`, `envelope.{svg,png}` (p5-p95 of
//! theta_e(t)) and `histogram.{svg,png}` (of max |theta_e|). It is written as a set
//! ([`crate::output::DirectorySet`]): in a temporary sibling under a lock, moved into place
//! when complete.
//!
//! # Shards
//! Shard `k/N` (`1 <= k <= N`, as cargo-nextest's `--partition count:k/N`) holds the runs
//! `[(k-1) n / N, k n / N)` and no summary. [`merge`] verifies every shard (the manifest,
//! each file's checksum, every row: width, index, law, order, no gap or repeat), concatenates
//! the rows in run order, and finalizes by the same code as an unsharded campaign, so the
//! result is the same byte for byte.
//!
//! # Limits
//! A campaign keeps its rows in memory until it writes them: [`MAX_RUNS`] runs, and at most
//! [`MEMORY_LIMIT`] bytes of rows in one shard (shard a larger campaign).

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, InputError};
use crate::output::{push_row, DirectorySet};
use crate::plot::{register_fonts, write, Figure, Line, Panel};
use crate::study::{Law, Study};

/// The header of `traces.csv`: run index, law, then theta_e (deg) every [`TRACE_DT`] s.
const TRACES_HEADER: &str = "index,law,theta_e_deg...\n";

/// Spacing of the recorded theta_e traces, s.
pub const TRACE_DT: f64 = 0.5;

/// The format of `campaign.json` written by this version.
pub const FORMAT: u32 = 2;

/// The largest number of runs of a campaign.
pub const MAX_RUNS: usize = 10_000_000;

/// The most memory the rows of one shard may take, bytes (4 GiB).
pub const MEMORY_LIMIT: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

/// The most worker threads.
pub const MAX_THREADS: usize = 256;

/// What a campaign runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Campaign {
    /// The laws, `["csm"]`, `["dsm"]` or both.
    pub laws: Vec<String>,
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
    pub laws: Vec<String>,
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

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The fingerprint of a scenario: the SHA-256 of its canonical TOML.
pub fn fingerprint(s: &crate::Scenario) -> String {
    hex(toml::to_string(s).unwrap_or_default().as_bytes())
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
    c.laws
        .iter()
        .map(|l| match l.as_str() {
            "csm" => Ok(Law::Csm),
            "dsm" => Ok(Law::Dsm),
            other => Err(InputError::Field {
                field: "--law".into(),
                value: other.into(),
                allowed: "csm, dsm or both".into(),
            }),
        })
        .collect()
}

/// Samples of a trace row over the study's horizon.
fn trace_samples(study: &Study) -> usize {
    (study.scenario.program.horizon / TRACE_DT).floor() as usize + 1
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
/// written: its arguments, the extreme draw of the dispersions (a truth
/// model that cannot be flown is refused here, not at run 9 317) and the
/// memory of its rows.
///
/// # Errors
/// [`InputError`] naming the argument or the dispersion.
pub fn check(study: &Study, c: &Campaign, threads: usize) -> Result<(), InputError> {
    check_arguments(c, threads)?;
    let n = c.shard[1];
    let extreme = study.scenario.dispersions.extreme();
    extreme
        .apply(&study.scenario)
        .validate()
        .map_err(|e| InputError::Dispersion {
            draw: extreme.describe(),
            source: Box::new(e),
        })?;
    // Rows kept until written: the metrics and draw (~400 B) and the trace (~22 B a sample).
    let per_row = 400.0 + 22.0 * trace_samples(study) as f64;
    let bytes = c.range().len() as f64 * c.laws.len() as f64 * per_row;
    if bytes > MEMORY_LIMIT {
        let shards = (bytes / MEMORY_LIMIT).ceil() * n as f64;
        return Err(InputError::Field {
            field: "--runs".into(),
            value: c.runs.to_string(),
            allowed: format!(
                "a shard whose rows fit in {:.0} GiB (this one needs about {:.1} GiB): use --shard k/N with N >= {shards}",
                MEMORY_LIMIT / (1u64 << 30) as f64,
                bytes / (1u64 << 30) as f64
            ),
        });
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

/// Whether `dir` holds a finished campaign (a readable manifest) and nothing
/// else: a directory with a file of the user's in it is not replaced
/// without `--force`.
pub fn is_campaign(dir: &Path) -> bool {
    crate::output::holds_only(dir, &CAMPAIGN_FILES)
        && std::fs::read(dir.join("campaign.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<Manifest>(&b).ok())
            .is_some_and(|m| m.kind == KIND)
}

/// Runs this campaign's shard into `out` with `threads` worker threads (0: rayon's
/// default) and a callback after each run (for a progress bar). Writes the directory as a
/// set; an existing non-empty `out` must be a finished campaign, unless `force`.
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
) -> Result<(), Error> {
    check(study, c, threads)?;
    let laws = laws(c)?;
    // Refuse a busy or foreign `out` before the work, not after it.
    let set = DirectorySet::open(out, is_campaign, force)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Internal(format!("cannot start the thread pool: {e}")))?;
    let every = (TRACE_DT / study.scenario.integrator.dt).round().max(1.0) as usize;
    let disp = study.scenario.dispersions;
    let results: Vec<Result<(String, String), InputError>> = pool.install(|| {
        c.range()
            .into_par_iter()
            .map(|i| {
                let draw = disp.draw(c.seed, i as u64);
                let in_run = |e: InputError| InputError::Run {
                    run: i,
                    draw: draw.describe(),
                    source: Box::new(e),
                };
                let truth = study.truth(&draw.apply(&study.scenario)).map_err(in_run)?;
                let mut runs_rows = String::new();
                let mut trace_rows = String::new();
                for &law in &laws {
                    let r = study.simulate_against(law, every, &truth).map_err(in_run)?;
                    let m = &r.metrics;
                    let mut row = format!("{i},{},{},", law.name(), m.csv_fields());
                    push_row(&mut row, &draw.values());
                    runs_rows.push_str(&row);
                    let te = r
                        .trace
                        .as_ref()
                        .and_then(|t| t.channel("theta_e"))
                        .unwrap_or_default();
                    trace_rows.push_str(&format!("{i},{},", law.name()));
                    let deg: Vec<f64> = te.iter().map(|v| v.to_degrees()).collect();
                    push_row(&mut trace_rows, &deg);
                }
                progress();
                Ok((runs_rows, trace_rows))
            })
            .collect()
    });
    let mut runs_csv = metrics_csv_header();
    let mut traces_csv = String::from(TRACES_HEADER);
    for r in results {
        let (a, b) = r?;
        runs_csv.push_str(&a);
        traces_csv.push_str(&b);
    }
    let rows = c.range().len() * c.laws.len();
    let written = write_files(
        set.path(),
        c,
        &fingerprint(&study.scenario),
        rows,
        &runs_csv,
        &traces_csv,
    )
    .and_then(|()| {
        if c.is_whole() {
            finalize(set.path())
        } else {
            Ok(())
        }
    });
    written.map_err(|e| set.shown(e))?;
    set.commit()
}

fn metrics_csv_header() -> String {
    let mut h = vec!["index", "law"];
    h.extend(crate::study::Metrics::CSV_COLUMNS);
    h.extend(crate::dispersion::DRAW_COLUMNS);
    let mut s = h.join(",");
    s.push('\n');
    s
}

fn write_file(dir: &Path, name: &str, contents: &[u8]) -> Result<(), Error> {
    let p = dir.join(name);
    std::fs::write(&p, contents).map_err(|e| Error::io("write", p, e))
}

fn write_files(
    dir: &Path,
    c: &Campaign,
    scenario: &str,
    rows: usize,
    runs: &str,
    traces: &str,
) -> Result<(), Error> {
    let r = c.range();
    let m = Manifest {
        format: FORMAT,
        kind: KIND.into(),
        laws: c.laws.clone(),
        runs: c.runs,
        seed: c.seed,
        shard: c.shard,
        range: [r.start, r.end],
        scenario: scenario.into(),
        rows,
        runs_sha256: hex(runs.as_bytes()),
        traces_sha256: hex(traces.as_bytes()),
    };
    let j = serde_json::to_string_pretty(&m).map_err(|e| Error::Internal(format!("campaign.json: {e}")))?;
    write_file(dir, "campaign.json", format!("{j}\n").as_bytes())?;
    write_file(dir, "runs.csv", runs.as_bytes())?;
    write_file(dir, "traces.csv", traces.as_bytes())
}

/// Reads a file of a campaign directory (bad input if it is missing or not text).
fn read(dir: &Path, name: &str) -> Result<String, Error> {
    if !dir.is_dir() {
        return Err(InputError::campaign(dir, name, "cannot be read: the shard is not a directory").into());
    }
    let p = dir.join(name);
    // A file larger than any shard can hold is refused before it is read.
    if let Ok(m) = std::fs::metadata(&p) {
        if m.len() as f64 > MEMORY_LIMIT {
            return Err(InputError::campaign(
                dir,
                name,
                format!("is {} bytes, more than any shard holds", m.len()),
            )
            .into());
        }
    }
    let bytes = std::fs::read(&p).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            Error::Input(InputError::campaign(dir, name, "is missing"))
        } else {
            Error::io("read", &p, e)
        }
    })?;
    String::from_utf8(bytes).map_err(|_| InputError::campaign(dir, name, "is not UTF-8 text").into())
}

/// A law's name with the p5, median and p95 of theta_e(t).
type Envelope = (String, Vec<f64>, Vec<f64>, Vec<f64>);

fn percentile(sorted: &[f64], q: f64) -> f64 {
    // Nearest rank.
    if sorted.is_empty() {
        return 0.0;
    }
    let r = ((q / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[r.clamp(1, sorted.len()) - 1]
}

fn stats(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    serde_json::json!({
        "p50": percentile(&v, 50.0),
        "p95": percentile(&v, 95.0),
        "p99": percentile(&v, 99.0),
        "max": v.last().copied().unwrap_or(0.0),
    })
}

/// Writes `summary.json` and the figures of a complete campaign directory from its
/// `campaign.json`, `runs.csv` and `traces.csv` (already verified).
fn finalize(dir: &Path) -> Result<(), Error> {
    let c: Manifest = serde_json::from_str(&read(dir, "campaign.json")?)
        .map_err(|e| InputError::campaign(dir, "campaign.json", e.to_string()))?;
    let runs = read(dir, "runs.csv")?;
    let traces = read(dir, "traces.csv")?;
    let header: Vec<&str> = runs.lines().next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| InputError::campaign(dir, "runs.csv", format!("has no column {name}")))
    };
    let (ci, ct, ca, cd) = (
        col("completed")?,
        col("max_abs_theta_e_deg")?,
        col("max_abs_alpha_deg")?,
        col("max_abs_delta_deg")?,
    );
    let num = |file: &str, s: Option<&&str>| -> Result<f64, Error> {
        s.and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| InputError::campaign(dir, file, "has a field that is not a number").into())
    };
    let mut summary = serde_json::Map::new();
    summary.insert("runs".into(), c.runs.into());
    summary.insert("seed".into(), c.seed.into());
    let mut envelopes: Vec<Envelope> = Vec::new();
    let mut histos: Vec<(String, Vec<f64>)> = Vec::new();
    for law in &c.laws {
        let rows: Vec<Vec<&str>> = runs
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|r| r.get(1) == Some(&law.as_str()))
            .collect();
        let n = rows.len().max(1) as f64;
        let completed = rows.iter().filter(|r| r.get(ci) == Some(&"true")).count() as f64 / n;
        let te: Vec<f64> = rows
            .iter()
            .map(|r| num("runs.csv", r.get(ct)))
            .collect::<Result<_, _>>()?;
        let al: Vec<f64> = rows
            .iter()
            .map(|r| num("runs.csv", r.get(ca)))
            .collect::<Result<_, _>>()?;
        let de: Vec<f64> = rows
            .iter()
            .map(|r| num("runs.csv", r.get(cd)))
            .collect::<Result<_, _>>()?;
        summary.insert(
            law.clone(),
            serde_json::json!({
                "runs": rows.len(),
                "completed_fraction": completed,
                "max_abs_theta_e_deg": stats(te.clone()),
                "max_abs_alpha_deg": stats(al),
                "max_abs_delta_deg": stats(de),
            }),
        );
        // Envelope over the runs that recorded the whole horizon.
        let tr: Vec<Vec<f64>> = traces
            .lines()
            .skip(1)
            .filter(|l| l.split(',').nth(1) == Some(law.as_str()))
            .map(|l| {
                l.split(',')
                    .skip(2)
                    .map(|v| num("traces.csv", Some(&v)))
                    .collect::<Result<Vec<f64>, _>>()
            })
            .collect::<Result<_, _>>()?;
        let len = tr.iter().map(Vec::len).max().unwrap_or(0);
        let full: Vec<&Vec<f64>> = tr.iter().filter(|t| t.len() == len).collect();
        let (mut p5, mut p50, mut p95) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..len {
            let mut col: Vec<f64> = full.iter().map(|t| t[k]).collect();
            col.sort_by(f64::total_cmp);
            p5.push(percentile(&col, 5.0));
            p50.push(percentile(&col, 50.0));
            p95.push(percentile(&col, 95.0));
        }
        envelopes.push((law.clone(), p5, p50, p95));
        histos.push((law.clone(), te));
    }
    let j = serde_json::to_string_pretty(&serde_json::Value::Object(summary))
        .map_err(|e| Error::Internal(format!("summary.json: {e}")))?;
    write_file(dir, "summary.json", format!("{j}\n").as_bytes())?;
    register_fonts()?;
    let len = envelopes.iter().map(|e| e.1.len()).max().unwrap_or(0);
    let t: Vec<f64> = (0..len).map(|k| k as f64 * TRACE_DT).collect();
    let labels: Vec<[String; 3]> = envelopes
        .iter()
        .map(|(l, ..)| [format!("{l} p5"), format!("{l} median"), format!("{l} p95")])
        .collect();
    let panels: Vec<Panel<'_>> = envelopes
        .iter()
        .zip(&labels)
        .map(|((_, a, b, c), lab)| Panel {
            ylabel: "theta_e (deg)",
            lines: vec![
                Line { label: &lab[0], y: a },
                Line { label: &lab[1], y: b },
                Line { label: &lab[2], y: c },
            ],
        })
        .collect();
    let title = format!(
        "Monte Carlo: p5-p95 envelope of theta_e, runs that completed, of {} dispersed (seed {})",
        c.runs, c.seed
    );
    stacked(&dir.join("envelope"), &title, "t (s)", &t, panels)?;
    // Histograms of max |theta_e| on 30 common bins, drawn as counts against bin centres.
    let all: Vec<f64> = histos.iter().flat_map(|h| h.1.iter().copied()).collect();
    let (lo, hi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let bins = 30;
    let w = (hi - lo) / bins as f64;
    let centres: Vec<f64> = (0..bins).map(|k| lo + (k as f64 + 0.5) * w).collect();
    let counts: Vec<Vec<f64>> = histos
        .iter()
        .map(|(_, v)| {
            let mut cnt = vec![0.0; bins];
            for &x in v {
                let b = ((x - lo) / w).max(0.0) as usize;
                cnt[b.min(bins - 1)] += 1.0;
            }
            cnt
        })
        .collect();
    let hl: Vec<String> = histos.iter().map(|(l, _)| format!("{l}: runs per bin")).collect();
    let panels: Vec<Panel<'_>> = counts
        .iter()
        .zip(&hl)
        .map(|(cnt, l)| Panel {
            ylabel: "runs",
            lines: vec![Line { label: l, y: cnt }],
        })
        .collect();
    let title = format!("Monte Carlo: histogram of max |theta_e| (deg), {} runs", c.runs);
    stacked(
        &dir.join("histogram"),
        &title,
        "max |theta_e| (deg), bin centre",
        &centres,
        panels,
    )?;
    Ok(())
}

/// Writes a figure of panels stacked in one column, 450 px a panel.
fn stacked(base: &Path, title: &str, xlabel: &str, x: &[f64], panels: Vec<Panel<'_>>) -> Result<(), Error> {
    let rows = panels.len().max(1);
    write(
        base,
        &Figure {
            title,
            xlabel,
            x,
            panels,
            grid: (rows, 1),
        },
        (1200, 450 * rows as u32),
    )
}

/// One verified shard: its manifest and data rows.
struct Shard {
    dir: String,
    manifest: Manifest,
    runs: String,
    traces: String,
}

/// Checks that `text` (the file `name` of `dir`) has the header `header` and then
/// exactly one row per (run, law) of `range` x `laws`, in that order, each with the
/// index and law first and a valid body (checked by `body`).
fn check_rows(
    dir: &Path,
    name: &str,
    text: &str,
    header: &str,
    range: std::ops::Range<usize>,
    laws: &[String],
    body: impl Fn(&[&str]) -> Result<(), String>,
) -> Result<(), InputError> {
    let bad = |what: String| InputError::campaign(dir, name, what);
    if !text.ends_with('\n') {
        return Err(bad("is cut: its last line has no end".into()));
    }
    let mut lines = text.lines();
    if lines.next() != Some(header.trim_end_matches('\n')) {
        return Err(bad("does not start with the expected header".into()));
    }
    let mut expected = range.flat_map(|i| laws.iter().map(move |l| (i, l)));
    for (n, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let Some((i, law)) = expected.next() else {
            return Err(bad(format!("has more rows than its shard holds (row {})", n + 1)));
        };
        let (idx, l) = (
            fields.first().copied().unwrap_or(""),
            fields.get(1).copied().unwrap_or(""),
        );
        if idx.parse::<usize>().ok() != Some(i) || l != law {
            return Err(bad(format!(
                "row {} is run {idx} law {l}, expected run {i} law {law} (a row missing, repeated or out of order)",
                n + 1
            )));
        }
        body(&fields).map_err(|e| bad(format!("row {} (run {i}, {law}): {e}", n + 1)))?;
    }
    if let Some((i, law)) = expected.next() {
        return Err(bad(format!("ends before run {i} law {law}")));
    }
    Ok(())
}

fn verify(dir: &Path) -> Result<Shard, Error> {
    let shown = dir.display().to_string();
    let text = read(dir, "campaign.json")?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| {
        InputError::campaign(dir, "campaign.json", format!("is not a campaign manifest ({e})"))
    })?;
    let bad = |file: &str, what: String| -> Error { InputError::campaign(dir, file, what).into() };
    if m.format != FORMAT || m.kind != KIND {
        return Err(bad(
            "campaign.json",
            format!(
                "is format {} of kind {:?}; this version reads format {FORMAT} of {KIND:?}",
                m.format, m.kind
            ),
        ));
    }
    let [k, n] = m.shard;
    if k == 0 || k > n || m.runs == 0 || m.runs > MAX_RUNS || m.laws.is_empty() {
        return Err(bad(
            "campaign.json",
            "has an impossible shard, runs or laws".into(),
        ));
    }
    let range = shard_range(m.runs, m.shard);
    if m.range != [range.start, range.end] || m.rows != range.len() * m.laws.len() {
        return Err(bad(
            "campaign.json",
            "has a range or row count that does not fit its shard".into(),
        ));
    }
    let runs = read(dir, "runs.csv")?;
    let traces = read(dir, "traces.csv")?;
    for (file, body, sum) in [
        ("runs.csv", &runs, &m.runs_sha256),
        ("traces.csv", &traces, &m.traces_sha256),
    ] {
        if hex(body.as_bytes()) != *sum {
            return Err(bad(
                file,
                "does not match its checksum in campaign.json (changed or cut)".into(),
            ));
        }
    }
    let header = metrics_csv_header();
    let width = header.trim_end().split(',').count();
    check_rows(dir, "runs.csv", &runs, &header, range.clone(), &m.laws, |f| {
        if f.len() != width {
            return Err(format!("{} fields, expected {width}", f.len()));
        }
        Ok(())
    })?;
    check_rows(dir, "traces.csv", &traces, TRACES_HEADER, range, &m.laws, |f| {
        if f.get(2..).unwrap_or(&[]).iter().all(|v| v.parse::<f64>().is_ok()) {
            Ok(())
        } else {
            Err("a sample that is not a number".into())
        }
    })?;
    Ok(Shard {
        dir: shown,
        manifest: m,
        runs,
        traces,
    })
}

/// Merges shard directories into `out`: verifies each (see the module docs), checks that
/// they belong to one campaign and cover every shard once, concatenates their rows in run
/// order, and finalizes, writing `out` as a set.
///
/// # Errors
/// [`Error::Input`] naming the shard and the file when the shards do not fit together or
/// one is corrupt, or when `out` is one of them; `out` keeps its previous contents then.
pub fn merge(shards: &[&Path], out: &Path, force: bool) -> Result<(), Error> {
    if shards.is_empty() {
        return Err(InputError::option("merge", "needs at least one shard directory").into());
    }
    let o = crate::output::absolute(out);
    for s in shards {
        let c = crate::output::absolute(s);
        if c == o || o.starts_with(&c) || c.starts_with(&o) {
            return Err(InputError::option(
                "--out",
                &format!(
                    "{} is (or holds, or is inside) the shard {}; give another directory",
                    out.display(),
                    s.display()
                ),
            )
            .into());
        }
    }
    let mut parts = shards
        .iter()
        .map(|d| verify(d))
        .collect::<Result<Vec<Shard>, Error>>()?;
    let first = parts[0].manifest.clone();
    let n = first.shard[1];
    for p in &parts {
        let m = &p.manifest;
        if m.laws != first.laws || m.runs != first.runs || m.seed != first.seed || m.shard[1] != n {
            return Err(InputError::campaign(
                Path::new(&p.dir),
                "campaign.json",
                format!(
                    "belongs to another campaign ({:?}, {} runs, seed {}, {} shards; the first has {:?}, {} runs, seed {}, {n} shards)",
                    m.laws, m.runs, m.seed, m.shard[1], first.laws, first.runs, first.seed
                ),
            )
            .into());
        }
        if m.scenario != first.scenario {
            return Err(InputError::campaign(
                Path::new(&p.dir),
                "campaign.json",
                format!(
                    "was run with another scenario than {} (fingerprints differ)",
                    parts[0].dir
                ),
            )
            .into());
        }
    }
    parts.sort_by_key(|p| p.manifest.shard[0]);
    for w in parts.windows(2) {
        if w[0].manifest.shard[0] == w[1].manifest.shard[0] {
            return Err(InputError::option(
                "merge",
                &format!(
                    "shard {}/{n} is given twice ({} and {})",
                    w[0].manifest.shard[0], w[0].dir, w[1].dir
                ),
            )
            .into());
        }
    }
    let have: Vec<usize> = parts.iter().map(|p| p.manifest.shard[0]).collect();
    let missing: Vec<String> = (1..=n)
        .filter(|k| !have.contains(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(InputError::option("merge", &format!("shard(s) {} missing", missing.join(", "))).into());
    }
    let mut runs = metrics_csv_header();
    let mut traces = String::from(TRACES_HEADER);
    for p in &parts {
        runs.extend(p.runs.lines().skip(1).map(|l| format!("{l}\n")));
        traces.extend(p.traces.lines().skip(1).map(|l| format!("{l}\n")));
    }
    let whole = Campaign {
        laws: first.laws.clone(),
        runs: first.runs,
        seed: first.seed,
        shard: [1, 1],
    };
    let set = DirectorySet::open(out, is_campaign, force)?;
    let written = write_files(
        set.path(),
        &whole,
        &first.scenario,
        whole.runs * whole.laws.len(),
        &runs,
        &traces,
    )
    .and_then(|()| finalize(set.path()));
    written.map_err(|e| set.shown(e))?;
    set.commit()
}

/// Sets the numeric scenario parameter at TOML path `param` (e.g. `dsm.wn`).
///
/// # Errors
/// [`InputError`] naming the parameter when it does not exist, is not a number, or the
/// value makes the scenario invalid.
pub fn set_param(s: &crate::Scenario, param: &str, value: f64) -> Result<crate::Scenario, InputError> {
    let mut v = toml::Value::try_from(s)
        .map_err(|e| InputError::parse("serialised for --param", None, serde::de::Error::custom(e)))?;
    let mut cur = &mut v;
    for key in param.split('.') {
        cur = cur.get_mut(key).ok_or_else(|| InputError::Field {
            field: "--param".into(),
            value: param.into(),
            allowed: "a numeric scenario parameter such as dsm.wn, csm.rho or vehicle.cmq".into(),
        })?;
    }
    match cur {
        toml::Value::Float(_) | toml::Value::Integer(_) => *cur = toml::Value::Float(value),
        _ => {
            return Err(InputError::Field {
                field: "--param".into(),
                value: param.into(),
                allowed: "a numeric (not a table or text) parameter".into(),
            })
        }
    }
    let out: crate::Scenario = v
        .try_into()
        .map_err(|e: toml::de::Error| InputError::parse(&format!("with {param} = {value:?}"), None, e))?;
    out.validate()
        .map_err(|e| e.renamed(param, &format!("{param} (--values)")))?;
    Ok(out)
}
