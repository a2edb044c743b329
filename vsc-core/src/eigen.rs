//! Offline analysis of dynamic size with faer (feature `faer`): an
//! independent root finder, eigenvalues and poles of matrices of any order
//! (the frozen closed loops of [`crate::frozen`]), singular values and exact
//! 2-norm condition numbers, used to cross-check the nalgebra and
//! stack-matrix paths.

use alloc::vec::Vec;
use faer::Mat;
use nalgebra::Complex;

use crate::poly::{sort_roots, Polynomial};
use crate::CoreError;

/// Roots of `p` as the eigenvalues of its companion matrix, computed by faer.
///
/// # Errors
/// [`CoreError::ZeroPolynomial`], or [`CoreError::NoConvergence`] if faer's
/// eigenvalue solver fails.
pub fn roots(p: &Polynomial) -> Result<Vec<Complex<f64>>, CoreError> {
    let c = p.companion()?;
    let n = c.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let m = Mat::<f64>::from_fn(n, n, |i, j| c[(i, j)]);
    let ev = m.eigenvalues().map_err(|_| CoreError::NoConvergence)?;
    let mut v: Vec<Complex<f64>> = ev.iter().map(|z| Complex::new(z.re, z.im)).collect();
    sort_roots(&mut v);
    Ok(v)
}

/// 2-norm condition number `s_max / s_min` of a dense matrix given row by row.
///
/// # Errors
/// [`CoreError::NoConvergence`] if the SVD fails.
pub fn cond2(rows: usize, cols: usize, entry: impl Fn(usize, usize) -> f64) -> Result<f64, CoreError> {
    let m = Mat::<f64>::from_fn(rows, cols, entry);
    let s = m.singular_values().map_err(|_| CoreError::NoConvergence)?;
    let max = s.iter().copied().fold(0.0, f64::max);
    let min = s.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(max / min)
}

/// Eigenvalues of a real square matrix (faer, dynamic size), sorted by
/// increasing modulus, then imaginary part.
///
/// # Errors
/// [`CoreError::NoConvergence`] if faer's eigenvalue solver fails, or the
/// matrix is not square.
pub fn eigenvalues(m: &nalgebra::DMatrix<f64>) -> Result<Vec<Complex<f64>>, CoreError> {
    let n = m.nrows();
    if n != m.ncols() {
        return Err(CoreError::NoConvergence);
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    let f = Mat::<f64>::from_fn(n, n, |i, j| m[(i, j)]);
    let ev = f.eigenvalues().map_err(|_| CoreError::NoConvergence)?;
    let mut v: Vec<Complex<f64>> = ev.iter().map(|z| Complex::new(z.re, z.im)).collect();
    v.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
    Ok(v)
}

/// A pole with its natural frequency and damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pole {
    /// The pole, rad/s.
    pub s: Complex<f64>,
    /// Natural frequency `|s|`, rad/s.
    pub wn: f64,
    /// Damping ratio `-Re(s) / |s|` (negative for an unstable pole; NaN
    /// for a pole at the origin, where it is undefined).
    pub zeta: f64,
}

impl Pole {
    /// The pole `s` with its natural frequency and damping.
    pub fn new(s: Complex<f64>) -> Self {
        let wn = s.norm();
        let zeta = if wn > 0.0 { -s.re / wn } else { f64::NAN };
        Self { s, wn, zeta }
    }
}

/// The eigenvalues of `m` as poles (see [`eigenvalues`]).
///
/// # Errors
/// As [`eigenvalues`].
pub fn poles(m: &nalgebra::DMatrix<f64>) -> Result<Vec<Pole>, CoreError> {
    Ok(eigenvalues(m)?.into_iter().map(Pole::new).collect())
}

/// Singular values of a dense matrix, largest first (faer's SVD).
///
/// # Errors
/// [`CoreError::NoConvergence`] if the SVD fails.
pub fn singular_values(m: &nalgebra::DMatrix<f64>) -> Result<Vec<f64>, CoreError> {
    if m.is_empty() {
        return Ok(Vec::new());
    }
    let f = Mat::<f64>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let mut s = f.singular_values().map_err(|_| CoreError::NoConvergence)?;
    s.sort_by(|a, b| b.total_cmp(a));
    Ok(s)
}

/// The 2-norm condition number `s_max / s_min` of the matrix of unit
/// eigenvectors of `m` (faer's eigendecomposition and complex SVD). By the
/// Bauer-Fike theorem a perturbation `dA` moves every eigenvalue of `m` by
/// at most this number times `||dA||_2`: 1 for a normal matrix, large near
/// a defective one (infinite for a defective one).
///
/// # Errors
/// [`CoreError::NoConvergence`] if faer's solvers fail, or the matrix is not
/// square.
pub fn eigenvector_condition(m: &nalgebra::DMatrix<f64>) -> Result<f64, CoreError> {
    let n = m.nrows();
    if n != m.ncols() {
        return Err(CoreError::NoConvergence);
    }
    if n == 0 {
        return Ok(1.0);
    }
    let f = Mat::<f64>::from_fn(n, n, |i, j| m[(i, j)]);
    let e = f.eigen().map_err(|_| CoreError::NoConvergence)?;
    let u = e.U();
    // Unit columns, so that the number does not depend on their scaling.
    let v = Mat::<faer::c64>::from_fn(n, n, |i, j| {
        let norm = (0..n).map(|k| u[(k, j)].norm_sqr()).sum::<f64>().sqrt();
        u[(i, j)] / faer::c64::new(norm.max(f64::MIN_POSITIVE), 0.0)
    });
    let s = v.singular_values().map_err(|_| CoreError::NoConvergence)?;
    let max = s.iter().copied().fold(0.0, f64::max);
    let min = s.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(if min > 0.0 { max / min } else { f64::INFINITY })
}
