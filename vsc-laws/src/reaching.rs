//! Reaching laws `sigma' = r(sigma)`.
//!
//! Each law below makes `V = sigma^2 / 2` decrease (paper eq. 9, 10) outside
//! its boundary layer; `rho`, `k` are rates in the units of `sigma` per
//! second (or per second to a power), `eps` is in the units of `sigma`.
//!
//! | law | `r(sigma)` | reaching time from `sigma_0` (with a perturbation of `sigma'` bounded by `d`, replace the gain `g` by `g - d`) |
//! |---|---|---|
//! | [`Sign`] | `-rho sign(sigma)` | `|sigma_0| / rho` (exact; chatters) |
//! | [`Saturation`] | `-rho sat(sigma / eps)` | `(|sigma_0| - eps) / rho` to the layer, then exponential |
//! | [`Smooth`] | `-rho tanh(sigma / eps)` | `<= (|sigma_0| - eps) / (rho tanh 1)` to the layer |
//! | [`ConstantProportional`] | `-rho sign(sigma) - k sigma` | `ln(1 + k |sigma_0| / rho) / k` |
//! | [`Exponential`] | `-k sign(sigma) / N(sigma)`, `N = d0 + (1 - d0) exp(-a |sigma|^p)` | `<= |sigma_0| / k` (faster far away) |
//! | [`PowerRate`] | `-k |sigma|^alpha sign(sigma)`, `0 < alpha < 1` | `|sigma_0|^(1-alpha) / (k (1 - alpha))` |
//! | [`SuperTwisting`] | `-k1 |sigma|^(1/2) sign(sigma) + v`, `v' = -k2 sign(sigma)` | finite; continuous control |
//! | [`Twisting`] | `v`, `v' = -r1 sign(sigma) - r2 sign(sigma')` | `sqrt(2 |sigma_0|) K / (1 - sqrt q)` from rest (see the law) |
//!
//! The constant-plus-proportional and power-rate laws are those of Gao and
//! Hung (1993); the exponential reaching law is that of Fallaha et al.
//! (2011); super-twisting is Levant's (1993) second-order algorithm, whose
//! discontinuity acts on `v'` only, so the control is continuous; the
//! twisting law is Levant's (Levantovsky 1985; Levant 1993) first
//! second-order algorithm, here on the rate of `sigma`.

//!
//! Every law is generic over the scalar `T` of its gains and of `sigma`
//! (`f64` by default): its branches (the sign, the saturation) are
//! selects, so laws of several runs in [`Lanes`](vsc_core::scalar::Lanes)
//! switch each lane on its own, bit for bit as the run's own law would.

use num_traits::Float;
use vsc_core::reaching::ReachingLaw;
use vsc_core::scalar::{Element, Real};

/// `sign(s)`: 1, -1, or 0 at zero (and for NaN), lane by lane.
#[inline(always)]
fn sign<T: Real>(s: T) -> T {
    let zero = T::zero();
    T::select(s.gt(zero), T::one(), T::select(s.lt(zero), -T::one(), zero))
}

/// Reaching-time facts of a law, for tests and docs.
pub trait ReachingBound {
    /// Half-width of the boundary layer (0 for ideal sliding).
    fn boundary_layer(&self) -> f64 {
        0.0
    }
    /// An upper bound of the time to reach the layer from `sigma0` when a
    /// perturbation of `sigma'` bounded by `d` acts (`None` where no closed
    /// form is given, or the gain does not dominate `d`).
    fn reaching_time(&self, _sigma0: f64, _d: f64) -> Option<f64> {
        None
    }
}

/// `r = -rho sign(sigma)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sign<T = f64> {
    /// Switching gain `rho`.
    pub rho: T,
}

impl<T: Real> ReachingLaw<T> for Sign<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        -self.rho * sign(s)
    }
}

impl ReachingBound for Sign {
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        (self.rho > d).then(|| Float::abs(s0) / (self.rho - d))
    }
}

/// `r = -rho sat(sigma / eps)`: the boundary-layer law of the paper's
/// eq. 20 and 25.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation<T = f64> {
    /// Switching gain `rho`.
    pub rho: T,
    /// Boundary-layer half-width `eps`.
    pub eps: T,
}

impl<E: Element> Saturation<E> {
    /// The same law in the scalar `U` whose lanes take `E` (every lane the
    /// same gains).
    pub fn splat<U: Real<Elem = E>>(self) -> Saturation<U> {
        Saturation {
            rho: U::splat(self.rho),
            eps: U::splat(self.eps),
        }
    }
}

impl<T: Real> ReachingLaw<T> for Saturation<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        -self.rho * (s / self.eps).clamp_to(-T::one(), T::one())
    }
    fn layer_width(&self) -> Option<f64> {
        Some(self.eps.lane(0))
    }
}

impl ReachingBound for Saturation {
    fn boundary_layer(&self) -> f64 {
        self.eps
    }
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        (self.rho > d).then(|| ((Float::abs(s0) - self.eps) / (self.rho - d)).max(0.0))
    }
}

/// `r = -rho tanh(sigma / eps)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smooth<T = f64> {
    /// Gain `rho`.
    pub rho: T,
    /// Width `eps`.
    pub eps: T,
}

impl<T: Real> ReachingLaw<T> for Smooth<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        -self.rho * (s / self.eps).tanh()
    }
    fn layer_width(&self) -> Option<f64> {
        Some(self.eps.lane(0))
    }
}

impl ReachingBound for Smooth {
    fn boundary_layer(&self) -> f64 {
        self.eps
    }
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        let r = self.rho * Float::tanh(1.0);
        (r > d).then(|| ((Float::abs(s0) - self.eps) / (r - d)).max(0.0))
    }
}

/// `r = -rho sign(sigma) - k sigma` (Gao and Hung's constant plus
/// proportional rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantProportional<T = f64> {
    /// Constant rate `rho`.
    pub rho: T,
    /// Proportional rate `k`, 1/s.
    pub k: T,
}

impl<T: Real> ReachingLaw<T> for ConstantProportional<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        -self.rho * sign(s) - self.k * s
    }
}

impl ReachingBound for ConstantProportional {
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        (self.rho > d).then(|| Float::ln(1.0 + self.k * Float::abs(s0) / (self.rho - d)) / self.k)
    }
}

/// `r = -k sign(sigma) / N(sigma)`, `N = d0 + (1 - d0) exp(-a |sigma|^p)`,
/// `0 < d0 < 1` (Fallaha et al.'s exponential reaching law: fast far from
/// the manifold, gentle near it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exponential<T = f64> {
    /// Gain `k`.
    pub k: T,
    /// `d0` in (0, 1).
    pub d0: T,
    /// `a > 0`.
    pub a: T,
    /// `p > 0`.
    pub p: T,
}

impl<T: Real> ReachingLaw<T> for Exponential<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        let n = self.d0 + (T::one() - self.d0) * (-self.a * s.abs().powf(self.p)).exp();
        -self.k * sign(s) / n
    }
}

impl ReachingBound for Exponential {
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        (self.k > d).then(|| Float::abs(s0) / (self.k - d))
    }
}

/// `r = -k |sigma|^alpha sign(sigma)`, `0 < alpha < 1` (Gao and Hung's power rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerRate<T = f64> {
    /// Gain `k`.
    pub k: T,
    /// Exponent `alpha` in (0, 1).
    pub alpha: T,
}

impl<T: Real> ReachingLaw<T> for PowerRate<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        -self.k * s.abs().powf(self.alpha) * sign(s)
    }
}

impl ReachingBound for PowerRate {
    /// The closed form holds without perturbation only (`d = 0`); with one,
    /// the law reaches a neighbourhood `k |sigma|^alpha <= d` in no closed form.
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        (d == 0.0).then(|| Float::powf(Float::abs(s0), 1.0 - self.alpha) / (self.k * (1.0 - self.alpha)))
    }
}

/// Levant's super-twisting law: `r = -k1 |sigma|^(1/2) sign(sigma) + v`,
/// `v' = -k2 sign(sigma)`, advanced once per control step. With a matched
/// perturbation whose rate is bounded by `L`, the usual sufficient gains
/// are `k2 > L`, `k1 > sqrt(k2)` (e.g. `k1 = 1.5 sqrt(L)`, `k2 = 1.1 L`).
///
/// # Why the integral is sampled
/// `v` is the controller's memory, and the controller is sampled: it reads
/// `sigma` at the control instants and holds its command between them (the
/// loop's zero-order hold). Its integrand `-k2 sign(sigma_k)` is then
/// constant over a step, so `v_{k+1} = v_k - h k2 sign(sigma_k)` is the
/// exact integral of what the controller knows, not an Euler approximation
/// of it, and it is what a flight computer runs. Integrating `v` with the
/// plant would make it read `sigma` between control instants, which a
/// sampled controller cannot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwisting<T = f64> {
    /// Gain `k1`.
    pub k1: T,
    /// Gain `k2`.
    pub k2: T,
    /// The integral state `v`.
    pub v: T,
}

impl SuperTwisting {
    /// A law with `v = 0`.
    pub fn new(k1: f64, k2: f64) -> Self {
        Self { k1, k2, v: 0.0 }
    }
}

impl<T: Real> ReachingLaw<T> for SuperTwisting<T> {
    #[inline(always)]
    fn rate(&self, s: T) -> T {
        -self.k1 * s.abs().sqrt() * sign(s) + self.v
    }
    #[inline(always)]
    fn update(&mut self, s: T, h: f64) {
        self.v -= self.k2 * sign(s) * T::from_f64(h);
    }
    fn reset(&mut self) {
        self.v = T::zero();
    }
}

impl ReachingBound for SuperTwisting {}

/// Levant's twisting law on the rate of `sigma`: `r = v`, with
/// `v' = -r1 sign(sigma) - r2 sign(sigma')`, `r1 > r2 > 0` (Levant,
/// "Sliding order and sliding accuracy in sliding mode control", Int. J.
/// Control 58(6), 1993, eq. 8; the algorithm of Levantovsky 1985).
///
/// Under the equivalent control `sigma' = v + Delta`, with `Delta` the
/// matched perturbation's share of `sigma'`: so `sigma'' = v' + Delta'`,
/// a relative-degree-2 output driven by the twisting algorithm, whose
/// trajectory twists about the origin of `(sigma, sigma')` and reaches it
/// in finite time when `r2 > C` and `r1 - r2 > C` for `|Delta'| <= C`.
/// From rest at `sigma_0` without perturbation, each half turn scales the
/// extremum of `|sigma|` by `q = (r1 - r2) / (r1 + r2)` and takes
/// `sqrt(2 |sigma_i|) K`, `K = 1 / sqrt(r1 - r2) + sqrt(r1 - r2) / (r1 + r2)`:
/// the origin is reached at `sqrt(2 |sigma_0|) K / (1 - sqrt q)`
/// ([`Twisting::convergence_time`]).
///
/// Symbols: `sigma` in its own unit `S`; `v` in `S/s`; `r1`, `r2` in `S/s^2`.
///
/// # What it reads
/// The law sees `sigma` only, at the control instants. The sign of
/// `sigma'` is that of `sigma_k - sigma_(k-1)`, as Levant (1993, section 4)
/// prescribes for a sampled twisting controller: no differentiator is
/// needed, and with a control period `h` the accuracy is of the second
/// order, `|sigma| = O(h^2)` and `|sigma'| = O(h)`, where a first-order law
/// keeps `|sigma| = O(h)`. `v` is advanced as [`SuperTwisting`]'s is (the
/// exact integral of what the sampled controller knows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Twisting<T = f64> {
    /// Gain `r1` of `sign(sigma)`.
    pub r1: T,
    /// Gain `r2 < r1` of `sign(sigma')`.
    pub r2: T,
    /// The integral state `v`, the prescribed `sigma'`.
    pub v: T,
    /// `sigma` at the last control instant (`None` before the first).
    pub last: Option<T>,
}

impl Twisting {
    /// A law with `v = 0` and no past sample.
    pub fn new(r1: f64, r2: f64) -> Self {
        Self {
            r1,
            r2,
            v: 0.0,
            last: None,
        }
    }

    /// The time from rest at `sigma0` to the origin without perturbation, s
    /// (`None` unless `r1 > r2 > 0`).
    pub fn convergence_time(&self, sigma0: f64) -> Option<f64> {
        let (r1, r2) = (self.r1, self.r2);
        if !(r1 > r2 && r2 > 0.0) {
            return None;
        }
        let q = (r1 - r2) / (r1 + r2);
        let k = 1.0 / Float::sqrt(r1 - r2) + Float::sqrt(r1 - r2) / (r1 + r2);
        Some(Float::sqrt(2.0 * Float::abs(sigma0)) * k / (1.0 - Float::sqrt(q)))
    }

    /// The contraction of `|sigma|`'s extrema per half turn, `(r1 - r2) / (r1 + r2)`.
    pub fn contraction(&self) -> f64 {
        (self.r1 - self.r2) / (self.r1 + self.r2)
    }
}

impl<T: Real> ReachingLaw<T> for Twisting<T> {
    #[inline(always)]
    fn rate(&self, _s: T) -> T {
        self.v
    }
    #[inline(always)]
    fn update(&mut self, s: T, h: f64) {
        let ds = match self.last {
            Some(last) => sign(s - last),
            None => T::zero(),
        };
        self.v -= (self.r1 * sign(s) + self.r2 * ds) * T::from_f64(h);
        self.last = Some(s);
    }
    fn reset(&mut self) {
        self.v = T::zero();
        self.last = None;
    }
}

impl ReachingBound for Twisting {
    /// From rest (`v = 0`) and without perturbation only (`d = 0`).
    fn reaching_time(&self, s0: f64, d: f64) -> Option<f64> {
        if d == 0.0 {
            self.convergence_time(s0)
        } else {
            None
        }
    }
}
