//! Rust values to Python objects: JSON texts to dicts, recorders and CSV
//! tables to dicts of named numpy arrays, matrices to 2-D arrays.

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vsc_core::sim::Recorder;

/// A JSON text as Python objects, parsed by Python's own `json` module, so
/// that every number is the float the text spells (the CLI's bytes, read
/// as Python reads them).
pub fn json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A JSON text whose numeric lists (and lists of equal numeric lists)
/// become numpy arrays (1-D and 2-D); everything else as [`json`].
pub fn json_arrays<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    arrays(py, json(py, text)?)
}

fn arrays<'py>(py: Python<'py>, v: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if let Ok(d) = v.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, x) in d.iter() {
            out.set_item(k, arrays(py, x)?)?;
        }
        return Ok(out.into_any());
    }
    if let Ok(l) = v.cast::<PyList>() {
        if let Some(row) = numbers(l) {
            return Ok(PyArray1::from_vec(py, row).into_any());
        }
        let rows: Option<Vec<Vec<f64>>> = l
            .iter()
            .map(|x| x.cast::<PyList>().ok().and_then(|r| numbers(r)))
            .collect();
        if let Some(rows) = rows.filter(|r| !r.is_empty()) {
            if let Ok(a) = PyArray2::from_vec2(py, &rows) {
                return Ok(a.into_any());
            }
        }
        let out = PyList::empty(py);
        for x in l.iter() {
            out.append(arrays(py, x)?)?;
        }
        return Ok(out.into_any());
    }
    Ok(v)
}

/// The list's items as floats, when every one is a number (not a bool) and
/// there is at least one.
fn numbers(l: &Bound<'_, PyList>) -> Option<Vec<f64>> {
    if l.is_empty() {
        return None;
    }
    l.iter()
        .map(|x| {
            if x.is_instance_of::<pyo3::types::PyBool>() {
                None
            } else if x.is_instance_of::<pyo3::types::PyFloat>() || x.is_instance_of::<pyo3::types::PyInt>() {
                x.extract::<f64>().ok()
            } else {
                None
            }
        })
        .collect()
}

/// A recorder as a dict `{name: numpy array}` in the recorder's column order.
pub fn recorder<'py>(py: Python<'py>, r: &Recorder) -> PyResult<Bound<'py, PyDict>> {
    let names = r.names();
    let n = r.len();
    let mut cols: Vec<Vec<f64>> = (0..names.len()).map(|_| Vec::with_capacity(n)).collect();
    for row in r.rows() {
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(*v);
        }
    }
    let out = PyDict::new(py);
    for (name, c) in names.iter().zip(cols) {
        out.set_item(name, PyArray1::from_vec(py, c))?;
    }
    Ok(out)
}

/// A CSV table of the study's writers (a header line, then rows) as a dict
/// `{column: values}`, typed per column as pandas' `read_csv` types it: a
/// bool array for a column of `true`/`false`, a float64 array for a column
/// of numbers (shortest round-trip form, `inf`, `-inf`, `NaN`; an empty
/// field is NaN), a list of str for any other (the law, the reason a run
/// was lost).
pub fn csv_table<'py>(py: Python<'py>, header: &str, rows: &[&str]) -> PyResult<Bound<'py, PyDict>> {
    let names: Vec<&str> = header.trim_end().split(',').collect();
    let mut cols: Vec<Vec<&str>> = vec![Vec::with_capacity(rows.len()); names.len()];
    for line in rows {
        for (c, f) in cols.iter_mut().zip(line.trim_end().split(',')) {
            c.push(f);
        }
    }
    let out = PyDict::new(py);
    for (name, c) in names.iter().zip(cols) {
        let flags: Option<Vec<bool>> = c
            .iter()
            .map(|f| match *f {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            })
            .collect();
        let numbers: Option<Vec<f64>> = c
            .iter()
            .map(|f| {
                if f.is_empty() {
                    Some(f64::NAN)
                } else {
                    f.parse::<f64>().ok()
                }
            })
            .collect();
        match (flags, numbers) {
            (Some(b), _) if !c.is_empty() => out.set_item(*name, PyArray1::from_vec(py, b))?,
            (_, Some(v)) => out.set_item(*name, PyArray1::from_vec(py, v))?,
            _ => out.set_item(*name, c)?,
        }
    }
    Ok(out)
}

/// The matrices `(A, B, C, D)` of a state-space system, as 2-D arrays.
pub type Abcd<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// A matrix as a 2-D numpy array (row-major, the matrix's shape).
pub fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let a = PyArray1::from_vec(py, m.transpose().as_slice().to_vec());
    a.reshape([m.nrows(), m.ncols()])
        .expect("the size is rows x columns")
}
