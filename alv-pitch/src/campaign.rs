//! Monte Carlo dispersion campaigns and parameter sweeps.
//!
//! A campaign flies `runs` dispersed truth models (see [`crate::dispersion`]) against
//! each chosen autopilot, which keeps designing from the nominal coefficients. Run `i`
//! depends only on `(seed, i)`; runs execute in parallel (rayon) and are collected in
//! index order, so the outputs do not depend on the thread count.
//!
//! A campaign directory holds `campaign.json` (what was run), `runs.csv` (one row per run
//! and law: the draw and the metrics) and `traces.csv` (theta_e every
//! [`TRACE_DT`] s), and, once complete, `summary.json`, `envelope.{svg,png}` (p5-p95 of
//! theta_e(t)) and `histogram.{svg,png}` (of max |theta_e|). A shard (`k/N`) holds the
//! contiguous slice `[k n / N, (k+1) n / N)` of the runs and no summary; [`merge`]
//! concatenates shards and writes the summary and figures by the same [`finalize`] as
//! an unsharded campaign, so the result is the same byte for byte.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::output::{push_row, write_atomic};
use crate::plot::{register_fonts, write, Figure, Line, Panel};
use crate::study::{Law, Study};

/// The header of `traces.csv`: run index, law, then theta_e (deg) every [`TRACE_DT`] s.
const TRACES_HEADER: &str = "index,law,theta_e_deg...\n";

/// Spacing of the recorded theta_e traces, s.
pub const TRACE_DT: f64 = 0.5;

/// What a campaign runs (written as `campaign.json`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Campaign {
    /// The laws, `["csm"]`, `["dsm"]` or both.
    pub laws: Vec<String>,
    /// Number of runs of the whole campaign.
    pub runs: usize,
    /// The seed.
    pub seed: u64,
    /// This directory's shard `[k, N]` (`[0, 1]` for a whole campaign).
    pub shard: [usize; 2],
}

impl Campaign {
    /// The run indices of this shard.
    pub fn range(&self) -> std::ops::Range<usize> {
        let [k, n] = self.shard;
        (k * self.runs / n)..((k + 1) * self.runs / n)
    }
}

/// Parses `k/N`.
///
/// # Errors
/// [`InputError::Field`] naming `--shard`.
pub fn parse_shard(s: &str) -> Result<[usize; 2], InputError> {
    let bad = || InputError::Field {
        field: "--shard".into(),
        value: s.into(),
        allowed: "k/N with 0 <= k < N".into(),
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n {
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
                field: "laws".into(),
                value: other.into(),
                allowed: "csm or dsm".into(),
            }),
        })
        .collect()
}

/// Runs this campaign's shard into `dir` (which must exist), with `threads` worker
/// threads (0: rayon's default) and a callback after each run (for a progress bar).
/// Writes `campaign.json`, `runs.csv`, `traces.csv`, and for a whole campaign the
/// summary and figures.
///
/// # Errors
/// [`CampaignError`] for bad input or a failed write.
pub fn run(
    study: &Study,
    c: &Campaign,
    threads: usize,
    dir: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<(), CampaignError> {
    let laws = laws(c)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CampaignError::Other(format!("thread pool: {e}")))?;
    let every = (TRACE_DT / study.scenario.integrator.dt).round().max(1.0) as usize;
    let disp = study.scenario.dispersions;
    let results: Vec<Result<(String, String), InputError>> = pool.install(|| {
        c.range()
            .into_par_iter()
            .map(|i| {
                let draw = disp.draw(c.seed, i as u64);
                let truth = study.truth(&draw.apply(&study.scenario))?;
                let mut runs_rows = String::new();
                let mut trace_rows = String::new();
                for &law in &laws {
                    let r = study.simulate_against(law, every, &truth)?;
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
    write_files(dir, c, &runs_csv, &traces_csv)?;
    if c.shard == [0, 1] {
        finalize(dir)?;
    }
    Ok(())
}

fn metrics_csv_header() -> String {
    let mut h = vec!["index", "law"];
    h.extend(crate::study::Metrics::CSV_COLUMNS);
    h.extend(crate::dispersion::DRAW_COLUMNS);
    let mut s = h.join(",");
    s.push('\n');
    s
}

fn write_files(dir: &Path, c: &Campaign, runs: &str, traces: &str) -> Result<(), CampaignError> {
    let j = serde_json::to_string_pretty(c).map_err(|e| CampaignError::Other(e.to_string()))?;
    write_atomic(&dir.join("campaign.json"), format!("{j}\n").as_bytes())?;
    write_atomic(&dir.join("runs.csv"), runs.as_bytes())?;
    write_atomic(&dir.join("traces.csv"), traces.as_bytes())?;
    Ok(())
}

/// Errors of campaigns: bad input (exit 2) or anything else (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// Bad input.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A file could not be read or written.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// Anything else.
    #[error("{0}")]
    Other(String),
}

fn read(dir: &Path, name: &str) -> Result<String, CampaignError> {
    let p = dir.join(name);
    std::fs::read_to_string(&p)
        .map_err(|e| InputError::Other(format!("cannot read {}: {e}", p.display())).into())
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
/// `campaign.json`, `runs.csv` and `traces.csv`.
///
/// # Errors
/// [`CampaignError`] when the files are missing, malformed, or a write fails.
pub fn finalize(dir: &Path) -> Result<(), CampaignError> {
    let c: Campaign = serde_json::from_str(&read(dir, "campaign.json")?)
        .map_err(|e| InputError::Other(format!("campaign.json: {e}")))?;
    let runs = read(dir, "runs.csv")?;
    let traces = read(dir, "traces.csv")?;
    let header: Vec<&str> = runs.lines().next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| InputError::Other(format!("runs.csv has no column {name}")))
    };
    let (ci, ct, ca, cd) = (
        col("completed")?,
        col("max_abs_theta_e_deg")?,
        col("max_abs_alpha_deg")?,
        col("max_abs_delta_deg")?,
    );
    let num = |s: &str| -> Result<f64, CampaignError> {
        s.parse::<f64>()
            .map_err(|_| InputError::Other(format!("runs.csv: not a number: {s}")).into())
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
        let completed = rows.iter().filter(|r| r[ci] == "true").count() as f64 / n;
        let te: Vec<f64> = rows.iter().map(|r| num(r[ct])).collect::<Result<_, _>>()?;
        let al: Vec<f64> = rows.iter().map(|r| num(r[ca])).collect::<Result<_, _>>()?;
        let de: Vec<f64> = rows.iter().map(|r| num(r[cd])).collect::<Result<_, _>>()?;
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
            .map(|l| l.split(',').skip(2).map(num).collect::<Result<Vec<f64>, _>>())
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
        .map_err(|e| CampaignError::Other(e.to_string()))?;
    write_atomic(&dir.join("summary.json"), format!("{j}\n").as_bytes())?;
    register_fonts().map_err(CampaignError::Other)?;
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
                cnt[(((x - lo) / w) as usize).min(bins - 1)] += 1.0;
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
fn stacked(
    base: &Path,
    title: &str,
    xlabel: &str,
    x: &[f64],
    panels: Vec<Panel<'_>>,
) -> Result<(), CampaignError> {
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
    .map_err(CampaignError::Other)
}

/// Merges shard directories into `out`: checks that they belong to one campaign and cover
/// every run once, concatenates their rows in run order, and finalizes.
///
/// # Errors
/// [`CampaignError::Input`] when the shards do not fit together.
pub fn merge(shards: &[&Path], out: &Path) -> Result<(), CampaignError> {
    let mut parts: Vec<(Campaign, String, String)> = Vec::new();
    for d in shards {
        let c: Campaign = serde_json::from_str(&read(d, "campaign.json")?)
            .map_err(|e| InputError::Other(format!("{}: campaign.json: {e}", d.display())))?;
        parts.push((c, read(d, "runs.csv")?, read(d, "traces.csv")?));
    }
    let first = parts
        .first()
        .ok_or_else(|| InputError::Other("merge: no shard given".into()))?
        .0
        .clone();
    parts.sort_by_key(|p| p.0.shard[0]);
    let n = first.shard[1];
    for (i, (c, ..)) in parts.iter().enumerate() {
        if c.laws != first.laws || c.runs != first.runs || c.seed != first.seed || c.shard[1] != n {
            return Err(InputError::Other(format!(
                "merge: shard {}/{} belongs to another campaign",
                c.shard[0], c.shard[1]
            ))
            .into());
        }
        if c.shard[0] != i {
            return Err(InputError::Other(format!("merge: shard {i}/{n} is missing or given twice")).into());
        }
    }
    if parts.len() != n {
        return Err(InputError::Other(format!("merge: {} of {n} shards given", parts.len())).into());
    }
    let mut runs = metrics_csv_header();
    let mut traces = String::from(TRACES_HEADER);
    for (_, r, t) in &parts {
        runs.extend(r.lines().skip(1).map(|l| format!("{l}\n")));
        traces.extend(t.lines().skip(1).map(|l| format!("{l}\n")));
    }
    let whole = Campaign {
        shard: [0, 1],
        ..first
    };
    write_files(out, &whole, &runs, &traces)?;
    finalize(out)
}

/// Sets the numeric scenario parameter at TOML path `param` (e.g. `dsm.wn`).
///
/// # Errors
/// [`InputError`] naming the parameter when it does not exist, is not a number, or the
/// value makes the scenario invalid.
pub fn set_param(s: &crate::Scenario, param: &str, value: f64) -> Result<crate::Scenario, InputError> {
    let mut v = toml::Value::try_from(s).map_err(|e| InputError::Other(e.to_string()))?;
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
        .map_err(|e: toml::de::Error| InputError::Other(e.to_string()))?;
    out.validate()?;
    Ok(out)
}
