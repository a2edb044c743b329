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
    floats(py, py.import("json")?.call_method1("loads", (text,))?)
}

/// `v` with every string value `"inf"`, `"-inf"` or `"nan"` (how the
/// tool's JSON writes a number that is not finite,
/// `alv_pitch::output::json_number`) as the float it stands for.
fn floats<'py>(py: Python<'py>, v: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if let Ok(d) = v.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, x) in d.iter() {
            out.set_item(k, floats(py, x)?)?;
        }
        return Ok(out.into_any());
    }
    if let Ok(l) = v.cast::<PyList>() {
        let out = PyList::empty(py);
        for x in l.iter() {
            out.append(floats(py, x)?)?;
        }
        return Ok(out.into_any());
    }
    if v.is_instance_of::<pyo3::types::PyString>() {
        let value = serde_json::Value::String(v.extract::<String>()?);
        if let Some(f) = alv_pitch::output::json_float(&value) {
            return Ok(pyo3::types::PyFloat::new(py, f).into_any());
        }
    }
    Ok(v)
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

/// One column of a [`Table`] as its values arrive, typed as pandas'
/// `read_csv` types it: `true`/`false` only, numbers (an empty field is
/// NaN), or text. Text is kept as an index into the column's distinct
/// values (a law, the reason a run was lost: a few distinct strings), so a
/// row costs 8 bytes a number column, 1 a flag and 4 a text column.
#[derive(Debug)]
enum Column {
    /// No value yet.
    Empty,
    /// `true`/`false`.
    Flags(Vec<bool>),
    /// Numbers, and the rows whose field was empty (NaN here, `""` again
    /// should the column turn out to be text).
    Numbers(Vec<f64>, Vec<u32>),
    /// Text: each row's index into the distinct values.
    Text(Vec<u32>, Vec<String>),
}

impl Column {
    /// The column's fields as text, to demote it to text when a field of
    /// another type arrives (a reason a run was lost after runs that were
    /// not: `""` then `theta_e`). A number is written back in its shortest
    /// form, an empty field as it was.
    fn fields(&self) -> Vec<String> {
        match self {
            Column::Empty => Vec::new(),
            Column::Flags(v) => v.iter().map(|b| b.to_string()).collect(),
            Column::Numbers(v, empty) => {
                let mut out: Vec<String> = v.iter().map(|x| alv_pitch::output::number(*x)).collect();
                for &i in empty {
                    out[i as usize].clear();
                }
                out
            }
            Column::Text(i, d) => i.iter().map(|&k| d[k as usize].clone()).collect(),
        }
    }

    /// Appends `field` to a text column.
    fn push_text(idx: &mut Vec<u32>, distinct: &mut Vec<String>, field: &str) {
        let k = distinct.iter().position(|d| d == field).unwrap_or_else(|| {
            distinct.push(field.to_string());
            distinct.len() - 1
        });
        idx.push(k as u32);
    }

    fn push(&mut self, field: &str) {
        let flag = match field {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        };
        let number = if field.is_empty() {
            Some(f64::NAN)
        } else {
            field.parse::<f64>().ok()
        };
        if matches!(self, Column::Empty) {
            *self = match (flag, number) {
                (Some(_), _) => Column::Flags(Vec::new()),
                (None, Some(_)) => Column::Numbers(Vec::new(), Vec::new()),
                (None, None) => Column::Text(Vec::new(), Vec::new()),
            };
        }
        match (&mut *self, flag, number) {
            (Column::Flags(v), Some(b), _) => v.push(b),
            (Column::Numbers(v, empty), None, Some(x)) => {
                if field.is_empty() {
                    empty.push(v.len() as u32);
                }
                v.push(x);
            }
            (Column::Text(idx, distinct), _, _) => Self::push_text(idx, distinct, field),
            _ => {
                let mut idx = Vec::new();
                let mut distinct = Vec::new();
                for f in self.fields().iter().map(String::as_str).chain([field]) {
                    Self::push_text(&mut idx, &mut distinct, f);
                }
                *self = Column::Text(idx, distinct);
            }
        }
    }

    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Column::Empty => PyArray1::<f64>::from_vec(py, Vec::new()).into_any(),
            Column::Flags(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Numbers(v, _) => PyArray1::from_vec(py, v).into_any(),
            Column::Text(idx, distinct) => {
                // One str object a distinct value, shared by its rows.
                let strs: Vec<Bound<'py, pyo3::types::PyString>> = distinct
                    .iter()
                    .map(|d| pyo3::types::PyString::new(py, d))
                    .collect();
                PyList::new(py, idx.iter().map(|&k| strs[k as usize].clone()))?.into_any()
            }
        })
    }
}

/// A CSV table of the study's writers (a header line, then rows) built row
/// by row as the rows arrive, in typed columns as pandas' `read_csv` types
/// them ([`Column`]: a bool array for `true`/`false`, a float64 array for
/// numbers in the writers' forms, `inf`, `-inf`, `NaN` and an empty field
/// as NaN, a list of str for any other column, such as the law or the
/// reason a run was lost): its memory is that of the values, not of the
/// rows' text.
#[derive(Debug)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Column>,
}

impl Table {
    /// An empty table with the columns of `header`.
    pub fn new(header: &str) -> Self {
        let names: Vec<String> = header.trim_end().split(',').map(str::to_string).collect();
        let columns = names.iter().map(|_| Column::Empty).collect();
        Self { names, columns }
    }

    /// Appends the rows of `lines` (CSV lines in the header's columns).
    pub fn push_lines(&mut self, lines: &str) {
        for line in lines.lines() {
            for (c, f) in self.columns.iter_mut().zip(line.split(',')) {
                c.push(f);
            }
        }
    }

    /// The table as a dict `{column: values}` (numpy arrays, or a list of
    /// str for a text column).
    pub fn into_dict<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for (name, c) in self.names.iter().zip(self.columns) {
            out.set_item(name, c.into_py(py)?)?;
        }
        Ok(out)
    }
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
