//! Small dense linear algebra on the stack, for the per-step path.
//!
//! [`solve_fixed`] solves `A x = b` for a fixed-size square `A` by Gaussian
//! elimination with partial pivoting and, from the same factors, forms
//! `A^{-1}` to report the exact 1-norm condition number
//! `kappa_1 = ||A||_1 ||A^{-1}||_1`. It allocates nothing and never returns a
//! non-finite solution: a zero pivot or a non-finite result gives `None`.

use nalgebra::{SMatrix, SVector};

use crate::scalar::{Element, Real};
use num_traits::Float;

/// Solution of a fixed-size linear system with its conditioning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedSolution<const N: usize> {
    /// The solution `x` of `A x = b`.
    pub x: SVector<f64, N>,
    /// The 1-norm condition number of `A`.
    pub cond: f64,
}

/// Maximum absolute column sum.
pub fn norm1<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    let mut best = 0.0_f64;
    for j in 0..N {
        let mut s = 0.0;
        for i in 0..N {
            s += Float::abs(a[(i, j)]);
        }
        best = best.max(s);
    }
    best
}

/// Solves `A x = b` with partial pivoting; `None` when `A` is singular to
/// working precision or the result is not finite.
pub fn solve_fixed<const N: usize>(a: &SMatrix<f64, N, N>, b: &SVector<f64, N>) -> Option<FixedSolution<N>> {
    let anorm = norm1(a);
    let mut lu = *a;
    let mut perm = [0usize; N];
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i;
    }
    for k in 0..N {
        let mut piv = k;
        let mut best = Float::abs(lu[(k, k)]);
        for i in (k + 1)..N {
            let v = Float::abs(lu[(i, k)]);
            if v > best {
                best = v;
                piv = i;
            }
        }
        if !(best > anorm * f64::EPSILON) {
            return None;
        }
        if piv != k {
            lu.swap_rows(k, piv);
            perm.swap(k, piv);
        }
        let inv = 1.0 / lu[(k, k)];
        for i in (k + 1)..N {
            let l = lu[(i, k)] * inv;
            lu[(i, k)] = l;
            for j in (k + 1)..N {
                lu[(i, j)] -= l * lu[(k, j)];
            }
        }
    }
    let solve = |rhs: &SVector<f64, N>| -> SVector<f64, N> {
        let mut y = SVector::<f64, N>::zeros();
        for i in 0..N {
            let mut s = rhs[perm[i]];
            for j in 0..i {
                s -= lu[(i, j)] * y[j];
            }
            y[i] = s;
        }
        for i in (0..N).rev() {
            let mut s = y[i];
            for j in (i + 1)..N {
                s -= lu[(i, j)] * y[j];
            }
            y[i] = s / lu[(i, i)];
        }
        y
    };
    let x = solve(b);
    // ||A^{-1}||_1 column by column: the inverse's columns solve A c = e_j.
    let mut inv_norm = 0.0_f64;
    for j in 0..N {
        let mut e = SVector::<f64, N>::zeros();
        e[j] = 1.0;
        let c = solve(&e);
        inv_norm = inv_norm.max(c.iter().map(|v| Float::abs(*v)).sum());
    }
    let cond = anorm * inv_norm;
    if x.iter().all(|v| v.is_finite()) && cond.is_finite() {
        Some(FixedSolution { x, cond })
    } else {
        None
    }
}

/// The transfer function `c^T (sI - A)^{-1} b = N(s) / D(s)` of a fixed-size
/// SISO state-space model, by the Faddeev-LeVerrier recursion
/// (`adj(sI - A) = sum_{k=1}^{n} M_k s^{n-k}`, `M_1 = I`,
/// `M_k = A M_{k-1} + d_{n-k+1} I`, `d_{n-k} = -tr(A M_k) / k`).
///
/// Returns `(num, den)` in ascending powers: `num` has `N` coefficients
/// (degree <= N-1) and `den` the `N` lower coefficients of the monic
/// `D(s) = s^N + den[N-1] s^(N-1) + ... + den[0]`. Allocates nothing.
pub fn siso_transfer<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    c: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let mut num = SVector::<f64, N>::zeros();
    let mut den = SVector::<f64, N>::zeros();
    let mut m = SMatrix::<f64, N, N>::identity();
    for k in 1..=N {
        if k > 1 {
            m = a * m + SMatrix::<f64, N, N>::identity() * den[N - k + 1];
        }
        num[N - k] = c.dot(&(m * b));
        den[N - k] = -(a * m).trace() / k as f64;
    }
    (num, den)
}

/// An output row `y = h^T x` in the element scalar `E` (`f64` by
/// default), with a fast path for the common case `y = x_k` (a unit row):
/// then `h^T v` is `v_k`, exactly, without the products by zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputRow<const N: usize, E = f64> {
    h: SVector<E, N>,
    unit: Option<usize>,
}

impl<E: Element, const N: usize> OutputRow<N, E> {
    /// The row `h`.
    pub fn new(h: SVector<E, N>) -> Self {
        let ones = h.iter().filter(|&&v| v == E::one()).count();
        let zeros = h.iter().filter(|&&v| v == E::zero()).count();
        let unit = (ones == 1 && zeros == N - 1)
            .then(|| h.iter().position(|&v| v == E::one()))
            .flatten();
        Self { h, unit }
    }

    /// The row `h`.
    pub fn row(&self) -> &SVector<E, N> {
        &self.h
    }

    /// `k` when the row is the unit row `e_k`.
    pub fn unit(&self) -> Option<usize> {
        self.unit
    }

    /// `h^T v`, for `v` in any scalar whose lanes take `E` (every lane by
    /// the same row).
    #[inline(always)]
    pub fn dot<T: Real<Elem = E>>(&self, v: &SVector<T, N>) -> T {
        match self.unit {
            // Entry k by constant indices (unrolled compares), so that `v`
            // can stay in registers instead of being stored to be indexed.
            Some(k) => (1..N).fold(v[0], |out, i| if i == k { v[i] } else { out }),
            None => self.h.map(T::splat).dot(v),
        }
    }
}

/// An output `y = h^T x` of an `N`-state vector, in the element scalar `E`:
/// a row given at run time ([`OutputRow`]) or a state known at compile time
/// ([`StateOutput`]), which a manifold evaluates at every stage.
pub trait Output<const N: usize, E: Element = f64>: Copy {
    /// The row `h`.
    fn row(&self) -> SVector<E, N>;
    /// `h^T v`, for `v` in any scalar whose lanes take `E` (every lane by
    /// the same row).
    fn dot<T: Real<Elem = E>>(&self, v: &SVector<T, N>) -> T;
}

impl<E: Element, const N: usize> Output<N, E> for OutputRow<N, E> {
    #[inline(always)]
    fn row(&self) -> SVector<E, N> {
        self.h
    }
    #[inline(always)]
    fn dot<T: Real<Elem = E>>(&self, v: &SVector<T, N>) -> T {
        OutputRow::dot(self, v)
    }
}

/// The output `y = x_K`, the unit row `e_K` known at compile time: `h^T v`
/// is `v[K]` with no test of the row at run time, and the entries of `v`
/// the output does not read are not computed at all once inlined (for the
/// launch vehicle's scalar DSM flight, 43 instructions a step fewer than
/// with [`OutputRow`]'s run-time unit row; docs/performance.md). A `K` that is
/// not below the state's size does not compile.
///
/// ```
/// use vsc_core::linalg::{Output, OutputRow, StateOutput};
/// use vsc_core::nalgebra::Vector3;
/// let v = Vector3::new(1.0, 2.0, 3.0);
/// assert_eq!(Output::<3, f64>::dot(&StateOutput::<2>, &v), 3.0);
/// let row = OutputRow::new(Vector3::new(0.0, 0.0, 1.0));
/// assert_eq!(Output::<3, f64>::row(&StateOutput::<2>), *row.row());
/// ```
///
/// ```compile_fail
/// use vsc_core::linalg::{Output, StateOutput};
/// use vsc_core::nalgebra::Vector3;
/// // x_3 of a three-state vector (its states are x_0 to x_2).
/// let _ = Output::<3, f64>::dot(&StateOutput::<3>, &Vector3::new(1.0, 2.0, 3.0));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StateOutput<const K: usize>;

impl<const K: usize> StateOutput<K> {
    /// `K < N`, checked when an `N`-state output is instantiated.
    const fn in_range<const N: usize>() {
        assert!(K < N, "StateOutput<K>: K must be below the number of states");
    }
}

impl<E: Element, const K: usize, const N: usize> Output<N, E> for StateOutput<K> {
    #[inline(always)]
    fn row(&self) -> SVector<E, N> {
        const { Self::in_range::<N>() };
        SVector::from_fn(|i, _| if i == K { E::one() } else { E::zero() })
    }
    #[inline(always)]
    fn dot<T: Real<Elem = E>>(&self, v: &SVector<T, N>) -> T {
        const { Self::in_range::<N>() };
        v[K]
    }
}

/// The transfer function `c^T (sI - A)^{-1} b = (n2 s^2 + n1 s + n0) /
/// (s^3 + d2 s^2 + d1 s + d0)` of a three-state SISO model, by cofactor
/// expansion: `adj(sI - A) = I s^2 + (A + d2 I) s + adj(A)`.
///
/// Returns `([n0, n1, n2], [d0, d1, d2])`. Unlike the general
/// Faddeev-LeVerrier recursion of [`siso_transfer`] it divides by nothing, so
/// structural zeros of `A`, `b` and `c` stay exact zeros in the result (a
/// plant of relative degree two gets `n2 = 0` exactly). About 60 flops.
pub fn siso_transfer3(
    a: &SMatrix<f64, 3, 3>,
    b: &SVector<f64, 3>,
    c: &SVector<f64, 3>,
) -> ([f64; 3], [f64; 3]) {
    siso_transfer3_row(a, b, &OutputRow::new(*c))
}

/// [`siso_transfer3`] for an [`OutputRow`]: for a unit row `e_k` only row
/// `k` of the adjugate is formed (the same values, about 30 flops fewer).
#[inline(always)]
pub fn siso_transfer3_row<E: Element>(
    a: &SMatrix<E, 3, 3>,
    b: &SVector<E, 3>,
    out: &OutputRow<3, E>,
) -> ([E; 3], [E; 3]) {
    cofactors::<Dense, E>(a, b, out)
}

/// The entries of a three-state SISO model `(A, b)` that are zero by
/// construction (a model assembled with literal zeros, as
/// `vsc_plants::launch::pitch_blocks` is): the pattern that
/// [`siso_transfer3_zeros`] leaves out of its products.
///
/// The pattern is a promise about the model's form, not about one model's
/// values, and it is checked: a model whose declared entries are not zero
/// gets the dense expansion.
pub trait Zeros3 {
    /// `A[i][j]` is zero.
    const A: [[bool; 3]; 3];
    /// `b[i]` is zero.
    const B: [bool; 3];
}

/// No entry declared zero: the dense cofactor expansion of
/// [`siso_transfer3_row`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dense;

impl Zeros3 for Dense {
    const A: [[bool; 3]; 3] = [[false; 3]; 3];
    const B: [bool; 3] = [false; 3];
}

/// [`siso_transfer3_row`] for a model whose entries `Z` declares are zero:
/// every product with such an entry, and every sum with such a product, is
/// left out. When the declared entries of `a` and `b` are zero this is the
/// dense expansion's value with fewer operations, in the same order for
/// the rest, so the same bits but in two cases: where a dense sum is a
/// signed zero (its sign can differ), and where a left-out entry's partner
/// is infinite or NaN (the dense expansion would give NaN). When one of
/// them is not zero it is [`siso_transfer3_row`], bit for bit.
///
/// The check costs nothing when the model is assembled inline with literal
/// zeros (the compiler folds it, and the products it leaves out); for the
/// launch vehicle's design plant it takes the cofactors from 69
/// instructions a step to 28 (docs/performance.md).
#[inline(always)]
pub fn siso_transfer3_zeros<Z: Zeros3, E: Element>(
    a: &SMatrix<E, 3, 3>,
    b: &SVector<E, 3>,
    out: &OutputRow<3, E>,
) -> ([E; 3], [E; 3]) {
    let zero = E::zero();
    let holds = (0..3).all(|i| (0..3).all(|j| !Z::A[i][j] || a[(i, j)] == zero))
        && (0..3).all(|i| !Z::B[i] || b[i] == zero);
    if holds {
        cofactors::<Z, E>(a, b, out)
    } else {
        cofactors::<Dense, E>(a, b, out)
    }
}

/// A term of the cofactor expansion: `None` is a structural zero, which
/// products and sums leave out (so it folds away at compile time).
#[derive(Clone, Copy)]
struct Term<E>(Option<E>);

impl<E: Element> Term<E> {
    #[inline(always)]
    fn value(self) -> E {
        self.0.unwrap_or(E::zero())
    }
}

impl<E: Element> core::ops::Add for Term<E> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Term(match (self.0, o.0) {
            (Some(x), Some(y)) => Some(x + y),
            (x, None) => x,
            (None, y) => y,
        })
    }
}

impl<E: Element> core::ops::Sub for Term<E> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Term(match (self.0, o.0) {
            (Some(x), Some(y)) => Some(x - y),
            (x, None) => x,
            (None, Some(y)) => Some(-y),
        })
    }
}

impl<E: Element> core::ops::Mul for Term<E> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Term(match (self.0, o.0) {
            (Some(x), Some(y)) => Some(x * y),
            _ => None,
        })
    }
}

impl<E: Element> core::ops::Neg for Term<E> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Term(self.0.map(|x| -x))
    }
}

/// The cofactor expansion of [`siso_transfer3_row`] with the entries `Z`
/// declares zero left out (none for [`Dense`]).
#[inline(always)]
fn cofactors<Z: Zeros3, E: Element>(
    a: &SMatrix<E, 3, 3>,
    b: &SVector<E, 3>,
    out: &OutputRow<3, E>,
) -> ([E; 3], [E; 3]) {
    let m = |i: usize, j: usize| Term((!Z::A[i][j]).then(|| a[(i, j)]));
    let bv = |i: usize| Term((!Z::B[i]).then(|| b[i]));
    // Principal 2x2 minors, and the characteristic polynomial.
    let p01 = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    let p02 = m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0);
    let p12 = m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1);
    let d2 = -(m(0, 0) + m(1, 1) + m(2, 2));
    let d1 = p01 + p02 + p12;
    let det = m(0, 0) * p12 - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    let d0 = -det;
    // adj(A)_ij = (-1)^(i+j) minor_ji(A), row by row.
    let adj_row = |i: usize| -> [Term<E>; 3] {
        match i {
            0 => [
                p12,
                -(m(0, 1) * m(2, 2) - m(0, 2) * m(2, 1)),
                m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1),
            ],
            1 => [
                -(m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)),
                p02,
                -(m(0, 0) * m(1, 2) - m(0, 2) * m(1, 0)),
            ],
            _ => [
                m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0),
                -(m(0, 0) * m(2, 1) - m(0, 1) * m(2, 0)),
                p01,
            ],
        }
    };
    // Row i of (A + d2 I) b and of adj(A) b.
    let first = |i: usize| m(i, 0) * bv(0) + m(i, 1) * bv(1) + m(i, 2) * bv(2) + d2 * bv(i);
    let second = |i: usize| {
        let r = adj_row(i);
        r[0] * bv(0) + r[1] * bv(1) + r[2] * bv(2)
    };
    let (n2, n1, n0) = match out.unit() {
        Some(k) => (bv(k).value(), first(k).value(), second(k).value()),
        None => {
            let c = out.row();
            let mut acc = [Term(Some(E::zero())); 3];
            for i in 0..3 {
                let ci = Term(Some(c[i]));
                acc[0] = acc[0] + ci * bv(i);
                acc[1] = acc[1] + ci * first(i);
                acc[2] = acc[2] + ci * second(i);
            }
            (acc[0].value(), acc[1].value(), acc[2].value())
        }
    };
    ([n0, n1, n2], [d0.value(), d1.value(), d2.value()])
}
