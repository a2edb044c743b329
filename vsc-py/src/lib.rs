//! # vsc-py
//!
//! The Python module `vsc`: the sliding-mode framework (`vsc-core`,
//! `vsc-laws`, `vsc-plants`) and the ALV pitch study (`alv-pitch`) reached
//! from Python at Rust speed, numpy in and numpy out. The Python package
//! (`python/vsc`) wraps this native module `vsc._vsc`; its stubs are
//! `python/vsc/*.pyi`.
//!
//! - [`study`]: `vsc.alv`, the study with the command-line tool's checks,
//!   messages and outputs (`Scenario`, `simulate`, `design`, `analyze`,
//!   `frozen_loop`, `monte_carlo`).
//! - [`framework`]: a plant of the user's own from numpy matrices, the
//!   manifolds, reaching laws, servo, gyro and disturbances, `simulate`,
//!   `linearize`, `margins`.
//! - [`errors`]: the exceptions (`ValueError` subclasses naming the field).
//!
//! Flights and campaigns release the GIL.
#![deny(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use pyo3::prelude::*;

mod convert;
pub mod errors;
pub mod framework;
pub mod interrupt;
pub mod study;

/// The native module `vsc._vsc`.
#[pymodule]
fn _vsc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API is imported now, at `import vsc`: imported at the first
    // array instead, an interrupt pending then (Ctrl-C during a first long
    // call) failed the import and panicked.
    let _ = numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    errors::register(m)?;
    study::register(m)?;
    framework::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
