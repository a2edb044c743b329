//! Offline analysis of dynamic size with faer (feature `faer`): an
//! independent root finder and exact 2-norm condition numbers, used to
//! cross-check the nalgebra and stack-matrix paths.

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
