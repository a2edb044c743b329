//! The closed-form design of a second-order `W` with an integrator, for a
//! three-state plant of relative degree two (the launch vehicle's attitude
//! design plant is one).
//!
//! # The design equations
//! With the design plant `G = y/x2 = N/D`, `D = s^3 + d2 s^2 + d1 s + d0`,
//! `N = n1 s + n0`, the compensator `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)`
//! (paper eq. 22) and the target `T4 = s^4 + t3 s^3 + t2 s^2 + t1 s + t0`,
//! matching the coefficients of
//!
//! ```text
//!     D (s^2 + b2 s) - N (a1 s^2 + a2 s + a3) = T4 (s + p)              (eq. 23-24)
//! ```
//!
//! gives
//!
//! ```text
//!     b2 = p + t3 - d2
//!     n1 a1 = d2 b2 + d1 - t2 - t3 p
//!     n1 a2 = d1 b2 + d0 - n0 a1 - t1 - t2 p
//!     n1 a3 = d0 b2 - n0 a2 - t0 - t1 p
//!     n0 a3 + t0 p = 0
//! ```
//!
//! Each unknown is affine in the free pole `p`; the last line then gives
//! `p = -n0 a3c / (n0 a3p + t0)` (with `a3 = a3p p + a3c`). The only divisors
//! are `n1` (for the launch vehicle `M_delta`, thrust times lever arm) and
//! `n0 a3p + t0`, which is `t0 > 0` where `n0 = 0`: no division by a small
//! plant zero. About 40 flops after the plant's transfer function
//! ([`vsc_core::linalg::siso_transfer3_row`], about 30 for a unit output row, fewer
//! for a model with declared zeros: [`ClosedFormDesigner::with_zeros`]), no allocation; equal to
//! the general Sylvester solution ([`PolePlacementDesigner`](super::PolePlacementDesigner)),
//! which the tests check. For a plant whose high-frequency gain `n1` is
//! small against its zero (`|n0| > `[`MAX_ZERO_RATIO`]` |n1| wn`) the
//! back-substitution through `n1` loses digits, and the designer refuses it
//! ([`DesignError::Inaccurate`], which the loop treats as any failed
//! design: it holds the last one); the general
//! [`PolePlacementDesigner`](super::PolePlacementDesigner) designs it.
//!
//! # Conditioning
//! The closed form gives no condition number by itself. The designer asks a
//! [`Conditioning`] policy for the 1-norm condition number of the
//! frequency-normalised Sylvester system (`s` replaced by `wn s`), and holds
//! designs above its threshold:
//! - [`ExactCondition`]: assembles the system and computes `kappa_1` exactly
//!   (an LU and five solves, about 0.5 us);
//! - [`TabulatedCondition`]: the exact value on a time grid, interpolated
//!   (for schedules whose coefficients change slowly; a table lookup);
//! - [`EstimatedCondition`]: the lower bound `||A||_1 ||x||_1 / ||b||_1` from
//!   the solution itself (about 30 flops), which can miss ill-conditioning
//!   in directions the right-hand side does not excite.

use core::marker::PhantomData;

use nalgebra::{SVector, Vector3};
use vsc_core::design::{DesignError, Feedback, Prototype, SquareProblem};
use vsc_core::linalg::{siso_transfer3_zeros, Dense, OutputRow, Zeros3};
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::scalar::{Element, Real};
use vsc_core::table::UniformSeries;

use super::{Compensator, CompensatorDesigner, Design};

/// The largest `|n0| / (|n1| scale)` for which the closed form designs
/// ([`ClosedFormDesigner::closed_form_is_accurate`]); past it the designer
/// refuses the plant ([`DesignError::Inaccurate`]), which the general
/// [`PolePlacementDesigner`](super::PolePlacementDesigner) designs. The closed form's error
/// grows about as the cube of this ratio times the unit roundoff: at 100,
/// about 1e-10 relative.
pub const MAX_ZERO_RATIO: f64 = 100.0;

/// A third-order design plant of relative degree two,
/// `G = (n1 s + n0)/(s^3 + d2 s^2 + d1 s + d0)`, in the element scalar `E`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThirdOrderPlant<E = f64> {
    /// `[n0, n1]`.
    pub num: [E; 2],
    /// `[d0, d1, d2]` (monic `D`).
    pub den: [E; 3],
}

/// What a conditioning policy sees of one frozen design.
#[derive(Clone, Copy, Debug)]
pub struct FrozenDesign<'a, E = f64> {
    /// Time, s.
    pub t: f64,
    /// The design plant.
    pub plant: &'a ThirdOrderPlant<E>,
    /// Lower coefficients `[t0, t1, t2, t3]` of the quartic target.
    pub target: &'a [E; 4],
    /// The normalising frequency, rad/s.
    pub scale: E,
    /// The closed-form solution `[b2, a3, a2, a1, p]` (the order of the
    /// unknowns of [`SquareProblem`], see [`ClosedFormDesigner::solve`]).
    pub solution: &'a [E; 5],
}

impl FrozenDesign<'_> {
    /// The design as the typed [`SquareProblem`] (sizes 3, 2, 1: a
    /// third-order plant, `W` of order 2 with `F = s`, one free root), to
    /// assemble or solve it.
    pub fn with_problem<T>(&self, f: impl FnOnce(&SquareProblem<'_, 3, 2, 1>) -> T) -> T {
        let num = Vector3::new(self.plant.num[0], self.plant.num[1], 0.0);
        let den = Vector3::from(self.plant.den);
        f(&SquareProblem {
            num: &num,
            den: &den,
            fixed: &[0.0],
            target: self.target,
            feedback: Feedback::Positive,
            scale: self.scale,
        })
    }
}

/// A way to measure the conditioning of the design system, in the element
/// scalar `E` (`f64` by default).
pub trait Conditioning<E: Element = f64> {
    /// The 1-norm condition number of the frequency-normalised system of
    /// `design` (infinite when singular).
    fn condition(&self, design: &FrozenDesign<'_, E>) -> E;
}

/// The exact 1-norm condition number of the assembled normalised system.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExactCondition;

impl Conditioning for ExactCondition {
    fn condition(&self, d: &FrozenDesign<'_>) -> f64 {
        d.with_problem(|p| p.solve::<5>(f64::INFINITY).map_or(f64::INFINITY, |(_, c)| c))
    }
}

/// The exact condition number on a time grid, linearly interpolated and
/// clamped at the ends (build it with [`ClosedFormDesigner::tabulate`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedCondition {
    /// Condition numbers against time.
    pub table: UniformSeries<f64>,
}

impl<E: Element> Conditioning<E> for TabulatedCondition {
    #[inline(always)]
    fn condition(&self, d: &FrozenDesign<'_, E>) -> E {
        <E as Real>::from_f64(self.table.eval(d.t))
    }
}

/// The lower bound `||A||_1 ||x||_1 / ||b||_1 <= kappa_1(A)` of the
/// normalised system `A x = b`, from the closed-form solution (no
/// factorisation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EstimatedCondition;

impl<E: Element> Conditioning<E> for EstimatedCondition {
    #[inline(always)]
    fn condition(&self, d: &FrozenDesign<'_, E>) -> E {
        let abs = |v: E| Real::abs(v);
        let one = E::one();
        let w = d.scale;
        let ([n0, n1], [d0, d1, d2]) = (d.plant.num, d.plant.den);
        let [t0, t1, t2, t3] = *d.target;
        // Normalised coefficients: k-th of a degree-n polynomial times w^(k-n)
        // (N with the degree of D), as Problem::assemble scales them.
        let (w2, w3) = (w * w, w * w * w);
        let (dn0, dn1, dn2) = (d0 / w3, d1 / w2, d2 / w);
        let (nn0, nn1) = (n0 / w3, n1 / w2);
        let (tn0, tn1, tn2, tn3) = (t0 / (w2 * w2), t1 / w3, t2 / w2, t3 / w);
        // Columns [b2, a3, a2, a1, p] of A: D s, three shifts of -N, -T4.
        let max = |a: E, b: E| if b > a { b } else { a };
        let norm_a = max(
            max(abs(dn0) + abs(dn1) + abs(dn2) + one, abs(nn0) + abs(nn1)),
            one + abs(tn0) + abs(tn1) + abs(tn2) + abs(tn3),
        );
        let norm_b = abs(tn0) + abs(tn1 - dn0) + abs(tn2 - dn1) + abs(tn3 - dn2);
        let [b2, a3, a2, a1, p] = *d.solution;
        let norm_x = abs(b2 / w) + abs(a3 / w2) + abs(a2 / w) + abs(a1) + abs(p / w);
        let k = norm_a * norm_x / norm_b;
        if Real::is_finite(k) {
            k
        } else {
            <E as Real>::from_f64(f64::INFINITY)
        }
    }
}

/// The closed-form designer of `W = (a1 s^2 + a2 s + a3)/(s^2 + b2 s)` for a
/// three-state single-input design model of relative degree two, closed
/// loop `T4(s) (s + p)` with `p` free (see the module docs).
///
/// It designs in the element scalar `E` (`f64` by default; `f32` on a
/// flight computer, from [`ClosedFormDesigner::cast`]). `Z` declares the
/// entries of the design model's `A11` and `A12` that are zero by
/// construction ([`Zeros3`]; none by default): the design plant's
/// transfer function leaves their products out
/// ([`siso_transfer3_zeros`], which checks them at every design and falls
/// back to the dense expansion where they are not zero), from
/// [`ClosedFormDesigner::with_zeros`].
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedFormDesigner<C = ExactCondition, E = f64, Z = Dense> {
    /// Output row `h` (`y = h^T x1`).
    pub output: OutputRow<3, E>,
    /// Lower coefficients `[t0, t1, t2, t3]` of the monic quartic target.
    pub target: [E; 4],
    /// Normalising frequency of the conditioning, rad/s.
    pub scale: E,
    /// Designs with a larger condition number are rejected (held).
    pub max_cond: E,
    /// How the condition number is measured.
    pub conditioning: C,
    zeros: PhantomData<fn() -> Z>,
}

impl ClosedFormDesigner<ExactCondition> {
    /// ITAE-4 at `wn` (rad/s) for output `h`, holding designs whose
    /// normalised condition number exceeds `max_cond`; exact conditioning.
    ///
    /// # Errors
    /// [`DesignError::BadFrequency`] for a bad `wn`.
    pub fn itae(output: SVector<f64, 3>, wn: f64, max_cond: f64) -> Result<Self, DesignError> {
        let t = Prototype::Itae(4).polynomial(wn)?;
        Ok(Self {
            output: OutputRow::new(output),
            target: [t.coeff(0), t.coeff(1), t.coeff(2), t.coeff(3)],
            scale: wn,
            max_cond,
            conditioning: ExactCondition,
            zeros: PhantomData,
        })
    }
}

impl<C, Z> ClosedFormDesigner<C, f64, Z> {
    /// The same designer in the element scalar `E2` (each constant rounded
    /// once, `f64` to `f32`, say).
    pub fn cast<E2: Element>(self) -> ClosedFormDesigner<C, E2, Z> {
        let e = |v: f64| <E2 as Real>::from_f64(v);
        ClosedFormDesigner {
            output: OutputRow::new(self.output.row().map(e)),
            target: self.target.map(e),
            scale: e(self.scale),
            max_cond: e(self.max_cond),
            conditioning: self.conditioning,
            zeros: PhantomData,
        }
    }
}

impl<C, E: Element, Z: Zeros3> ClosedFormDesigner<C, E, Z> {
    /// The same designer with another conditioning policy.
    pub fn with_conditioning<C2: Conditioning<E>>(self, conditioning: C2) -> ClosedFormDesigner<C2, E, Z> {
        ClosedFormDesigner {
            output: self.output,
            target: self.target,
            scale: self.scale,
            max_cond: self.max_cond,
            conditioning,
            zeros: PhantomData,
        }
    }

    /// The same designer for design models whose `A11` and `A12` have the
    /// zeros `Z2` declares (see [`siso_transfer3_zeros`]): the same designs,
    /// fewer operations.
    pub fn with_zeros<Z2: Zeros3>(self) -> ClosedFormDesigner<C, E, Z2> {
        ClosedFormDesigner {
            output: self.output,
            target: self.target,
            scale: self.scale,
            max_cond: self.max_cond,
            conditioning: self.conditioning,
            zeros: PhantomData,
        }
    }

    /// The design plant `G = h^T (sI - A11)^{-1} A12` of the frozen model.
    ///
    /// # Errors
    /// [`DesignError::Degrees`] when the relative degree is not two
    /// (`h^T A12` is not zero to 1e-12 of `|h| |A12|`).
    #[inline(always)]
    pub fn plant(&self, model: &RegularModel<3, 1, E>) -> Result<ThirdOrderPlant<E>, DesignError> {
        let b = model.a12.column(0).into_owned();
        let ([n0, n1, n2], den) = siso_transfer3_zeros::<Z, E>(&model.a11, &b, &self.output);
        // Exactly zero for a structural zero (the common case, one test).
        if n2 != E::zero()
            && !(Real::abs(n2) <= <E as Real>::from_f64(1e-12) * self.output.row().norm() * b.norm())
        {
            return Err(DesignError::Degrees {
                reason: "the closed-form designer needs a design plant of relative degree 2 (h^T A12 = 0)",
            });
        }
        Ok(ThirdOrderPlant { num: [n0, n1], den })
    }

    /// The unknowns `[b2, a3, a2, a1, p]` for `plant`, in the one order of
    /// the design's unknowns: that of the general [`Problem`](vsc_core::design::Problem) (the lower
    /// coefficients of `Q / s`, then `P` ascending, then the free root), so
    /// that this solution and the Sylvester system's compare element by
    /// element; `None` when a divisor vanishes or the result is not finite.
    #[inline(always)]
    pub fn solve(&self, plant: &ThirdOrderPlant<E>) -> Option<[E; 5]> {
        let [t0, t1, t2, t3] = self.target;
        let ([n0, n1], [d0, d1, d2]) = (plant.num, plant.den);
        if !(Real::abs(n1) > E::zero()) {
            return None;
        }
        let im = E::one() / n1;
        let c4 = t3 - d2;
        // (slope in p, constant) of each unknown.
        let (a1p, a1c) = ((d2 - t3) * im, (d2 * c4 - t2 + d1) * im);
        let (a2p, a2c) = ((d1 - n0 * a1p - t2) * im, (d1 * c4 - n0 * a1c - t1 + d0) * im);
        let (a3p, a3c) = ((d0 - n0 * a2p - t1) * im, (d0 * c4 - n0 * a2c - t0) * im);
        let piv = n0 * a3p + t0;
        if !(Real::abs(piv) > <E as Real>::from_f64(1e-12) * t0) {
            return None;
        }
        let p = -n0 * a3c / piv;
        let out = [p + c4, a3p * p + a3c, a2p * p + a2c, a1p * p + a1c, p];
        out.iter().all(|v| Real::is_finite(*v)).then_some(out)
    }

    /// Whether the closed form is accurate for `plant`: `|n0| <= `
    /// [`MAX_ZERO_RATIO`]` |n1| scale`. Its back-substitution divides by
    /// `n1` three times in a row, each multiplying the rounding error of the
    /// step before by about `|n0| / (|n1| scale)`: far below one for the
    /// launch vehicle (the plant zero `n0 / n1` is a fraction of `wn`), but
    /// a plant whose high-frequency gain `n1` is small lost half its digits
    /// (`n0 / (n1 wn) = 1e4`: `a3` wrong in the fourth digit, where the
    /// normalised Sylvester system's condition number was 163).
    #[inline(always)]
    pub fn closed_form_is_accurate(&self, plant: &ThirdOrderPlant<E>) -> bool {
        Real::abs(plant.num[0])
            <= <E as Real>::from_f64(MAX_ZERO_RATIO) * Real::abs(plant.num[1]) * self.scale
    }

    /// The refusal of a plant the closed form is not accurate for, with its
    /// ratio.
    #[cold]
    fn inaccurate(&self, plant: &ThirdOrderPlant<E>) -> DesignError {
        let ratio = Real::abs(plant.num[0]).to_f64() / (Real::abs(plant.num[1]) * self.scale).to_f64();
        DesignError::Inaccurate {
            ratio,
            limit: MAX_ZERO_RATIO,
        }
    }
}

impl<C, Z: Zeros3> ClosedFormDesigner<C, f64, Z> {
    /// The exact condition number of the design on `model` at the times
    /// `t0 + k dt` up to `t1` (infinite where singular or the model does not
    /// fit), as a [`TabulatedCondition`] policy.
    ///
    /// # Errors
    /// [`DesignError::Degrees`] for a grid with fewer than two points or a
    /// step that is not finite and positive.
    pub fn tabulate(
        &self,
        model: &impl RegularForm<3, 1>,
        t0: f64,
        t1: f64,
        dt: f64,
    ) -> Result<TabulatedCondition, DesignError> {
        let bad = DesignError::BadGrid { t0, t1, dt };
        if !(dt.is_finite() && dt > 0.0 && t1 > t0 && t0.is_finite() && t1.is_finite()) {
            return Err(bad);
        }
        let n = num_traits::Float::ceil((t1 - t0) / dt) as usize;
        let conds = (0..=n)
            .map(|k| {
                let t = t0 + k as f64 * dt;
                let m = model.model(t);
                match self.plant(&m) {
                    Ok(plant) if !self.closed_form_is_accurate(&plant) => f64::INFINITY,
                    Ok(plant) => match self.solve(&plant) {
                        Some(sol) => ExactCondition.condition(&FrozenDesign {
                            t,
                            plant: &plant,
                            target: &self.target,
                            scale: self.scale,
                            solution: &sol,
                        }),
                        None => f64::INFINITY,
                    },
                    Err(_) => f64::INFINITY,
                }
            })
            .collect();
        let table = UniformSeries::new(t0, dt, conds).map_err(|_| bad)?;
        Ok(TabulatedCondition { table })
    }
}

impl<C: Conditioning<E>, E: Element, Z: Zeros3> CompensatorDesigner<3, 2, E> for ClosedFormDesigner<C, E, Z> {
    #[inline(always)]
    fn design(&self, t: f64, model: &RegularModel<3, 1, E>) -> Result<Design<2, E>, DesignError> {
        let plant = self.plant(model)?;
        if !self.closed_form_is_accurate(&plant) {
            // A refusal, not a call of the pivoted solve: a call inside the
            // flight's step (every vector register is caller-saved) cost the
            // DSM flight 38 instructions a step even when never taken.
            return Err(self.inaccurate(&plant));
        }
        let sol = self
            .solve(&plant)
            .ok_or(DesignError::Singular { cond: f64::INFINITY })?;
        let cond = self.conditioning.condition(&FrozenDesign {
            t,
            plant: &plant,
            target: &self.target,
            scale: self.scale,
            solution: &sol,
        });
        if !(cond <= self.max_cond) {
            return Err(DesignError::Singular { cond: cond.to_f64() });
        }
        let [b2, a3, a2, a1, p] = sol;
        let zero = E::zero();
        Ok(Design {
            w: Compensator::from_indices([a1, a2, a3, b2]),
            free: [p, zero, zero, zero],
            cond,
        })
    }
}
