//! Monte Carlo dispersion campaigns (the parameter sweeps are
//! [`crate::sweep`]).
//!
//! A campaign flies `runs` dispersed truth models (see [`crate::dispersion`]) against
//! each chosen autopilot, which keeps designing from the nominal coefficients. Run `i`
//! depends only on `(seed, i)`; runs execute in parallel (rayon) in groups of lanes on the
//! framework's engine ([`vsc_core::campaign`]), and the rows come back in index order as
//! they complete, no group starting a window of [`CHUNK_PER_THREAD`] runs a thread past
//! the last row delivered, so the rows do not depend on the thread count and the memory
//! does not grow with the runs.
//!
//! Each run gives one row of `runs.csv` per law (the metrics and the draw, in the columns
//! of [`metrics_csv_header`]) and one of `traces.csv` (theta_e in deg every [`TRACE_DT`]
//! s, see [`traces_header`]). Shard `k/N` (`1 <= k <= N`, as cargo-nextest's
//! `--partition count:k/N`) holds the runs `[(k-1) n / N, k n / N)` ([`Shard::range`]).
//! The campaign directory, its manifest, the verified merge of shards and the summary's
//! figures are the tool's (the crate `alv-pitch-cli`).

mod engine;
mod lanes;
pub mod margins;

use crate::error::{Allowed, InputError, Name, Param};
use crate::study::{Autopilot, Study};

pub use engine::{fly_runs, fly_runs_in_lanes, Report, Rows};
pub use lanes::{
    best_lanes, check_environment, dispatch, dispatch_refused, FlightCode, LaneCount, LANES, LANE_COUNTS,
    RAYON_ENV, RETIRED_DISPATCH_ENV, VECTOR_CLONES,
};
/// The framework's scheduler, which the engine flies on.
pub use vsc_core::campaign::in_order;
/// Shard `k/N` of a campaign (the framework's): its runs, its text `k/N`.
pub use vsc_core::campaign::Shard;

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
pub fn is_traces_header(line: &str) -> bool {
    let fields: Vec<&str> = line.trim_end().split(',').collect();
    fields.len() > 2
        && fields[..2] == ["index", "law"]
        && traces_header(fields.len() - 2).trim_end() == line.trim_end()
}

/// The number of trace samples of a flight of `study`.
pub fn trace_samples(study: &Study) -> usize {
    let every = (TRACE_DT / study.scenario().integrator.dt).round().max(1.0) as usize;
    study.span().steps / every + 1
}

/// Spacing of the recorded theta_e traces, s.
pub const TRACE_DT: f64 = 0.5;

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
    /// This directory's shard `k/N` ([`Shard::WHOLE`] for a whole campaign).
    pub shard: Shard,
}

impl Campaign {
    /// The run indices of this shard.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.shard.range(self.runs)
    }

    /// Whether this is a whole campaign (one shard).
    pub fn is_whole(&self) -> bool {
        self.shard == Shard::WHOLE
    }
}

/// The fingerprint of a scenario: the SHA-256 of its canonical TOML.
pub fn fingerprint(s: &crate::Scenario) -> String {
    vsc_core::campaign::sha256_hex(toml::to_string(s).unwrap_or_default().as_bytes())
}

/// One shard of a campaign to be joined ([`order_shards`]): where it was
/// read from (a directory, or a label such as `shards[2]`), its campaign
/// and its scenario's [`fingerprint`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardPart {
    /// Where the shard was read from, as messages name it.
    pub source: std::path::PathBuf,
    /// Its campaign and shard.
    pub campaign: Campaign,
    /// The fingerprint of the scenario it was flown with.
    pub scenario: String,
}

/// Checks that `parts` are shards of one campaign (the laws, runs, seed,
/// shard count and scenario fingerprint of the first) that cover each shard
/// `1/N .. N/N` once, and returns their positions in shard order: the
/// checks of the command line's `merge` and of the Python module's
/// `vsc.alv.merge`, one definition. `file` is what a part's source holds
/// its identity in (`campaign.json`; empty for an in-memory table), for
/// messages.
///
/// # Errors
/// [`InputError::Option`] naming [`Param::Shards`] for no parts, a shard
/// given twice or shards missing; [`InputError::Campaign`] for a part of
/// another campaign or scenario, naming it and the first.
pub fn order_shards(parts: &[ShardPart], file: &'static str) -> Result<Vec<usize>, InputError> {
    use crate::error::{CampaignFault, Refusal};
    let Some(first) = parts.first() else {
        return Err(InputError::option(
            Param::Shards,
            "needs at least one shard directory",
        ));
    };
    let (f, n) = (&first.campaign, first.campaign.shard.n());
    for p in parts {
        let c = &p.campaign;
        if c.laws != f.laws || c.runs != f.runs || c.seed != f.seed || c.shard.n() != n {
            return Err(InputError::campaign(
                &p.source,
                file,
                CampaignFault::OtherCampaign {
                    laws: c.laws.clone(),
                    runs: c.runs,
                    seed: c.seed,
                    shards: c.shard.n(),
                    first_laws: f.laws.clone(),
                    first_runs: f.runs,
                    first_seed: f.seed,
                    first_shards: n,
                },
            ));
        }
        if p.scenario != first.scenario {
            return Err(InputError::campaign(
                &p.source,
                file,
                CampaignFault::OtherScenario {
                    first: first.source.clone(),
                },
            ));
        }
    }
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&i| parts[i].campaign.shard.k());
    for w in order.windows(2) {
        let (a, b) = (&parts[w[0]], &parts[w[1]]);
        if a.campaign.shard.k() == b.campaign.shard.k() {
            return Err(InputError::option(
                Param::Shards,
                Refusal::ShardTwice {
                    k: a.campaign.shard.k(),
                    n,
                    dirs: [a.source.clone(), b.source.clone()],
                },
            ));
        }
    }
    if order.len() < n {
        let have: Vec<usize> = order.iter().map(|&i| parts[i].campaign.shard.k()).collect();
        return Err(InputError::option(Param::Shards, missing_shards(&have, n)));
    }
    Ok(order)
}

/// Which of the shards `1..=n` are not in `have` (sorted, distinct), as runs
/// of consecutive shards (the message shows at most eight of them).
fn missing_shards(have: &[usize], n: usize) -> crate::error::Refusal {
    let mut missing: Vec<(usize, usize)> = Vec::new();
    let mut next = 1;
    for k in have.iter().copied().chain([n + 1]) {
        if k > next {
            missing.push((next, k - 1));
        }
        next = k + 1;
    }
    crate::error::Refusal::MissingShards { missing, n }
}

/// Parses `k/N` with `1 <= k <= N`.
///
/// # Errors
/// [`InputError::Field`] naming [`Param::Shard`].
pub fn parse_shard(s: &str) -> Result<Shard, InputError> {
    s.parse().map_err(|_| {
        InputError::text_field(
            Param::Shard,
            s,
            "k/N with 1 <= k <= N (shards are numbered from 1)",
        )
    })
}

/// The laws of `c`, each once, csm before dsm.
///
/// # Errors
/// [`InputError`] naming [`Param::Autopilot`] otherwise.
pub fn laws(c: &Campaign) -> Result<Vec<Autopilot>, InputError> {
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
    if c.shard.n() > c.runs {
        return Err(InputError::text_field(
            Param::Shard,
            &c.shard.to_string(),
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
    let h = study.scenario().integrator.dt;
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
    let d = &study.scenario().dispersions;
    for corner in [d.extreme(), d.lightest()] {
        corner
            .apply(study.scenario())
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
