//! Reading the user's arguments: matrices of a given shape, positive numbers, block errors.

use nalgebra::DMatrix;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors;

/// `x` as a float64 matrix of `rows x cols`: a scalar for 1 x 1, a 1-D
/// array for a row or a column, or a 2-D array of that shape.
pub(crate) fn matrix_arg(
    x: &Bound<'_, PyAny>,
    name: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let py = x.py();
    let np = py.import("numpy")?;
    let shape_err =
        |got: String| errors::text_field(name, &got, vsc_core::input::Allowed::Matrix { rows, cols });
    // A complex array would lose its imaginary part in the cast with only
    // a warning: it is refused, as any value of no real matrix.
    let complex = np
        .call_method1("iscomplexobj", (x,))
        .and_then(|b| b.extract::<bool>())
        .unwrap_or(false);
    if complex {
        return Err(shape_err(format!("complex ({})", shown(x))));
    }
    // Numbers only: numpy would read the text "-20" as -20.0, and a bool
    // as 0 or 1, where a scalar argument of the same meaning is refused.
    let kind: String = np
        .call_method1("asarray", (x,))
        .and_then(|a| a.getattr("dtype"))
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract())
        .unwrap_or_default();
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        let what = match kind.as_str() {
            "U" | "S" => "text",
            "b" => "bool",
            _ => "not numeric",
        };
        return Err(shape_err(format!("{what} ({})", shown(x))));
    }
    let a = np
        .call_method1("asarray", (x, "float64"))
        .map_err(|e| shape_err(format!("not numeric ({})", e.value(py))))?;
    let a = a
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| shape_err("not an array".into()))?;
    let ro = a.readonly();
    let v = ro.as_array();
    let (r, c) = match v.shape() {
        [] => (1, 1),
        [k] => match (rows, cols) {
            (Some(1), _) => (1, *k),
            _ => (*k, 1),
        },
        [r, c] => (*r, *c),
        s => return Err(shape_err(format!("an array of shape {s:?}"))),
    };
    if rows.is_some_and(|n| n != r) || cols.is_some_and(|n| n != c) {
        return Err(shape_err(format!("shape ({r}, {c})")));
    }
    let flat: Vec<f64> = v.iter().copied().collect();
    if let Some(bad) = flat.iter().find(|x| !x.is_finite()) {
        return Err(errors::field(name, *bad, "finite entries"));
    }
    Ok(DMatrix::from_row_slice(r, c, &flat))
}

/// A whole-number argument `name` in `lo..=hi` (a Python `int` or an
/// object with `__index__`, such as a numpy integer; not a `bool`), or a
/// `FieldError` naming it with `domain`: an `int` past 64 bits is refused
/// as out of the domain, not raised as an `OverflowError` that names no
/// argument.
pub(crate) fn whole(
    name: &str,
    v: &Bound<'_, PyAny>,
    lo: u64,
    hi: u64,
    domain: &'static str,
) -> PyResult<u64> {
    let bad = || errors::text_field(name, &shown(v), domain);
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    match v.extract::<u64>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(bad()),
    }
}

/// The argument `shard`: absent for the whole campaign, or `(k, n)` with
/// `1 <= k <= n` (whole numbers), as the command line's `--shard k/n`.
pub(crate) fn shard(v: Option<&Bound<'_, PyAny>>) -> PyResult<vsc_core::campaign::Shard> {
    const DOMAIN: &str = "(k, n) with 1 <= k <= n (shards are numbered from 1)";
    let Some(v) = v else {
        return Ok(vsc_core::campaign::Shard::WHOLE);
    };
    let bad = || errors::text_field("shard", &shown(v), DOMAIN);
    let pair = v
        .extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>()
        .map_err(|_| bad())?;
    let k = whole("shard", &pair.0, 1, u64::MAX, DOMAIN).map_err(|_| bad())?;
    let n = whole("shard", &pair.1, 1, u64::MAX, DOMAIN).map_err(|_| bad())?;
    usize::try_from(k)
        .ok()
        .zip(usize::try_from(n).ok())
        .and_then(|(k, n)| vsc_core::campaign::Shard::new(k, n).ok())
        .ok_or_else(bad)
}

/// `v` as a message shows it: its `repr` (the error clips and escapes it,
/// as every value it shows).
pub(crate) fn shown(v: &Bound<'_, PyAny>) -> String {
    v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
}

/// A positive finite number named `name`.
pub(crate) fn positive(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(errors::field(name, v, "a finite number > 0"))
    }
}

/// A framework plant error as a field error named `owner.field`.
pub(crate) fn plant_error(owner: &str, e: vsc_plants::PlantError) -> PyErr {
    match e {
        vsc_plants::PlantError::Field {
            field,
            value,
            allowed,
        } => errors::field(format!("{owner}.{field}"), value, allowed),
        other => errors::text_field(owner, &other.to_string(), "a block that can be built"),
    }
}
