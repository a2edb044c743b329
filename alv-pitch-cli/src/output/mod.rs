//! Outputs: where the study's texts go ([`Destination`]: a file written
//! atomically, or standard output for `-`); the file system under them is
//! [`fs`]: atomic writes, directories written as sets under a lock. The
//! texts themselves (floats, CSV rows, JSON) are the study library's
//! ([`alv_pitch::output`], re-exported here).
//!
//! A file is written to a temporary sibling and renamed into place, so a
//! failed or interrupted write never leaves a truncated file where a good
//! one was; a symbolic link is followed to its target, special files are
//! refused, and `-` is standard output. A directory of outputs (a campaign,
//! a sweep) is written as a set ([`DirectorySet`]).

pub mod fs;

pub use alv_pitch::output::*;
pub use fs::{
    absolute, check_replace, holds_only, open_input, read_input, write_atomic, write_files, DirectorySet,
    FileOut,
};

use std::io::Write as _;
use std::path::{Path, PathBuf};

use alv_pitch::error::Error;

/// What a single-file output of the tool holds: an existing file is
/// replaced only when it is one of the same kind (a rerun), or with
/// `--force`; anything else (a file of the user's, a campaign's `runs.csv`)
/// is refused ([`FileKind::recognises`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// `simulate --out`: the trace CSV of either law.
    Trace,
    /// `simulate --metrics`: the metrics JSON.
    Metrics,
    /// `analyze --out`: the margins and poles CSV.
    Margins,
    /// `analyze --loop-out`: the broken loop JSON.
    Loop,
    /// `coefficients --out`: the coefficient schedule CSV.
    Coefficients,
}

/// The most bytes of an existing file read to recognise it.
const RECOGNISE_BYTES: u64 = 1 << 20;

impl FileKind {
    /// What the command writes, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Trace => "a trace of simulate --out",
            FileKind::Metrics => "metrics of simulate --metrics",
            FileKind::Margins => "a margins table of analyze --out",
            FileKind::Loop => "a loop of analyze --loop-out",
            FileKind::Coefficients => "a coefficient table of coefficients --out",
        }
    }

    /// Whether the file at `path` is an output of this kind, by its
    /// contents: the CSV header the command writes (for a trace, either
    /// law's), or a JSON object with exactly the keys the command writes.
    /// A file that cannot be read, is larger than an output of its kind can
    /// be, or is not UTF-8, is not one.
    pub fn recognises(self, path: &Path) -> bool {
        use std::io::{BufRead as _, Read as _};
        let Ok(file) = std::fs::File::open(path) else {
            return false;
        };
        // A JSON output whole (it is small); a CSV output by its header
        // line alone (a trace may be 160 MB).
        let json = |want: &[&str]| {
            let mut text = String::new();
            (&file)
                .take(RECOGNISE_BYTES + 1)
                .read_to_string(&mut text)
                .is_ok()
                && text.len() as u64 <= RECOGNISE_BYTES
                && serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(&text)
                    .is_ok_and(|m| m.len() == want.len() && want.iter().all(|k| m.contains_key(*k)))
        };
        let header = || {
            let mut line = String::new();
            let read = std::io::BufReader::new(&file)
                .take(RECOGNISE_BYTES)
                .read_line(&mut line);
            read.map_or(String::new(), |_| line.trim_end_matches(['\n', '\r']).to_string())
        };
        match self {
            FileKind::Metrics => json(&alv_pitch::study::Metrics::JSON_KEYS),
            FileKind::Loop => json(&alv_pitch::analysis::LOOP_JSON_KEYS),
            FileKind::Trace => {
                let first = header();
                [alv_pitch::Autopilot::Csm, alv_pitch::Autopilot::Dsm]
                    .iter()
                    .any(|&l| first == alv_pitch::trace::trace_columns(l).join(","))
            }
            FileKind::Coefficients => header() == COEFFICIENT_COLUMNS.join(","),
            FileKind::Margins => header()
                .strip_prefix(alv_pitch::analysis::CSV_COLUMNS.join(",").as_str())
                .is_some_and(|rest| rest.is_empty() || rest.starts_with(",pole1_re_rad_s,")),
        }
    }
}

/// Where a single output goes: a file, or standard output for `-`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Destination {
    /// Standard output.
    Stdout,
    /// A file (written atomically).
    File(PathBuf),
}

impl Destination {
    /// `-` is standard output, anything else a file.
    pub fn of(path: &Path) -> Self {
        if path.as_os_str() == "-" {
            Destination::Stdout
        } else {
            Destination::File(path.to_path_buf())
        }
    }

    /// Checks, before any work, that the destination can take an output of
    /// `kind`: a new file in an existing directory, or an existing regular
    /// file (or a link to one) of that kind, or any regular file with
    /// `force` ([`check_replace`]). [`write_outputs`] checks again under
    /// the lock when it writes.
    ///
    /// # Errors
    /// As [`write_files`].
    pub fn check(&self, kind: FileKind, force: bool) -> Result<(), Error> {
        match self {
            Destination::Stdout => Ok(()),
            Destination::File(p) => check_replace(p, kind, force).map(|_| ()),
        }
    }
}

/// Writes `contents` to standard output.
///
/// # Errors
/// [`Error::Io`] for a failed write.
pub fn print(contents: &[u8]) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    out.write_all(contents)
        .and_then(|()| out.flush())
        .map_err(|e| Error::io("write", "standard output", e))
}

/// Writes the single-file outputs of one command, `(destination, kind,
/// contents)`: the files as one set ([`write_files`]: under their locks,
/// each replacing only an output of its kind unless `force`), then what
/// goes to standard output, in order.
///
/// # Errors
/// As [`write_files`]; a failed write to standard output.
pub fn write_outputs(outputs: &[(&Destination, FileKind, &[u8])], force: bool) -> Result<(), Error> {
    let files: Vec<FileOut<'_>> = outputs
        .iter()
        .filter_map(|&(d, kind, contents)| match d {
            Destination::File(path) => Some(FileOut { path, contents, kind }),
            Destination::Stdout => None,
        })
        .collect();
    if !files.is_empty() {
        write_files(&files, force)?;
    }
    for &(d, _, contents) in outputs {
        if *d == Destination::Stdout {
            print(contents)?;
        }
    }
    Ok(())
}
