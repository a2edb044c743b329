//! The user's plant in regular form, from numpy matrices or a state-space object.

use nalgebra::{DMatrix, SVector};
use numpy::PyArray2;
use pyo3::prelude::*;
use vsc_core::plant::{RegularForm, RegularModel};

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
/// knows); the loop integrates the plant with them.
#[pyclass(module = "vsc._vsc", name = "RegularPlant", frozen)]
#[derive(Clone, Debug)]
pub struct PyPlant {
    pub(crate) model: DMatrix<f64>,
    pub(crate) b2: f64,
    pub(crate) n1: usize,
    pub(crate) f1: Vec<Channel>,
    pub(crate) f2: Channel,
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
        })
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
        let a = matrix_arg(&sys.getattr("A")?, "A", None, None)?;
        let n = a.nrows();
        if a.ncols() != n || !(2..=MAX_N1 + 1).contains(&n) {
            return Err(errors::text_field(
                "A",
                &format!("shape ({n}, {})", a.ncols()),
                "a square array of order 2 to 5",
            ));
        }
        let b = matrix_arg(&sys.getattr("B")?, "B", Some(n), Some(1))?;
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

    /// ``A`` of the undisturbed plant, ``(n1 + 1) x (n1 + 1)``.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, &self.model)
    }

    /// ``B = [0, ..., 0, b2]^T``.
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
        format!("RegularPlant(n1={}, b2={:?})", self.n1, self.b2)
    }
}

/// The user's plant in the framework's regular form, of size `N1`.
#[derive(Clone, Debug)]
pub struct UserPlant<const N1: usize> {
    pub(crate) model: RegularModel<N1, 1>,
    pub(crate) f1: Vec<Channel>,
    pub(crate) f2: Channel,
    pub(crate) disturbed: bool,
}

impl<const N1: usize> UserPlant<N1> {
    pub(crate) fn of(p: &PyPlant, disturbed: bool) -> Self {
        let mut m = RegularModel::<N1, 1>::zeros();
        for i in 0..N1 {
            for j in 0..N1 {
                m.a11[(i, j)] = p.model[(i, j)];
            }
            m.a12[(i, 0)] = p.model[(i, N1)];
            m.a21[(0, i)] = p.model[(N1, i)];
        }
        m.a22[(0, 0)] = p.model[(N1, N1)];
        m.b2[(0, 0)] = p.b2;
        Self {
            model: m,
            f1: p.f1.clone(),
            f2: p.f2.clone(),
            disturbed,
        }
    }
}

impl<const N1: usize> RegularForm<N1, 1> for UserPlant<N1> {
    fn model(&self, _t: f64) -> RegularModel<N1, 1> {
        self.model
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
