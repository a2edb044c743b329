//! Outputs: CSV tables and where they go ([`Destination`]); the file
//! system under them is [`fs`]: bounded reads of inputs, atomic writes,
//! directories written as sets under a lock.
//!
//! Floats are printed in Rust's shortest round-trip form (`{:?}`), a
//! negative zero as `0.0` ([`number`]). A file is
//! written to a temporary sibling and renamed into place, so a failed or
//! interrupted write never leaves a truncated file where a good one was; a
//! symbolic link is followed to its target, special files are refused, and
//! `-` is standard output. A directory of outputs (a campaign, a sweep) is
//! written as a set ([`DirectorySet`]).

pub mod fs;

pub use fs::{
    absolute, check_replace, holds_only, open_input, read_input, write_atomic, write_files, DirectorySet,
    FileOut,
};

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use vsc_core::sim::Recorder;
use vsc_plants::launch::Nominal;

use crate::error::{Error, Fault};

/// The header of `alv-pitch coefficients`.
pub const COEFFICIENT_COLUMNS: [&str; 16] = [
    "t", "V", "h", "mach", "qbar", "theta_c", "q_c", "qdot_c", "Zv", "Zq", "Ztheta", "Zdelta", "Mvz", "Mq",
    "Mdelta", "c",
];

/// A float as every output writes it: Rust's shortest round-trip form, a
/// negative zero as `0.0` (an output never shows a sign its value does not
/// have), `inf` and `NaN` as Python's `float` reads them.
pub fn number(v: f64) -> String {
    let mut s = String::new();
    write_number(&mut s, v);
    s
}

/// Appends `v` as [`number`] writes it, without a new string.
pub fn write_number(out: &mut String, v: f64) {
    // -0.0 + 0.0 is +0.0; every other value is unchanged.
    let _ = write!(out, "{:?}", v + 0.0);
}

/// Appends one CSV row of floats (each as [`number`] writes it).
pub fn push_row(out: &mut String, row: &[f64]) {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        write_number(out, *v);
    }
    out.push('\n');
}

/// A float as every JSON output writes it: a number when finite, else one
/// of the strings `"inf"`, `"-inf"`, `"nan"` (JSON has no such numbers; a
/// `null` would lose the sign of an infinite margin). The CSV outputs
/// spell them `inf`, `-inf`, `NaN`, as Python's `float` reads them; the
/// JSON strings are those Python's `float` reads too, and the module `vsc`
/// reads them back as floats ([`json_float`]).
pub fn json_number(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else if v.is_nan() {
        serde_json::Value::String("nan".into())
    } else if v > 0.0 {
        serde_json::Value::String("inf".into())
    } else {
        serde_json::Value::String("-inf".into())
    }
}

/// The float a JSON output wrote with [`json_number`] (a number, or one of
/// its three strings); `None` for anything else.
pub fn json_float(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => match s.as_str() {
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            "nan" => Some(f64::NAN),
            _ => None,
        },
        _ => None,
    }
}

/// Serialises a float field as [`json_number`] does (for
/// `#[serde(serialize_with = ...)]`).
///
/// # Errors
/// The serializer's.
pub fn serialize_number<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&json_number(*v), s)
}

/// Serialises an optional float field as [`json_number`] does, `None` as
/// `null` (for `#[serde(serialize_with = ...)]`).
///
/// # Errors
/// The serializer's.
pub fn serialize_option_number<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&v.map(json_number), s)
}

/// `value` as JSON text (pretty or compact) with every negative zero made
/// positive, as [`number`] writes floats.
///
/// # Errors
/// [`Error::Internal`] naming `what` if it cannot be serialised (a map
/// with keys that are not strings; never for this tool's types).
pub fn json_text(value: &impl serde::Serialize, pretty: bool, what: &'static str) -> Result<String, Error> {
    fn unsign(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) if n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()) => {
                *v = serde_json::json!(0.0);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(unsign),
            serde_json::Value::Object(o) => o.values_mut().for_each(unsign),
            _ => {}
        }
    }
    let json = |error| Error::Internal(Fault::Json { what, error });
    let mut v = serde_json::to_value(value).map_err(json)?;
    unsign(&mut v);
    if pretty {
        serde_json::to_string_pretty(&v)
    } else {
        serde_json::to_string(&v)
    }
    .map_err(json)
}

/// A recorder as CSV text.
pub fn recorder_csv(r: &Recorder) -> String {
    r.to_csv()
}

/// The coefficient schedule sampled every `dt` seconds (on the nominal grid
/// points nearest to multiples of `dt`), as CSV.
pub fn coefficients_csv(nominal: &Nominal, dt: f64) -> String {
    let mut s = COEFFICIENT_COLUMNS.join(",");
    s.push('\n');
    let stride = ((dt / nominal.dt()).round() as usize).max(1);
    for p in nominal.points().iter().step_by(stride) {
        let c = p.coeffs;
        push_row(
            &mut s,
            &[
                p.t, p.v, p.h, p.mach, p.qbar, p.theta_c, p.q_c, p.qdot_c, c.zv, c.zq, c.ztheta, c.zdelta,
                c.mvz, c.mq, c.mdelta, c.c,
            ],
        );
    }
    s
}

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
            FileKind::Metrics => json(&crate::study::Metrics::JSON_KEYS),
            FileKind::Loop => json(&crate::analysis::LOOP_JSON_KEYS),
            FileKind::Trace => {
                let first = header();
                [crate::Autopilot::Csm, crate::Autopilot::Dsm]
                    .iter()
                    .any(|&l| first == crate::trace::trace_columns(l).join(","))
            }
            FileKind::Coefficients => header() == COEFFICIENT_COLUMNS.join(","),
            FileKind::Margins => header()
                .strip_prefix(crate::analysis::CSV_COLUMNS.join(",").as_str())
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
