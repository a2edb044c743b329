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
//!
//! The constant-plus-proportional and power-rate laws are those of Gao and
//! Hung (1993); the exponential reaching law is that of Fallaha et al.
//! (2011); super-twisting is Levant's (1993) second-order algorithm, whose
//! discontinuity acts on `v'` only, so the control is continuous.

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
