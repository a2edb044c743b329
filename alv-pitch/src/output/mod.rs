//! The study's texts: floats, CSV rows and JSON as every output writes them
//! ([`number`], [`push_row`], [`json_number`], [`json_text`]), the trace and
//! coefficient tables, and the bounded reads of inputs ([`read_input`],
//! [`open_input`]). Where the texts are written (atomic files, directories
//! as sets, standard output) is the tool's: the crate `alv-pitch-cli`.
//!
//! Floats are printed in Rust's shortest round-trip form (`{:?}`), a
//! negative zero as `0.0` ([`number`]).

mod input;

pub use input::{kind_of, open_input, read_input};

use std::fmt::Write as _;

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
