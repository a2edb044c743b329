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
//! - `margins_scenario.toml`: the scenario flown (its fingerprint is the
//!   manifest's), from which `analyze --scenario margins_scenario.toml --run
//!   I --seed S` reproduces any run, and `merge` the summary;
//! - `margins.json`: the manifest ([`MarginsManifest`]).
//!
//! The summary and the figure are made from the files (`finalize`), by
//! the same code for a campaign and for the merge of its shards
//! ([`merge_margins`], which verifies each shard's manifest, scenario and
//! checksum and every row's run first), so the two give the same bytes.
//! Written as a set ([`DirectorySet`]). The summary's percentiles are exact
//! order statistics found in a few passes over `margins.csv` with a fixed
//! memory (a radix selection, as the campaign's summary finds its own:
//! about 14 KiB an instant and measure, whatever the runs); what grows with
//! the runs is 18 numbers a run (its draw and worst values, for the rank
//! correlations): 144 bytes a run.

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
use vsc_core::campaign::{
    hex, rank_correlation, Distribution, InstantSummary, Report, Summary, Worse, WorstCase,
};

use crate::output::DirectorySet;
use crate::plot::{register_fonts, write, Figure, Line, Panel, Style};

pub use alv_pitch::campaign::margins::LEVELS;

/// The `kind` of a margins manifest.
pub const MARGINS_KIND: &str = "monte-carlo-margins";

/// The format of `margins.json` written by this version.
pub const MARGINS_FORMAT: u32 = 1;

/// The files a margins directory may hold.
pub const MARGINS_FILES: [&str; 6] = [
    "margins.json",
    "margins.csv",
    "margins_scenario.toml",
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
    crate::output::read_input("manifest", &dir.join("margins.json"), super::files::MAX_MANIFEST)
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

/// What the summary keeps of each run.
struct RunWorst {
    run: usize,
    draw: [f64; 10],
    worst: [f64; 8],
    /// Fewer rows than instants: lost before the end.
    short: bool,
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
        let mut w = TableOut::create(set.path(), &margins_header(law))?;
        let mut rows = 0usize;
        let report = fly_margins(study, c, every, threads, progress, |r| {
            rows += r.analysed;
            w.write(&r.rows)
        })?;
        let sha = w.finish()?;
        write_scenario(set.path(), study)?;
        finalize(set.path(), study, c, every, rows, sha, &instants)?;
        Ok(report)
    })();
    let report = written.map_err(|e| set.shown(e))?;
    set.commit()?;
    Ok(report)
}

/// `margins.csv` being written: buffered, hashed as it goes.
struct TableOut {
    path: std::path::PathBuf,
    w: std::io::BufWriter<std::fs::File>,
    hash: Sha256,
}

impl TableOut {
    /// Creates `dir/margins.csv` and writes `header` (with its line end).
    fn create(dir: &Path, header: &str) -> Result<Self, Error> {
        let path = dir.join("margins.csv");
        let file = std::fs::File::create(&path).map_err(|e| Error::io("write", &path, e))?;
        let mut t = Self {
            path,
            w: std::io::BufWriter::with_capacity(1 << 16, file),
            hash: Sha256::new(),
        };
        t.write(header)?;
        Ok(t)
    }

    /// Appends `text`.
    fn write(&mut self, text: &str) -> Result<(), Error> {
        self.hash.update(text.as_bytes());
        self.w
            .write_all(text.as_bytes())
            .map_err(|e| Error::io("write", &self.path, e))
    }

    /// Flushes the file and returns its SHA-256.
    fn finish(mut self) -> Result<String, Error> {
        self.w.flush().map_err(|e| Error::io("write", &self.path, e))?;
        Ok(hex(&self.hash.finalize()))
    }
}

/// Writes `margins_scenario.toml`: the scenario's canonical TOML, whose
/// SHA-256 is its [`fingerprint`].
fn write_scenario(dir: &Path, study: &Study) -> Result<(), Error> {
    let text = toml::to_string(study.scenario()).map_err(|e| Error::Internal(Fault::Toml(e)))?;
    let p = dir.join("margins_scenario.toml");
    std::fs::write(&p, text).map_err(|e| Error::io("write", &p, e))
}

/// The summary, the figure (a whole campaign) and the manifest of the
/// directory `dir` whose `margins.csv` holds `rows` rows of SHA-256 `sha`:
/// read back from the file, so that a campaign and the merge of its shards
/// give the same bytes.
fn finalize(
    dir: &Path,
    study: &Study,
    c: &Campaign,
    every: f64,
    rows: usize,
    sha: String,
    instants: &[f64],
) -> Result<(), Error> {
    let law = c.laws[0];
    let (summary, runs) = read_back(dir, study, c, instants)?;
    let summary = summary_json(study, c, every, instants, summary, &runs)?;
    let p = dir.join("margins_summary.json");
    std::fs::write(&p, summary.0).map_err(|e| Error::io("write", &p, e))?;
    if c.is_whole() {
        figure(study, c, &dir.join("margins_envelope"), &summary.1)?;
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
        scenario: fingerprint(study.scenario()),
        rows,
        margins_sha256: sha,
    };
    let text = serde_json::to_string_pretty(&m).map_err(|error| {
        Error::Internal(Fault::Json {
            what: "margins.json",
            error,
        })
    })?;
    let p = dir.join("margins.json");
    std::fs::write(&p, format!("{text}\n")).map_err(|e| Error::io("write", &p, e))
}

/// One row of `margins.csv` as the summary reads it.
struct Row {
    run: usize,
    instant: usize,
    values: [f64; 8],
}

/// The columns of `margins.csv` the summary reads.
struct Columns {
    index: usize,
    t: usize,
    measures: [Option<usize>; 8],
    pole_re: Vec<usize>,
}

impl Columns {
    fn of(header: &str) -> Option<Self> {
        let names: Vec<&str> = header.split(',').collect();
        let col = |n: &str| names.iter().position(|h| *h == n);
        let mut measures = [None; 8];
        for (m, (n, _)) in MEASURES.iter().enumerate() {
            measures[m] = col(n);
        }
        Some(Self {
            index: col("index")?,
            t: col("t_s")?,
            measures,
            pole_re: names
                .iter()
                .enumerate()
                .filter(|(_, n)| n.starts_with("pole") && n.ends_with("_re_rad_s"))
                .map(|(k, _)| k)
                .collect(),
        })
    }

    /// The row `line` at `instants`, or `None` for a row of other columns
    /// or instants.
    fn row(&self, line: &str, instants: &[f64]) -> Option<Row> {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok());
        let run = f.get(self.index)?.parse().ok()?;
        let t = num(self.t)?;
        let instant = instants.iter().position(|&x| x == t)?;
        let mut values = [f64::NAN; 8];
        for (m, c) in self.measures.iter().enumerate() {
            values[m] = match c {
                Some(c) => num(*c)?,
                // The largest real part of the closed-loop poles.
                None => {
                    let mut max = f64::NEG_INFINITY;
                    for &p in &self.pole_re {
                        max = max.max(num(p)?);
                    }
                    max
                }
            };
        }
        Some(Row { run, instant, values })
    }
}

/// Calls `each` with every row of `dir`'s `margins.csv`.
fn each_row(dir: &Path, instants: &[f64], mut each: impl FnMut(Row)) -> Result<(), Error> {
    use std::io::BufRead;
    let path = dir.join("margins.csv");
    let file = std::fs::File::open(&path).map_err(|e| Error::io("read", &path, e))?;
    let mut lines = std::io::BufReader::with_capacity(1 << 16, file).lines();
    let bad = || Error::Internal(Fault::ReadBack(path.clone()));
    let header = lines
        .next()
        .ok_or_else(bad)?
        .map_err(|e| Error::io("read", &path, e))?;
    let cols = Columns::of(&header).ok_or_else(bad)?;
    for line in lines {
        let line = line.map_err(|e| Error::io("read", &path, e))?;
        each(cols.row(&line, instants).ok_or_else(bad)?);
    }
    Ok(())
}

/// The summary (percentiles, counts, worst cases) and each run's worst
/// values and draw, read from `dir`'s `margins.csv` (the runs of `c`'s
/// shard) in a few passes with a fixed memory for the percentiles: a radix
/// selection of the two order statistics around each of numpy's linear
/// percentiles ([`Selection::linear`](super::summary::Selection::linear)),
/// 14 queries of 1 KiB an instant and measure, whatever the runs. What grows
/// with the runs is 18 numbers a run (its draw and worst values, for the
/// rank correlations).
fn read_back(
    dir: &Path,
    study: &Study,
    c: &Campaign,
    instants: &[f64],
) -> Result<(Summary, Vec<RunWorst>), Error> {
    let m = MEASURES.len();
    let cell = |instant: usize, measure: usize| instant * m + measure;
    let mut sel = super::summary::Selection::linear(instants.len() * m, &LEVELS);
    let mut reached = vec![0usize; instants.len()];
    let mut missing = vec![vec![0usize; m]; instants.len()];
    let mut worst: Vec<Option<WorstCase>> = vec![None; m];
    let mut runs: Vec<RunWorst> = Vec::with_capacity(c.range().len());
    let mut rows_of = std::collections::BTreeMap::<usize, usize>::new();
    // The first pass: the counts, the worst cases and the runs, and the
    // selection's first histograms.
    each_row(dir, instants, |r| {
        reached[r.instant] += 1;
        *rows_of.entry(r.run).or_default() += 1;
        if runs.last().is_none_or(|w| w.run != r.run) {
            runs.push(RunWorst {
                run: r.run,
                draw: study.scenario().dispersions.draw(c.seed, r.run as u64).values(),
                worst: [f64::NAN; 8],
                short: false,
            });
        }
        let w = runs.last_mut().expect("pushed");
        for (k, (&x, (_, dir))) in r.values.iter().zip(&MEASURES).enumerate() {
            if !x.is_finite() {
                missing[r.instant][k] += 1;
                continue;
            }
            sel.add(cell(r.instant, k), x);
            let worse = |than: f64| match dir {
                Worse::Lower => x < than,
                Worse::Higher => x > than,
                Worse::Neither => false,
            };
            if w.worst[k].is_nan() || worse(w.worst[k]) {
                w.worst[k] = x;
            }
            if *dir != Worse::Neither && worst[k].is_none_or(|b| worse(b.value)) {
                worst[k] = Some(WorstCase {
                    run: r.run,
                    t: instants[r.instant],
                    value: x,
                });
            }
        }
    })?;
    sel.end_pass();
    while !sel.done() {
        each_row(dir, instants, |r| {
            for (k, &x) in r.values.iter().enumerate() {
                if x.is_finite() && sel.wants(cell(r.instant, k)) {
                    sel.add(cell(r.instant, k), x);
                }
            }
        })?;
        sel.end_pass();
    }
    // A run with fewer rows than instants was lost before the end (or had
    // an instant with no linear loop).
    for r in &mut runs {
        r.short = rows_of[&r.run] < instants.len();
    }
    let summary = Summary {
        names: MEASURES.iter().map(|(n, _)| (*n).to_string()).collect(),
        levels: LEVELS.to_vec(),
        instants: instants
            .iter()
            .enumerate()
            .map(|(i, &t)| InstantSummary {
                t,
                runs: reached[i],
                measures: (0..m)
                    .map(|k| Distribution {
                        count: sel.count(cell(i, k)) as usize,
                        missing: missing[i][k],
                        percentiles: sel.linear_results(cell(i, k)),
                    })
                    .collect(),
            })
            .collect(),
        worst,
    };
    Ok((summary, runs))
}

/// What the figure draws: per measure the instants' percentiles and the
/// nominal values, and the worst cases.
struct Drawn {
    t: Vec<f64>,
    /// `percentiles[measure][level]`: one value an instant.
    percentiles: Vec<Vec<Vec<f64>>>,
    nominal: Vec<Vec<f64>>,
    worst: Vec<Option<vsc_core::campaign::WorstCase>>,
    /// The runs analysed at the last instant (not lost before it).
    at_end: usize,
}

/// The summary's JSON text, and what the figure draws.
fn summary_json(
    study: &Study,
    c: &Campaign,
    every: f64,
    instants: &[f64],
    s: Summary,
    runs: &[RunWorst],
) -> Result<(String, Drawn), Error> {
    let law = c.laws[0];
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
        "runs_short": runs.iter().filter(|r| r.short).count(),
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
            at_end: s.instants.last().map_or(0, |i| i.runs),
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
    // A margin that exists in no run at no instant (the DSM's gain-increase
    // margin: no phase crossover above its gain crossover) is said in the
    // title, not drawn as an empty panel.
    let exists = |s: &Series| s.median.iter().chain(&s.min).any(|v| v.is_finite());
    let absent: Vec<&str> = panels_of
        .iter()
        .zip(&series)
        .filter(|(_, s)| !exists(s))
        .map(|(&(_, ylabel, _), _)| ylabel.split(" (").next().unwrap_or(ylabel))
        .collect();
    let panels: Vec<Panel<'_>> = panels_of
        .iter()
        .zip(&series)
        .filter(|(_, s)| exists(s))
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
    let none = if absent.is_empty() {
        String::new()
    } else {
        format!("; no {} in any run (infinite)", absent.join(", no "))
    };
    let title = format!(
        "Frozen-time margins of the {} across {} dispersed runs (seed {}), each up to its loss ({} reach the end){none}",
        c.laws[0].name().to_uppercase(),
        c.runs,
        c.seed,
        d.at_end
    );
    let windows = study.scenario().disturbances.named_windows();
    let n = panels.len();
    let (grid, size) = if n == 4 {
        ((2, 2), (1600, 1000))
    } else {
        ((n.max(1), 1), (1600, 420 * n.max(1) as u32))
    };
    let fig = Figure {
        shade: &windows,
        ..Figure::new(&title, "t (s)", &d.t, panels, grid)
    };
    write(base, &fig, size)
}

/// The manifest and scenario of margins shard `dir`, checked for what can
/// be checked alone: format and kind, a shard, range and rows that can be,
/// the digests' form, and a scenario file whose fingerprint is the
/// manifest's.
fn shard_of(dir: &Path) -> Result<(MarginsManifest, alv_pitch::Scenario), Error> {
    use super::files::{open, MAX_MANIFEST};
    use alv_pitch::error::{CampaignFault, InputError};
    use std::io::Read;
    let bad =
        |file: &'static str, fault: CampaignFault| -> Error { InputError::campaign(dir, file, fault).into() };
    let mut text = String::new();
    open(dir, "margins.json")?
        .take(MAX_MANIFEST)
        .read_to_string(&mut text)
        .map_err(|_| bad("margins.json", CampaignFault::NotUtf8))?;
    let m: MarginsManifest =
        serde_json::from_str(&text).map_err(|e| bad("margins.json", CampaignFault::NotManifest(e)))?;
    if m.format != MARGINS_FORMAT || m.kind != MARGINS_KIND {
        return Err(bad(
            "margins.json",
            CampaignFault::Format {
                format: m.format,
                kind: m.kind,
                reads: MARGINS_FORMAT,
                reads_kind: MARGINS_KIND,
            },
        ));
    }
    let shard = super::Shard::new(m.shard[0], m.shard[1])
        .map_err(|_| bad("margins.json", CampaignFault::Impossible))?;
    if m.runs == 0 || m.runs > super::MAX_RUNS || shard.n() > m.runs {
        return Err(bad("margins.json", CampaignFault::Impossible));
    }
    let range = shard.range(m.runs);
    if m.range != [range.start, range.end] {
        return Err(bad("margins.json", CampaignFault::Misfit));
    }
    for (field, v) in [("scenario", &m.scenario), ("margins_sha256", &m.margins_sha256)] {
        if v.len() != 64
            || !v
                .bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
        {
            return Err(bad("margins.json", CampaignFault::NotDigest { field }));
        }
    }
    let mut toml_text = String::new();
    open(dir, "margins_scenario.toml")?
        .take(MAX_MANIFEST)
        .read_to_string(&mut toml_text)
        .map_err(|_| bad("margins_scenario.toml", CampaignFault::NotUtf8))?;
    let origin = dir.join("margins_scenario.toml").display().to_string();
    let scenario = alv_pitch::Scenario::parse_toml_named(&toml_text, &origin)?;
    if fingerprint(&scenario) != m.scenario {
        return Err(bad("margins_scenario.toml", CampaignFault::ScenarioFile));
    }
    Ok((m, scenario))
}

/// Merges margins shard directories into `out` (`alv-pitch merge` of the
/// shards of `monte-carlo-margins`): checks that their manifests belong to
/// one campaign (the command line's checks of any shards,
/// [`alv_pitch::campaign::order_shards`], and one spacing) and cover every
/// shard once, streams their rows in run order into the merged
/// `margins.csv` while verifying each file's checksum and every row's run,
/// then finalizes with the code of an unsharded campaign: the same bytes.
///
/// # Errors
/// [`Error::Input`] naming the shard and the file when the shards do not
/// fit together or one is corrupt; `out` keeps its previous contents then.
pub fn merge_margins(shards: &[&Path], out: &Path, force: bool) -> Result<(), Error> {
    use alv_pitch::campaign::{order_shards, ShardPart};
    use alv_pitch::error::{CampaignFault, InputError};
    super::files::refuse_out_in_shards(shards, out)?;
    let parts = shards
        .iter()
        .map(|d| shard_of(d).map(|(m, s)| (d.to_path_buf(), m, s)))
        .collect::<Result<Vec<_>, Error>>()?;
    let ids: Vec<ShardPart> = parts
        .iter()
        .map(|(dir, m, _)| ShardPart {
            source: dir.clone(),
            campaign: Campaign {
                laws: vec![m.law],
                runs: m.runs,
                seed: m.seed,
                shard: super::Shard::new(m.shard[0], m.shard[1]).expect("checked by shard_of"),
            },
            scenario: m.scenario.clone(),
        })
        .collect();
    let order = order_shards(&ids, "margins.json")?;
    let first = &parts[order[0]];
    for &i in &order {
        let (dir, m, _) = &parts[i];
        if m.every_s != first.1.every_s {
            return Err(InputError::campaign(
                dir,
                "margins.json",
                CampaignFault::OtherSpacing {
                    every: m.every_s,
                    first_every: first.1.every_s,
                },
            )
            .into());
        }
    }
    let every = first.1.every_s;
    let whole = Campaign {
        shard: super::Shard::WHOLE,
        ..ids[order[0]].campaign.clone()
    };
    let study = Study::new(first.2.clone())?;
    let instants = check_margins(&study, &whole, every, 0)?;
    let law = whole.laws[0];
    let scenario = first.1.scenario.clone();
    let set = DirectorySet::open(out, |d| is_margins_of(d, &whole, every, &scenario), force)?;
    let written = (|| {
        let header = margins_header(law);
        let mut w = TableOut::create(set.path(), &header)?;
        let mut total = 0;
        for &i in &order {
            let (dir, m, _) = &parts[i];
            let bad =
                |fault: CampaignFault| -> Error { InputError::campaign(dir, "margins.csv", fault).into() };
            let mut lines = super::files::Lines::open(dir, "margins.csv")?;
            if lines.next_line()? != Some(header.trim_end()) {
                return Err(bad(CampaignFault::Header));
            }
            let (mut rows, mut last) = (0usize, m.range[0]);
            while let Some(line) = lines.next_line()? {
                rows += 1;
                let field = line.split(',').next().unwrap_or_default();
                let run = field
                    .parse::<usize>()
                    .ok()
                    .filter(|r| (last..m.range[1]).contains(r));
                let Some(run) = run else {
                    return Err(bad(CampaignFault::RowRun {
                        row: rows,
                        run: alv_pitch::error::clip(field, alv_pitch::error::MAX_SHOWN),
                        first: m.range[0],
                        end: m.range[1],
                    }));
                };
                last = run;
                w.write(line)?;
                w.write("\n")?;
            }
            if rows != m.rows || lines.digest() != m.margins_sha256 {
                return Err(bad(CampaignFault::Checksum));
            }
            total += rows;
        }
        let sha = w.finish()?;
        write_scenario(set.path(), &study)?;
        finalize(set.path(), &study, &whole, every, total, sha, &instants)
    })();
    written.map_err(|e| set.shown(e))?;
    set.commit()
}

/// Whether `dir` is a shard directory of a margins campaign (it holds
/// `margins.json`): `merge` joins those with [`merge_margins`].
pub fn is_margins_shard(dir: &Path) -> bool {
    dir.join("margins.json").is_file()
}
