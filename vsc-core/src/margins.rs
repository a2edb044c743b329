//! Stability margins of a SISO loop `L(s)`, exactly (feature `faer`).
//!
//! # Convention
//! `L(s) = C (sI - A)^{-1} B + D` is the return ratio with the
//! negative-feedback sign: the closed loop is `1 / (1 + L)`, the convention
//! of python-control's `stability_margins` and of MATLAB's `margin` (and the
//! one [`FrozenLoop::loop_at_input`](crate::frozen::FrozenLoop::loop_at_input) exports).
//!
//! # What is computed
//! - **Gain crossovers** `|L(jw)| = 1`, each with its phase margin
//!   `PM = 180 deg + arg L(jw)`, wrapped to `(-180, 180]` deg.
//! - **Phase crossovers** `arg L(jw) = -180 deg` (`Im L = 0`, `Re L < 0`),
//!   including `w = 0` when `L(0)` is finite and negative, each with its
//!   gain margin `k = -1 / Re L(jw)`: the loop gain `k L` passes through
//!   `-1` there. For a nominally stable loop, stability holds for gains in
//!   `(k_low, k_high)`: [`Margins::gain_margin_low`] is the largest `k < 1`
//!   (the gain-reduction margin of an open-loop unstable plant, negative in
//!   dB) and [`Margins::gain_margin_high`] the smallest `k > 1`.
//! - **Delay margin**: the smallest `PM / w` over the gain crossovers, with
//!   `PM` taken in `[0, 360)` deg (a pure delay only lags).
//! - **Nyquist**: the counter-clockwise encirclements of `-1` by `L` along
//!   a contour just right of the imaginary axis (`Re s = sigma_0`,
//!   `sigma_0 = 1e-9 R`, `R` the largest pole modulus or 1, so poles on the
//!   axis count as stable), from the winding of `1 + L`; with `P` open-loop
//!   poles right of the contour, `Z = P - ccw` closed-loop poles lie right
//!   of it. [`Margins::closed_loop_unstable`] counts them independently,
//!   from the eigenvalues of the closed loop; the two agree for a correct
//!   analysis.
//!
//! # How the crossings are found
//! `L(jw)` is evaluated through the Hessenberg form of `A`
//! ([`FrequencyResponse`]) on a logarithmic grid of
//! 50 points a decade from `1e-8 R` to `1e4 R`, refined by bisection until
//! consecutive points differ by less than 15 deg of phase and 30 % of gain
//! (so no crossing is stepped over). Each sign change of `ln |L|` or of
//! `Im L / |L|` is then refined by bisection in `ln w` to 1e-14 relative:
//! the crossings are exact to rounding, not read off the grid. A sign
//! change of `Im L` that is a jump through a pole or a zero on the axis, or
//! a crossing of the positive real axis, is not a phase crossover.
//!
//! # Bounded work
//! Every refinement is bounded, so that no loop, however absurd, makes
//! [`margins`] run or allocate without end: each sweep evaluates `L` at most
//! [`MAX_SWEEP_POINTS`] times (the study's loops take about 800; a sweep
//! holds at most 32 bytes a point, 6.4 MB), each bisection at most 200
//! times, and a loop whose largest entry exceeds [`MAX_LOOP_ENTRY`] is
//! refused before any work ([`MarginError::Scale`]): its frequency response
//! would overflow `f64` in the elimination. A sweep that cannot resolve `L` within
//! its points (a response that is not finite, or that turns faster than the
//! sweep can follow) is [`MarginError::Unresolved`], never a wrong margin.

use alloc::vec::Vec;
use nalgebra::{Complex, DMatrix};

use crate::analysis::eigenvalues;
use crate::poly::{Polynomial, StateSpace, TransferFunction};
use crate::CoreError;

/// A gain crossover `|L(jw)| = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainCrossover {
    /// Frequency, rad/s.
    pub w: f64,
    /// Phase margin `180 + arg L(jw)`, deg, in `(-180, 180]`.
    pub phase_margin_deg: f64,
}

impl GainCrossover {
    /// The delay that brings this crossover to `-180 deg`: the phase margin
    /// taken in `[0, 360)` deg, over `w`; s.
    pub fn delay_margin(&self) -> f64 {
        self.phase_margin_deg.rem_euclid(360.0).to_radians() / self.w
    }
}

/// A phase crossover `arg L(jw) = -180 deg`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseCrossover {
    /// Frequency, rad/s (0 for the crossing of a finite, negative `L(0)`).
    pub w: f64,
    /// The gain factor `k = -1 / Re L(jw)` that puts `k L(jw)` on `-1`.
    pub gain_margin: f64,
}

impl PhaseCrossover {
    /// The gain margin in dB, `20 log10 k`.
    pub fn gain_margin_db(&self) -> f64 {
        20.0 * self.gain_margin.log10()
    }
}

/// The margins of one loop (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// Every gain crossover, by increasing frequency.
    pub gain_crossovers: Vec<GainCrossover>,
    /// Every phase crossover, by increasing frequency.
    pub phase_crossovers: Vec<PhaseCrossover>,
    /// Open-loop poles right of the Nyquist contour (unstable).
    pub open_loop_unstable: usize,
    /// Closed-loop poles right of the contour, from the closed loop's
    /// eigenvalues.
    pub closed_loop_unstable: usize,
    /// Counter-clockwise encirclements of `-1` by `L` (the Nyquist count).
    pub nyquist_ccw: i64,
    /// The abscissa of the contour, `sigma_0`, rad/s.
    pub contour: f64,
}

impl Margins {
    /// The gain-reduction margin: the largest phase-crossover gain below 1.
    pub fn gain_margin_low(&self) -> Option<&PhaseCrossover> {
        self.phase_crossovers
            .iter()
            .filter(|p| p.gain_margin < 1.0)
            .max_by(|a, b| a.gain_margin.total_cmp(&b.gain_margin))
    }

    /// The gain-increase margin: the smallest phase-crossover gain above 1.
    pub fn gain_margin_high(&self) -> Option<&PhaseCrossover> {
        self.phase_crossovers
            .iter()
            .filter(|p| p.gain_margin >= 1.0)
            .min_by(|a, b| a.gain_margin.total_cmp(&b.gain_margin))
    }

    /// The gain crossover of the smallest `|PM|`.
    pub fn phase_margin(&self) -> Option<&GainCrossover> {
        self.gain_crossovers
            .iter()
            .min_by(|a, b| a.phase_margin_deg.abs().total_cmp(&b.phase_margin_deg.abs()))
    }

    /// The gain crossover of the smallest delay margin, and that margin (s).
    pub fn delay_margin(&self) -> Option<(&GainCrossover, f64)> {
        self.gain_crossovers
            .iter()
            .map(|g| (g, g.delay_margin()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The worst margins as numbers, with the conventions of a table: a
    /// margin that does not exist is infinite (`-inf` dB for no gain
    /// reduction, `+inf` dB for no gain increase) or NaN (no phase or delay
    /// margin without a gain crossover), and its frequency NaN.
    pub fn summary(&self) -> MarginSummary {
        let (gm_low_db, w_gm_low) = self
            .gain_margin_low()
            .map_or((f64::NEG_INFINITY, f64::NAN), |p| (p.gain_margin_db(), p.w));
        let (gm_high_db, w_gm_high) = self
            .gain_margin_high()
            .map_or((f64::INFINITY, f64::NAN), |p| (p.gain_margin_db(), p.w));
        let (pm_deg, w_pm) = self
            .phase_margin()
            .map_or((f64::NAN, f64::NAN), |g| (g.phase_margin_deg, g.w));
        let (delay_margin, w_delay_margin) = self
            .delay_margin()
            .map_or((f64::NAN, f64::NAN), |(g, d)| (d, g.w));
        MarginSummary {
            gm_low_db,
            w_gm_low,
            gm_high_db,
            w_gm_high,
            pm_deg,
            w_pm,
            delay_margin,
            w_delay_margin,
        }
    }

    /// The frequencies of the gain crossovers and of the phase crossovers
    /// above `w = 0` (rad/s), by increasing frequency: what
    /// [`polynomial_crossings`] finds, to compare.
    pub fn frequencies(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.gain_crossovers.iter().map(|g| g.w).collect(),
            self.phase_crossovers
                .iter()
                .filter(|p| p.w > 0.0)
                .map(|p| p.w)
                .collect(),
        )
    }

    /// Closed-loop poles right of the contour by the Nyquist criterion,
    /// `P - ccw`.
    pub fn nyquist_closed_loop_unstable(&self) -> i64 {
        self.open_loop_unstable as i64 - self.nyquist_ccw
    }

    /// Whether the closed loop is stable by its eigenvalues and by the
    /// Nyquist count.
    pub fn is_stable(&self) -> bool {
        self.closed_loop_unstable == 0 && self.nyquist_closed_loop_unstable() == 0
    }
}

/// The worst margins of a loop as numbers ([`Margins::summary`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarginSummary {
    /// The gain-reduction margin, dB (`-inf` for none).
    pub gm_low_db: f64,
    /// Its phase crossover, rad/s (NaN for none).
    pub w_gm_low: f64,
    /// The gain-increase margin, dB (`+inf` for none).
    pub gm_high_db: f64,
    /// Its phase crossover, rad/s (NaN for none).
    pub w_gm_high: f64,
    /// The smallest phase margin, deg (NaN without a gain crossover).
    pub pm_deg: f64,
    /// Its gain crossover, rad/s.
    pub w_pm: f64,
    /// The smallest delay margin, s (NaN without a gain crossover).
    pub delay_margin: f64,
    /// Its gain crossover, rad/s.
    pub w_delay_margin: f64,
}

/// Why margins could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MarginError {
    /// `1 + D = 0`: the closed loop is not defined.
    #[error("1 + D = 0: the loop closed around L has an algebraic loop and no closed-loop matrix")]
    AlgebraicLoop,
    /// The matrices are not of matching sizes.
    #[error("the state-space matrices do not fit: A is {rows}x{cols}, B has {b} rows, C has {c} entries")]
    Shape {
        /// Rows of `A`.
        rows: usize,
        /// Columns of `A`.
        cols: usize,
        /// Rows of `B`.
        b: usize,
        /// Entries of `C`.
        c: usize,
    },
    /// An entry is not finite.
    #[error("the loop has a non-finite entry")]
    NotFinite,
    /// An entry is so large that the frequency response overflows `f64`.
    #[error(
        "the loop's largest entry is {largest:e}, beyond the {limit:e} up to which its frequency response \
         can be evaluated in f64 (no physical loop has such a gain; check the model's units)"
    )]
    Scale {
        /// The largest absolute entry of `A`, `B`, `C`, `D`.
        largest: f64,
        /// [`MAX_LOOP_ENTRY`].
        limit: f64,
    },
    /// The frequency sweep did not resolve `L(jw)` within its points.
    #[error(
        "the {sweep} was not resolved within {points} evaluations of L (near w = {w:e} rad/s, where L = {value}): \
         the response is not finite there or turns faster than the sweep can follow"
    )]
    Unresolved {
        /// Which sweep: the imaginary axis (the crossings) or the Nyquist
        /// contour.
        sweep: &'static str,
        /// [`MAX_SWEEP_POINTS`].
        points: usize,
        /// The frequency where the refinement was at when the budget ran
        /// out, rad/s.
        w: f64,
        /// `L` (or `1 + L`) there, as text.
        value: alloc::string::String,
    },
    /// The eigenvalue solver failed.
    #[error(transparent)]
    Eigen(#[from] CoreError),
    /// The winding of `1 + L` is not a whole number of turns (a closed-loop
    /// pole on the contour).
    #[error("the winding of 1 + L is {turns:?} half-turns, not a whole number: a closed-loop pole lies on the imaginary axis")]
    Winding {
        /// The half-turns counted.
        turns: f64,
    },
}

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
struct Point {
    w: f64,
    v: Complex<f64>,
}

/// The angle of `b / a` in (-pi, pi].
fn turn(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (b * a.conj()).arg()
}

/// The most evaluations of `L` one frequency sweep of [`margins`] makes
/// (there are two sweeps a loop). The study's loops take about 800; a
/// refinement that needs more is refused ([`MarginError::Unresolved`]).
pub const MAX_SWEEP_POINTS: usize = 200_000;

/// The largest absolute entry of a loop [`margins`] analyses. The
/// elimination in [`FrequencyResponse::at`] divides complex numbers, which
/// squares their moduli (overflowing `f64` past about `1e154`), at `|s|` up
/// to `1e4` times the largest pole modulus (itself up to `n` times the
/// largest entry); `1e100` keeps every such product finite with a wide
/// margin, and is far beyond any physical loop gain.
pub const MAX_LOOP_ENTRY: f64 = 1e100;

/// A sweep of `f(w)` from `w0` to `w1` (log grid), refined until
/// consecutive values differ by < 15 deg and < 30 % in modulus, with at most
/// [`MAX_SWEEP_POINTS`] evaluations of `f`.
fn sweep(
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
fn bisect(g: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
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

/// The margins of the loop `l` (see the module docs).
///
/// # Errors
/// [`MarginError`] for matrices that do not fit, are not finite or are
/// beyond [`MAX_LOOP_ENTRY`], an algebraic loop, an eigenvalue failure, a
/// closed-loop pole on the axis, or a response the sweeps cannot resolve
/// within [`MAX_SWEEP_POINTS`].
pub fn margins(l: &StateSpace) -> Result<Margins, MarginError> {
    let hess = FrequencyResponse::new(l)?;
    let largest =
        l.a.iter()
            .chain(l.b.iter())
            .chain(l.c.iter())
            .chain(core::iter::once(&l.d))
            .fold(0.0f64, |m, v| m.max(v.abs()));
    if largest > MAX_LOOP_ENTRY {
        return Err(MarginError::Scale {
            largest,
            limit: MAX_LOOP_ENTRY,
        });
    }
    if 1.0 + l.d == 0.0 {
        return Err(MarginError::AlgebraicLoop);
    }
    let closed: DMatrix<f64> = &l.a - &l.b * l.c.transpose() / (1.0 + l.d);
    let (ol, cl) = (eigenvalues(&l.a)?, eigenvalues(&closed)?);
    let radius = ol
        .iter()
        .chain(cl.iter())
        .map(|z| z.norm())
        .fold(1.0f64, f64::max);
    let sigma0 = 1e-9 * radius;
    let right = |v: &[Complex<f64>]| v.iter().filter(|z| z.re > sigma0).count();

    // Crossings on the imaginary axis.
    let on_axis = |w: f64| hess.at(Complex::new(0.0, w));
    let pts = sweep(
        &on_axis,
        1e-8 * radius,
        1e4 * radius,
        false,
        "sweep of the imaginary axis",
    )?;
    let log_gain = |w: f64| on_axis(w).norm().ln();
    let sin_phase = |w: f64| {
        let v = on_axis(w);
        v.im / v.norm()
    };
    let mut gain_crossovers = Vec::new();
    let mut phase_crossovers = Vec::new();
    // L(0) is finite where no open-loop pole lies at the origin (within the
    // contour's offset, the eigenvalues' accuracy).
    let pole_at_origin = ol.iter().any(|z| z.norm() <= sigma0);
    // The same evaluation as the sweep's (a pole gives infinity).
    if let Some(v0) = (!pole_at_origin)
        .then(|| on_axis(0.0))
        .filter(|v| v.re.is_finite())
    {
        if v0.re < 0.0 && v0.im.abs() <= 1e-12 * v0.norm() {
            phase_crossovers.push(PhaseCrossover {
                w: 0.0,
                gain_margin: -1.0 / v0.re,
            });
        }
    }
    for pair in pts.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let (ga, gb) = (a.v.norm().ln(), b.v.norm().ln());
        if ga.is_finite() && gb.is_finite() && (ga > 0.0) != (gb > 0.0) {
            let w = bisect(&log_gain, a.w, b.w);
            let v = on_axis(w);
            let pm = 180.0 + v.arg().to_degrees();
            let pm = if pm > 180.0 { pm - 360.0 } else { pm };
            gain_crossovers.push(GainCrossover {
                w,
                phase_margin_deg: pm,
            });
        }
        let (sa, sb) = (a.v.im, b.v.im);
        if sa.is_finite() && sb.is_finite() && sa != 0.0 && (sa > 0.0) != (sb > 0.0) {
            let w = bisect(&sin_phase, a.w, b.w);
            let v = on_axis(w);
            // A crossing of the negative real axis, not a jump through a
            // pole or zero, nor the positive real axis.
            if v.re < 0.0 && v.im.abs() <= 1e-6 * v.norm() {
                phase_crossovers.push(PhaseCrossover {
                    w,
                    gain_margin: -1.0 / v.re,
                });
            }
        }
    }

    // Nyquist: the winding of 1 + L along Re s = sigma0, w from 0 to the top
    // of the sweep, doubled by symmetry, plus the tail to 1 + D.
    let one_plus = |w: f64| Complex::new(1.0, 0.0) + hess.at(Complex::new(sigma0, w));
    let line = sweep(
        &one_plus,
        1e-3 * sigma0,
        1e4 * radius,
        true,
        "sweep of the Nyquist contour",
    )?;
    let mut half: f64 = line.windows(2).map(|p| turn(p[0].v, p[1].v)).sum();
    if let Some(last) = line.last() {
        half += turn(last.v, Complex::new(1.0 + l.d, 0.0));
    }
    let turns = half / core::f64::consts::PI;
    if (turns - turns.round()).abs() > 0.05 {
        return Err(MarginError::Winding { turns });
    }
    Ok(Margins {
        gain_crossovers,
        phase_crossovers,
        open_loop_unstable: right(&ol),
        closed_loop_unstable: right(&cl),
        nyquist_ccw: turns.round() as i64,
        contour: sigma0,
    })
}

/// The characteristic polynomial `det(sI - m)` from the eigenvalues of `m`.
fn characteristic(m: &DMatrix<f64>) -> Result<Polynomial, CoreError> {
    Ok(Polynomial::from_roots(&eigenvalues(m)?))
}

/// The transfer function `N/D` of the SISO loop `l`: `D = det(sI - A)` and
/// `N = (1 + D_l) det(sI - A_cl) - det(sI - A)`, with `A_cl` the closed
/// loop (so that `1 + L = (1 + D_l) det(sI - A_cl) / det(sI - A)`), both
/// from eigenvalues. An independent path to `L(s)` for cross-checks; the
/// state-space evaluation of [`margins`] is the better conditioned one.
///
/// # Errors
/// As [`margins`].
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
/// [`margins`]; its accuracy falls with the spread of the coefficients.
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
        let mut v: Vec<f64> = crate::analysis::roots(p)?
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A response that never resolves (not finite, or turning a half-turn
    /// between any two frequencies) stops at the budget with an error, after
    /// at most `MAX_SWEEP_POINTS` evaluations.
    #[test]
    fn a_sweep_that_cannot_resolve_stops_at_its_budget() {
        let calls = core::cell::Cell::new(0usize);
        let nan = |_: f64| {
            calls.set(calls.get() + 1);
            Complex::new(f64::NAN, 0.0)
        };
        match sweep(&nan, 1e-3, 1e3, false, "test sweep") {
            Err(MarginError::Unresolved { points, sweep, .. }) => {
                assert_eq!(points, MAX_SWEEP_POINTS);
                assert_eq!(sweep, "test sweep");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(calls.get(), MAX_SWEEP_POINTS + 1);
        // A phase that turns by a fixed large angle at every halving of the
        // interval, whatever its width: no refinement can follow it.
        let spin = |w: f64| Complex::from_polar(1.0, 1e12 * w.ln());
        assert!(matches!(
            sweep(&spin, 1.0, 10.0, true, "spin"),
            Err(MarginError::Unresolved { .. })
        ));
        // A smooth response takes the grid and a little refinement.
        let smooth = |w: f64| Complex::new(1.0, 0.0) / Complex::new(1.0, w);
        let pts = sweep(&smooth, 1e-3, 1e3, false, "smooth").unwrap();
        assert!(pts.len() >= 301 && pts.len() < 1000, "{}", pts.len());
    }
}
