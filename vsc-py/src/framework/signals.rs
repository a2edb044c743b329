//! The disturbances: the framework's windowed pulses, sampled arrays, and one channel of either.

use pyo3::prelude::*;
use vsc_plants::signal::Pulse as FwPulse;

use crate::errors;

use super::*;

/// A windowed pulse of the framework (`vsc_plants::signal::Pulse`): a
/// step, a ``1 - cos`` gust or a sine, on a window of time.
///
/// Build one with :func:`step`, :func:`gust` or :func:`sine`; a list of
/// pulses is their sum.
#[pyclass(module = "vsc._vsc", name = "Pulse", frozen)]
#[derive(Clone, Copy)]
pub struct PyPulse {
    pub(crate) inner: FwPulse,
}

#[pymethods]
impl PyPulse {
    /// The value at ``t`` (s).
    pub(crate) fn at(&self, t: f64) -> f64 {
        self.inner.at(t)
    }

    fn __repr__(&self) -> String {
        format!("{:?}", self.inner)
    }
}

/// A step of ``value`` on ``[start, end)`` (s; ``end`` infinite for a step
/// that stays).
#[pyfunction]
#[pyo3(signature = (value, start, end = f64::INFINITY))]
pub(crate) fn step(value: f64, start: f64, end: f64) -> PyResult<PyPulse> {
    window("step", value, start, end)?;
    Ok(PyPulse {
        inner: FwPulse::Step { value, start, end },
    })
}

/// A ``1 - cos`` gust of height ``peak`` on ``[start, start + duration)`` (s).
#[pyfunction]
pub(crate) fn gust(peak: f64, start: f64, duration: f64) -> PyResult<PyPulse> {
    positive("gust.duration", duration)?;
    window("gust", peak, start, start + duration)?;
    Ok(PyPulse {
        inner: FwPulse::Gust {
            peak,
            start,
            duration,
        },
    })
}

/// ``amplitude sin(2 pi (t - start) / period)`` on ``[start, end)`` (s).
#[pyfunction]
#[pyo3(signature = (amplitude, start, period, end = f64::INFINITY))]
pub(crate) fn sine(amplitude: f64, start: f64, period: f64, end: f64) -> PyResult<PyPulse> {
    positive("sine.period", period)?;
    window("sine", amplitude, start, end)?;
    Ok(PyPulse {
        inner: FwPulse::Sine {
            amplitude,
            start,
            period,
            end,
        },
    })
}

pub(crate) fn window(kind: &str, value: f64, start: f64, end: f64) -> PyResult<()> {
    if !value.is_finite() {
        return Err(errors::field(format!("{kind}.value"), value, "a finite number"));
    }
    if !start.is_finite() {
        return Err(errors::field(format!("{kind}.start"), start, "a finite time, s"));
    }
    if !(end > start) {
        return Err(errors::field(
            format!("{kind}.end"),
            end,
            "a time after the start, s",
        ));
    }
    Ok(())
}

/// A disturbance sampled on a uniform grid ``t0, t0 + dt, ...``, linear
/// between samples and held at its first and last values outside.
///
/// Parameters
/// ----------
/// t0 : float
///     The first instant, s.
/// dt : float
///     The spacing, s (> 0).
/// values : array_like
///     ``(k,)`` for one channel, or ``(k, n1)`` for the unmatched ``f1`` of
///     ``n1`` channels.
#[pyclass(module = "vsc._vsc", name = "Sampled", frozen)]
#[derive(Clone)]
pub struct PySampled {
    pub(crate) t0: f64,
    pub(crate) dt: f64,
    /// One column per channel.
    pub(crate) columns: Vec<Vec<f64>>,
}

#[pymethods]
impl PySampled {
    #[new]
    fn new(t0: f64, dt: f64, values: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !t0.is_finite() {
            return Err(errors::field("Sampled.t0", t0, "a finite time, s"));
        }
        positive("Sampled.dt", dt)?;
        let m = matrix_arg(values, "Sampled.values", None, None)?;
        if m.nrows() < 2 {
            return Err(errors::field(
                "Sampled.values",
                m.nrows() as f64,
                "at least 2 samples (rows)",
            ));
        }
        let columns = (0..m.ncols())
            .map(|j| m.column(j).iter().copied().collect())
            .collect();
        Ok(Self { t0, dt, columns })
    }

    /// The number of channels (columns).
    #[getter]
    fn channels(&self) -> usize {
        self.columns.len()
    }
}

/// The disturbance of one channel (the study's `trace::Channel` is a column of a trace): a constant, pulses or samples.
#[derive(Clone, Debug)]
pub(crate) enum Disturbance {
    Constant(f64),
    Pulses(Box<vsc_plants::signal::Signal>),
    Sampled { t0: f64, dt: f64, v: Vec<f64> },
}

impl Disturbance {
    /// Whether the channel is the constant zero (no disturbance given).
    pub(crate) fn is_zero(&self) -> bool {
        matches!(self, Disturbance::Constant(c) if *c == 0.0)
    }

    #[inline]
    pub(crate) fn at(&self, t: f64) -> f64 {
        match self {
            Disturbance::Constant(c) => *c,
            Disturbance::Pulses(s) => s.at(t),
            Disturbance::Sampled { t0, dt, v } => {
                let x = (t - t0) / dt;
                if !(x > 0.0) {
                    return v[0];
                }
                let last = v.len() - 1;
                let i = x.floor() as usize;
                if i >= last {
                    return v[last];
                }
                let f = x - i as f64;
                v[i] + f * (v[i + 1] - v[i])
            }
        }
    }
}

/// One channel from a float, a pulse, a list of pulses or a one-column
/// `Sampled`.
pub(crate) fn channel(x: &Bound<'_, PyAny>, name: &str) -> PyResult<Disturbance> {
    if let Ok(p) = x.cast::<PyPulse>() {
        return pulses(&[p.get().inner], name);
    }
    if let Ok(s) = x.cast::<PySampled>() {
        let s = s.get();
        if s.columns.len() != 1 {
            return Err(errors::field(
                name,
                s.columns.len() as f64,
                "a Sampled of one channel here",
            ));
        }
        return Ok(Disturbance::Sampled {
            t0: s.t0,
            dt: s.dt,
            v: s.columns[0].clone(),
        });
    }
    if let Ok(v) = x.extract::<f64>() {
        if !v.is_finite() {
            return Err(errors::field(name, v, "a finite number"));
        }
        return Ok(Disturbance::Constant(v));
    }
    if let Ok(items) = x.extract::<Vec<Bound<'_, PyAny>>>() {
        let ps: Option<Vec<FwPulse>> = items
            .iter()
            .map(|i| i.cast::<PyPulse>().ok().map(|p| p.get().inner))
            .collect();
        if let Some(ps) = ps {
            return pulses(&ps, name);
        }
    }
    Err(errors::text_field(
        name,
        &x.repr().map_or_else(|_| "?".into(), |r| r.to_string()),
        "a float, a Pulse, a list of Pulses or a Sampled",
    ))
}

pub(crate) fn pulses(ps: &[FwPulse], name: &str) -> PyResult<Disturbance> {
    vsc_plants::signal::Signal::sum(ps)
        .map(|s| Disturbance::Pulses(Box::new(s)))
        .ok_or_else(|| {
            errors::field(
                name,
                ps.len() as f64,
                vsc_core::input::Allowed::count(
                    "at most ",
                    vsc_plants::signal::Signal::CAPACITY as u64,
                    " pulses on one channel",
                ),
            )
        })
}

/// The disturbance of `n` channels named `name` (`None`: zero).
pub(crate) fn channels(x: Option<&Bound<'_, PyAny>>, name: &str, n: usize) -> PyResult<Vec<Disturbance>> {
    let Some(x) = x else {
        return Ok(vec![Disturbance::Constant(0.0); n]);
    };
    if n == 1 {
        return Ok(vec![channel(x, name)?]);
    }
    if let Ok(s) = x.cast::<PySampled>() {
        let s = s.get();
        if s.columns.len() != n {
            return Err(errors::field(
                name,
                s.columns.len() as f64,
                vsc_core::input::Allowed::count(
                    "a Sampled of ",
                    n as u64,
                    " channels (columns), one per state of x1",
                ),
            ));
        }
        return Ok(s
            .columns
            .iter()
            .map(|v| Disturbance::Sampled {
                t0: s.t0,
                dt: s.dt,
                v: v.clone(),
            })
            .collect());
    }
    let items: Vec<Bound<'_, PyAny>> = x.try_iter().and_then(|it| it.collect()).map_err(|_| {
        errors::text_field(
            name,
            &x.to_string(),
            vsc_core::input::Allowed::count("", n as u64, " channels, one per state of x1"),
        )
    })?;
    if items.len() != n {
        return Err(errors::field(
            name,
            items.len() as f64,
            vsc_core::input::Allowed::count("", n as u64, " channels, one per state of x1"),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, c)| channel(c, &format!("{name}[{i}]")))
        .collect()
}
