//! Error types of the case study, with their cause chains.
//!
//! [`InputError`] is bad input: arguments, scenario files, values out of
//! range, campaign directories that do not fit together. [`Error`] is
//! everything the tool can meet, with one exit code per kind
//! ([`Error::exit_code`]): 2 for bad input, 1 for a fault of the system (a
//! file that cannot be written, a figure that cannot be drawn). Causes are
//! kept as `source`s; [`chain`] prints them in one line.

use std::path::PathBuf;

mod names;
mod refusal;

pub use names::{Allowed, Name, Param, Value};
pub use refusal::{CampaignFault, Refusal, RowFault};
/// The text rules of every message (the framework's, [`vsc_core::input`]).
pub use vsc_core::input::{chain, clip, escaped, is_hidden, MAX_MESSAGE, MAX_SHOWN};

/// Bad input (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A value is out of its domain.
    #[error("{field} = {value}: must be {allowed}")]
    Field {
        /// The scenario field or the parameter.
        field: Name,
        /// The value given.
        value: Value,
        /// What is allowed.
        allowed: Allowed,
    },
    /// An option that does not apply, or options that contradict each other.
    #[error("{option}: {reason}")]
    Option {
        /// The option (a parameter, a scenario field or a path given).
        option: Name,
        /// Why it is refused (boxed: some reasons carry paths and key
        /// lists, and every `Result` of the crate carries this error).
        reason: Box<Refusal>,
    },
    /// The scenario file could not be parsed (the message names the key).
    #[error("scenario {origin}{}", at.as_ref().map_or(String::new(), |(l, c, text)| format!(", line {l}, column {c} ({text})")))]
    Parse {
        /// Where the text came from.
        origin: String,
        /// Line and column (1-based) of the fault, when known, with the
        /// line's table and text.
        at: Option<(usize, usize, String)>,
        /// The parser's error.
        #[source]
        source: TomlError,
    },
    /// The vehicle or program cannot be flown.
    #[error("{context}")]
    Plant {
        /// What was being built.
        context: String,
        /// The cause.
        #[source]
        source: vsc_plants::PlantError,
    },
    /// No on-line design exists.
    #[error("{context}")]
    Design {
        /// What was being designed.
        context: String,
        /// The cause.
        #[source]
        source: vsc_core::design::DesignError,
    },
    /// The loop has no linear model at an instant (frozen-time analysis).
    #[error("{context}")]
    Linearize {
        /// The instant and law.
        context: String,
        /// The cause.
        #[source]
        source: vsc_core::frozen::LinearizeError,
    },
    /// The margins of a frozen loop cannot be computed.
    #[error("{context}")]
    Margins {
        /// The instant and law.
        context: String,
        /// The cause.
        #[source]
        source: vsc_core::margins::MarginError,
    },
    /// An input file the user named cannot be read: it is missing, or not
    /// readable by this user.
    #[error("cannot read the {what} {}", crate::error::shown(path))]
    Unreadable {
        /// What the file is (`scenario`, `shard file`).
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An input file the user named is not a regular file (a device, a
    /// FIFO, a socket or a directory): refused before it is read, so that
    /// nothing can hang or stream without end.
    #[error("the {what} {} is {kind}; give a regular file", crate::error::shown(path))]
    NotRegular {
        /// What the file is (`scenario`, `shard file`).
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
    },
    /// An input file the user named is larger than such a file can be.
    #[error(
        "the {what} {} is larger than {} bytes; such a file is far smaller",
        crate::error::shown(path),
        max
    )]
    TooLarge {
        /// What the file is.
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// The most bytes read.
        max: u64,
    },
    /// A path the user gave cannot name a file: a loop of symbolic links,
    /// a name too long, or a file where a directory should be.
    #[error("cannot {action} {}", crate::error::shown(path))]
    Path {
        /// What was being done.
        action: &'static str,
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A campaign or shard directory that is not what it should be.
    #[error("{}{}{file}: {fault}", crate::error::shown(dir), if file.is_empty() { "" } else { "/" })]
    Campaign {
        /// The directory.
        dir: PathBuf,
        /// The file in it (empty: `dir` is the source itself).
        file: &'static str,
        /// What is wrong (boxed, as [`InputError::Option`]'s reason).
        fault: Box<CampaignFault>,
    },
    /// One run of a campaign whose dispersed truth cannot be flown.
    #[error("run {run} of the campaign (its draw: {draw})")]
    Run {
        /// The run index.
        run: usize,
        /// The draw, as `name = value` pairs.
        draw: String,
        /// What is wrong with it.
        #[source]
        source: Box<InputError>,
    },
    /// The dispersions reach a truth that cannot be flown.
    #[error("dispersions: the extreme draw {draw} gives a truth model that cannot be flown")]
    Dispersion {
        /// The extreme draw, as `name = value` pairs.
        draw: String,
        /// What is wrong with its truth.
        #[source]
        source: Box<InputError>,
    },
}

impl InputError {
    /// The same error, with the scenario field `from` reported as `to`
    /// (for example a scenario field set from a command-line option), in
    /// its causes too (see [`InputError::map_names`]).
    pub fn renamed(self, from: &str, to: impl Into<Name>) -> Self {
        let to = to.into();
        self.map_names(&|n| if n.is_key(from) { to.clone() } else { n })
    }

    /// The same error with every [`Param`] it names spelt as the front end
    /// `flag` spells it (the command line's options, Python's arguments),
    /// in its causes too (see [`InputError::map_names`]).
    pub fn named_by(self, flag: &impl Fn(Param) -> &'static str) -> Self {
        self.map_names(&|n| n.named_by(flag))
    }

    /// The same error with every [`Name`] it holds (the field, the option,
    /// those of a refusal and of the causes) passed through `f`: the one
    /// way a front end renames what an error names.
    pub fn map_names(self, f: &impl Fn(Name) -> Name) -> Self {
        match self {
            Self::Field {
                field,
                value,
                allowed,
            } => Self::Field {
                field: f(field),
                value,
                allowed,
            },
            Self::Option { option, reason } => Self::Option {
                option: f(option),
                reason: Box::new(reason.map_names(f)),
            },
            Self::Run { run, draw, source } => Self::Run {
                run,
                draw,
                source: Box::new(source.map_names(f)),
            },
            Self::Dispersion { draw, source } => Self::Dispersion {
                draw,
                source: Box::new(source.map_names(f)),
            },
            e => e,
        }
    }

    /// The name of the field or option at fault, when the error has one.
    pub fn name(&self) -> Option<&Name> {
        match self {
            Self::Field { field, .. } => Some(field),
            Self::Option { option, .. } => Some(option),
            _ => None,
        }
    }

    /// A field error with a numeric value (printed in shortest form).
    pub fn field(field: impl Into<Name>, value: f64, allowed: impl Into<Allowed>) -> Self {
        Self::Field {
            field: field.into(),
            value: Value::Number(value),
            allowed: allowed.into(),
        }
    }

    /// A field error with a count.
    pub fn count(field: impl Into<Name>, value: u64, allowed: impl Into<Allowed>) -> Self {
        Self::Field {
            field: field.into(),
            value: Value::Count(value),
            allowed: allowed.into(),
        }
    }

    /// A field error with a value given as text (shown clipped).
    pub fn text_field(field: impl Into<Name>, value: &str, allowed: impl Into<Allowed>) -> Self {
        Self::Field {
            field: field.into(),
            value: Value::text(value),
            allowed: allowed.into(),
        }
    }

    /// An option that does not apply.
    pub fn option(option: impl Into<Name>, reason: impl Into<Refusal>) -> Self {
        Self::Option {
            option: option.into(),
            reason: Box::new(reason.into()),
        }
    }

    /// A fault of one file of a campaign directory (`file` empty: of the
    /// source `dir` itself, an in-memory table's label).
    pub fn campaign(dir: &std::path::Path, file: &'static str, fault: CampaignFault) -> Self {
        Self::Campaign {
            dir: dir.to_path_buf(),
            file,
            fault: Box::new(fault),
        }
    }

    /// A plant error, as bad input of the scenario: a field error keeps its
    /// field (under `prefix`, e.g. `servo.`), anything else is kept as the
    /// cause of `context` (what was being built).
    pub fn plant(prefix: &str, context: &str, e: vsc_plants::PlantError) -> Self {
        match e {
            vsc_plants::PlantError::Field {
                field,
                value,
                allowed,
            } => Self::field(Name::key(format!("{prefix}{field}")), value, allowed),
            other => Self::Plant {
                context: context.to_string(),
                source: other,
            },
        }
    }
}

/// Every error of the tool.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A file or directory could not be read, written or moved (exit code 1).
    #[error("cannot {action} {}", crate::error::shown(path))]
    Io {
        /// What was being done (`write`, `read`, `create`, ...).
        action: &'static str,
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn (exit code 1).
    #[error("cannot draw {}", crate::error::shown(path))]
    Draw {
        /// The figure's file.
        path: PathBuf,
        /// The drawing library's error, as a sentence.
        #[source]
        source: DrawError,
    },
    /// A fault of the tool itself (exit code 1).
    #[error("{0}")]
    Internal(Fault),
    /// The work was cancelled through its [`vsc_core::sim::cancel::Cancel`]
    /// token (Ctrl-C in the Python module): what was flown is dropped
    /// (exit code 130, as a shell reports SIGINT).
    #[error("interrupted: the flights were cancelled")]
    Interrupted,
}

/// A fault of the tool itself: what should not happen, each kind with what
/// it was about (exit code 1, as [`Error::Internal`]).
#[derive(Debug, thiserror::Error)]
pub enum Fault {
    /// A value that could not be serialised as JSON (`what` names it:
    /// "summary.json", "the metrics", ...).
    #[error("{what}: {error}")]
    Json {
        /// What was serialised.
        what: &'static str,
        /// serde_json's error.
        error: serde_json::Error,
    },
    /// The scenario could not be serialised as TOML.
    #[error("the scenario as TOML: {0}")]
    Toml(toml::ser::Error),
    /// The worker threads could not be started.
    #[error("cannot start the thread pool: {0}")]
    ThreadPool(rayon::ThreadPoolBuildError),
    /// The framework's engine refused a plan the campaign's checks passed.
    #[error("the campaign's plan: {0}")]
    Plan(vsc_core::campaign::PlanError),
    /// The progress bar's template was refused (the progress library's
    /// message).
    #[error("progress bar: {0}")]
    Progress(String),
    /// A shipped font could not be registered.
    #[error("cannot register the DejaVu Sans{} font", if *.bold { " Bold" } else { "" })]
    Font {
        /// The bold face (else the regular one).
        bold: bool,
    },
    /// A campaign wrote other row counts than its runs and laws make.
    #[error("wrote {runs_rows} runs rows and {trace_rows} trace rows for {runs} runs of {laws} laws")]
    Rows {
        /// Rows of runs.csv.
        runs_rows: usize,
        /// Rows of traces.csv.
        trace_rows: usize,
        /// Runs of the campaign.
        runs: usize,
        /// Laws flown.
        laws: usize,
    },
    /// runs.csv lacks a column the summary reads.
    #[error("runs.csv has no column {0}")]
    Column(&'static str),
    /// A table just written (and checked, when merged) does not read back
    /// in its own columns.
    #[error("{} does not read back as the table written (a row of other columns or instants)", crate::error::shown(.0))]
    ReadBack(std::path::PathBuf),
    /// The summary's percentile selection did not converge.
    #[error("the percentile selection did not converge")]
    Percentiles,
    /// The closed-loop polynomial of a design has no roots to report.
    #[error("the closed-loop poles at t = {t:?} s: {error}")]
    Poles {
        /// The design's instant, s.
        t: f64,
        /// Why the roots failed.
        error: vsc_core::CoreError,
    },
    /// The two laws' frozen-time analyses are on different instants.
    #[error("the two laws were analysed at different instants")]
    Grid,
}

/// A TOML error in one line: the parser's message without its snippet of
/// the file (the line and column are in [`InputError::Parse`]).
#[derive(Debug)]
pub struct TomlError(pub Box<toml::de::Error>);

impl std::fmt::Display for TomlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0.message().trim_end())
    }
}

impl std::error::Error for TomlError {}

impl InputError {
    /// A parse error of `text` (read from `origin`), located by line and
    /// column.
    pub fn parse(origin: &str, text: Option<&str>, e: toml::de::Error) -> Self {
        let at = text.zip(e.span()).map(|(t, span)| {
            let start = span.start.min(t.len());
            let before = &t.as_bytes()[..start];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
            let lines: Vec<&str> = t.lines().collect();
            let code = |l: &str| l.split('#').next().unwrap_or("").trim().to_string();
            let here = lines.get(line - 1).map_or(String::new(), |l| code(l));
            let table = lines[..(line - 1).min(lines.len())]
                .iter()
                .rev()
                .map(|l| code(l))
                .find(|l| l.starts_with('['))
                .map(|l| l.trim_matches(|c| c == '[' || c == ']').to_string());
            let mut shown: String = match table {
                Some(tb) if !here.starts_with('[') => format!("{tb}: {here}"),
                _ => here,
            };
            if shown.chars().count() > 80 {
                shown = shown.chars().take(77).collect::<String>() + "...";
            }
            (line, column, escaped(&shown).into_owned())
        });
        Self::Parse {
            origin: origin.to_string(),
            at,
            source: TomlError(Box::new(e)),
        }
    }
}

/// Why a figure could not be drawn (plotters' own errors print as debug
/// dumps; these are sentences).
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// The drawing backend failed (a font, say).
    #[error("the drawing backend failed: {0}")]
    Backend(Box<dyn std::error::Error + Send + Sync>),
    /// The drawing area is shared.
    #[error("the drawing area is shared")]
    Shared,
    /// The figure's layout does not fit its size.
    #[error("the figure's layout does not fit")]
    Layout,
    /// The bitmap could not be encoded as PNG (the encoder's error).
    #[error("cannot encode the PNG image: {0}")]
    Encode(Box<dyn std::error::Error + Send + Sync>),
}

impl Error {
    /// The same error with every [`Param`] it names spelt by the front end
    /// `flag` (see [`InputError::named_by`]).
    pub fn named_by(self, flag: &impl Fn(Param) -> &'static str) -> Self {
        match self {
            Error::Input(e) => Error::Input(e.named_by(flag)),
            other => other,
        }
    }

    /// The exit code of this kind of error: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => 2,
            Error::Interrupted => 130,
            _ => 1,
        }
    }

    /// A failed read of an input file the user named: bad input (exit code
    /// 2) when the file is missing, not readable by this user, or a
    /// directory; a fault of the system (exit code 1) otherwise.
    pub fn read(what: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        use std::io::ErrorKind as K;
        let path = path.into();
        if is_path_fault(&source) {
            return InputError::Path {
                action: "read",
                path,
                source,
            }
            .into();
        }
        match source.kind() {
            K::NotFound | K::PermissionDenied | K::IsADirectory | K::InvalidData => {
                InputError::Unreadable { what, path, source }.into()
            }
            _ => Error::io("read", path, source),
        }
    }

    /// An I/O error with what was done and where: bad input (exit code 2)
    /// when the path itself cannot name a file (a loop of symbolic links, a
    /// name too long, a file where a directory should be), a fault of the
    /// system (exit code 1) otherwise.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        let path = path.into();
        if is_path_fault(&source) {
            return InputError::Path { action, path, source }.into();
        }
        Error::Io { action, path, source }
    }
}

/// Whether `e` says that a path cannot name a file at all (its fault, not
/// the system's).
fn is_path_fault(e: &std::io::Error) -> bool {
    #[cfg(unix)]
    {
        matches!(
            e.raw_os_error(),
            Some(libc::ELOOP) | Some(libc::ENAMETOOLONG) | Some(libc::ENOTDIR)
        )
    }
    #[cfg(not(unix))]
    {
        let _ = e;
        false
    }
}

/// A path as a message shows it: its display form with its control
/// characters escaped ([`escaped`]), so that a name holding a line break or
/// an escape sequence shows as what it is.
pub fn shown(path: &std::path::Path) -> String {
    escaped(&path.display().to_string()).into_owned()
}
