//! The user's plant in regular form, from numpy matrices or a state-space object.

use nalgebra::{DMatrix, SVector};
use numpy::PyArray2;
use pyo3::prelude::*;
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::table::UniformSeries;

use crate::convert;
use crate::errors;

use super::*;

/// A single-input plant in regular form (the paper's eq. 8),
/// ``x1' = A11 x1 + A12 x2 + f1(t)``, ``x2' = A21 x1 + A22 x2 + B2 u + f2(t)``,
/// with ``x1`` of ``n1`` states (``1 <= n1 <= 4``) and ``x2``, ``u`` scalars.
///
/// Parameters
/// ----------
/// a11 : array_like, (n1, n1)
/// a12 : array_like, (n1, 1)
/// a21 : array_like, (1, n1)
/// a22 : float
/// b2 : float
///     Non-zero.
/// f1 : disturbance, optional
///     The unmatched disturbance: a float or list of ``n1`` channels (each a
///     float, a :class:`Pulse`, a list of pulses or a one-channel
///     :class:`Sampled`), or a :class:`Sampled` of ``n1`` columns.
/// f2 : disturbance, optional
///     The matched disturbance, one channel.
///
/// Notes
/// -----
/// The controller designs on the plant without its disturbances (what it
/// knows); the loop integrates the plant with them. A time-varying plant
/// is built by :meth:`scheduled` from plants sampled on a time grid.
#[pyclass(module = "vsc._vsc", name = "RegularPlant", frozen)]
#[derive(Clone, Debug)]
pub struct PyPlant {
    /// `A` (of the first sample, for a scheduled plant).
    pub(crate) model: DMatrix<f64>,
    /// `b2` (of the first sample, for a scheduled plant).
    pub(crate) b2: f64,
    pub(crate) n1: usize,
    pub(crate) f1: Vec<Disturbance>,
    pub(crate) f2: Disturbance,
    /// The samples of a scheduled plant.
    pub(crate) schedule: Option<Schedule>,
}

/// The samples `(A_k, b2_k)` of a scheduled plant at `t0 + k dt`.
#[derive(Clone, Debug)]
pub(crate) struct Schedule {
    t0: f64,
    dt: f64,
    samples: Vec<(DMatrix<f64>, f64)>,
}

/// The uniform grid `(t0, dt)` of the sample times `t`, or the error
/// naming `name`: at least two finite, increasing times, equally spaced to
/// 1e-9 of the step (a grid from `numpy.linspace` or `numpy.arange`).
pub(crate) fn uniform_grid(name: &str, t: &[f64]) -> PyResult<(f64, f64)> {
    let bad = |why: &str| {
        errors::text_field(
            name,
            why,
            "at least 2 finite, increasing, equally spaced times (s)",
        )
    };
    if t.len() < 2 {
        return Err(bad(&format!("{} time(s)", t.len())));
    }
    if let Some(v) = t.iter().find(|v| !v.is_finite()) {
        return Err(errors::field(name, *v, "finite times (s)"));
    }
    let (t0, n) = (t[0], t.len() - 1);
    let dt = (t[n] - t0) / n as f64;
    if !(dt > 0.0) {
        return Err(bad(&format!("from {t0:?} to {:?}", t[n])));
    }
    for (k, v) in t.iter().enumerate() {
        let want = t0 + k as f64 * dt;
        if (v - want).abs() > 1e-9 * dt.max(want.abs()) {
            return Err(bad(&format!(
                "spaced unevenly (t[{k}] = {v:?} where the uniform grid from {t0:?} by {dt:?} has {want:?})"
            )));
        }
    }
    Ok((t0, dt))
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (a11, a12, a21, a22, b2, f1 = None, f2 = None))]
    #[allow(clippy::too_many_arguments)] // the blocks of eq. 8
    fn new(
        a11: &Bound<'_, PyAny>,
        a12: &Bound<'_, PyAny>,
        a21: &Bound<'_, PyAny>,
        a22: &Bound<'_, PyAny>,
        b2: &Bound<'_, PyAny>,
        f1: Option<&Bound<'_, PyAny>>,
        f2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let a11 = matrix_arg(a11, "a11", None, None)?;
        let n1 = a11.nrows();
        if a11.ncols() != n1 || !(1..=MAX_N1).contains(&n1) {
            return Err(errors::text_field(
                "a11",
                &format!("shape ({n1}, {})", a11.ncols()),
                "a square n1 x n1 array, 1 <= n1 <= 4",
            ));
        }
        let a12 = matrix_arg(a12, "a12", Some(n1), Some(1))?;
        let a21 = matrix_arg(a21, "a21", Some(1), Some(n1))?;
        let a22 = matrix_arg(a22, "a22", Some(1), Some(1))?[0];
        let b2 = matrix_arg(b2, "b2", Some(1), Some(1))?[0];
        if b2 == 0.0 {
            return Err(errors::field("b2", b2, "non-zero (the input must reach x2)"));
        }
        let n = n1 + 1;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&a11);
        a.view_mut((0, n1), (n1, 1)).copy_from(&a12);
        a.view_mut((n1, 0), (1, n1)).copy_from(&a21);
        a[(n1, n1)] = a22;
        Ok(Self {
            model: a,
            b2,
            n1,
            f1: channels(f1, "f1", n1)?,
            f2: channels(f2, "f2", 1)?.remove(0),
            schedule: None,
        })
    }

    /// A linear time-varying plant: the plants ``plants[k]`` (each a
    /// constant :class:`RegularPlant`, say from :meth:`from_statespace`)
    /// hold at the times ``t[k]``, and every entry of ``A`` and ``b2`` is
    /// interpolated linearly between them and held beyond the ends (the
    /// framework's ``vsc_core::table::UniformSeries``, as the study's
    /// coefficient tables). The controller's design model is the same
    /// schedule without the disturbances, unless the controller has its own.
    ///
    /// Parameters
    /// ----------
    /// t : array_like, (k,)
    ///     At least two equally spaced, increasing times (s).
    /// plants : sequence of RegularPlant, (k,)
    ///     All of the same ``n1``, not scheduled, without disturbances, and
    ///     with ``b2`` of one sign (so that no interpolated ``b2`` is zero).
    /// f1, f2 : disturbance, optional
    ///     As for the constructor.
    ///
    /// Raises
    /// ------
    /// FieldError
    ///     Naming ``t`` or ``plants[k]`` (and what is wrong with it).
    #[staticmethod]
    #[pyo3(signature = (t, plants, f1 = None, f2 = None))]
    fn scheduled(
        t: Vec<f64>,
        plants: Vec<PyRef<'_, PyPlant>>,
        f1: Option<&Bound<'_, PyAny>>,
        f2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (t0, dt) = uniform_grid("t", &t)?;
        if plants.len() != t.len() {
            return Err(errors::text_field(
                "plants",
                &format!("{} plants for {} times", plants.len(), t.len()),
                "one plant per time of t",
            ));
        }
        let first = &plants[0];
        for (k, p) in plants.iter().enumerate() {
            let name = format!("plants[{k}]");
            if p.schedule.is_some() {
                return Err(errors::text_field(
                    &name,
                    "a scheduled plant",
                    "a constant RegularPlant",
                ));
            }
            if p.n1 != first.n1 {
                return Err(errors::field(
                    &name,
                    p.n1 as f64,
                    vsc_core::input::Allowed::count("n1 = ", first.n1 as u64, " (that of plants[0])"),
                ));
            }
            let disturbed = p.f1.iter().chain([&p.f2]).any(|c| !c.is_zero());
            if disturbed {
                return Err(errors::text_field(
                    &name,
                    "a plant with disturbances",
                    "an undisturbed plant (give f1 and f2 to scheduled())",
                ));
            }
            if p.b2.signum() != first.b2.signum() {
                return Err(errors::field(
                    format!("{name}.b2"),
                    p.b2,
                    vsc_core::input::Allowed::bound(
                        "of the sign of plants[0].b2 = ",
                        first.b2,
                        " (b2 must not cross zero)",
                    ),
                ));
            }
        }
        let n1 = first.n1;
        Ok(Self {
            model: first.model.clone(),
            b2: first.b2,
            n1,
            f1: channels(f1, "f1", n1)?,
            f2: channels(f2, "f2", 1)?.remove(0),
            schedule: Some(Schedule {
                t0,
                dt,
                samples: plants.iter().map(|p| (p.model.clone(), p.b2)).collect(),
            }),
        })
    }

    /// Whether the plant is scheduled (time-varying).
    #[getter]
    fn is_scheduled(&self) -> bool {
        self.schedule.is_some()
    }

    /// ``(A, B)`` of the undisturbed plant at ``t`` (s): the interpolated
    /// matrices of a scheduled plant, the constant ones otherwise.
    fn matrices<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>) {
        let (a, b2) = match &self.schedule {
            None => (self.model.clone(), self.b2),
            Some(s) => {
                let series = UniformSeries::new(s.t0, s.dt, s.samples.iter().map(|(_, b)| *b).collect())
                    .expect("the grid was checked when the plant was built");
                let (i, f) = series.locate(t);
                let (a0, a1) = (&s.samples[i].0, &s.samples[i + 1].0);
                (a0 + (a1 - a0) * f, series.eval(t))
            }
        };
        let mut b = DMatrix::zeros(self.n1 + 1, 1);
        b[self.n1] = b2;
        (convert::matrix(py, &a), convert::matrix(py, &b))
    }

    /// The plant of a state-space system already in regular form, ``A`` of
    /// order ``n`` and ``B = [0, ..., 0, b2]^T`` (one input): a
    /// python-control ``StateSpace`` (read through its ``A`` and ``B``) or
    /// any object with those attributes.
    ///
    /// Raises
    /// ------
    /// FieldError
    ///     ``B`` not of that form (bring the state to regular form first),
    ///     a system of more than one input, or of an order outside 2 ..= 5.
    #[staticmethod]
    #[pyo3(signature = (sys, f1 = None, f2 = None))]
    fn from_statespace(
        sys: &Bound<'_, PyAny>,
        f1: Option<&Bound<'_, PyAny>>,
        f2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        // Anything without the matrices is refused naming `sys`, not with
        // Python's AttributeError.
        let matrix = |m: &str| {
            sys.getattr(m).map_err(|_| {
                errors::text_field(
                    "sys",
                    &shown(sys),
                    "a state-space system with matrices A and B (a python-control StateSpace)",
                )
            })
        };
        let a = matrix_arg(&matrix("A")?, "A", None, None)?;
        let n = a.nrows();
        if a.ncols() != n || !(2..=MAX_N1 + 1).contains(&n) {
            return Err(errors::text_field(
                "A",
                &format!("shape ({n}, {})", a.ncols()),
                "a square array of order 2 to 5",
            ));
        }
        let b = matrix_arg(&matrix("B")?, "B", Some(n), Some(1))?;
        if b.rows(0, n - 1).iter().any(|v| *v != 0.0) || b[n - 1] == 0.0 {
            return Err(errors::text_field(
                "B",
                &format!("{:?}", b.iter().collect::<Vec<_>>()),
                "[0, ..., 0, b2] with b2 != 0 (the regular form; transform the state first)",
            ));
        }
        let py = sys.py();
        let n1 = n - 1;
        let blk = |r0: usize, c0: usize, r: usize, c: usize| -> PyResult<Bound<'_, PyAny>> {
            Ok(convert::matrix(py, &a.view((r0, c0), (r, c)).into_owned()).into_any())
        };
        let b2 = b[n - 1].into_pyobject(py)?.into_any();
        Self::new(
            &blk(0, 0, n1, n1)?,
            &blk(0, n1, n1, 1)?,
            &blk(n1, 0, 1, n1)?,
            &blk(n1, n1, 1, 1)?,
            &b2,
            f1,
            f2,
        )
    }

    /// The order ``n1`` of ``x1``.
    #[getter]
    fn n1(&self) -> usize {
        self.n1
    }

    /// ``A`` of the undisturbed plant, ``(n1 + 1) x (n1 + 1)`` (at the first
    /// time of a scheduled plant: see :meth:`matrices`).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, &self.model)
    }

    /// ``B = [0, ..., 0, b2]^T`` (at the first time of a scheduled plant).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut b = DMatrix::zeros(self.n1 + 1, 1);
        b[self.n1] = self.b2;
        convert::matrix(py, &b)
    }

    /// The disturbances ``(f1, f2)`` at ``t`` (s).
    fn disturbance(&self, t: f64) -> (Vec<f64>, f64) {
        (self.f1.iter().map(|c| c.at(t)).collect(), self.f2.at(t))
    }

    fn __repr__(&self) -> String {
        match &self.schedule {
            None => format!("RegularPlant(n1={}, b2={:?})", self.n1, self.b2),
            Some(s) => format!(
                "RegularPlant.scheduled(n1={}, {} samples from t = {:?} by {:?})",
                self.n1,
                s.samples.len(),
                s.t0,
                s.dt
            ),
        }
    }
}

/// The user's plant in the framework's regular form, of size `N1`.
#[derive(Clone, Debug)]
pub struct UserPlant<const N1: usize> {
    pub(crate) model: RegularModel<N1, 1>,
    /// The models of a scheduled plant on its grid.
    pub(crate) schedule: Option<UniformSeries<RegularModel<N1, 1>>>,
    pub(crate) f1: Vec<Disturbance>,
    pub(crate) f2: Disturbance,
    pub(crate) disturbed: bool,
}

impl<const N1: usize> UserPlant<N1> {
    pub(crate) fn of(p: &PyPlant, disturbed: bool) -> Self {
        let schedule = p.schedule.as_ref().map(|s| {
            let models = s.samples.iter().map(|(a, b2)| regular::<N1>(a, *b2)).collect();
            UniformSeries::new(s.t0, s.dt, models).expect("the grid was checked when the plant was built")
        });
        Self {
            model: regular::<N1>(&p.model, p.b2),
            schedule,
            f1: p.f1.clone(),
            f2: p.f2.clone(),
            disturbed,
        }
    }
}

/// The regular-form blocks of `A` (`(N1 + 1)` square) and `b2`.
fn regular<const N1: usize>(a: &DMatrix<f64>, b2: f64) -> RegularModel<N1, 1> {
    let mut m = RegularModel::<N1, 1>::zeros();
    for i in 0..N1 {
        for j in 0..N1 {
            m.a11[(i, j)] = a[(i, j)];
        }
        m.a12[(i, 0)] = a[(i, N1)];
        m.a21[(0, i)] = a[(N1, i)];
    }
    m.a22[(0, 0)] = a[(N1, N1)];
    m.b2[(0, 0)] = b2;
    m
}

impl<const N1: usize> RegularForm<N1, 1> for UserPlant<N1> {
    #[inline]
    fn model(&self, t: f64) -> RegularModel<N1, 1> {
        match &self.schedule {
            None => self.model,
            Some(s) => s.eval(t),
        }
    }

    fn disturbance(&self, t: f64) -> (SVector<f64, N1>, SVector<f64, 1>) {
        if !self.disturbed {
            return (SVector::zeros(), SVector::zeros());
        }
        (
            SVector::<f64, N1>::from_fn(|i, _| self.f1[i].at(t)),
            SVector::<f64, 1>::new(self.f2.at(t)),
        )
    }
}
