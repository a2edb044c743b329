//! The exceptions of the module, and the mapping of the crates' errors onto
//! them.
//!
//! Bad input is a `ValueError`: [`InputError`] and its subclasses, each
//! carrying the message of the command-line tool (the whole cause chain) and
//! the name of what was wrong as attributes. A fault of the system (a file
//! that cannot be written) is a [`VscError`], a `RuntimeError`. No Rust
//! panic is expected to cross the boundary; should one, PyO3 raises it as
//! `pyo3_runtime.PanicException` rather than abort the interpreter.

use alv_pitch::error::Param;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use vsc_core::input::Allowed;

create_exception!(
    vsc,
    InputError,
    PyValueError,
    "Bad input: a value out of its domain, an unknown key, a design that does not exist."
);
create_exception!(
    vsc,
    FieldError,
    InputError,
    "A value out of its domain. Attributes: `field` (the scenario path or argument name), `value`, `allowed`."
);
create_exception!(
    vsc,
    OptionError,
    InputError,
    "Arguments that do not apply or contradict each other. Attribute: `option`."
);
create_exception!(
    vsc,
    ParseError,
    InputError,
    "A scenario text that is not valid TOML of the scenario's shape. Attributes: `origin`, `line`, `column`."
);
create_exception!(
    vsc,
    DesignError,
    InputError,
    "No design exists: an on-line pole placement that is singular, a polynomial of the wrong degree."
);
create_exception!(
    vsc,
    LinearizeError,
    InputError,
    "A loop with no linear model at the instant asked (a kink of the law, a held command)."
);
create_exception!(
    vsc,
    VscError,
    PyRuntimeError,
    "A fault of the system, not of the input (a file that cannot be written)."
);

create_exception!(
    vsc,
    RelayWarning,
    pyo3::exceptions::PyRuntimeWarning,
    "A sampled boundary layer that is a relay: rho dt / eps >= 2, so s(k+1) = (1 - rho dt / eps) s(k) does not decay in the layer and the flight chatters at the control rate instead of sliding."
);

/// The text of an error with its causes, as the command-line tool prints it.
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    vsc_core::input::chain(e)
}

/// A Python exception of `T` with message `msg` and the attributes `attrs`.
fn raise<T: pyo3::PyTypeInfo>(msg: String, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    Python::attach(|py| {
        let err = PyErr::new::<T, _>(msg);
        let value = err.value(py);
        for (k, v) in attrs {
            // Setting an attribute on a fresh exception instance cannot fail.
            let _ = value.setattr(*k, v.bind(py));
        }
        err
    })
}

fn text(s: &str) -> Py<PyAny> {
    Python::attach(|py| s.into_pyobject(py).expect("a str converts").into_any().unbind())
}

/// How the module names a parameter of the library: its Python argument,
/// which is the library's name but for the scenario assignment (a method).
pub fn argument(p: Param) -> &'static str {
    match p {
        Param::Set => "Scenario.set",
        other => other.name(),
    }
}

/// The study's input error as the matching exception, its parameters
/// named as the module's arguments.
pub fn input(e: alv_pitch::InputError) -> PyErr {
    input_named(e, &argument)
}

/// [`input`] with the parameters named by `name` (an argument that is
/// called otherwise in one function: `t` for the instant, say).
pub fn input_named(e: alv_pitch::InputError, name: &impl Fn(Param) -> &'static str) -> PyErr {
    use alv_pitch::InputError as E;
    let e = e.named_by(name);
    let msg = message(&e);
    match &e {
        E::Field {
            field,
            value,
            allowed,
        } => raise::<FieldError>(
            msg,
            &[
                ("field", text(&field.to_string())),
                ("value", text(&value.to_string())),
                ("allowed", text(&allowed.to_string())),
            ],
        ),
        E::Option { option, .. } => raise::<OptionError>(msg, &[("option", text(&option.to_string()))]),
        E::Parse { origin, at, .. } => {
            let (line, column) = at.as_ref().map_or((None, None), |(l, c, _)| (Some(*l), Some(*c)));
            Python::attach(|py| {
                let n = |v: Option<usize>| v.into_pyobject(py).expect("an int converts").into_any().unbind();
                raise::<ParseError>(
                    msg,
                    &[("origin", text(origin)), ("line", n(line)), ("column", n(column))],
                )
            })
        }
        E::Design { .. } => raise::<DesignError>(msg, &[]),
        E::Linearize { .. } | E::Margins { .. } => raise::<LinearizeError>(msg, &[]),
        E::Run { .. } | E::Dispersion { .. } | E::Plant { .. } => raise::<InputError>(msg, &[]),
        _ => raise::<InputError>(msg, &[]),
    }
}

/// The tool's error: bad input as [`input`], anything else as [`VscError`].
pub fn tool(e: alv_pitch::error::Error) -> PyErr {
    match e {
        alv_pitch::error::Error::Input(i) => input(i),
        other => raise::<VscError>(message(&other), &[]),
    }
}

/// The framework's field error as a [`FieldError`], with its attributes.
pub fn field_error(e: &vsc_core::input::FieldError) -> PyErr {
    raise::<FieldError>(
        message(e),
        &[
            (
                "field",
                text(&vsc_core::input::clip(&e.field, vsc_core::input::MAX_SHOWN)),
            ),
            ("value", text(&e.value.to_string())),
            ("allowed", text(&e.allowed.to_string())),
        ],
    )
}

/// A field error named `field` with `value` (shortest form) and what is allowed.
pub fn field(field: impl AsRef<str>, value: f64, allowed: impl Into<Allowed>) -> PyErr {
    field_error(&vsc_core::input::FieldError::number(
        field.as_ref().to_string(),
        value,
        allowed,
    ))
}

/// A field error named `field` with a value given as text.
pub fn text_field(field: impl AsRef<str>, value: &str, allowed: impl Into<Allowed>) -> PyErr {
    field_error(&vsc_core::input::FieldError::text(
        field.as_ref().to_string(),
        value,
        allowed,
    ))
}

/// A framework design error, naming what was designed.
pub fn design(what: &str, e: vsc_core::design::DesignError) -> PyErr {
    raise::<DesignError>(format!("{what}: {e}"), &[])
}

/// Registers the exceptions in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("FieldError", py.get_type::<FieldError>())?;
    m.add("OptionError", py.get_type::<OptionError>())?;
    m.add("ParseError", py.get_type::<ParseError>())?;
    m.add("DesignError", py.get_type::<DesignError>())?;
    m.add("LinearizeError", py.get_type::<LinearizeError>())?;
    m.add("VscError", py.get_type::<VscError>())?;
    m.add("RelayWarning", py.get_type::<RelayWarning>())?;
    Ok(())
}
