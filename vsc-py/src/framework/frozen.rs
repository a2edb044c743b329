//! The loop of a plant of the user's own frozen at an instant: its
//! state-space matrices (`vsc.linearize_loop`) and its margins
//! (`vsc.margins`), by the framework's linearisation (`vsc_core::frozen`)
//! of the same loop `simulate` flies.

use nalgebra::DMatrix;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vsc_core::poly::StateSpace;

use super::{dispatch, environment, Done, Op};
use super::{matrix_arg, positive, PyController, PyGyro, PyPlant, PyServo};
use crate::convert;
use crate::errors;
use crate::interrupt;
use vsc_core::sim::Span;

/// The state-space matrices of a SISO loop as 2-D arrays.
pub fn abcd<'py>(py: Python<'py>, l: &StateSpace) -> convert::Abcd<'py> {
    let n = l.a.nrows();
    (
        convert::matrix(py, &l.a),
        convert::matrix(py, &DMatrix::from_column_slice(n, 1, l.b.as_slice())),
        convert::matrix(py, &DMatrix::from_row_slice(1, n, l.c.as_slice())),
        convert::matrix(py, &DMatrix::from_element(1, 1, l.d)),
    )
}

/// The loop frozen at ``t`` about the plant state ``x0`` and broken at the
/// command (``u``): ``L(s) = C (sI - A)^-1 B + D`` with the
/// negative-feedback sign, so that ``control.ss(A, B, C, D)`` and
/// ``control.stability_margins`` take it as it is.
///
/// Parameters
/// ----------
/// plant, controller, servo, gyro
///     As :func:`simulate`.
/// t : float
///     The instant, s.
/// x0 : array_like, (n1 + 1,)
///     The plant state linearised about (servo, gyro, compensator at rest);
///     it must lie inside the reaching law's boundary layer, where the law
///     is linear.
/// dt : float, default 1e-3
///     The control period handed to the controller, s.
/// reference, z0 : optional
///     As :func:`simulate`: the reference tracked (the loop is linearised
///     about ``x0`` with the manifold's error ``x - x_d(t)``) and the
///     compensator's state at ``x0``.
///
/// Returns
/// -------
/// A, B, C, D : numpy.ndarray
///
/// Raises
/// ------
/// LinearizeError
///     A base state ``x0`` outside the reaching law's boundary layer
///     (``|sigma| >= eps`` for ``saturation`` and ``smooth``: the law's
///     rate is constant there, and the loop linearised would be another;
///     the message names ``sigma`` and ``eps``), or a loop that is not
///     affine about ``x0`` (a relay, the edge of the layer) or holds its
///     command there.
#[pyfunction]
#[pyo3(signature = (plant, controller, t, x0, servo = None, gyro = None, dt = 1e-3, reference = None, z0 = None))]
#[allow(clippy::too_many_arguments)] // the loop's blocks and the instant
pub(super) fn linearize_loop<'py>(
    py: Python<'py>,
    plant: &PyPlant,
    controller: &PyController,
    t: f64,
    x0: &Bound<'py, PyAny>,
    servo: Option<PyServo>,
    gyro: Option<PyGyro>,
    dt: f64,
    reference: Option<&Bound<'py, PyAny>>,
    z0: Option<&Bound<'py, PyAny>>,
) -> PyResult<convert::Abcd<'py>> {
    let l = frozen(plant, controller, t, x0, servo, gyro, dt, reference, z0)?;
    Ok(abcd(py, &l))
}

#[allow(clippy::too_many_arguments)]
fn frozen(
    plant: &PyPlant,
    controller: &PyController,
    t: f64,
    x0: &Bound<'_, PyAny>,
    servo: Option<PyServo>,
    gyro: Option<PyGyro>,
    dt: f64,
    reference: Option<&Bound<'_, PyAny>>,
    z0: Option<&Bound<'_, PyAny>>,
) -> PyResult<StateSpace> {
    if !t.is_finite() {
        return Err(errors::field("t", t, "a finite instant, s"));
    }
    positive("dt", dt)?;
    environment()?;
    // A callable reference is sampled on the grid 0, dt, ... up to t.
    let grid = Span {
        t0: 0.0,
        h: dt,
        steps: (t.max(0.0) / dt).ceil() as usize + 1,
    };
    let start = std::sync::Arc::new(super::Start::of(reference, z0, plant.n1, &grid)?);
    let x = matrix_arg(x0, "x0", Some(plant.n1 + 1), Some(1))?;
    let x: Vec<f64> = x.iter().copied().collect();
    let py = x0.py();
    match interrupt::call(py, || {
        dispatch(
            plant,
            controller,
            servo,
            gyro,
            &x,
            Op::Linearize { t, h: dt, start },
        )
    })?? {
        Ok(Done::Frozen(f)) => Ok(f.loop_at_input(0).expect("one command channel")),
        Ok(Done::Flown(..)) => unreachable!("a linearisation freezes"),
        Err(e) => Err(PyErr::new::<errors::LinearizeError, _>(e)),
    }
}

/// The margins of the loop frozen at ``t`` about ``x0`` and broken at the
/// command (see :func:`linearize_loop`), by this framework's own algorithm
/// (``vsc_core::margins``: gain crossings and phase crossings of
/// ``L(jw)``, the Nyquist count of the closed loop).
///
/// Raises
/// ------
/// LinearizeError
///     As :func:`linearize_loop`: a base state outside the boundary layer
///     is refused with its ``sigma``.
///
/// Returns
/// -------
/// dict
///     ``gm_low_db`` and ``gm_high_db`` (the gain-reduction and
///     gain-increase margins, dB, ``-inf``/``inf`` for none), their
///     frequencies ``w_gm_low``, ``w_gm_high`` (rad/s), ``pm_deg`` and
///     ``w_pm`` (the smallest phase margin and its crossover), the delay
///     margin ``delay_margin_s``, and ``stable`` (the closed loop).
#[pyfunction]
#[pyo3(signature = (plant, controller, t, x0, servo = None, gyro = None, dt = 1e-3, reference = None, z0 = None))]
#[allow(clippy::too_many_arguments)] // the loop's blocks and the instant
pub(super) fn margins<'py>(
    py: Python<'py>,
    plant: &PyPlant,
    controller: &PyController,
    t: f64,
    x0: &Bound<'py, PyAny>,
    servo: Option<PyServo>,
    gyro: Option<PyGyro>,
    dt: f64,
    reference: Option<&Bound<'py, PyAny>>,
    z0: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let l = frozen(plant, controller, t, x0, servo, gyro, dt, reference, z0)?;
    // Bounded work (vsc_core::margins::MAX_SWEEP_POINTS), without the GIL.
    let m = interrupt::call(py, || vsc_core::margins::margins(&l))?
        .map_err(|e| PyErr::new::<errors::LinearizeError, _>(e.to_string()))?;
    let d = PyDict::new(py);
    let sum = m.summary();
    d.set_item("gm_low_db", sum.gm_low_db)?;
    d.set_item("w_gm_low", sum.w_gm_low)?;
    d.set_item("gm_high_db", sum.gm_high_db)?;
    d.set_item("w_gm_high", sum.w_gm_high)?;
    d.set_item("pm_deg", sum.pm_deg)?;
    d.set_item("w_pm", sum.w_pm)?;
    d.set_item("delay_margin_s", sum.delay_margin)?;
    d.set_item("stable", m.is_stable())?;
    Ok(d)
}
