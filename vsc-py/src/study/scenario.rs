//! `vsc.alv.Scenario`: a scenario of the study, read, changed by TOML path
//! and validated as the command-line tool does.

use std::path::PathBuf;

use alv_pitch::error::{Name, Param, Refusal};
use alv_pitch::scenario::{Accept, DEFAULT_TOML};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::convert;
use crate::errors;

/// The largest scenario file read, bytes (as the command-line tool).
const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// A scenario of the ALV pitch study: the vehicle, the pitch program, the
/// disturbances, the servo and gyro, both laws, the integrator, the loss
/// thresholds and the dispersions (``alv-pitch scenario --print-default``
/// lists every field with its unit).
///
/// Parameters
/// ----------
/// (none): ``Scenario()`` is the default scenario; see
/// :meth:`from_toml` and :meth:`from_file`.
///
/// Examples
/// --------
/// >>> sc = vsc.alv.Scenario()
/// >>> sc.set("dsm.wn", 8.0)
/// >>> sc.get("dsm.wn")
/// 8.0
#[pyclass(module = "vsc._vsc", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: alv_pitch::Scenario,
}

#[pymethods]
impl PyScenario {
    /// The default scenario.
    #[new]
    fn new() -> Self {
        Self {
            inner: alv_pitch::Scenario::default(),
        }
    }

    /// A scenario from TOML text: the defaults with the text's fields over
    /// them, validated.
    ///
    /// Parameters
    /// ----------
    /// text : str
    ///     TOML of the scenario's shape (any subset of its tables).
    /// origin : str, optional
    ///     Where the text came from, for messages.
    ///
    /// Raises
    /// ------
    /// ParseError
    ///     Text that is not TOML of the scenario's shape (names the line).
    /// FieldError
    ///     A value out of its domain (names the TOML path).
    #[staticmethod]
    #[pyo3(signature = (text, origin = "text"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Self> {
        let inner = alv_pitch::Scenario::parse_toml_named(text, origin).map_err(errors::input)?;
        inner.validate().map_err(errors::input)?;
        Ok(Self { inner })
    }

    /// A scenario from a TOML file (at most 1 MiB, a regular file), as the
    /// command-line tool's ``--scenario``.
    ///
    /// Raises
    /// ------
    /// InputError
    ///     A missing, unreadable, non-regular or oversized file.
    /// ParseError, FieldError
    ///     As :meth:`from_toml`.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text =
            alv_pitch::output::read_input("scenario", &path, MAX_SCENARIO_BYTES).map_err(errors::tool)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The commented default scenario as TOML text (every field, its unit).
    #[staticmethod]
    fn default_toml() -> &'static str {
        DEFAULT_TOML
    }

    /// Sets the field at the TOML path ``path`` (``"dsm.wn"``) to ``value``
    /// and validates; on an error the scenario is unchanged.
    ///
    /// Parameters
    /// ----------
    /// path : str
    ///     A dotted TOML path of the scenario.
    /// value : float, int, bool, str or list
    ///     The new value, of the field's type.
    ///
    /// Raises
    /// ------
    /// OptionError
    ///     An unknown path (the message lists the keys there).
    /// ParseError
    ///     A value of the wrong type.
    /// FieldError
    ///     A value out of its domain (names the path).
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = toml_value(path, value)?;
        let next = self
            .inner
            .assign(Param::Set, path, v, Accept::AnyValue)
            .map_err(errors::input)?;
        next.validate().map_err(errors::input)?;
        self.inner = next;
        Ok(())
    }

    /// The value at the TOML path ``path`` (a float, int, bool, str, list
    /// or, for a table, a dict).
    ///
    /// Raises
    /// ------
    /// OptionError
    ///     An unknown path (the message lists the keys there).
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let root = toml::Value::try_from(&self.inner)
            .map_err(|e| errors::text_field("Scenario", &e.to_string(), "a scenario that serialises"))?;
        let mut cur = &root;
        let mut walked = String::from("the scenario");
        for key in path.split('.') {
            let table = cur.as_table().ok_or_else(|| {
                errors::input(alv_pitch::InputError::option(
                    Name::Flag("Scenario.get"),
                    Refusal::NotATable {
                        path: path.to_string(),
                        here: walked.clone(),
                    },
                ))
            })?;
            cur = table.get(key).ok_or_else(|| {
                errors::input(alv_pitch::InputError::option(
                    Name::Flag("Scenario.get"),
                    Refusal::NoKey {
                        path: path.to_string(),
                        here: walked.clone(),
                        key: key.to_string(),
                        keys: table.keys().cloned().collect(),
                    },
                ))
            })?;
            walked = key.to_string();
        }
        let text =
            serde_json::to_string(cur).map_err(|e| errors::text_field(path, &e.to_string(), "a value"))?;
        convert::json(py, &text)
    }

    /// The scenario as TOML text (every field; ``from_toml`` reads it back
    /// to the same scenario).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner)
            .map_err(|e| errors::text_field("Scenario", &e.to_string(), "a scenario that serialises"))
    }

    /// Pickles as its TOML text, which ``Scenario.from_toml`` reads back to
    /// the same scenario: a scenario can be sent to another process (a Dask
    /// or multiprocessing worker).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_toml = py.get_type::<PyScenario>().getattr("from_toml")?;
        Ok((from_toml, (self.to_toml()?,)))
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scenario(horizon={:?} s, dt={:?} s, csm.rho={:?}, dsm.wn={:?}, dsm.rho={:?})",
            s.program.horizon, s.integrator.dt, s.csm.rho, s.dsm.wn, s.dsm.rho
        )
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}

/// A Python value as the TOML value of a scenario field.
fn toml_value(path: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(errors::text_field(path, &v.to_string(), "an integer of 64 bits")),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|x| toml_value(path, x))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // numpy scalars and anything with __float__.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(errors::text_field(
        path,
        &v.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string()),
        "a float, int, bool, str or list",
    ))
}
