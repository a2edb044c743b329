//! The summary and figures of a finished campaign directory, read from its
//! files in a few passes with a fixed memory.
//!
//! The percentiles are exact nearest-rank order statistics (`r = ceil(q n / 100)`), found
//! by a radix selection on the order-preserving 64-bit key of each value: every pass
//! histograms the next 8 bits of the values that share the prefix chosen so far, and a
//! query whose candidates fall to [`COLLECT`] collects and sorts them. A query needs at most
//! 8 passes and typically 2 or 3; the memory is 1 KiB a query plus the collected
//! candidates, whatever the number of runs. The envelope of `theta_e(t)` is taken at no
//! more than [`ENVELOPE_POINTS`] instants.

use std::path::Path;

use super::files::{manifest, Lines};
use super::TRACE_DT;
use crate::plot::{register_fonts, write, Figure, Line, Panel, Style};
use alv_pitch::error::{CampaignFault, Error, Fault, InputError};

/// Candidates of a query below which they are collected and sorted.
pub const COLLECT: u64 = 1024;

/// The most instants of the envelope figure.
pub const ENVELOPE_POINTS: usize = 1001;

/// The order-preserving key of a float: `a < b` iff `key(a) < key(b)` (for
/// non-NaN values; `-0.0` sorts before `0.0`).
pub fn order_key(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// The float of an [`order_key`].
pub fn from_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// The nearest rank (1-based) of percentile `q` (in percent) among `n` values.
fn nearest_rank(q: f64, n: u64) -> u64 {
    (((q / 100.0) * n as f64).ceil() as u64).clamp(1, n.max(1))
}

/// Which order statistic a [`Query`] selects of `n` values.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Rank {
    /// The nearest rank of percentile `q` (percent).
    Nearest(f64),
    /// The lower neighbour of numpy's linear percentile `q`: rank
    /// `floor(q/100 (n - 1)) + 1`.
    Below(f64),
    /// Its upper neighbour (the same at the last rank).
    Above(f64),
}

impl Rank {
    /// The rank (1-based) among `n` values.
    fn of(self, n: u64) -> u64 {
        let lower = |q: f64| ((q / 100.0) * (n - 1) as f64).floor() as u64 + 1;
        match self {
            Rank::Nearest(q) => nearest_rank(q, n),
            Rank::Below(q) => lower(q).clamp(1, n),
            Rank::Above(q) => (lower(q) + 1).clamp(1, n),
        }
    }
}

/// One order statistic being selected.
#[derive(Clone, Debug)]
struct Query {
    /// Which one.
    q: Rank,
    rank: u64,
    prefix: u64,
    bits: u32,
    below: u64,
    hist: Vec<u32>,
    collected: Vec<u64>,
    collecting: bool,
    result: Option<f64>,
}

impl Query {
    fn new(q: Rank) -> Self {
        Self {
            q,
            rank: 0,
            prefix: 0,
            bits: 0,
            below: 0,
            hist: vec![0; 256],
            collected: Vec::new(),
            collecting: false,
            result: None,
        }
    }

    #[inline]
    fn add(&mut self, key: u64) {
        if self.result.is_some() || (self.bits > 0 && key >> (64 - self.bits) != self.prefix) {
            return;
        }
        if self.collecting {
            self.collected.push(key);
        } else {
            self.hist[((key >> (56 - self.bits)) & 0xff) as usize] += 1;
        }
    }

    /// Narrows the prefix after a pass over all `n` values.
    fn end_pass(&mut self, first: bool, n: u64) {
        if self.result.is_some() {
            return;
        }
        if n == 0 {
            self.result = Some(0.0);
            return;
        }
        if first {
            self.rank = self.q.of(n);
        }
        if self.collecting {
            self.collected.sort_unstable();
            let i = (self.rank - 1 - self.below) as usize;
            self.result = Some(from_key(self.collected[i]));
            self.collected = Vec::new();
            self.hist = Vec::new();
            return;
        }
        let mut cum = 0u64;
        for (d, &c) in self.hist.iter().enumerate() {
            if self.below + cum + c as u64 >= self.rank {
                self.below += cum;
                self.prefix = (self.prefix << 8) | d as u64;
                self.bits += 8;
                if self.bits == 64 {
                    self.result = Some(from_key(self.prefix));
                    self.hist = Vec::new();
                } else if c as u64 <= COLLECT {
                    self.collecting = true;
                    self.collected.reserve(c as usize);
                }
                break;
            }
            cum += c as u64;
        }
        self.hist.iter_mut().for_each(|h| *h = 0);
    }
}

/// Exact percentiles of many columns of values read in passes.
#[derive(Clone, Debug, Default)]
pub struct Selection {
    counts: Vec<u64>,
    queries: Vec<Vec<Query>>,
    first: bool,
}

impl Selection {
    /// A selection of percentiles `qs` (percent; 100 is the maximum) of each of
    /// `columns` columns.
    pub fn new(columns: usize, qs: &[f64]) -> Self {
        Self {
            counts: vec![0; columns],
            queries: vec![qs.iter().map(|&q| Query::new(Rank::Nearest(q))).collect(); columns],
            first: true,
        }
    }

    /// A selection of numpy's linear percentiles `qs` (percent) of each of
    /// `columns` columns: the two order statistics around each, read by
    /// [`Selection::linear_results`].
    pub fn linear(columns: usize, qs: &[f64]) -> Self {
        let pair = qs
            .iter()
            .flat_map(|&q| [Query::new(Rank::Below(q)), Query::new(Rank::Above(q))])
            .collect();
        Self {
            counts: vec![0; columns],
            queries: vec![pair; columns],
            first: true,
        }
    }

    /// The linear percentiles of column `c` of a [`Selection::linear`], as
    /// numpy's `percentile` computes them (NaN for an empty column).
    pub fn linear_results(&self, c: usize) -> Vec<f64> {
        let n = self.counts[c];
        self.queries[c]
            .chunks(2)
            .map(|pair| {
                let (Rank::Below(q), Some(a), Some(b)) = (pair[0].q, pair[0].result, pair[1].result) else {
                    return f64::NAN;
                };
                if n == 0 {
                    return f64::NAN;
                }
                let r = q / 100.0 * (n - 1) as f64;
                let f = r - r.floor();
                // numpy's lerp, from the nearer end.
                if f >= 0.5 {
                    b - (b - a) * (1.0 - f)
                } else {
                    a + (b - a) * f
                }
            })
            .collect()
    }

    /// Whether column `c` still needs its values.
    pub fn wants(&self, c: usize) -> bool {
        self.queries[c].iter().any(|q| q.result.is_none())
    }

    /// Whether every percentile is known.
    pub fn done(&self) -> bool {
        (0..self.queries.len()).all(|c| !self.wants(c))
    }

    /// Value `v` of column `c` (every value, in every pass).
    #[inline]
    pub fn add(&mut self, c: usize, v: f64) {
        if self.first {
            self.counts[c] += 1;
        }
        let key = order_key(v);
        for q in &mut self.queries[c] {
            q.add(key);
        }
    }

    /// Ends a pass over all values.
    pub fn end_pass(&mut self) {
        for (c, qs) in self.queries.iter_mut().enumerate() {
            for q in qs {
                q.end_pass(self.first, self.counts[c]);
            }
        }
        self.first = false;
    }

    /// The percentiles of column `c`, in the order given (0 for an empty column).
    pub fn results(&self, c: usize) -> Vec<f64> {
        self.queries[c].iter().map(|q| q.result.unwrap_or(0.0)).collect()
    }

    /// The number of values of column `c`.
    pub fn count(&self, c: usize) -> u64 {
        self.counts[c]
    }
}

/// Percentiles of the summary (p50, p95, p99, max).
const STATS: [f64; 4] = [50.0, 95.0, 99.0, 100.0];

/// Percentiles of the envelope (p5, median, p95).
const ENVELOPE: [f64; 3] = [5.0, 50.0, 95.0];

/// Writes `summary.json` and the figures of a complete campaign directory from its
/// `campaign.json`, `runs.csv` and `traces.csv` (already verified), reading them in a
/// few passes (see the module docs).
pub(super) fn finalize(dir: &Path) -> Result<(), Error> {
    let c = manifest(dir)?;
    let nl = c.laws.len();
    let header = super::metrics_csv_header();
    let cols: Vec<&str> = header.trim_end().split(',').collect();
    let col = |name: &'static str| {
        cols.iter()
            .position(|h| *h == name)
            .ok_or(Error::Internal(Fault::Column(name)))
    };
    let (ci, ct, ca, cd) = (
        col("completed")?,
        col("max_abs_theta_e_deg")?,
        col("max_abs_alpha_deg")?,
        col("max_abs_delta_deg")?,
    );
    let bad = |file: &'static str| -> Error {
        InputError::campaign(dir, file, CampaignFault::NotANumberField).into()
    };
    // Samples of a whole trace: the horizon's, from the first completed run.
    let mut samples: Option<usize> = None;
    let mut stride = 1;
    let mut stats = Selection::new(3 * nl, &STATS);
    let mut envelope = Selection::default();
    let (mut rows, mut completed) = (vec![0u64; nl], vec![0u64; nl]);
    // The histogram's range of each law (its own bins), from the first pass.
    let (mut lo, mut hi) = (vec![f64::INFINITY; nl], vec![f64::NEG_INFINITY; nl]);
    let bins = 30;
    let mut counts = vec![vec![0.0; bins]; nl];
    let mut pass = 0;
    loop {
        let mut runs = Lines::open(dir, "runs.csv")?;
        let mut traces = Lines::open(dir, "traces.csv")?;
        runs.next_line()?;
        traces.next_line()?;
        // Each law's bins, from the range found in the first pass.
        let edges: Vec<(f64, f64)> = (0..nl).map(|l| bin_range(lo[l], hi[l], bins)).collect();
        while let Some(line) = runs.next_line()? {
            let f: Vec<&str> = line.split(',').collect();
            let law = c
                .laws
                .iter()
                .position(|l| Some(&l.name()) == f.get(1))
                .ok_or_else(|| bad("runs.csv"))?;
            let done = f.get(ci) == Some(&"true");
            let num = |k: usize| {
                f.get(k)
                    .and_then(|s| s.parse::<f64>().ok())
                    .ok_or_else(|| bad("runs.csv"))
            };
            let te = num(ct)?;
            if pass == 0 {
                rows[law] += 1;
                completed[law] += u64::from(done);
                lo[law] = lo[law].min(te);
                hi[law] = hi[law].max(te);
            } else if pass == 1 {
                let (hlo, w) = edges[law];
                let b = ((te - hlo) / w).max(0.0) as usize;
                counts[law][b.min(bins - 1)] += 1.0;
            }
            for (k, v) in [(0, te), (1, num(ca)?), (2, num(cd)?)] {
                if stats.wants(3 * law + k) {
                    stats.add(3 * law + k, v);
                }
            }
            let trace = traces.next_line()?.ok_or_else(|| bad("traces.csv"))?;
            if !done {
                continue;
            }
            let values = trace.split(',').skip(2);
            let n = match samples {
                Some(n) => n,
                None => {
                    let n = values.clone().count();
                    samples = Some(n);
                    stride = n.div_ceil(ENVELOPE_POINTS).max(1);
                    envelope = Selection::new(nl * n.div_ceil(stride), &ENVELOPE);
                    n
                }
            };
            let m = n.div_ceil(stride);
            if !(0..m).any(|j| envelope.wants(law * m + j)) {
                continue;
            }
            let mut got = 0;
            for (s, v) in values.enumerate() {
                got += 1;
                if s % stride == 0 && s < n {
                    let v = v.parse::<f64>().map_err(|_| bad("traces.csv"))?;
                    envelope.add(law * m + s / stride, v);
                }
            }
            if got != n {
                return Err(
                    InputError::campaign(dir, "traces.csv", CampaignFault::SampleCounts { got, n }).into(),
                );
            }
        }
        stats.end_pass();
        envelope.end_pass();
        pass += 1;
        if pass >= 2 && stats.done() && envelope.done() {
            break;
        }
        if pass > 12 {
            return Err(Error::Internal(Fault::Percentiles));
        }
    }
    // summary.json
    let mut summary = serde_json::Map::new();
    summary.insert("runs".into(), c.runs.into());
    summary.insert("seed".into(), c.seed.into());
    let n = crate::output::json_number;
    let stat = |k: usize| {
        let r = stats.results(k);
        serde_json::json!({"p50": n(r[0]), "p95": n(r[1]), "p99": n(r[2]), "max": n(r[3])})
    };
    for (j, law) in c.laws.iter().enumerate() {
        summary.insert(
            law.name().to_string(),
            serde_json::json!({
                "runs": rows[j],
                "completed_fraction": n(completed[j] as f64 / rows[j].max(1) as f64),
                "max_abs_theta_e_deg": stat(3 * j),
                "max_abs_alpha_deg": stat(3 * j + 1),
                "max_abs_delta_deg": stat(3 * j + 2),
            }),
        );
    }
    let j = serde_json::to_string_pretty(&serde_json::Value::Object(summary)).map_err(|error| {
        Error::Internal(Fault::Json {
            what: "summary.json",
            error,
        })
    })?;
    let p = dir.join("summary.json");
    std::fs::write(&p, format!("{j}\n")).map_err(|e| Error::io("write", p, e))?;
    // The envelope figure.
    register_fonts()?;
    let n = samples.unwrap_or(0);
    let m = n.div_ceil(stride);
    let t: Vec<f64> = (0..m).map(|k| (k * stride) as f64 * TRACE_DT).collect();
    let env: Vec<[Vec<f64>; 3]> = (0..nl)
        .map(|law| {
            let mut out: [Vec<f64>; 3] = Default::default();
            for k in 0..m {
                // A law without a completed run has an empty envelope.
                if envelope.count(law * m + k) == 0 {
                    continue;
                }
                for (o, v) in out.iter_mut().zip(envelope.results(law * m + k)) {
                    o.push(v);
                }
            }
            out
        })
        .collect();
    let labels: Vec<[String; 2]> = c
        .laws
        .iter()
        .map(|l| [format!("{l}: p5 to p95"), format!("{l}: median")])
        .collect();
    let panels: Vec<Panel<'_>> = env
        .iter()
        .zip(&labels)
        .map(|([a, b, cc], lab)| Panel {
            ylabel: "θ_e (deg)",
            lines: vec![
                Line::new(&lab[0], cc).styled(Style::BandTo(a)),
                Line::new(&lab[1], b),
            ],
            log: false,
            min_span: 0.0,
        })
        .collect();
    let title = format!(
        "Monte Carlo: p5-p95 envelope of θ_e over the completed runs of {} dispersed (seed {})",
        c.runs, c.seed
    );
    stacked(&dir.join("envelope"), &title, "t (s)", &t, panels)?;
    // Histograms of max |theta_e|, each law on its own 30 bins, as bars.
    let centres: Vec<Vec<f64>> = (0..nl)
        .map(|l| {
            let (b0, w) = bin_range(lo[l], hi[l], bins);
            (0..bins).map(|k| b0 + (k as f64 + 0.5) * w).collect()
        })
        .collect();
    let hl: Vec<String> = c.laws.iter().map(|l| format!("{l}: runs per bin")).collect();
    let panels: Vec<Panel<'_>> = counts
        .iter()
        .zip(&hl)
        .zip(&centres)
        .map(|((cnt, l), x)| Panel {
            ylabel: "runs",
            lines: vec![Line::new(l, cnt).against(x).styled(Style::Bars)],
            log: false,
            min_span: 0.0,
        })
        .collect();
    let title = format!(
        "Monte Carlo: histogram of max |θ_e| (deg), {} runs, each law on its own bins",
        c.runs
    );
    stacked(&dir.join("histogram"), &title, "max |θ_e| (deg)", &[], panels)
}

/// The first edge and the width of `bins` bins over `[lo, hi]` (a unit
/// range where the values do not spread).
fn bin_range(lo: f64, hi: f64, bins: usize) -> (f64, f64) {
    let (a, b) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    (a, (b - a) / bins as f64)
}

/// Writes a figure of panels stacked in one column, 450 px a panel.
fn stacked(base: &Path, title: &str, xlabel: &str, x: &[f64], panels: Vec<Panel<'_>>) -> Result<(), Error> {
    let rows = panels.len().max(1);
    write(
        base,
        &Figure::new(title, xlabel, x, panels, (rows, 1)),
        (1200, 450 * rows as u32),
    )
}
