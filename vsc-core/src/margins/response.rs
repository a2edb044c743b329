//! The loop's frequency response `L(jw)`: evaluated through the Hessenberg
//! form ([`FrequencyResponse`]) or the dense solve ([`response`]), swept on
//! a refined logarithmic grid and bisected to its crossings.

use alloc::vec::Vec;
use nalgebra::Complex;

use super::MarginError;
use crate::poly::StateSpace;

/// `L(s)` at a complex `s`, or infinity at a pole.
pub fn response(l: &StateSpace, s: Complex<f64>) -> Complex<f64> {
    l.eval_complex(s)
        .unwrap_or(Complex::new(f64::INFINITY, f64::INFINITY))
}

/// `L(s) = c^T (sI - A)^-1 b + d` with `A` reduced once to upper Hessenberg
/// form, `A = Q H Q^T` (orthogonal `Q`): `L(s) = (Q^T c)^T (sI - H)^-1
/// (Q^T b) + d`, and `sI - H` is solved by Gaussian elimination with partial
/// pivoting between adjacent rows, `O(n^2)` a frequency instead of the dense
/// solve's `O(n^3)` (Laub, "Efficient multivariable frequency response
/// computations", IEEE TAC 26(2), 1981). Both are backward stable; the
/// margins evaluate `L` here, and [`response`] is the dense solve.
///
/// It keeps a scratch buffer behind a `RefCell`: clone it for each thread.
///
/// ```
/// use vsc_core::margins::{response, FrequencyResponse};
/// use vsc_core::nalgebra::{Complex, DMatrix, DVector};
/// use vsc_core::poly::StateSpace;
///
/// // L(s) = 1 / ((s + 1)(s + 2)) in companion form.
/// let l = StateSpace {
///     a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]),
///     b: DVector::from_column_slice(&[0.0, 1.0]),
///     c: DVector::from_column_slice(&[1.0, 0.0]),
///     d: 0.0,
/// };
/// let s = Complex::new(0.0, 1.0);
/// let fast = FrequencyResponse::new(&l).unwrap().at(s);
/// let want = Complex::new(1.0, 0.0) / ((s + 1.0) * (s + 2.0));
/// assert!((fast - want).norm() < 1e-15);
/// assert!((fast - response(&l, s)).norm() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct FrequencyResponse {
    /// `-H` as complex numbers, column-major (zero below the subdiagonal).
    minus_h: Vec<Complex<f64>>,
    /// `Q^T b`, complex.
    b: Vec<Complex<f64>>,
    /// `Q^T c`.
    c: Vec<f64>,
    d: f64,
    /// The system `sI - H` (column-major) then its right-hand side,
    /// overwritten at each `s`.
    scratch: core::cell::RefCell<Vec<Complex<f64>>>,
}

impl FrequencyResponse {
    /// Reduces `l.a` to Hessenberg form (once for every frequency).
    ///
    /// # Errors
    /// [`MarginError::Shape`] for matrices that do not fit,
    /// [`MarginError::NotFinite`] for an entry that is not finite.
    pub fn new(l: &StateSpace) -> Result<Self, MarginError> {
        let n = l.a.nrows();
        if l.a.ncols() != n || l.b.len() != n || l.c.len() != n {
            return Err(MarginError::Shape {
                rows: n,
                cols: l.a.ncols(),
                b: l.b.len(),
                c: l.c.len(),
            });
        }
        let finite =
            l.a.iter()
                .chain(l.b.iter())
                .chain(l.c.iter())
                .all(|v| v.is_finite());
        if !finite || !l.d.is_finite() {
            return Err(MarginError::NotFinite);
        }
        let (minus_h, b, c) = if n == 0 {
            (Vec::new(), Vec::new(), Vec::new())
        } else {
            let (q, h) = nalgebra::linalg::Hessenberg::new(l.a.clone()).unpack();
            let qt = q.transpose();
            (
                h.iter().map(|&v| Complex::new(-v, 0.0)).collect(),
                (&qt * &l.b).iter().map(|&v| Complex::new(v, 0.0)).collect(),
                (&qt * &l.c).iter().copied().collect(),
            )
        };
        Ok(Self {
            scratch: core::cell::RefCell::new([&minus_h[..], &b[..]].concat()),
            minus_h,
            b,
            c,
            d: l.d,
        })
    }

    /// `L(s)`, or infinity where `sI - H` is singular (a pole).
    pub fn at(&self, s: Complex<f64>) -> Complex<f64> {
        let n = self.b.len();
        let zero = Complex::new(0.0, 0.0);
        let pole = Complex::new(f64::INFINITY, f64::INFINITY);
        let mut scratch = self.scratch.borrow_mut();
        let (m, x) = scratch.split_at_mut(n * n);
        m.copy_from_slice(&self.minus_h);
        x.copy_from_slice(&self.b);
        for k in 0..n {
            m[k + k * n] += s;
        }
        // Eliminate the subdiagonal: rows k and k + 1 are zero left of
        // column k, and adjacent in each column.
        for k in 0..n.saturating_sub(1) {
            let (p, q) = (m[k + k * n], m[k + 1 + k * n]);
            let swap = q.norm_sqr() > p.norm_sqr();
            let (pivot, below) = if swap { (q, p) } else { (p, q) };
            if pivot == zero {
                return pole;
            }
            let f = below / pivot;
            for col in m[k * n..].chunks_exact_mut(n) {
                let pair = &mut col[k..k + 2];
                if swap {
                    pair.swap(0, 1);
                }
                let top = pair[0];
                pair[1] -= f * top;
            }
            if swap {
                x.swap(k, k + 1);
            }
            let top = x[k];
            x[k + 1] -= f * top;
        }
        for i in (0..n).rev() {
            let pivot = m[i + i * n];
            if pivot == zero {
                return pole;
            }
            let mut acc = x[i];
            for j in i + 1..n {
                acc -= m[i + j * n] * x[j];
            }
            x[i] = acc / pivot;
        }
        x.iter().zip(&self.c).fold(zero, |acc, (xi, &ci)| acc + xi * ci) + self.d
    }
}

/// One point of a frequency sweep.
#[derive(Clone, Copy, Debug)]
pub(super) struct Point {
    /// The frequency, rad/s.
    pub(super) w: f64,
    /// `L(jw)`.
    pub(super) v: Complex<f64>,
}

/// The angle of `b / a` in (-pi, pi].
pub(super) fn turn(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (b * a.conj()).arg()
}

/// The most evaluations of `L` one frequency sweep of [`margins`](super::margins) makes
/// (there are two sweeps a loop). The study's loops take about 800; a
/// refinement that needs more is refused ([`MarginError::Unresolved`]).
pub const MAX_SWEEP_POINTS: usize = 200_000;

/// The largest absolute entry of a loop [`margins`](super::margins) analyses. The
/// elimination in [`FrequencyResponse::at`] divides complex numbers, which
/// squares their moduli (overflowing `f64` past about `1e154`), at `|s|` up
/// to `1e4` times the largest pole modulus (itself up to `n` times the
/// largest entry); `1e100` keeps every such product finite with a wide
/// margin, and is far beyond any physical loop gain.
pub const MAX_LOOP_ENTRY: f64 = 1e100;

/// A sweep of `f(w)` from `w0` to `w1` (log grid), refined until
/// consecutive values differ by < 15 deg and < 30 % in modulus, with at most
/// [`MAX_SWEEP_POINTS`] evaluations of `f`.
pub(super) fn sweep(
    f: &impl Fn(f64) -> Complex<f64>,
    w0: f64,
    w1: f64,
    start_at_zero: bool,
    name: &'static str,
) -> Result<Vec<Point>, MarginError> {
    const PER_DECADE: f64 = 50.0;
    const MAX_DEPTH: usize = 40;
    let decades = (w1 / w0).log10();
    // The grid itself within the budget (at most 32 decades for finite,
    // positive w0 < w1 inside f64).
    let n = (decades * PER_DECADE)
        .ceil()
        .clamp(2.0, MAX_SWEEP_POINTS as f64 / 2.0) as usize;
    let mut grid: Vec<f64> = (0..=n)
        .map(|i| w0 * 10f64.powf(decades * i as f64 / n as f64))
        .collect();
    if start_at_zero {
        grid.insert(0, 0.0);
    }
    let close = |a: &Point, b: &Point| {
        let (ma, mb) = (a.v.norm(), b.v.norm());
        if !(ma.is_finite() && mb.is_finite()) {
            return false;
        }
        let ratio = if ma.min(mb) > 0.0 {
            ma.max(mb) / ma.min(mb)
        } else {
            f64::INFINITY
        };
        turn(a.v, b.v).abs() < 15f64.to_radians() && ratio < 1.3
    };
    let mut evaluations = 0usize;
    let mut eval = |w: f64| -> Result<Point, MarginError> {
        evaluations += 1;
        let v = f(w);
        if evaluations > MAX_SWEEP_POINTS {
            return Err(MarginError::Unresolved {
                sweep: name,
                points: MAX_SWEEP_POINTS,
                w,
                value: alloc::format!("{v}"),
            });
        }
        Ok(Point { w, v })
    };
    let mut out = Vec::with_capacity(grid.len() * 2);
    out.push(eval(grid[0])?);
    for &w in &grid[1..] {
        // Depth-first refinement of (last, w): the stack holds at most
        // MAX_DEPTH + 1 points.
        let mut stack = alloc::vec![(eval(w)?, 0usize)];
        while let Some((b, depth)) = stack.pop() {
            let a = *out.last().expect("the sweep starts with a point");
            if depth >= MAX_DEPTH || close(&a, &b) {
                out.push(b);
                continue;
            }
            let wm = if a.w > 0.0 { (a.w * b.w).sqrt() } else { 0.5 * b.w };
            stack.push((b, depth + 1));
            stack.push((eval(wm)?, depth + 1));
        }
    }
    Ok(out)
}

/// The root of `g` between `a` and `b` (opposite signs), by bisection in
/// `ln w` to 1e-14 relative.
pub(super) fn bisect(g: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let ga = g(a);
    for _ in 0..200 {
        let m = if a > 0.0 { (a * b).sqrt() } else { 0.5 * (a + b) };
        if (b - a) <= 1e-14 * b || m <= a || m >= b {
            break;
        }
        if (g(m) > 0.0) == (ga > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    if a > 0.0 {
        (a * b).sqrt()
    } else {
        0.5 * (a + b)
    }
}
