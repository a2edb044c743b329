//! Real polynomials and SISO rational transfer functions.
//!
//! A [`Polynomial`] stores its coefficients in **ascending** powers of `s`:
//! `c[0] + c[1] s + ... + c[n] s^n`. Arithmetic trims trailing zeros, so the
//! degree is always the index of the last stored coefficient (the zero
//! polynomial has no coefficients and degree `None`).
//!
//! A [`TransferFunction`] is a ratio `N(s)/D(s)` of two polynomials, in the
//! vocabulary of python-control (`poles`, `zeros`, `dcgain`) and with a
//! realisation in controllable canonical form ([`TransferFunction::controllable_canonical`]).

use alloc::vec;
use alloc::vec::Vec;
use core::ops::{Add, Mul, Neg, Sub};
use nalgebra::{Complex, DMatrix, DVector};

use crate::CoreError;

/// A real polynomial in `s`, coefficients in ascending powers.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Polynomial {
    coeffs: Vec<f64>,
}

impl Polynomial {
    /// Builds a polynomial from ascending coefficients (`c[k]` multiplies `s^k`).
    /// Trailing (highest-power) zeros are dropped.
    pub fn new(ascending: impl Into<Vec<f64>>) -> Self {
        let mut p = Self {
            coeffs: ascending.into(),
        };
        p.trim();
        p
    }

    /// Builds a polynomial from descending coefficients, as written on paper
    /// (`[1.0, 2.1, 3.4]` is `s^2 + 2.1 s + 3.4`).
    pub fn from_descending(descending: &[f64]) -> Self {
        Self::new(descending.iter().rev().copied().collect::<Vec<_>>())
    }

    /// The zero polynomial.
    pub fn zero() -> Self {
        Self { coeffs: Vec::new() }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        Self::new(vec![c])
    }

    /// The monomial `s^k`.
    pub fn monomial(k: usize) -> Self {
        let mut c = vec![0.0; k + 1];
        c[k] = 1.0;
        Self { coeffs: c }
    }

    /// The monic polynomial with the given real roots, `prod (s - r_i)`.
    pub fn from_real_roots(roots: &[f64]) -> Self {
        roots
            .iter()
            .fold(Self::constant(1.0), |acc, &r| &acc * &Self::new(vec![-r, 1.0]))
    }

    /// The monic real polynomial with the given roots. Complex roots must come
    /// in conjugate pairs; the imaginary rounding left over by the product is
    /// dropped (and so is the imaginary part of a set that is not paired:
    /// [`real_polynomial`](crate::design::real_polynomial) checks the pairs
    /// and refuses such a set, which is what a front end taking a user's
    /// poles calls).
    pub fn from_roots(roots: &[Complex<f64>]) -> Self {
        let mut acc: Vec<Complex<f64>> = vec![Complex::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![Complex::new(0.0, 0.0); acc.len() + 1];
            for (k, &a) in acc.iter().enumerate() {
                next[k + 1] += a;
                next[k] -= a * r;
            }
            acc = next;
        }
        Self::new(acc.into_iter().map(|c| c.re).collect::<Vec<_>>())
    }

    fn trim(&mut self) {
        while let Some(&last) = self.coeffs.last() {
            if last == 0.0 {
                self.coeffs.pop();
            } else {
                break;
            }
        }
    }

    /// Ascending coefficients (empty for the zero polynomial).
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// Coefficient of `s^k` (zero beyond the degree).
    pub fn coeff(&self, k: usize) -> f64 {
        self.coeffs.get(k).copied().unwrap_or(0.0)
    }

    /// Degree, `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.coeffs.len().checked_sub(1)
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// Leading (highest-power) coefficient, zero for the zero polynomial.
    pub fn leading(&self) -> f64 {
        self.coeffs.last().copied().unwrap_or(0.0)
    }

    /// The polynomial divided by its leading coefficient.
    ///
    /// # Errors
    /// [`CoreError::ZeroPolynomial`] for the zero polynomial.
    pub fn monic(&self) -> Result<Self, CoreError> {
        let l = self.leading();
        if l == 0.0 {
            return Err(CoreError::ZeroPolynomial);
        }
        Ok(self.scale(1.0 / l))
    }

    /// Every coefficient multiplied by `k`.
    pub fn scale(&self, k: f64) -> Self {
        Self::new(self.coeffs.iter().map(|c| c * k).collect::<Vec<_>>())
    }

    /// `p(k s)`: the frequency scaling used to normalise designs (coefficient
    /// `c_j` becomes `c_j k^j`).
    pub fn scale_variable(&self, k: f64) -> Self {
        let mut f = 1.0;
        let mut out = Vec::with_capacity(self.coeffs.len());
        for &c in &self.coeffs {
            out.push(c * f);
            f *= k;
        }
        Self::new(out)
    }

    /// Value at a real `s` (Horner).
    pub fn eval(&self, s: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, &c| acc * s + c)
    }

    /// Value at a complex `s` (Horner).
    pub fn eval_complex(&self, s: Complex<f64>) -> Complex<f64> {
        self.coeffs
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
    }

    /// First derivative with respect to `s`.
    pub fn derivative(&self) -> Self {
        Self::new(
            self.coeffs
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, &c)| c * k as f64)
                .collect::<Vec<_>>(),
        )
    }

    /// Polynomial long division: `(quotient, remainder)` with
    /// `self = quotient * divisor + remainder`, `deg remainder < deg divisor`.
    ///
    /// # Errors
    /// [`CoreError::ZeroPolynomial`] when dividing by zero.
    pub fn div_rem(&self, divisor: &Self) -> Result<(Self, Self), CoreError> {
        let dd = divisor.degree().ok_or(CoreError::ZeroPolynomial)?;
        let lead = divisor.leading();
        let mut rem = self.coeffs.clone();
        let Some(nd) = self.degree() else {
            return Ok((Self::zero(), Self::zero()));
        };
        if nd < dd {
            return Ok((Self::zero(), self.clone()));
        }
        let mut quot = vec![0.0; nd - dd + 1];
        for k in (0..=nd - dd).rev() {
            let q = rem[k + dd] / lead;
            quot[k] = q;
            for (j, &d) in divisor.coeffs.iter().enumerate() {
                rem[k + j] -= q * d;
            }
            rem[k + dd] = 0.0;
        }
        rem.truncate(dd);
        Ok((Self::new(quot), Self::new(rem)))
    }

    /// The companion matrix of the monic version of this polynomial (top row
    /// holds the negated normalised coefficients).
    ///
    /// # Errors
    /// [`CoreError::ZeroPolynomial`] for the zero polynomial.
    pub fn companion(&self) -> Result<DMatrix<f64>, CoreError> {
        let n = self.degree().ok_or(CoreError::ZeroPolynomial)?;
        let lead = self.leading();
        let mut m = DMatrix::zeros(n, n);
        for j in 0..n {
            m[(0, j)] = -self.coeffs[n - 1 - j] / lead;
        }
        for i in 1..n {
            m[(i, i - 1)] = 1.0;
        }
        Ok(m)
    }

    /// Roots, as the eigenvalues of the companion matrix (nalgebra's real
    /// Schur form). Degree-0 polynomials have no roots.
    ///
    /// # Errors
    /// [`CoreError::ZeroPolynomial`] for the zero polynomial, and
    /// [`CoreError::NoConvergence`] if the eigenvalue iteration fails.
    pub fn roots(&self) -> Result<Vec<Complex<f64>>, CoreError> {
        let n = self.degree().ok_or(CoreError::ZeroPolynomial)?;
        if n == 0 {
            return Ok(Vec::new());
        }
        if n == 1 {
            return Ok(vec![Complex::new(-self.coeffs[0] / self.coeffs[1], 0.0)]);
        }
        let c = self.companion()?;
        let schur =
            nalgebra::linalg::Schur::try_new(c, f64::EPSILON, 10_000).ok_or(CoreError::NoConvergence)?;
        let ev: DVector<Complex<f64>> = schur.complex_eigenvalues();
        let mut v: Vec<_> = ev.iter().copied().collect();
        sort_roots(&mut v);
        Ok(v)
    }
}

/// Sorts roots by real part, then imaginary part, for reproducible output.
pub fn sort_roots(v: &mut [Complex<f64>]) {
    v.sort_by(|a, b| {
        a.re.partial_cmp(&b.re)
            .unwrap_or(core::cmp::Ordering::Equal)
            .then(a.im.partial_cmp(&b.im).unwrap_or(core::cmp::Ordering::Equal))
    });
}

impl Add for &Polynomial {
    type Output = Polynomial;
    fn add(self, rhs: &Polynomial) -> Polynomial {
        let n = self.coeffs.len().max(rhs.coeffs.len());
        Polynomial::new((0..n).map(|k| self.coeff(k) + rhs.coeff(k)).collect::<Vec<_>>())
    }
}

impl Sub for &Polynomial {
    type Output = Polynomial;
    fn sub(self, rhs: &Polynomial) -> Polynomial {
        let n = self.coeffs.len().max(rhs.coeffs.len());
        Polynomial::new((0..n).map(|k| self.coeff(k) - rhs.coeff(k)).collect::<Vec<_>>())
    }
}

impl Mul for &Polynomial {
    type Output = Polynomial;
    fn mul(self, rhs: &Polynomial) -> Polynomial {
        if self.is_zero() || rhs.is_zero() {
            return Polynomial::zero();
        }
        let mut c = vec![0.0; self.coeffs.len() + rhs.coeffs.len() - 1];
        for (i, &a) in self.coeffs.iter().enumerate() {
            for (j, &b) in rhs.coeffs.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Polynomial::new(c)
    }
}

impl Neg for &Polynomial {
    type Output = Polynomial;
    fn neg(self) -> Polynomial {
        self.scale(-1.0)
    }
}

macro_rules! forward_owned {
    ($tr:ident, $m:ident) => {
        impl $tr for Polynomial {
            type Output = Polynomial;
            fn $m(self, rhs: Polynomial) -> Polynomial {
                (&self).$m(&rhs)
            }
        }
    };
}
forward_owned!(Add, add);
forward_owned!(Sub, sub);
forward_owned!(Mul, mul);

/// A SISO rational transfer function `N(s)/D(s)`.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    /// Numerator `N(s)`.
    pub num: Polynomial,
    /// Denominator `D(s)`, never the zero polynomial.
    pub den: Polynomial,
}

/// A state-space realisation `x' = A x + B u`, `y = C x + D u` of a SISO
/// transfer function.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix `A` (n x n).
    pub a: DMatrix<f64>,
    /// Input matrix `B` (n x 1).
    pub b: DVector<f64>,
    /// Output matrix `C` (1 x n), stored as a vector.
    pub c: DVector<f64>,
    /// Feed-through `D`.
    pub d: f64,
}

impl TransferFunction {
    /// Builds `num/den`.
    ///
    /// # Errors
    /// [`CoreError::ZeroPolynomial`] when `den` is zero.
    pub fn new(num: Polynomial, den: Polynomial) -> Result<Self, CoreError> {
        if den.is_zero() {
            return Err(CoreError::ZeroPolynomial);
        }
        Ok(Self { num, den })
    }

    /// Whether `deg N <= deg D` (a realisable, proper transfer function).
    pub fn is_proper(&self) -> bool {
        self.num.degree().unwrap_or(0) <= self.den.degree().unwrap_or(0)
    }

    /// Value at a complex frequency `s`.
    pub fn eval_complex(&self, s: Complex<f64>) -> Complex<f64> {
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// Steady-state gain `N(0)/D(0)` (infinite for a pole at the origin).
    pub fn dcgain(&self) -> f64 {
        self.num.coeff(0) / self.den.coeff(0)
    }

    /// Poles (roots of the denominator).
    ///
    /// # Errors
    /// As [`Polynomial::roots`].
    pub fn poles(&self) -> Result<Vec<Complex<f64>>, CoreError> {
        self.den.roots()
    }

    /// Zeros (roots of the numerator).
    ///
    /// # Errors
    /// As [`Polynomial::roots`].
    pub fn zeros(&self) -> Result<Vec<Complex<f64>>, CoreError> {
        if self.num.is_zero() {
            return Ok(Vec::new());
        }
        self.num.roots()
    }

    /// Series connection `self * other`.
    pub fn series(&self, other: &Self) -> Self {
        Self {
            num: &self.num * &other.num,
            den: &self.den * &other.den,
        }
    }

    /// Realisation in controllable canonical form: with the monic
    /// `D(s) = s^n + q_{n-1} s^{n-1} + ... + q_0` and `N(s) = d D(s) + r(s)`,
    /// `z_k' = z_{k+1}` for `k < n-1`, `z_{n-1}' = -sum q_k z_k + u`, and
    /// `y = sum r_k z_k + d u`.
    ///
    /// # Errors
    /// [`CoreError::Improper`] when `deg N > deg D`.
    pub fn controllable_canonical(&self) -> Result<StateSpace, CoreError> {
        if !self.is_proper() {
            return Err(CoreError::Improper);
        }
        let lead = self.den.leading();
        let den = self.den.scale(1.0 / lead);
        let num = self.num.scale(1.0 / lead);
        let n = den.degree().unwrap_or(0);
        let d = num.coeff(n);
        let r = &num - &den.scale(d);
        let mut a = DMatrix::zeros(n, n);
        for k in 0..n.saturating_sub(1) {
            a[(k, k + 1)] = 1.0;
        }
        for k in 0..n {
            a[(n - 1, k)] = -den.coeff(k);
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = DVector::from_iterator(n, (0..n).map(|k| r.coeff(k)));
        Ok(StateSpace { a, b, c, d })
    }
}

impl StateSpace {
    /// Transfer function value `C (sI - A)^{-1} B + D` at a complex `s`,
    /// by a dense complex solve; `None` if `s` is an eigenvalue of `A`.
    pub fn eval_complex(&self, s: Complex<f64>) -> Option<Complex<f64>> {
        let n = self.a.nrows();
        if n == 0 {
            return Some(Complex::new(self.d, 0.0));
        }
        let m = DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { Complex::new(0.0, 0.0) };
            diag - Complex::new(self.a[(i, j)], 0.0)
        });
        let b = self.b.map(|x| Complex::new(x, 0.0));
        let x = m.lu().solve(&b)?;
        let y = x
            .iter()
            .zip(self.c.iter())
            .fold(Complex::new(0.0, 0.0), |acc, (xi, ci)| acc + xi * *ci);
        Some(y + self.d)
    }
}
