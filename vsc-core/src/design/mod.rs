//! Characteristic-polynomial prototypes and polynomial (Diophantine) pole
//! placement.
//!
//! # Prototypes
//! [`Prototype::Itae`] gives the ITAE-optimal characteristic polynomials for a
//! step input of Graham and Lathrop (1953), in the rounded form tabulated by
//! Dorf and Bishop, *Modern Control Systems*, Table 5.6; for `wn = 1`:
//!
//! | n | coefficients, descending |
//! |---|---|
//! | 1 | 1, 1 |
//! | 2 | 1, 1.4, 1 |
//! | 3 | 1, 1.75, 2.15, 1 |
//! | 4 | 1, 2.1, 3.4, 2.7, 1 |
//! | 5 | 1, 2.8, 5.0, 5.5, 3.4, 1 |
//! | 6 | 1, 3.25, 6.60, 8.60, 7.45, 3.95, 1 |
//! | 7 | 1, 4.475, 10.42, 15.08, 15.54, 10.64, 4.58, 1 |
//! | 8 | 1, 5.20, 12.80, 21.60, 25.75, 22.20, 13.30, 5.15, 1 |
//!
//! and for any `wn` the coefficient of `s^(n-k)` is multiplied by `wn^k`.
//! [`Prototype::Butterworth`] places the roots evenly on the left half of the
//! circle of radius `wn`; [`Prototype::Binomial`] is `(s + wn)^n`.
//!
//! # Pole placement
//! For a plant `G = N/D` and a compensator `W = P/Q` with `Q = F Q'`, where `F`
//! is a fixed monic factor (for example `s`, integral action) and `Q'` is
//! monic of a chosen degree, the closed-loop characteristic polynomial is
//!
//! ```text
//!     C(s) = D(s) F(s) Q'(s) + sign N(s) P(s)
//! ```
//!
//! with `sign = +1` for negative feedback `u = -W y` and `sign = -1` for
//! positive feedback `u = +W y` (the dynamic sliding manifold of the ALV
//! study, `delta = -W(s)(theta_c - theta)`, is the latter). The design asks
//! `C(s) = T(s) R(s)` for a given monic target `T` and a monic factor `R` of
//! chosen degree whose roots are left free. The equation is linear in the
//! coefficients of `Q'`, `P` and `R` (a Sylvester system); [`PolePlacement`]
//! solves it exactly when square (with the 1-norm condition number),
//! in least squares when over-determined (with the residual), and returns a
//! [`DesignError`] when it is singular.
//!
//! Conditioning is measured on the frequency-normalised system (`s`
//! replaced by `scale * s`), since the raw matrix mixes units and its
//! condition number grows as a power of the bandwidth for that reason alone.

use alloc::vec;
use alloc::vec::Vec;
use nalgebra::{Complex, DMatrix, DVector};
use num_traits::Float;

use crate::poly::Polynomial;

mod prototype;
mod square;
pub use prototype::Prototype;
pub use square::{Sizes, SquareProblem, SquareSizes};

/// Largest polynomial length (degree + 1) that the allocation-free assembly
/// supports.
pub const MAX_LEN: usize = 24;

/// Errors of the design layer.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// The prototype order is outside its table.
    #[error("prototype order {order} is out of range (ITAE has orders 1 to 8, others need >= 1)")]
    PrototypeOrder {
        /// The order asked for.
        order: usize,
    },
    /// The natural frequency is not finite and positive.
    #[error("natural frequency wn = {wn:?} must be finite and > 0")]
    BadFrequency {
        /// The frequency given.
        wn: f64,
    },
    /// The degrees do not fit: the target (times the free factor) does not
    /// have the degree of the closed loop, or a polynomial is too long.
    #[error("degrees do not match: {reason}")]
    Degrees {
        /// What is wrong.
        reason: &'static str,
    },
    /// The target `T` of a designer of fixed sizes has another order than
    /// its sizes ask for (`deg T = N1 + NQ - R`, see [`SquareSizes`]).
    #[error("the target polynomial T has order {order}; this designer's sizes need order {needed}")]
    TargetOrder {
        /// The order given.
        order: usize,
        /// The order the designer's sizes need.
        needed: usize,
    },
    /// A set of poles that is not closed under conjugation: the polynomial
    /// with these roots is not real ([`real_polynomial`]).
    #[error("the pole {re:?} {sign} {im_abs:?}i has no conjugate among the poles: the polynomial with these roots is not real (give complex poles in conjugate pairs)", sign = if *im < 0.0 { "-" } else { "+" }, im_abs = im.abs())]
    Unpaired {
        /// Its real part, rad/s.
        re: f64,
        /// Its imaginary part, rad/s.
        im: f64,
    },
    /// A search for a good design was given no instant to design at.
    #[error("no instant to design at")]
    NoInstant,
    /// An output row in a new representation is not the row the design
    /// was made for.
    #[error("the output row given is not the row the design was made for")]
    OutputRow,
    /// A fixed design was asked for a new design: it has no designer.
    #[error("a fixed design has no designer")]
    NoDesigner,
    /// A time grid is not `t0 < t1` with a finite step `dt > 0`.
    #[error(
        "a time grid needs t0 < t1 and a finite step dt > 0 (got t0 = {t0:?}, t1 = {t1:?}, dt = {dt:?})"
    )]
    BadGrid {
        /// Its start, s.
        t0: f64,
        /// Its end, s.
        t1: f64,
        /// Its step, s.
        dt: f64,
    },
    /// Fewer equations than unknowns.
    #[error("under-determined design: {equations} equations for {unknowns} unknowns")]
    Underdetermined {
        /// Number of equations.
        equations: usize,
        /// Number of unknowns.
        unknowns: usize,
    },
    /// A closed-form designer's back-substitution would lose digits on
    /// this plant: its high-frequency gain is small against its zero
    /// (`|n0| / (|n1| wn)` past the designer's limit). The general
    /// pole-placement designer designs it.
    #[error("the closed form would lose digits on this plant: |n0| / (|n1| wn) = {ratio:e}, above {limit:e} (a small high-frequency gain n1); design it with the pole-placement designer")]
    Inaccurate {
        /// `|n0| / (|n1| wn)` of the plant.
        ratio: f64,
        /// The designer's limit.
        limit: f64,
    },
    /// The Sylvester system is singular to working precision (for example,
    /// `N` and `D F` share a root).
    #[error("singular Sylvester system (condition number {cond:e})")]
    Singular {
        /// The condition number found (may be infinite).
        cond: f64,
    },
}

/// Sign convention of the loop closed by the compensator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// `u = -W(s) y`: closed loop `D Q + N P`.
    Negative,
    /// `u = +W(s) y`: closed loop `D Q - N P`.
    Positive,
}

impl Feedback {
    fn sign(self) -> f64 {
        match self {
            Feedback::Negative => 1.0,
            Feedback::Positive => -1.0,
        }
    }
}

/// The polynomial data of a pole-placement problem, as ascending coefficient
/// slices, so that the allocation-free and the general solver assemble the
/// same Sylvester system.
#[derive(Clone, Copy, Debug)]
pub struct Problem<'a> {
    /// Plant numerator `N` (ascending).
    pub num: &'a [f64],
    /// Plant denominator `D` (ascending, monic).
    pub den: &'a [f64],
    /// Fixed monic factor `F` of the compensator denominator (ascending;
    /// `[1.0]` for none, `[0.0, 1.0]` for `s`).
    pub fixed: &'a [f64],
    /// Degree of the free monic part `Q'` of the compensator denominator.
    pub free_den_degree: usize,
    /// Degree of the compensator numerator `P`.
    pub num_degree: usize,
    /// Monic target `T` (ascending).
    pub target: &'a [f64],
    /// Degree of the monic factor `R` of the closed loop whose roots are left
    /// free.
    pub free_roots: usize,
    /// Loop sign.
    pub feedback: Feedback,
    /// Frequency scale used to normalise the system (1 for none).
    pub scale: f64,
}

/// Sizes of an assembled system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Number of equations (rows).
    pub rows: usize,
    /// Number of unknowns (columns): `Q'` (without its leading 1), `P`, `R`
    /// (without its leading 1), in this order.
    pub cols: usize,
}

fn deg(p: &[f64]) -> usize {
    p.len().saturating_sub(1)
}

/// Coefficient `k` of `p(scale s) / scale^deg p`.
fn scaled(p: &[f64], k: usize, scale: f64) -> f64 {
    match p.get(k) {
        Some(&c) => c * Float::powi(scale, k as i32 - deg(p) as i32),
        None => 0.0,
    }
}

impl<'a> Problem<'a> {
    /// Checks the degrees and gives the shape of the Sylvester system.
    ///
    /// # Errors
    /// [`DesignError::Degrees`] when they do not fit.
    pub fn shape(&self) -> Result<Shape, DesignError> {
        let lens = [
            self.num.len(),
            self.den.len(),
            self.fixed.len(),
            self.target.len(),
        ];
        if lens.iter().any(|&l| l == 0 || l > MAX_LEN / 2) {
            return Err(DesignError::Degrees {
                reason: "every polynomial needs 1 to 12 coefficients",
            });
        }
        let deg_q = deg(self.fixed) + self.free_den_degree;
        let ncl = deg(self.den) + deg_q;
        if deg(self.target) + self.free_roots != ncl {
            return Err(DesignError::Degrees {
                reason: "deg T + free roots must equal deg D + deg Q",
            });
        }
        if self.num_degree > deg_q {
            return Err(DesignError::Degrees {
                reason: "compensator must be proper (deg P <= deg Q)",
            });
        }
        if deg(self.num) > deg(self.den) {
            return Err(DesignError::Degrees {
                reason: "plant must be proper (deg N <= deg D)",
            });
        }
        if ncl + 1 > MAX_LEN {
            return Err(DesignError::Degrees {
                reason: "closed loop too long",
            });
        }
        // The leading coefficient of C is 1 by construction unless N P reaches
        // that degree; its row is then an equation too.
        let rows = if deg(self.num) + self.num_degree >= ncl {
            ncl + 1
        } else {
            ncl
        };
        let cols = self.free_den_degree + self.num_degree + 1 + self.free_roots;
        Ok(Shape { rows, cols })
    }

    /// Writes the (normalised) Sylvester system through `set_a(row, col, v)`
    /// and `set_b(row, v)`; entries not written are zero. Allocates nothing.
    ///
    /// # Errors
    /// As [`Problem::shape`].
    pub fn assemble(
        &self,
        mut set_a: impl FnMut(usize, usize, f64),
        mut set_b: impl FnMut(usize, f64),
    ) -> Result<Shape, DesignError> {
        let shape = self.shape()?;
        self.fill(shape, &mut set_a, &mut set_b);
        Ok(shape)
    }

    /// The assembly of [`Problem::assemble`] for a `shape` already known to
    /// be this problem's (checked by [`Problem::shape`], or fixed by the
    /// types of a [`SquareProblem`]).
    pub(crate) fn fill(
        &self,
        shape: Shape,
        set_a: &mut impl FnMut(usize, usize, f64),
        set_b: &mut impl FnMut(usize, f64),
    ) {
        let s = self.scale;
        // D F, normalised (monic stays monic).
        let mut df = [0.0; MAX_LEN];
        let ldf = self.den.len() + self.fixed.len() - 1;
        for i in 0..self.den.len() {
            for j in 0..self.fixed.len() {
                df[i + j] += scaled(self.den, i, s) * scaled(self.fixed, j, s);
            }
        }
        // N normalised with the power of D, so that N P / D Q keeps its units.
        let dd = deg(self.den) as i32;
        let nn = |k: usize| -> f64 {
            self.num
                .get(k)
                .map_or(0.0, |&c| c * Float::powi(s, k as i32 - dd))
        };
        let sign = self.feedback.sign();
        let nq = self.free_den_degree;
        let np = self.num_degree + 1;
        for row in 0..shape.rows {
            for k in 0..nq {
                if row >= k && row - k < ldf {
                    set_a(row, k, df[row - k]);
                }
            }
            for k in 0..np {
                if row >= k {
                    let v = nn(row - k);
                    if v != 0.0 {
                        set_a(row, nq + k, sign * v);
                    }
                }
            }
            for k in 0..self.free_roots {
                if row >= k {
                    let v = scaled(self.target, row - k, s);
                    if v != 0.0 {
                        set_a(row, nq + np + k, -v);
                    }
                }
            }
            let t = if row >= self.free_roots {
                scaled(self.target, row - self.free_roots, s)
            } else {
                0.0
            };
            let d = if row >= nq && row - nq < ldf {
                df[row - nq]
            } else {
                0.0
            };
            set_b(row, t - d);
        }
    }

    /// Undoes the normalisation of one unknown (index as in [`Shape::cols`]).
    pub fn unscale(&self, col: usize, v: f64) -> f64 {
        let s = self.scale;
        let nq = self.free_den_degree;
        let np = self.num_degree + 1;
        let deg_q = (deg(self.fixed) + nq) as i32;
        if col < nq {
            v * Float::powi(s, nq as i32 - col as i32)
        } else if col < nq + np {
            v * Float::powi(s, deg_q - (col - nq) as i32)
        } else {
            let k = col - nq - np;
            v * Float::powi(s, self.free_roots as i32 - k as i32)
        }
    }
}

/// A general pole-placement problem with owned polynomials.
#[derive(Clone, Debug)]
pub struct PolePlacement {
    /// Plant numerator `N`.
    pub num: Polynomial,
    /// Plant denominator `D` (made monic on solve, with `N` scaled alike).
    pub den: Polynomial,
    /// Fixed monic factor `F` of the compensator denominator.
    pub fixed: Polynomial,
    /// Degree of the free monic part `Q'`.
    pub free_den_degree: usize,
    /// Degree of `P`.
    pub num_degree: usize,
    /// Monic target `T`.
    pub target: Polynomial,
    /// Degree of the free factor `R`.
    pub free_roots: usize,
    /// Loop sign.
    pub feedback: Feedback,
    /// Normalising frequency (1 for none).
    pub scale: f64,
}

/// The solution of a [`PolePlacement`].
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Compensator denominator `Q = F Q'` (monic).
    pub den: Polynomial,
    /// Compensator numerator `P`.
    pub num: Polynomial,
    /// The free monic factor `R` (constant 1 when none).
    pub free: Polynomial,
    /// The achieved closed-loop polynomial `D Q + sign N P`.
    pub closed_loop: Polynomial,
    /// 1-norm condition number of the normalised system (2-norm, from the
    /// singular values, for least squares).
    pub cond: f64,
    /// Euclidean norm of the residual of the normalised system (zero for a
    /// square one up to rounding).
    pub residual: f64,
}

impl PolePlacement {
    /// Solves the Diophantine equation.
    ///
    /// # Errors
    /// [`DesignError`] for bad degrees, under-determined or singular systems.
    pub fn solve(&self) -> Result<Placement, DesignError> {
        let lead = self.den.leading();
        if lead == 0.0 {
            return Err(DesignError::Degrees {
                reason: "plant denominator is zero",
            });
        }
        let den = self.den.scale(1.0 / lead);
        let num = self.num.scale(1.0 / lead);
        let fixed = self.fixed.monic().map_err(|_| DesignError::Degrees {
            reason: "fixed factor is zero",
        })?;
        let target = self.target.monic().map_err(|_| DesignError::Degrees {
            reason: "target is zero",
        })?;
        let numc = if num.is_zero() {
            vec![0.0]
        } else {
            num.coeffs().to_vec()
        };
        let prob = Problem {
            num: &numc,
            den: den.coeffs(),
            fixed: fixed.coeffs(),
            free_den_degree: self.free_den_degree,
            num_degree: self.num_degree,
            target: target.coeffs(),
            free_roots: self.free_roots,
            feedback: self.feedback,
            scale: self.scale,
        };
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(DesignError::BadFrequency { wn: self.scale });
        }
        let shape = prob.shape()?;
        let mut a = DMatrix::zeros(shape.rows, shape.cols);
        let mut b = DVector::zeros(shape.rows);
        prob.assemble(|i, j, v| a[(i, j)] = v, |i, v| b[i] = v)?;
        if shape.rows < shape.cols {
            return Err(DesignError::Underdetermined {
                equations: shape.rows,
                unknowns: shape.cols,
            });
        }
        let svd = a.clone().svd(true, true);
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        if !(smin > smax * 1e-13) {
            return Err(DesignError::Singular { cond: smax / smin });
        }
        let (x, cond) = if shape.rows == shape.cols {
            let inv = a
                .clone()
                .try_inverse()
                .ok_or(DesignError::Singular { cond: f64::INFINITY })?;
            let n1 = |m: &DMatrix<f64>| {
                (0..m.ncols())
                    .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
                    .fold(0.0, f64::max)
            };
            let x = a
                .clone()
                .lu()
                .solve(&b)
                .ok_or(DesignError::Singular { cond: f64::INFINITY })?;
            (x, n1(&a) * n1(&inv))
        } else {
            let x = svd
                .solve(&b, 0.0)
                .map_err(|_| DesignError::Singular { cond: smax / smin })?;
            (x, smax / smin)
        };
        let residual = (&a * &x - &b).norm();
        let x: Vec<f64> = x.iter().enumerate().map(|(j, &v)| prob.unscale(j, v)).collect();
        let nq = self.free_den_degree;
        let np = self.num_degree + 1;
        let mut qf = x[..nq].to_vec();
        qf.push(1.0);
        let mut r = x[nq + np..].to_vec();
        r.push(1.0);
        let q = &fixed * &Polynomial::new(qf);
        let p = Polynomial::new(x[nq..nq + np].to_vec());
        let closed = &(&den * &q) + &(&num * &p).scale(self.feedback.sign());
        Ok(Placement {
            den: q,
            num: p,
            free: Polynomial::new(r),
            closed_loop: closed,
            cond,
            residual,
        })
    }
}

/// The real monic polynomial with the roots `roots`, which must be closed
/// under conjugation (each complex root with its conjugate, to `1e-9`
/// relative to the largest root): [`Polynomial::from_roots`] keeps the real
/// parts of the coefficients, so a set that is not would be flown as another
/// polynomial than the one asked for.
///
/// # Errors
/// [`DesignError::Unpaired`] naming a root without its conjugate.
pub fn real_polynomial(roots: &[Complex<f64>]) -> Result<Polynomial, DesignError> {
    // Moduli by num-traits (libm without std).
    let modulus = |z: Complex<f64>| Float::hypot(z.re, z.im);
    let scale = roots.iter().fold(1.0f64, |m, &z| m.max(modulus(z)));
    let tol = 1e-9 * scale;
    let mut used = alloc::vec![false; roots.len()];
    for (i, z) in roots.iter().enumerate() {
        if used[i] || z.im.abs() <= tol {
            used[i] = true;
            continue;
        }
        let partner = (0..roots.len()).find(|&j| j != i && !used[j] && modulus(roots[j] - z.conj()) <= tol);
        match partner {
            Some(j) => {
                used[i] = true;
                used[j] = true;
            }
            None => return Err(DesignError::Unpaired { re: z.re, im: z.im }),
        }
    }
    Ok(Polynomial::from_roots(roots))
}
