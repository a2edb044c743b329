//! The dispersion of `vsc.monte_carlo`, read from Python: per-run stacks
//! of matrices ([`stack_arg`]) and entries drawn from each run's stream
//! ([`dispersion`]).

use nalgebra::DMatrix;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;

/// A per-run stack of `rows x cols` matrices, `name` of shape
/// `(runs, rows, cols)` (`(runs, rows)` when `cols` is 1): finite, real.
pub(super) fn stack_arg(
    x: &Bound<'_, PyAny>,
    name: &str,
    rows: usize,
    cols: usize,
) -> PyResult<Vec<DMatrix<f64>>> {
    let py = x.py();
    let np = py.import("numpy")?;
    let want = if rows == 1 && cols == 1 {
        "an array of shape (runs,), one value a run"
    } else if cols == 1 {
        "an array of shape (runs, n), one row a run (n = n1 + 1, the plant's order)"
    } else {
        "an array of shape (runs, n, n), one matrix a run (n = n1 + 1, the plant's order)"
    };
    let bad = |got: String| match rows {
        1 => errors::text_field(name, &got, want),
        n => errors::text_field(name, &format!("{got}, n = {n}"), want),
    };
    let complex = np
        .call_method1("iscomplexobj", (x,))
        .and_then(|b| b.extract::<bool>())
        .unwrap_or(false);
    if complex {
        return Err(bad("complex".into()));
    }
    let a = np
        .call_method1("asarray", (x, "float64"))
        .map_err(|e| bad(format!("not numeric ({})", e.value(py))))?
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| bad("not an array".into()))?;
    let ro = a.readonly();
    let v = ro.as_array();
    let runs = match (v.shape(), cols) {
        ([k], 1) if rows == 1 => *k,
        ([k, r], 1) if *r == rows => *k,
        ([k, r, c], _) if *r == rows && *c == cols => *k,
        (s, _) => return Err(bad(format!("shape {s:?}"))),
    };
    if runs == 0 {
        return Err(bad("no runs (shape with 0 first)".into()));
    }
    let flat: Vec<f64> = v.iter().copied().collect();
    if let Some(bad) = flat.iter().find(|x| !x.is_finite()) {
        return Err(errors::field(name, *bad, "finite entries"));
    }
    let m = rows * cols;
    Ok(flat
        .chunks(m)
        .map(|c| DMatrix::from_row_slice(rows, cols, c))
        .collect())
}

/// A plant entry a dispersion draws: `a[i, j]`, `b2` or `x0[i]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Entry {
    A(usize, usize),
    B2,
    X0(usize),
}

/// How an entry is drawn from the run's stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Dist {
    /// Uniform on `[lo, hi)` (`lo` itself when `lo == hi`).
    Uniform(f64, f64),
    /// Normal of mean `m` and standard deviation `sd`, by Box-Muller from
    /// two uniform draws (`u1` in (0, 1], `u2` in [0, 1)):
    /// `m + sd sqrt(-2 ln u1) cos(2 pi u2)`.
    Normal(f64, f64),
}

impl Dist {
    pub(super) fn draw(&self, rng: &mut vsc_core::campaign::ChaCha8Rng) -> f64 {
        use vsc_core::campaign::rand::Rng;
        match *self {
            Dist::Uniform(lo, hi) if hi > lo => rng.random_range(lo..hi),
            Dist::Uniform(lo, _) => lo,
            Dist::Normal(m, sd) => {
                let u1 = 1.0 - rng.random::<f64>();
                let u2 = rng.random::<f64>();
                m + sd * (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
            }
        }
    }
}

/// The entry named `key` of a plant of order `n`.
fn entry(key: &str, n: usize) -> Option<Entry> {
    let index = |s: &str| s.trim().parse::<usize>().ok().filter(|i| *i < n);
    if key == "b2" {
        return Some(Entry::B2);
    }
    if let Some(i) = key.strip_prefix("x0[").and_then(|r| r.strip_suffix(']')) {
        return index(i).map(Entry::X0);
    }
    let (i, j) = key
        .strip_prefix("a[")
        .and_then(|r| r.strip_suffix(']'))?
        .split_once(',')?;
    Some(Entry::A(index(i)?, index(j)?))
}

/// `disperse`: entries named `a[i, j]`, `b2`, `x0[i]`, each a
/// `("uniform", lo, hi)` or `("normal", mean, sd)`, in the dict's order.
pub(super) fn dispersion(d: &Bound<'_, PyDict>, n: usize) -> PyResult<Vec<(String, Entry, Dist)>> {
    const WHAT: &str = "(\"uniform\", lo, hi) with lo <= hi, or (\"normal\", mean, sd) with sd >= 0, finite";
    let mut out = Vec::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| errors::text_field("disperse", &k.to_string(), "entry names (str)"))?;
        let e = entry(&key, n).ok_or_else(|| {
            errors::text_field(
                "disperse",
                &key,
                "an entry of the plant: \"a[i, j]\" or \"x0[i]\" (0 <= i, j < n = n1 + 1) or \"b2\"",
            )
        })?;
        if out.iter().any(|(_, f, _)| *f == e) {
            return Err(errors::text_field("disperse", &key, "each entry once"));
        }
        let field = format!("disperse[{key:?}]");
        let (name, p, q): (String, f64, f64) = v
            .extract()
            .map_err(|_| errors::text_field(&field, &v.to_string(), WHAT))?;
        let dist = match name.as_str() {
            "uniform" if p.is_finite() && q.is_finite() && p <= q => Dist::Uniform(p, q),
            "normal" if p.is_finite() && q.is_finite() && q >= 0.0 => Dist::Normal(p, q),
            _ => return Err(errors::text_field(&field, &v.to_string(), WHAT)),
        };
        out.push((key, e, dist));
    }
    Ok(out)
}
