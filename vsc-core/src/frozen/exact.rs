//! The frozen loop with exact derivatives, in dual numbers
//! ([`linearize_exact`]).

use nalgebra::{DMatrix, DVector, SVector};

use super::{FrozenLoop, LinearizeError};
use crate::dual::Dual;
use crate::sim::ClosedLoop;

/// [`linearize_loop`](super::linearize_loop) with exact derivatives: the loop `sys` in dual
/// numbers of `K = N + M` partials ([`Dual`]), its stacked state seeded as
/// partials `0..N` and its command as `N..N + M`, so that one derivative
/// evaluation gives `A` and `B` and one control evaluation gives `K`, exact
/// to rounding (no difference step). `x0` is the base state in `f64`; the
/// loop it returns is `sys` after forming its command at `x0` and `t`.
///
/// A dual takes the derivative of the branch it is on: a saturation, rate
/// limit or relay met exactly at `x0` gives that side's matrix, where
/// [`linearize`](super::linearize) reports [`LinearizeError::NotAffine`] or
/// [`LinearizeError::Jump`]. Keep `x0` inside every linear regime (the
/// study checks `|sigma| < eps / 2`).
///
/// `K` must be `N + M` (a compile-time check).
///
/// # Errors
/// [`LinearizeError::NotFinite`] for a state, command, derivative or partial
/// that is not finite; [`LinearizeError::Held`] when the loop holds its
/// command at `t`.
// Offline analysis: one copy per loop type, and a symbol profilers can name.
#[inline(never)]
pub fn linearize_exact<L, const N: usize, const M: usize, const K: usize>(
    sys: &L,
    t: f64,
    h: f64,
    x0: &SVector<f64, N>,
) -> Result<(FrozenLoop, L), LinearizeError>
where
    L: ClosedLoop<State = SVector<Dual<K>, N>, Control = SVector<Dual<K>, M>> + Clone,
{
    const {
        assert!(
            K == N + M,
            "a dual of the frozen loop has one partial per state and command"
        )
    };
    let s = sys.sample(t);
    let p = sys.preview(t);
    let mut base = sys.clone();
    let held0 = base.held_commands();
    let u0 = base.control(t, &s, &p, &x0.map(Dual::constant), h);
    let held1 = base.held_commands();
    let x = SVector::<Dual<K>, N>::from_fn(|i, _| Dual::seed(x0[i], i));
    let u = SVector::<Dual<K>, M>::from_fn(|j, _| Dual::seed(u0[j].re, N + j));
    let f = base.derivative(&s, &x, &u);
    let mut c = base.clone();
    let k = c.control(t, &s, &p, &x, h);
    let re = |v: &[Dual<K>]| v.iter().all(|d| d.re.is_finite());
    let partials = |v: &[Dual<K>]| v.iter().all(|d| d.eps.iter().all(|e| e.is_finite()));
    for (what, ok) in [
        ("state", x0.iter().all(|v| v.is_finite())),
        ("command", re(u0.as_slice())),
        ("derivative", re(f.as_slice())),
        ("derivative's partials", partials(f.as_slice())),
        ("control's partials", partials(k.as_slice())),
    ] {
        if !ok {
            return Err(LinearizeError::NotFinite { t, what });
        }
    }
    if held1 != held0 || c.held_commands() != held1 {
        return Err(LinearizeError::Held { t });
    }
    let frozen = FrozenLoop {
        t,
        x0: DVector::from_column_slice(x0.as_slice()),
        u0: DVector::from_fn(M, |j, _| u0[j].re),
        a: DMatrix::from_fn(N, N, |r, c| f[r].eps[c]),
        b: DMatrix::from_fn(N, M, |r, c| f[r].eps[N + c]),
        k: DMatrix::from_fn(M, N, |r, c| k[r].eps[c]),
    };
    Ok((frozen, base))
}
