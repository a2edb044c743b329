//! Why an option is refused ([`Refusal`]) and what is wrong with a file of
//! a campaign directory ([`CampaignFault`]), typed, each with the values
//! at fault.

use std::fmt;
use std::path::PathBuf;

use super::names::Name;
use crate::study::Autopilot;

/// Why an option does not apply, or contradicts another.
#[derive(Debug, PartialEq)]
pub enum Refusal {
    /// A reason in words.
    Text(&'static str),
    /// A dispersion parameter given to a sweep (which flies the nominal
    /// truth).
    DispersionsOnly {
        /// The parameter.
        param: String,
    },
    /// A parameter of the autopilot that is not flown.
    OtherAutopilot {
        /// The parameter.
        param: String,
        /// The autopilot flown.
        law: Autopilot,
    },
    /// An output directory that is, holds or lies inside a shard read.
    HoldsShard {
        /// The output.
        out: PathBuf,
        /// The shard.
        shard: PathBuf,
    },
    /// One shard given twice.
    ShardTwice {
        /// Its number `k` of `n`.
        k: usize,
        /// The shards of the campaign.
        n: usize,
        /// The two directories.
        dirs: [PathBuf; 2],
    },
    /// Shards missing from a merge.
    MissingShards {
        /// The ranges `a..=b` of missing shards (ascending).
        missing: Vec<(usize, usize)>,
        /// The shards of the campaign.
        n: usize,
    },
    /// A frozen-time analysis whose reference state lies outside the
    /// law's boundary layer.
    OutsideLayer {
        /// The autopilot.
        law: Autopilot,
        /// The instant, s.
        t: f64,
        /// The sliding variable there.
        sigma: f64,
        /// The boundary layer.
        eps: f64,
    },
    /// A scenario assignment without `=`.
    NotAssignment {
        /// What was given.
        given: String,
    },
    /// A scenario assignment holding a line break or another control
    /// character.
    ControlCharacter {
        /// What was given.
        given: String,
    },
    /// A scenario assignment whose value is not one TOML value.
    NotOneValue {
        /// What was given.
        given: String,
    },
    /// A scenario path that walks into a value.
    NotATable {
        /// The path given.
        path: String,
        /// The value it walked into.
        here: String,
    },
    /// A scenario path with a key that does not exist.
    NoKey {
        /// The path given.
        path: String,
        /// The table walked to.
        here: String,
        /// The key that is not there.
        key: String,
        /// The keys that are.
        keys: Vec<String>,
    },
    /// A scenario path that names a table.
    IsATable {
        /// The path given.
        path: String,
        /// Its keys.
        keys: Vec<String>,
    },
    /// A scenario path that does not name a number where one is needed.
    NotANumber {
        /// The path given.
        path: String,
        /// What it holds.
        holds: String,
    },
    /// An output directory held by another run's lock.
    Busy {
        /// The lock file.
        lock: PathBuf,
        /// What the lock says of its holder (empty for nothing).
        holder: String,
    },
    /// An output directory with files of something else.
    NotThisOutput {
        /// The option that would replace it.
        force: Name,
    },
    /// An output directory that holds directories.
    HoldsDirectories {
        /// The option that replaces a directory of files.
        force: Name,
    },
    /// An output path that is not a regular file.
    NotRegular {
        /// What it is (`a directory`, `a FIFO`).
        kind: &'static str,
    },
    /// An output path that is a symbolic link to nothing.
    DanglingLink {
        /// The link's final target, which does not exist.
        target: PathBuf,
    },
    /// An output path whose name holds a control character.
    ControlInName,
    /// `-` given where a directory is written.
    StdoutDirectory,
    /// An existing single file that is not an output of this kind.
    NotThisFile {
        /// What the command writes there.
        kind: &'static str,
        /// The option that would replace it.
        force: Name,
    },
    /// The scenario file given twice.
    ScenarioTwice {
        /// Before the command.
        before: PathBuf,
        /// After it.
        after: PathBuf,
    },
    /// An output that is (or holds) the scenario file.
    IsScenario {
        /// The output.
        out: PathBuf,
        /// The scenario file.
        scenario: PathBuf,
    },
    /// Two outputs that name one destination.
    SameDestination {
        /// The other output.
        first: Name,
    },
    /// A scenario assignment that changes nothing in this command.
    ChangesNothing {
        /// The path set.
        path: String,
        /// Why.
        why: &'static str,
    },
    /// A field set both by an option and by an assignment.
    SetTwice {
        /// The field.
        path: String,
        /// The assignment's option.
        set: Name,
    },
}

impl Refusal {
    /// The same reason with every name it holds passed through `f` (see
    /// [`InputError::map_names`](super::InputError::map_names)).
    pub(super) fn map_names(self, f: &impl Fn(super::Name) -> super::Name) -> Self {
        match self {
            Refusal::NotThisOutput { force } => Refusal::NotThisOutput { force: f(force) },
            Refusal::HoldsDirectories { force } => Refusal::HoldsDirectories { force: f(force) },
            Refusal::NotThisFile { kind, force } => Refusal::NotThisFile {
                kind,
                force: f(force),
            },
            Refusal::SameDestination { first } => Refusal::SameDestination { first: f(first) },
            Refusal::SetTwice { path, set } => Refusal::SetTwice { path, set: f(set) },
            other => other,
        }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let clip = |s: &str| super::clip(s, super::MAX_SHOWN);
        match self {
            Refusal::Text(s) => f.write_str(s),
            Refusal::DispersionsOnly { param } => write!(
                f,
                "{} is used by monte-carlo only: a sweep flies the nominal truth, every row would be the same",
                clip(param)
            ),
            Refusal::OtherAutopilot { param, law } => write!(
                f,
                "{} is a parameter of the other autopilot: with the law {} every row would be the same",
                clip(param),
                law.name()
            ),
            Refusal::HoldsShard { out, shard } => write!(
                f,
                "{} is (or holds, or is inside) the shard {}; give another directory",
                crate::error::shown(out),
                crate::error::shown(shard)
            ),
            Refusal::ShardTwice { k, n, dirs } => write!(
                f,
                "shard {k}/{n} is given twice ({} and {})",
                crate::error::shown(&dirs[0]),
                crate::error::shown(&dirs[1])
            ),
            Refusal::MissingShards { missing, n } => {
                let count: usize = missing.iter().map(|&(a, b)| b - a + 1).sum();
                let shown: Vec<String> = missing
                    .iter()
                    .take(8)
                    .map(|&(a, b)| {
                        if a == b {
                            format!("{a}/{n}")
                        } else {
                            format!("{a}/{n} to {b}/{n}")
                        }
                    })
                    .collect();
                let more = if missing.len() > 8 {
                    format!(" and {} more ranges", missing.len() - 8)
                } else {
                    String::new()
                };
                write!(f, "shard(s) {}{more} missing ({count} of {n})", shown.join(", "))
            }
            Refusal::OutsideLayer { law, t, sigma, eps } => write!(
                f,
                "{} at t = {t:?} s: sigma = {sigma:?} is not inside the boundary layer (eps = {eps:?}) at the reference state",
                law.name()
            ),
            Refusal::NotAssignment { given } => {
                write!(f, "{:?}: give PATH=VALUE, for instance dsm.wn=8", clip(given))
            }
            Refusal::ControlCharacter { given } => write!(
                f,
                "{:?} holds a line break or another control character; give one PATH=VALUE per assignment",
                clip(given)
            ),
            Refusal::NotOneValue { given } => write!(f, "{:?}: VALUE must be one TOML value", clip(given)),
            Refusal::NotATable { path, here } => {
                write!(f, "{}: {} is a value, not a table", clip(path), clip(here))
            }
            Refusal::NoKey { path, here, key, keys } => write!(
                f,
                "{}: {} has no {:?}; it has {}",
                clip(path),
                clip(here),
                clip(key),
                keys.join(", ")
            ),
            Refusal::IsATable { path, keys } => {
                write!(f, "{} is a table; set one of its keys: {}", clip(path), keys.join(", "))
            }
            Refusal::NotANumber { path, holds } => write!(
                f,
                "{} is not a number ({}); give a numeric parameter",
                clip(path),
                clip(holds)
            ),
            Refusal::Busy { lock, holder } => write!(
                f,
                "another run is writing it (lock {}{})",
                crate::error::shown(lock),
                if holder.is_empty() {
                    String::new()
                } else {
                    format!(", {}", super::clip(holder, 100))
                }
            ),
            Refusal::NotThisOutput { force } => write!(
                f,
                "holds files that are not this output (another run, another kind, or files of yours); \
                 give another directory, or {force} to replace it"
            ),
            Refusal::HoldsDirectories { force } => write!(
                f,
                "holds directories; {force} replaces a directory of files only (remove it yourself if you mean it)"
            ),
            Refusal::NotRegular { kind } => write!(
                f,
                "is {kind}; outputs are written to regular files (or - for standard output)"
            ),
            Refusal::DanglingLink { target } => write!(
                f,
                "is a symbolic link to {}, which does not exist; an output follows a link to what exists \
                 and creates nothing where only a link names it",
                crate::error::shown(target)
            ),
            Refusal::ControlInName => f.write_str(
                "holds a control character (a line break, a tab, an escape) or a bidirectional override; give a name without one",
            ),
            Refusal::StdoutDirectory => f.write_str(
                "is standard output where a single file is written; this output is a directory: name one",
            ),
            Refusal::NotThisFile { kind, force } => write!(
                f,
                "exists and is not {kind} (a file of yours, or another command's output); \
                 give another path, or {force} to replace it"
            ),
            Refusal::ScenarioTwice { before, after } => write!(
                f,
                "given twice ({} before the command, {} after it); give one scenario file",
                crate::error::shown(before),
                crate::error::shown(after)
            ),
            Refusal::IsScenario { out, scenario } => write!(
                f,
                "{} is (or holds) the scenario file {}; give another path",
                crate::error::shown(out),
                crate::error::shown(scenario)
            ),
            Refusal::SameDestination { first } => {
                write!(f, "names the same destination as {first}; give two different files")
            }
            Refusal::ChangesNothing { path, why } => write!(f, "{} changes nothing here: {why}", clip(path)),
            Refusal::SetTwice { path, set } => write!(f, "and {set} {path}=... both set {path}; give one of them"),
        }
    }
}

/// What is wrong with one row of a campaign file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowFault {
    /// Another number of fields than the header's.
    Fields {
        /// Fields found.
        got: usize,
        /// Fields of the header.
        expected: usize,
    },
    /// Another number of trace samples than the campaign's.
    Samples {
        /// Samples found.
        got: usize,
        /// Samples of the campaign.
        expected: usize,
    },
    /// A sample that is not a number.
    NotANumber,
}

impl fmt::Display for RowFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RowFault::Fields { got, expected } => write!(f, "{got} fields, expected {expected}"),
            RowFault::Samples { got, expected } => write!(f, "{got} samples, expected {expected}"),
            RowFault::NotANumber => f.write_str("a sample that is not a number"),
        }
    }
}

/// What is wrong with a file of a campaign or shard directory.
#[derive(Debug, thiserror::Error)]
pub enum CampaignFault {
    /// The shard is not a directory.
    #[error("cannot be read: the shard is not a directory")]
    NotADirectory,
    /// The shard directory does not exist.
    #[error("cannot be read: the shard directory does not exist")]
    NoDirectory,
    /// The file is missing.
    #[error("is missing")]
    Missing,
    /// The file is not UTF-8.
    #[error("is not UTF-8 text")]
    NotUtf8,
    /// The manifest does not parse.
    #[error("is not a campaign manifest ({0})")]
    NotManifest(serde_json::Error),
    /// A manifest of another format or kind.
    #[error("is format {format} of kind {kind:?}; this version reads format {reads} of {reads_kind:?}")]
    Format {
        /// Its format.
        format: u32,
        /// Its kind.
        kind: String,
        /// The format this version reads.
        reads: u32,
        /// The kind this version reads.
        reads_kind: &'static str,
    },
    /// A manifest whose shard, runs or laws cannot be.
    #[error("has an impossible shard, runs or laws")]
    Impossible,
    /// A manifest whose laws repeat a law or stand out of the tool's order
    /// (each law once, `csm` before `dsm`).
    #[error(
        "lists the laws [{}]: a campaign flies each law once, csm before dsm",
        .laws.iter().map(|l| l.name()).collect::<Vec<_>>().join(", ")
    )]
    Laws {
        /// The laws it lists.
        laws: Vec<Autopilot>,
    },
    /// A manifest field that should be a SHA-256 in lower-case hexadecimal
    /// and is not.
    #[error("has a {field} that is not a SHA-256 (64 lower-case hexadecimal digits)")]
    NotDigest {
        /// The field.
        field: &'static str,
    },
    /// A manifest whose range or row count does not fit its shard.
    #[error("has a range or row count that does not fit its shard")]
    Misfit,
    /// A line longer than a campaign file's lines can be.
    #[error("has a line longer than {max} bytes")]
    LongLine {
        /// The longest line read, bytes.
        max: usize,
    },
    /// The file ends inside a line.
    #[error("is cut: its last line has no end")]
    Cut,
    /// A file without its header.
    #[error("does not start with the expected header")]
    Header,
    /// More rows than the shard holds.
    #[error("has more rows than its shard holds (row {row})")]
    ExtraRow {
        /// The row (1-based, after the header).
        row: usize,
    },
    /// A row out of order.
    #[error("row {row} is run {run} law {law}, expected run {expected_run} law {expected_law} (a row missing, repeated or out of order)")]
    OutOfOrder {
        /// The row.
        row: usize,
        /// Its run field.
        run: String,
        /// Its law field.
        law: String,
        /// The run expected.
        expected_run: usize,
        /// The law expected.
        expected_law: Autopilot,
    },
    /// A row whose fields are wrong.
    #[error("row {row} (run {run}, {law}): {fault}")]
    BadRow {
        /// The row.
        row: usize,
        /// Its run.
        run: usize,
        /// Its law.
        law: Autopilot,
        /// What is wrong.
        fault: RowFault,
    },
    /// The file ends before a run.
    #[error("ends before run {run} law {law}")]
    EndsBefore {
        /// The run.
        run: usize,
        /// The law.
        law: Autopilot,
    },
    /// The file does not match its checksum.
    #[error("does not match its checksum in its manifest (changed or cut)")]
    Checksum,
    /// A shard of another campaign.
    #[error("belongs to another campaign ({laws:?}, {runs} runs, seed {seed}, {shards} shards; the first has {first_laws:?}, {first_runs} runs, seed {first_seed}, {first_shards} shards)")]
    OtherCampaign {
        /// Its laws.
        laws: Vec<Autopilot>,
        /// Its runs.
        runs: usize,
        /// Its seed.
        seed: u64,
        /// Its shards.
        shards: usize,
        /// The first shard's laws.
        first_laws: Vec<Autopilot>,
        /// The first shard's runs.
        first_runs: usize,
        /// The first shard's seed.
        first_seed: u64,
        /// The first shard's shards.
        first_shards: usize,
    },
    /// A shard flown with another scenario.
    #[error(
        "was run with another scenario than {} (fingerprints differ)",
        crate::error::shown(first)
    )]
    OtherScenario {
        /// The first shard.
        first: PathBuf,
    },
    /// A margins shard whose scenario file is not the scenario of its
    /// manifest.
    #[error("is not the scenario its manifest names (its fingerprint differs)")]
    ScenarioFile,
    /// A margins shard analysed at another spacing than the first.
    #[error("was analysed every {every} s, the first shard every {first_every} s")]
    OtherSpacing {
        /// Its spacing, s.
        every: f64,
        /// The first shard's.
        first_every: f64,
    },
    /// A row of a margins table whose run is not of its shard, or before
    /// the previous row's.
    #[error("row {row} is of run {run}, not a run of this shard [{first}, {end}) after the previous row's")]
    RowRun {
        /// The row (1-based, after the header).
        row: usize,
        /// Its run field.
        run: String,
        /// The shard's first run.
        first: usize,
        /// The end of its runs.
        end: usize,
    },
    /// traces.csv without a traces header.
    #[error("does not start with a traces header (index,law,theta_e_deg_at_0s,...)")]
    TracesHeader,
    /// A field that is not a number.
    #[error("has a field that is not a number")]
    NotANumberField,
    /// Completed runs of different lengths.
    #[error("has a completed run of {got} samples, another of {n}")]
    SampleCounts {
        /// One run's samples.
        got: usize,
        /// Another's.
        n: usize,
    },
}

impl From<&'static str> for Refusal {
    fn from(s: &'static str) -> Self {
        Refusal::Text(s)
    }
}
