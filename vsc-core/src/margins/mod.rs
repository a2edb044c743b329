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

use crate::eigen::eigenvalues;
use crate::poly::StateSpace;
use crate::CoreError;

mod polynomial;
mod response;

pub use polynomial::{polynomial_crossings, transfer_function};
use response::{bisect, sweep, turn};
pub use response::{response, FrequencyResponse, MAX_LOOP_ENTRY, MAX_SWEEP_POINTS};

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
