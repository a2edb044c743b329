//! The directory of a campaign of frozen-time analyses
//! (`alv-pitch monte-carlo-margins`, [`alv_pitch::campaign::margins`]):
//!
//! - `margins.csv`: one row a run and instant, `index` then the columns of
//!   `analyze --out`, streamed in run order;
//! - `margins_summary.json`: per instant the percentiles ([`LEVELS`]) of
//!   each measure ([`MEASURES`]) over the runs that reached it, each
//!   measure's worst run and instant with that run's draw, the nominal
//!   vehicle's values at the same instants, and the rank correlation of
//!   each run's worst value with each drawn parameter;
//! - `margins_envelope.{svg,png}` (a whole campaign): each margin's 1-99 %
//!   band, extremes, median and nominal along the flight, under the
//!   disturbance windows, the worst run marked;
//! - `margins.json`: the manifest ([`MarginsManifest`]).
//!
//! Written as a set ([`DirectorySet`]). The summary holds 18 numbers a run
//! (its draw and its worst values) and 8 a row (the envelope's exact
//! percentiles): about 64 MB for 10 000 runs at 101 instants.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};

use alv_pitch::analysis::{analyse_with, Jacobians};
use alv_pitch::campaign::margins::{self, check_margins, fly_margins, margins_header, MEASURES};
use alv_pitch::campaign::{fingerprint, Campaign};
use alv_pitch::dispersion::DRAW_COLUMNS;
use alv_pitch::error::{Error, Fault};
use alv_pitch::output::json_number;
use alv_pitch::study::{Autopilot, Study};
use vsc_core::campaign::{hex, rank_correlation, Envelope, Report, Worse};

use crate::output::DirectorySet;
use crate::plot::{register_fonts, write, Figure, Line, Panel, Style};

pub use alv_pitch::campaign::margins::LEVELS;

/// The `kind` of a margins manifest.
pub const MARGINS_KIND: &str = "monte-carlo-margins";

/// The format of `margins.json` written by this version.
pub const MARGINS_FORMAT: u32 = 1;

/// The files a margins directory may hold.
pub const MARGINS_FILES: [&str; 5] = [
    "margins.json",
    "margins.csv",
    "margins_summary.json",
    "margins_envelope.svg",
    "margins_envelope.png",
];

/// `margins.json`: what a margins directory holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginsManifest {
    /// [`MARGINS_FORMAT`].
    pub format: u32,
    /// [`MARGINS_KIND`].
    pub kind: String,
    /// The law analysed.
    pub law: Autopilot,
    /// Runs of the whole campaign.
    pub runs: usize,
    /// The seed.
    pub seed: u64,
    /// `[k, N]`, 1-based.
    pub shard: [usize; 2],
    /// The run indices `[first, end)` of this directory.
    pub range: [usize; 2],
    /// The spacing of the instants, s.
    pub every_s: f64,
    /// SHA-256 of the scenario's canonical TOML.
    pub scenario: String,
    /// Data rows of `margins.csv`.
    pub rows: usize,
    /// SHA-256 of `margins.csv`.
    pub margins_sha256: String,
}

/// Whether `dir` holds a finished margins run of the same campaign (only
/// such a directory is replaced without `--force`).
fn is_margins_of(dir: &Path, c: &Campaign, every: f64, scenario: &str) -> bool {
    if !crate::output::holds_only(dir, &MARGINS_FILES) {
        return false;
    }
    crate::output::read_input("manifest", &dir.join("margins.json"), 1 << 16)
        .ok()
        .and_then(|t| serde_json::from_str::<MarginsManifest>(&t).ok())
        .is_some_and(|m| {
            m.kind == MARGINS_KIND
                && [m.law] == c.laws[..]
                && m.runs == c.runs
                && m.seed == c.seed
                && m.shard == <[usize; 2]>::from(c.shard)
                && m.every_s == every
                && m.scenario == scenario
        })
}

/// What the sink keeps of each run for the summary.
struct RunWorst {
    run: usize,
    draw: [f64; 10],
    worst: [f64; 8],
    lost: bool,
}

/// A number of the summary JSON.
fn num(v: f64) -> Value {
    json_number(v)
}

/// Runs the analyses of `c`'s shard (one law) at `0, every, ...` into
/// `out` with `threads` worker threads (0: one per core) and `progress`
/// after each run: `margins.csv` streamed, then the summary, the figure (a
/// whole campaign) and the manifest, the directory written as a set.
///
/// # Errors
/// [`Error`] for bad input (checked before anything is written) or a failed
/// write; `out` keeps its previous contents then.
pub fn run_margins(
    study: &Study,
    c: &Campaign,
    every: f64,
    threads: usize,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Report, Error> {
    let instants = check_margins(study, c, every, threads)?;
    let law = c.laws[0];
    let scenario = fingerprint(study.scenario());
    let set = DirectorySet::open(out, |d| is_margins_of(d, c, every, &scenario), force)?;
    let written = (|| {
        let path = set.path().join("margins.csv");
        let file = std::fs::File::create(&path).map_err(|e| Error::io("write", &path, e))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        let mut hash = Sha256::new();
        let header = margins_header(law);
        w.write_all(header.as_bytes())
            .map_err(|e| Error::io("write", &path, e))?;
        hash.update(header.as_bytes());
        let mut env = margins::envelope(&instants);
        let mut runs: Vec<RunWorst> = Vec::with_capacity(c.range().len());
        let (mut rows, mut skipped) = (0usize, 0usize);
        let report = fly_margins(study, c, every, threads, progress, |r| {
            w.write_all(r.rows.as_bytes())
                .map_err(|e| Error::io("write", &path, e))?;
            hash.update(r.rows.as_bytes());
            rows += r.values.len();
            skipped += r.skipped;
            let mut worst = [f64::NAN; 8];
            for (k, v) in &r.values {
                env.push(r.run, *k, v)
                    .expect("the instants and measures of the envelope");
                for (m, (&x, (_, dir))) in v.iter().zip(&MEASURES).enumerate() {
                    let worse = match dir {
                        _ if !x.is_finite() => false,
                        _ if worst[m].is_nan() => true,
                        Worse::Lower => x < worst[m],
                        Worse::Higher => x > worst[m],
                        Worse::Neither => false,
                    };
                    if worse {
                        worst[m] = x;
                    }
                }
            }
            runs.push(RunWorst {
                run: r.run,
                draw: r.draw.values(),
                worst,
                lost: r.lost_at.is_some(),
            });
            Ok(())
        })?;
        w.flush().map_err(|e| Error::io("write", &path, e))?;
        drop(w);
        let sha = hex(&hash.finalize());
        let summary = summary_json(study, c, every, &instants, &env, &runs, skipped)?;
        let p = set.path().join("margins_summary.json");
        std::fs::write(&p, summary.0).map_err(|e| Error::io("write", &p, e))?;
        if c.is_whole() {
            figure(study, c, &set.path().join("margins_envelope"), &summary.1)?;
        }
        let range = c.range();
        let m = MarginsManifest {
            format: MARGINS_FORMAT,
            kind: MARGINS_KIND.into(),
            law,
            runs: c.runs,
            seed: c.seed,
            shard: c.shard.into(),
            range: [range.start, range.end],
            every_s: every,
            scenario: scenario.clone(),
            rows,
            margins_sha256: sha,
        };
        let text = serde_json::to_string_pretty(&m).map_err(|error| {
            Error::Internal(Fault::Json {
                what: "margins.json",
                error,
            })
        })?;
        let p = set.path().join("margins.json");
        std::fs::write(&p, format!("{text}\n")).map_err(|e| Error::io("write", &p, e))?;
        Ok(report)
    })();
    let report = written.map_err(|e| set.shown(e))?;
    set.commit()?;
    Ok(report)
}

/// What the figure draws: per measure the instants' percentiles and the
/// nominal values, and the worst cases.
struct Drawn {
    t: Vec<f64>,
    /// `percentiles[measure][level]`: one value an instant.
    percentiles: Vec<Vec<Vec<f64>>>,
    nominal: Vec<Vec<f64>>,
    worst: Vec<Option<vsc_core::campaign::WorstCase>>,
}

/// The summary's JSON text, and what the figure draws.
fn summary_json(
    study: &Study,
    c: &Campaign,
    every: f64,
    instants: &[f64],
    env: &Envelope,
    runs: &[RunWorst],
    skipped: usize,
) -> Result<(String, Drawn), Error> {
    let law = c.laws[0];
    let s = env.summary(&LEVELS);
    // The nominal vehicle at the same instants.
    let nominal = analyse_with(study, law, instants, Jacobians::Differences)?;
    let mut nom = vec![vec![f64::NAN; instants.len()]; MEASURES.len()];
    for f in &nominal.rows {
        if let Some(k) = instants.iter().position(|&t| t == f.t) {
            for (m, v) in margins::measures(f).into_iter().enumerate() {
                nom[m][k] = v;
            }
        }
    }
    let mut measures = Map::new();
    for (m, (name, dir)) in MEASURES.iter().enumerate() {
        let worse = match dir {
            Worse::Lower => "lower",
            Worse::Higher => "higher",
            Worse::Neither => "neither",
        };
        measures.insert(
            (*name).into(),
            json!({ "worse": worse, "nominal": nom[m].iter().map(|v| num(*v)).collect::<Vec<_>>() }),
        );
    }
    let per_instant: Vec<Value> = s
        .instants
        .iter()
        .map(|i| {
            let mut o = Map::new();
            o.insert("t_s".into(), num(i.t));
            o.insert("runs".into(), json!(i.runs));
            for (d, (name, _)) in i.measures.iter().zip(&MEASURES) {
                o.insert(
                    (*name).into(),
                    json!({
                        "count": d.count,
                        "missing": d.missing,
                        "percentiles": d.percentiles.iter().map(|v| num(*v)).collect::<Vec<_>>(),
                    }),
                );
            }
            Value::Object(o)
        })
        .collect();
    let mut worst = Map::new();
    let mut correlation = Map::new();
    for (m, ((name, dir), w)) in MEASURES.iter().zip(&s.worst).enumerate() {
        if *dir == Worse::Neither {
            continue;
        }
        let value = match w {
            None => Value::Null,
            Some(w) => {
                let r = runs
                    .iter()
                    .find(|r| r.run == w.run)
                    .expect("the worst run was flown");
                let draw: Map<String, Value> = DRAW_COLUMNS
                    .iter()
                    .zip(r.draw)
                    .map(|(k, v)| ((*k).to_string(), num(v)))
                    .collect();
                json!({ "run": w.run, "t_s": num(w.t), "value": num(w.value), "draw": draw })
            }
        };
        worst.insert((*name).into(), value);
        let y: Vec<f64> = runs.iter().map(|r| r.worst[m]).collect();
        let by: Map<String, Value> = DRAW_COLUMNS
            .iter()
            .enumerate()
            .map(|(j, k)| {
                let x: Vec<f64> = runs.iter().map(|r| r.draw[j]).collect();
                ((*k).to_string(), num(rank_correlation(&x, &y)))
            })
            .collect();
        correlation.insert((*name).into(), Value::Object(by));
    }
    let range = c.range();
    let doc = json!({
        "kind": MARGINS_KIND,
        "law": law.name(),
        "runs": c.runs,
        "seed": c.seed,
        "shard": <[usize; 2]>::from(c.shard),
        "range": [range.start, range.end],
        "every_s": every,
        "runs_lost": runs.iter().filter(|r| r.lost).count(),
        "instants_skipped": skipped,
        "levels": LEVELS,
        "measures": measures,
        "instants": per_instant,
        "worst": worst,
        "rank_correlation_of_worst_with_draw": correlation,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|error| {
        Error::Internal(Fault::Json {
            what: "margins_summary.json",
            error,
        })
    })?;
    let percentiles = (0..MEASURES.len())
        .map(|m| {
            (0..LEVELS.len())
                .map(|l| s.instants.iter().map(|i| i.measures[m].percentiles[l]).collect())
                .collect()
        })
        .collect();
    Ok((
        format!("{text}\n"),
        Drawn {
            t: instants.to_vec(),
            percentiles,
            nominal: nom,
            worst: s.worst,
        },
    ))
}

/// The envelope figure: the four margins along the flight.
fn figure(study: &Study, c: &Campaign, base: &Path, d: &Drawn) -> Result<(), Error> {
    register_fonts()?;
    // (measure, y label, sign): the gain-reduction margin drawn as the
    // positive dB of gain reduction the loop stands.
    let panels_of = [
        (0, "gain-reduction margin (dB)", -1.0),
        (1, "gain-increase margin (dB)", 1.0),
        (2, "phase margin (deg)", 1.0),
        (3, "delay margin (ms)", 1.0),
    ];
    struct Series {
        band_lo: Vec<f64>,
        band_hi: Vec<f64>,
        min: Vec<f64>,
        max: Vec<f64>,
        median: Vec<f64>,
        nominal: Vec<f64>,
        worst_t: Vec<f64>,
        worst_v: Vec<f64>,
        worst_label: String,
    }
    let level = |l: f64| {
        LEVELS
            .iter()
            .position(|&x| x == l)
            .expect("a level of the summary")
    };
    let series: Vec<Series> = panels_of
        .iter()
        .map(|&(m, _, sign)| {
            let p = &d.percentiles[m];
            let signed = |v: &Vec<f64>| v.iter().map(|x| sign * x).collect::<Vec<f64>>();
            let (lo, hi) = if sign < 0.0 { (99.0, 1.0) } else { (1.0, 99.0) };
            let (min, max) = if sign < 0.0 { (100.0, 0.0) } else { (0.0, 100.0) };
            let (worst_t, worst_v, worst_label) = match d.worst[m] {
                Some(w) => (
                    vec![w.t],
                    vec![sign * w.value],
                    format!("worst: run {} at {} s", w.run, w.t),
                ),
                None => (Vec::new(), Vec::new(), "worst: none".into()),
            };
            Series {
                band_lo: signed(&p[level(lo)]),
                band_hi: signed(&p[level(hi)]),
                min: signed(&p[level(min)]),
                max: signed(&p[level(max)]),
                median: signed(&p[level(50.0)]),
                nominal: signed(&d.nominal[m]),
                worst_t,
                worst_v,
                worst_label,
            }
        })
        .collect();
    let panels: Vec<Panel<'_>> = panels_of
        .iter()
        .zip(&series)
        .map(|(&(_, ylabel, _), s)| {
            Panel::new(
                ylabel,
                vec![
                    Line::new("runs: 1 to 99 %", &s.band_hi).styled(Style::BandTo(&s.band_lo)),
                    Line::new("runs: least", &s.min),
                    Line::new("runs: median", &s.median),
                    Line::new("nominal vehicle", &s.nominal),
                    Line::new("runs: most", &s.max),
                    Line::new(&s.worst_label, &s.worst_v)
                        .against(&s.worst_t)
                        .styled(Style::Crosses),
                ],
            )
        })
        .collect();
    let title = format!(
        "Frozen-time margins of the {} across {} dispersed runs (seed {}), the loop broken at the servo command",
        c.laws[0].name().to_uppercase(),
        c.runs,
        c.seed
    );
    let windows = study.scenario().disturbances.named_windows();
    let fig = Figure {
        shade: &windows,
        ..Figure::new(&title, "t (s)", &d.t, panels, (2, 2))
    };
    write(base, &fig, (1600, 1000))
}
