//! The distribution of measures across the runs of a campaign, instant by
//! instant ([`Envelope`]): the percentiles of each measure at each instant
//! and the run and instant that set its worst value. What a Monte Carlo
//! linear analysis reports: the stability margins of every dispersed run
//! along the flight, their envelope, and the worst case.
//!
//! Percentiles are those of numpy's `percentile` with its default
//! (`linear`) method over the values that exist: a measure that is not
//! finite at a run and instant (a margin that does not exist, as a phase
//! margin without a gain crossover, or an infinite gain margin) is counted
//! as missing, not ranked. The worst value is the smallest or the largest,
//! as the measure's [`Worse`] says; ties go to the first run, then the
//! first instant.
//!
//! ```
//! use vsc_core::campaign::{Envelope, Worse};
//!
//! // Two measures at two instants, three runs.
//! let mut e = Envelope::new(&[("pm_deg", Worse::Lower), ("gm_db", Worse::Higher)], &[0.0, 1.0]);
//! for (run, pm) in [(0, 40.0), (1, 30.0), (2, 50.0)] {
//!     e.push(run, 0, &[pm, -6.0]).unwrap();
//!     e.push(run, 1, &[pm + 1.0, f64::NEG_INFINITY]).unwrap();
//! }
//! let s = e.summary(&[0.0, 50.0, 100.0]);
//! assert_eq!(s.instants[0].measures[0].percentiles, vec![30.0, 40.0, 50.0]);
//! assert_eq!(s.instants[1].measures[1].missing, 3);
//! let worst = s.worst[0].unwrap();
//! assert_eq!((worst.run, worst.t, worst.value), (1, 0.0, 30.0));
//! ```

/// Which way a measure gets worse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Worse {
    /// Smaller is worse (a phase or delay margin).
    Lower,
    /// Larger is worse (the largest real part of the closed-loop poles; a
    /// gain-reduction margin in dB, negative, worse towards 0).
    Higher,
    /// Neither: percentiles only (a crossover frequency).
    Neither,
}

/// The worst value of a measure: its run, its instant and the value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorstCase {
    /// The run.
    pub run: usize,
    /// The instant, s.
    pub t: f64,
    /// The value there.
    pub value: f64,
}

/// A measure at one instant across the runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution {
    /// The values that exist (finite).
    pub count: usize,
    /// The runs at the instant whose value does not exist (not finite).
    pub missing: usize,
    /// The percentiles asked, of the finite values (NaN when none is).
    pub percentiles: Vec<f64>,
}

/// One instant of a [`Summary`].
#[derive(Clone, Debug, PartialEq)]
pub struct InstantSummary {
    /// The instant, s.
    pub t: f64,
    /// The runs that reached it (pushed a row there).
    pub runs: usize,
    /// Each measure's distribution, in the envelope's order.
    pub measures: Vec<Distribution>,
}

/// What an [`Envelope`] says: per instant the distribution of each measure,
/// and per measure its worst case over every run and instant (`None` for a
/// measure of [`Worse::Neither`] or one that never exists).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The measures' names.
    pub names: Vec<String>,
    /// The percentiles asked (0 to 100).
    pub levels: Vec<f64>,
    /// Each instant.
    pub instants: Vec<InstantSummary>,
    /// Each measure's worst case.
    pub worst: Vec<Option<WorstCase>>,
}

/// Why a value cannot be added to an [`Envelope`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EnvelopeError {
    /// An instant index past the envelope's instants.
    #[error("instant {index} of an envelope of {instants} instants")]
    Instant {
        /// The index given.
        index: usize,
        /// The instants.
        instants: usize,
    },
    /// A row of another width than the measures.
    #[error("a row of {got} values for {expected} measures")]
    Width {
        /// The values given.
        got: usize,
        /// The measures.
        expected: usize,
    },
}

/// The measures of a campaign's runs at a set of instants, gathered to be
/// summarised ([`Envelope::summary`]). It holds every value (8 bytes a
/// measure, run and instant: exact percentiles, as numpy computes them);
/// the worst cases are kept as the values arrive.
#[derive(Clone, Debug)]
pub struct Envelope {
    names: Vec<String>,
    worse: Vec<Worse>,
    instants: Vec<f64>,
    /// `values[instant][measure]`: the finite values, in arrival order.
    values: Vec<Vec<Vec<f64>>>,
    /// The rows pushed at each instant.
    runs: Vec<usize>,
    missing: Vec<Vec<usize>>,
    worst: Vec<Option<WorstCase>>,
}

impl Envelope {
    /// An empty envelope of the measures `measures` (name, which way is
    /// worse) at the instants `instants` (s).
    pub fn new(measures: &[(&str, Worse)], instants: &[f64]) -> Self {
        let m = measures.len();
        Self {
            names: measures.iter().map(|(n, _)| (*n).to_string()).collect(),
            worse: measures.iter().map(|(_, w)| *w).collect(),
            instants: instants.to_vec(),
            values: vec![vec![Vec::new(); m]; instants.len()],
            runs: vec![0; instants.len()],
            missing: vec![vec![0; m]; instants.len()],
            worst: vec![None; m],
        }
    }

    /// Adds run `run`'s values of the measures at instant `index`. Runs
    /// are to be pushed in run order, instants in order within a run, for
    /// the ties of the worst case to go to the first.
    ///
    /// # Errors
    /// [`EnvelopeError`] for an instant past the envelope's or a row of
    /// another width.
    pub fn push(&mut self, run: usize, index: usize, values: &[f64]) -> Result<(), EnvelopeError> {
        if index >= self.instants.len() {
            return Err(EnvelopeError::Instant {
                index,
                instants: self.instants.len(),
            });
        }
        if values.len() != self.names.len() {
            return Err(EnvelopeError::Width {
                got: values.len(),
                expected: self.names.len(),
            });
        }
        let t = self.instants[index];
        self.runs[index] += 1;
        for (m, &v) in values.iter().enumerate() {
            if !v.is_finite() {
                self.missing[index][m] += 1;
                continue;
            }
            self.values[index][m].push(v);
            let worse = match (self.worse[m], self.worst[m]) {
                (Worse::Neither, _) => false,
                (_, None) => true,
                (Worse::Lower, Some(w)) => v < w.value,
                (Worse::Higher, Some(w)) => v > w.value,
            };
            if worse {
                self.worst[m] = Some(WorstCase { run, t, value: v });
            }
        }
        Ok(())
    }

    /// The percentiles `levels` (0 to 100) of each measure at each instant,
    /// and each measure's worst case.
    pub fn summary(&self, levels: &[f64]) -> Summary {
        let instants = self
            .instants
            .iter()
            .enumerate()
            .map(|(i, &t)| InstantSummary {
                t,
                runs: self.runs[i],
                measures: self.values[i]
                    .iter()
                    .zip(&self.missing[i])
                    .map(|(v, &missing)| {
                        let mut sorted = v.clone();
                        sorted.sort_by(f64::total_cmp);
                        Distribution {
                            count: sorted.len(),
                            missing,
                            percentiles: levels.iter().map(|&p| percentile(&sorted, p)).collect(),
                        }
                    })
                    .collect(),
            })
            .collect();
        Summary {
            names: self.names.clone(),
            levels: levels.to_vec(),
            instants,
            worst: self.worst.clone(),
        }
    }
}

/// The `p`-th percentile (0 to 100) of `sorted` (ascending, finite) by
/// linear interpolation between the closest ranks, numpy's default: rank
/// `p/100 (n - 1)`. NaN for no values or a `p` outside `[0, 100]`.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 || !(0.0..=100.0).contains(&p) {
        return f64::NAN;
    }
    let rank = p / 100.0 * (n - 1) as f64;
    let lo = rank.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let f = rank - lo as f64;
    let (a, b) = (sorted[lo], sorted[hi]);
    // numpy's lerp: from the nearer end, so that f = 1 gives b exactly.
    if f >= 0.5 {
        b - (b - a) * (1.0 - f)
    } else {
        a + (b - a) * f
    }
}

/// The ranks of `v` from 1 (ties share their mean rank).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of the pairs `(x[i], y[i])` whose both
/// values are finite: Pearson's correlation of their ranks (ties at their
/// mean rank), as `scipy.stats.spearmanr` computes it. NaN for fewer than
/// two pairs or a constant side.
pub fn rank_correlation(x: &[f64], y: &[f64]) -> f64 {
    let (x, y): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    if x.len() < 2 {
        return f64::NAN;
    }
    let (rx, ry) = (ranks(&x), ranks(&y));
    let n = rx.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        return f64::NAN;
    }
    sxy / (sxx * syy).sqrt()
}
