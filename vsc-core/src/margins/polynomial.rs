//! The loop as a transfer function, and its crossings by python-control's
//! polynomial method: an independent path to what [`margins`](super::margins)(super::margins)
//! computes from the state space, for cross-checks.

use alloc::vec::Vec;
use nalgebra::{Complex, DMatrix};

use super::MarginError;
use crate::eigen::eigenvalues;
use crate::poly::{Polynomial, StateSpace, TransferFunction};
use crate::CoreError;

/// The characteristic polynomial `det(sI - m)` from the eigenvalues of `m`.
fn characteristic(m: &DMatrix<f64>) -> Result<Polynomial, CoreError> {
    Ok(Polynomial::from_roots(&eigenvalues(m)?))
}

/// The transfer function `N/D` of the SISO loop `l`: `D = det(sI - A)` and
/// `N = (1 + D_l) det(sI - A_cl) - det(sI - A)`, with `A_cl` the closed
/// loop (so that `1 + L = (1 + D_l) det(sI - A_cl) / det(sI - A)`), both
/// from eigenvalues. An independent path to `L(s)` for cross-checks; the
/// state-space evaluation of [`margins`](super::margins) is the better conditioned one.
///
/// # Errors
/// As [`margins`](super::margins).
pub fn transfer_function(l: &StateSpace) -> Result<TransferFunction, MarginError> {
    if 1.0 + l.d == 0.0 {
        return Err(MarginError::AlgebraicLoop);
    }
    let closed: DMatrix<f64> = &l.a - &l.b * l.c.transpose() / (1.0 + l.d);
    let den = characteristic(&l.a)?;
    let num = &characteristic(&closed)?.scale(1.0 + l.d) - &den;
    Ok(TransferFunction::new(num, den)?)
}

/// `p(jw) = R(w) + j I(w)` as two real polynomials in `w`.
fn on_axis(p: &Polynomial) -> (Polynomial, Polynomial) {
    let n = p.coeffs().len();
    let (mut re, mut im) = (alloc::vec![0.0; n], alloc::vec![0.0; n]);
    for (k, &c) in p.coeffs().iter().enumerate() {
        let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 0 {
            re[k] = sign * c;
        } else {
            im[k] = sign * c;
        }
    }
    (Polynomial::new(re), Polynomial::new(im))
}

/// The gain and phase crossover frequencies of `N/D` by python-control's
/// method: the positive real roots of `|N(jw)|^2 - |D(jw)|^2` and of
/// `Im(N(jw) conj D(jw))` (the latter where `Re L < 0`), with `s` scaled by
/// `w_scale` (rad/s) to balance the coefficients. An independent check of
/// [`margins`](super::margins); its accuracy falls with the spread of the coefficients.
///
/// # Errors
/// [`CoreError`] if a root finder fails.
pub fn polynomial_crossings(tf: &TransferFunction, w_scale: f64) -> Result<(Vec<f64>, Vec<f64>), CoreError> {
    let (n, d) = (tf.num.scale_variable(w_scale), tf.den.scale_variable(w_scale));
    // One factor for both keeps N/D.
    let lead = d
        .coeffs()
        .iter()
        .chain(n.coeffs())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    let (n, d) = (n.scale(1.0 / lead), d.scale(1.0 / lead));
    let (rn, inn) = on_axis(&n);
    let (rd, id) = on_axis(&d);
    let gain = &(&(&rn * &rn) + &(&inn * &inn)) - &(&(&rd * &rd) + &(&id * &id));
    let phase = &(&inn * &rd) - &(&rn * &id);
    let positive = |p: &Polynomial| -> Result<Vec<f64>, CoreError> {
        let mut v: Vec<f64> = crate::eigen::roots(p)?
            .into_iter()
            .filter(|z| z.im.abs() <= 1e-7 * z.norm().max(1e-300) && z.re > 0.0)
            .map(|z| z.re * w_scale)
            .collect();
        v.sort_by(f64::total_cmp);
        Ok(v)
    };
    let wg = positive(&gain)?;
    let wp = positive(&phase)?
        .into_iter()
        .filter(|&w| tf.eval_complex(Complex::new(0.0, w)).re < 0.0)
        .collect();
    Ok((wg, wp))
}
