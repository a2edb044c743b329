//! The scalar of a state: `f64` (the default, what users write against),
//! `f32` (a flight computer's), or [`Lanes`] of `f64` (several runs of a
//! campaign flown in the lanes of one register).
//!
//! # Why a trait of our own
//! nalgebra's `SimdRealField` (simba) would also do, and nalgebra's matrices
//! take any such scalar. [`Real`] is smaller and says what the framework
//! needs and nothing more:
//!
//! - the field operations, and [`Real::from_f64`], which puts a constant
//!   or a time step into every lane;
//! - comparisons that give a [`Mask`] and [`Real::select`] that picks per
//!   lane: a branch of a scalar law (a saturation, a sign, a rate limit, a
//!   held design, the loss test) becomes a select, so that every lane
//!   takes its own side;
//! - `abs`, `sqrt`, `sin`, `cos`, `tanh`, `exp` and `powf`, lane by lane;
//! - lane access ([`Real::lane`], [`Real::from_lanes`]) for what leaves the
//!   loop (metrics, traces), which is per run.
//!
//! Every operation of [`Lanes`] is the `f64` operation applied to each lane
//! in turn, in IEEE arithmetic with no contraction into fused multiply-adds
//! (Rust never contracts), so lane `i` of a computation is bit for bit the
//! scalar computation on the inputs of lane `i`, whatever vector unit the
//! loops compile to. Its loops over a fixed-size array are what LLVM
//! vectorises; `sin` and `cos` are called per lane.
//!
//! Time is not a [`Real`]: the runs in the lanes share the time grid, so
//! times stay `f64`, and a step enters a state's arithmetic through
//! [`Real::from_f64`].

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A per-lane truth value: the result of a comparison of [`Real`]s.
pub trait Mask: Copy + Debug + PartialEq + Send + Sync + 'static {
    /// The same value in every lane.
    fn splat(b: bool) -> Self;
    /// Whether every lane is true.
    fn all(self) -> bool;
    /// Whether any lane is true.
    fn any(self) -> bool;
    /// Lane-wise and.
    fn and(self, other: Self) -> Self;
    /// Lane-wise or.
    fn or(self, other: Self) -> Self;
    /// Lane-wise not.
    fn not(self) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn and(self, other: Self) -> Self {
        self & other
    }
    #[inline(always)]
    fn or(self, other: Self) -> Self {
        self | other
    }
    #[inline(always)]
    fn not(self) -> Self {
        !self
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> bool {
        self
    }
}

/// The scalar of a state vector: `f64`, `f32` or [`Lanes`].
///
/// Comparisons follow IEEE: a NaN compares false, so `x.lt(y).not()` is
/// true for a NaN `x`, as `!(x < y)` is for `f64`.
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + num_traits::Zero
    + num_traits::One
{
    /// Lanes in one value (1 for `f64` and `f32`).
    const LANES: usize;
    /// The unit roundoff of one lane (`f64::EPSILON / 2`, `f32::EPSILON / 2`).
    const UNIT_ROUNDOFF: f64;
    /// The result of a comparison.
    type Mask: Mask;
    /// The scalar of one lane (`f64` for `f64` and [`Lanes`], `f32` for
    /// `f32`): what a controller computes from time alone (its design
    /// model, the inverse of its input gain, an on-line redesign) is in
    /// this scalar, once for all lanes, which share it.
    type Elem: Element;

    /// `v` in every lane (rounded to the nearest `f32` for `f32`).
    fn from_f64(v: f64) -> Self;
    /// `e` in every lane (exact).
    fn splat(e: Self::Elem) -> Self;
    /// A value whose lane `i` is `f(i)`.
    fn from_lanes(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`, as `f64`.
    fn lane(self, i: usize) -> f64;
    /// `if m { a } else { b }`, lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// `self < other`, lane by lane.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other`, lane by lane.
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other`, lane by lane.
    #[inline(always)]
    fn gt(self, other: Self) -> Self::Mask {
        other.lt(self)
    }
    /// `self >= other`, lane by lane.
    #[inline(always)]
    fn ge(self, other: Self) -> Self::Mask {
        other.le(self)
    }
    /// Whether each lane is finite.
    fn is_finite(self) -> Self::Mask;
    /// `|self|`.
    fn abs(self) -> Self;
    /// The square root.
    fn sqrt(self) -> Self;
    /// The sine.
    fn sin(self) -> Self;
    /// The cosine.
    fn cos(self) -> Self;
    /// The hyperbolic tangent.
    fn tanh(self) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// `self^p`.
    fn powf(self, p: Self) -> Self;
    /// `self` clamped to `[lo, hi]` by two compares (`lo <= hi`): a NaN
    /// stays NaN, as a saturation of a lost run must not hide it.
    #[inline(always)]
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        let low = Self::select(self.lt(lo), lo, self);
        Self::select(hi.lt(low), hi, low)
    }
}

/// `v` in the scalar `U`, lane by lane, each lane rounded once (`f64` to
/// `f32`, say). A one-lane value goes into every lane of `U`; of a value of
/// several lanes, `U`'s lane `i` takes lane `i` (or the last, past it).
#[inline(always)]
pub fn convert<T: Real, U: Real>(v: T) -> U {
    U::from_lanes(|i| v.lane(i.min(T::LANES - 1)))
}

macro_rules! primitive {
    ($t:ty) => {
        impl Real for $t {
            const LANES: usize = 1;
            const UNIT_ROUNDOFF: f64 = <$t>::EPSILON as f64 / 2.0;
            type Mask = bool;
            type Elem = $t;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn splat(e: $t) -> Self {
                e
            }
            #[inline(always)]
            fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
                f(0) as $t
            }
            #[inline(always)]
            fn lane(self, _i: usize) -> f64 {
                self as f64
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
            fn lt(self, other: Self) -> bool {
                self < other
            }
            #[inline(always)]
            fn le(self, other: Self) -> bool {
                self <= other
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                num_traits::Float::abs(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                num_traits::Float::sqrt(self)
            }
            #[inline(always)]
            fn sin(self) -> Self {
                num_traits::Float::sin(self)
            }
            #[inline(always)]
            fn cos(self) -> Self {
                num_traits::Float::cos(self)
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                num_traits::Float::tanh(self)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                num_traits::Float::exp(self)
            }
            #[inline(always)]
            fn powf(self, p: Self) -> Self {
                num_traits::Float::powf(self, p)
            }
        }
    };
}

primitive!(f64);
primitive!(f32);

/// The scalar of one lane, `f64` or `f32`: a [`Real`] of one lane whose
/// comparisons are `bool`s, ordered, and a nalgebra `RealField` (so that
/// the design layer may factor and invert its matrices). Generic code over
/// an `Element` calls the methods the two traits share (`abs`, `sqrt`)
/// through [`Real`], as `Real::abs(x)`.
pub trait Element: Real<Mask = bool, Elem = Self> + PartialOrd + nalgebra::RealField {
    /// As `f64` (exact).
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self.lane(0)
    }
}

impl Element for f64 {}
impl Element for f32 {}

/// `[f(0), ..., f(L - 1)]` by a plain loop, which LLVM vectorises and
/// inlines where `core::array::from_fn`'s closure machinery may stay a call.
#[inline(always)]
pub fn each<V: Copy + Default, const L: usize>(mut f: impl FnMut(usize) -> V) -> [V; L] {
    let mut out = [V::default(); L];
    for (i, o) in out.iter_mut().enumerate() {
        *o = f(i);
    }
    out
}

/// `L` lanes of `f64`, one run of a campaign in each: every operation is
/// the `f64` operation lane by lane (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Lanes<const L: usize>(pub [f64; L]);

/// The mask of [`Lanes`]: one lane of all ones (true) or all zeros
/// (false) for each lane of `f64`, the form a vector compare produces and a
/// blend consumes, so that masks stay in vector registers (a `bool` a lane
/// made every `and` and `select` convert bytes to lanes and back).
#[derive(Clone, Copy, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct LaneMask<const L: usize>([u64; L]);

/// A lane of a [`LaneMask`] that is true.
const ON: u64 = !0;

/// `ON` for true, 0 for false.
#[inline(always)]
fn lane_of(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl<const L: usize> LaneMask<L> {
    /// The mask whose lane `i` is `lanes[i]`.
    #[inline(always)]
    pub fn new(lanes: [bool; L]) -> Self {
        Self(lanes.map(lane_of))
    }

    /// Each lane as a `bool`.
    #[inline(always)]
    pub fn lanes(self) -> [bool; L] {
        self.0.map(|m| m != 0)
    }
}

impl<const L: usize> core::fmt::Debug for LaneMask<L> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_tuple("LaneMask").field(&self.lanes()).finish()
    }
}

impl<const L: usize> Mask for LaneMask<L> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self([lane_of(b); L])
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().all(|&m| m == ON)
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&m| m != 0)
    }
    #[inline(always)]
    fn and(self, other: Self) -> Self {
        Self(each(|i| self.0[i] & other.0[i]))
    }
    #[inline(always)]
    fn or(self, other: Self) -> Self {
        Self(each(|i| self.0[i] | other.0[i]))
    }
    #[inline(always)]
    fn not(self) -> Self {
        Self(each(|i| !self.0[i]))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self(each(|i| self.0[i] $op o.0[i]))
            }
        }
        impl<const L: usize> $atr for Lanes<L> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                for i in 0..L {
                    self.0[i] = self.0[i] $op o.0[i];
                }
            }
        }
    };
}

lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(each(|i| -self.0[i]))
    }
}

impl<const L: usize> num_traits::Zero for Lanes<L> {
    #[inline(always)]
    fn zero() -> Self {
        Self([0.0; L])
    }
    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.0.iter().all(|&v| v == 0.0)
    }
}

impl<const L: usize> num_traits::One for Lanes<L> {
    #[inline(always)]
    fn one() -> Self {
        Self([1.0; L])
    }
}

impl<const L: usize> Real for Lanes<L> {
    const LANES: usize = L;
    const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;
    type Mask = LaneMask<L>;
    type Elem = f64;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        Self([v; L])
    }
    #[inline(always)]
    fn splat(e: f64) -> Self {
        Self([e; L])
    }
    #[inline(always)]
    fn from_lanes(f: impl FnMut(usize) -> f64) -> Self {
        Self(each(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn select(m: LaneMask<L>, a: Self, b: Self) -> Self {
        // A blend of the bit patterns: lane i is a's or b's, whole.
        Self(each(|i| {
            f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]))
        }))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<L> {
        LaneMask(each(|i| lane_of(self.0[i] < o.0[i])))
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<L> {
        LaneMask(each(|i| lane_of(self.0[i] <= o.0[i])))
    }
    #[inline(always)]
    fn is_finite(self) -> LaneMask<L> {
        LaneMask(each(|i| lane_of(self.0[i].is_finite())))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(each(|i| num_traits::Float::abs(self.0[i])))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(each(|i| num_traits::Float::sqrt(self.0[i])))
    }
    #[inline(always)]
    fn sin(self) -> Self {
        Self(each(|i| num_traits::Float::sin(self.0[i])))
    }
    #[inline(always)]
    fn cos(self) -> Self {
        Self(each(|i| num_traits::Float::cos(self.0[i])))
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        Self(each(|i| num_traits::Float::tanh(self.0[i])))
    }
    #[inline(always)]
    fn exp(self) -> Self {
        Self(each(|i| num_traits::Float::exp(self.0[i])))
    }
    #[inline(always)]
    fn powf(self, p: Self) -> Self {
        Self(each(|i| num_traits::Float::powf(self.0[i], p.0[i])))
    }
}
