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
    /// Numbers.
    Numbers(Vec<f64>),
    /// Text: each row's index into the distinct values.
    Text(Vec<u32>, Vec<String>),
}

impl Column {
    fn text_of(values: Vec<String>) -> Self {
        let mut distinct: Vec<String> = Vec::new();
        let idx = values
            .into_iter()
            .map(|v| match distinct.iter().position(|d| *d == v) {
                Some(i) => i as u32,
                None => {
                    distinct.push(v);
                    (distinct.len() - 1) as u32
                }
            })
            .collect();
        Column::Text(idx, distinct)
    }

    /// The column's values as text (to demote it when a value of another
    /// type arrives: never for the study's tables, whose columns keep one
    /// type).
    fn as_text(&self) -> Vec<String> {
        match self {
            Column::Empty => Vec::new(),
            Column::Flags(v) => v.iter().map(|b| b.to_string()).collect(),
            Column::Numbers(v) => v.iter().map(|x| alv_pitch::output::number(*x)).collect(),
            Column::Text(i, d) => i.iter().map(|&k| d[k as usize].clone()).collect(),
        }
    }

    fn push(&mut self, field: &str) {
        let number = || {
            if field.is_empty() {
                Some(f64::NAN)
            } else {
                field.parse::<f64>().ok()
            }
        };
        let flag = match field {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        };
        match self {
            Column::Empty => {
                *self = match (flag, number()) {
                    (Some(b), _) => Column::Flags(vec![b]),
                    (_, Some(x)) => Column::Numbers(vec![x]),
                    _ => Column::text_of(vec![field.to_string()]),
                }
            }
            Column::Flags(v) if flag.is_some() => v.push(flag.unwrap_or_default()),
            Column::Numbers(v) if number().is_some() => v.push(number().unwrap_or(f64::NAN)),
            Column::Text(idx, distinct) => {
                let k = match distinct.iter().position(|d| d == field) {
                    Some(k) => k,
                    None => {
                        distinct.push(field.to_string());
                        distinct.len() - 1
                    }
                };
                idx.push(k as u32);
            }
            _ => {
                let mut all = self.as_text();
                all.push(field.to_string());
                *self = Column::text_of(all);
            }
        }
    }

    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Column::Empty => PyArray1::<f64>::from_vec(py, Vec::new()).into_any(),
            Column::Flags(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Numbers(v) => PyArray1::from_vec(py, v).into_any(),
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
/// by row as the rows arrive, in typed columns ([`Column`]): its memory is
/// that of the values, not of the rows' text.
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
    /// str for a text column), as [`csv_table`] gives it.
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
