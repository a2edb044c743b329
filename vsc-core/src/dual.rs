//! Forward-mode dual numbers: a value and its partial derivatives with
//! respect to `K` seeds, as a [`Real`] scalar of one lane.
//!
//! ```text
//!     x = x.re + sum_k x.eps[k] e_k,     e_j e_k = 0
//!     f(x) = f(x.re) + f'(x.re) sum_k x.eps[k] e_k
//! ```
//!
//! Every block of the framework is generic over its [`Real`] scalar, so a
//! loop instantiated in `Dual<K>` carries the exact derivatives of its
//! states, commands and rates through the same code that flies it in `f64`.
//! [`crate::frozen::linearize_exact`] seeds the stacked state and the
//! command and reads the frozen matrices `A`, `B`, `K` off the partials of
//! one derivative and one control evaluation.
//!
//! Comparisons look at the value alone (`x.lt(y)` is `x.re < y.re`), and
//! [`Real::select`] picks a whole dual: a saturation, a rate limit or a
//! relay gives the derivative of the branch it is on. A kink exactly at the
//! base state is therefore not detected here (the central differences of
//! [`crate::frozen::linearize`] report it); keep the base state inside
//! every linear regime. The element scalar (`Real::Elem`) is `f64`: what a
//! controller computes from time alone (its design model, its on-line
//! design) carries no derivative, as it depends on no state.

use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::scalar::Real;

/// A value `re` and its partial derivatives `eps[k]` with respect to `K`
/// seeds (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const K: usize> {
    /// The value.
    pub re: f64,
    /// The partial derivatives of the value with respect to the seeds.
    pub eps: [f64; K],
}

impl<const K: usize> Dual<K> {
    /// The constant `re` (every partial zero).
    #[inline(always)]
    pub const fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; K] }
    }

    /// The seed `k` at the value `re`: the variable whose partial with
    /// respect to itself is one.
    ///
    /// # Panics
    /// If `k >= K`.
    #[inline(always)]
    pub fn seed(re: f64, k: usize) -> Self {
        let mut eps = [0.0; K];
        eps[k] = 1.0;
        Self { re, eps }
    }

    /// `f(re)` with the derivative `df` at `re`: the chain rule.
    #[inline(always)]
    fn chain(self, f: f64, df: f64) -> Self {
        Self {
            re: f,
            eps: self.eps.map(|e| df * e),
        }
    }
}

impl<const K: usize> Add for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            re: self.re + o.re,
            eps: core::array::from_fn(|k| self.eps[k] + o.eps[k]),
        }
    }
}

impl<const K: usize> Sub for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            re: self.re - o.re,
            eps: core::array::from_fn(|k| self.eps[k] - o.eps[k]),
        }
    }
}

impl<const K: usize> Mul for Dual<K> {
    type Output = Self;
    // The product rule: a sum in a product, on purpose.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self {
            re: self.re * o.re,
            eps: core::array::from_fn(|k| self.re * o.eps[k] + self.eps[k] * o.re),
        }
    }
}

impl<const K: usize> Div for Dual<K> {
    type Output = Self;
    // The quotient rule: (a' - (a / b) b') / b.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let re = self.re / o.re;
        Self {
            re,
            eps: core::array::from_fn(|k| (self.eps[k] - re * o.eps[k]) / o.re),
        }
    }
}

impl<const K: usize> Neg for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            re: -self.re,
            eps: self.eps.map(|e| -e),
        }
    }
}

macro_rules! assign {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const K: usize> $tr for Dual<K> {
            #[inline(always)]
            fn $f(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

assign!(AddAssign, add_assign, +);
assign!(SubAssign, sub_assign, -);
assign!(MulAssign, mul_assign, *);
assign!(DivAssign, div_assign, /);

impl<const K: usize> num_traits::Zero for Dual<K> {
    #[inline(always)]
    fn zero() -> Self {
        Self::constant(0.0)
    }
    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.re == 0.0 && self.eps.iter().all(|&e| e == 0.0)
    }
}

impl<const K: usize> num_traits::One for Dual<K> {
    #[inline(always)]
    fn one() -> Self {
        Self::constant(1.0)
    }
}

/// One lane; the comparisons and the mask are the value's.
impl<const K: usize> Real for Dual<K> {
    const LANES: usize = 1;
    const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;
    type Mask = bool;
    type Elem = f64;

    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        Self::constant(v)
    }
    #[inline(always)]
    fn splat(e: f64) -> Self {
        Self::constant(e)
    }
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        Self::constant(f(0))
    }
    /// The value (a dual has one lane; its partials are not lanes).
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self.re
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self.re < o.re
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self.re <= o.re
    }
    /// The value and every partial finite.
    #[inline(always)]
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.eps.iter().all(|e| e.is_finite())
    }
    /// `|x|`, with the partials of `x` where `x.re >= 0` (also at `+0` and
    /// `-0`: one side of the kink) and of `-x` below.
    #[inline(always)]
    fn abs(self) -> Self {
        if self.re < 0.0 {
            -self
        } else {
            self
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let s = Real::sqrt(self.re);
        self.chain(s, 0.5 / s)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        self.chain(Real::sin(self.re), Real::cos(self.re))
    }
    #[inline(always)]
    fn cos(self) -> Self {
        self.chain(Real::cos(self.re), -Real::sin(self.re))
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        let t = Real::tanh(self.re);
        self.chain(t, 1.0 - t * t)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        let e = Real::exp(self.re);
        self.chain(e, e)
    }
    /// `x^p`: `p x^(p-1) dx + ln(x) x^p dp`; the second term only where `p`
    /// has partials (a constant exponent of a negative base stays finite).
    #[inline(always)]
    fn powf(self, p: Self) -> Self {
        let v = Real::powf(self.re, p.re);
        let dx = if p.re == 0.0 {
            0.0
        } else {
            p.re * Real::powf(self.re, p.re - 1.0)
        };
        let mut out = self.chain(v, dx);
        if p.eps.iter().any(|&e| e != 0.0) {
            let dp = num_traits::Float::ln(self.re) * v;
            for (o, e) in out.eps.iter_mut().zip(p.eps) {
                *o += dp * e;
            }
        }
        out
    }
}
