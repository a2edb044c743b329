//! Actuators: a first-order lag with rate and position limits.
//!
//! The servo of the paper's eq. 16, `delta / delta_c = 1 / (tau s + 1)` with
//! `|d delta / dt| <= r_max`, is realised as
//!
//! ```text
//!     d delta / dt = clamp((delta_c - delta) / tau, -r_max, r_max)
//! ```
//!
//! and, with a position limit `|delta| <= p_max`, the rate is cut to zero
//! where it would push `delta` beyond the limit. `tau` in s, rates in
//! rad/s, positions in rad. As a [`vsc_core::blocks::Actuator`] its state is
//! `[delta]` and it applies `delta`.

//!
//! The actuator is generic over the scalar `T` of the loop (`f64` by
//! default; `f32`; [`Lanes`] of several runs, whose actuators
//! [`FirstOrderActuator::pack`] puts into the lanes): the limits are
//! selects, so each lane is limited on its own.

use vsc_core::blocks::Actuator;
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::{convert, Lanes, Real};

use crate::PlantError;

/// A first-order actuator with rate limit and optional position limit, in
/// the scalar `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderActuator<T = f64> {
    tau: T,
    inv_tau: T,
    rate_limit: T,
    position_limit: T,
    /// `tau r_max`: the command offset beyond which the rate is limited.
    limited_offset: T,
}

impl FirstOrderActuator {
    /// A lag of time constant `tau` (s) with rate limit `rate_limit` (rad/s,
    /// infinite for none) and no position limit.
    ///
    /// # Errors
    /// [`PlantError::Field`] for `tau` not finite and > 0, or a rate limit
    /// not > 0.
    pub fn new(tau: f64, rate_limit: f64) -> Result<Self, PlantError> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(PlantError::Field {
                field: "tau",
                value: tau,
                allowed: "a finite number > 0",
            });
        }
        let a = Self {
            tau,
            inv_tau: 1.0 / tau,
            rate_limit,
            position_limit: f64::INFINITY,
            limited_offset: tau * rate_limit,
        };
        a.check_limit("rate_limit", rate_limit)?;
        Ok(a)
    }

    /// The same actuator with a position limit `p_max` (rad).
    ///
    /// # Errors
    /// [`PlantError::Field`] for a limit not > 0.
    pub fn with_position_limit(mut self, p_max: f64) -> Result<Self, PlantError> {
        self.check_limit("position_limit", p_max)?;
        self.position_limit = p_max;
        Ok(self)
    }

    fn check_limit(&self, field: &'static str, v: f64) -> Result<(), PlantError> {
        if v > 0.0 {
            Ok(())
        } else {
            Err(PlantError::Field {
                field,
                value: v,
                allowed: "a number > 0 (infinite for none)",
            })
        }
    }

    /// Time constant `tau`, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Rate limit, rad/s (infinite for none).
    pub fn rate_limit(&self) -> f64 {
        self.rate_limit
    }

    /// Position limit, rad (infinite for none).
    pub fn position_limit(&self) -> f64 {
        self.position_limit
    }

    /// The actuators of `L` runs in the lanes of one (lane `i` is
    /// `each[i]`, bit for bit).
    pub fn pack<const L: usize>(each: [&Self; L]) -> FirstOrderActuator<Lanes<L>> {
        let lanes = |f: fn(&Self) -> f64| Lanes::from_lanes(|i| f(each[i]));
        FirstOrderActuator {
            tau: lanes(|a| a.tau),
            inv_tau: lanes(|a| a.inv_tau),
            rate_limit: lanes(|a| a.rate_limit),
            position_limit: lanes(|a| a.position_limit),
            limited_offset: lanes(|a| a.limited_offset),
        }
    }
}

impl<T: Real> FirstOrderActuator<T> {
    /// The same actuator in another scalar (`f32`, say), each parameter
    /// rounded once.
    pub fn to_scalar<U: Real>(&self) -> FirstOrderActuator<U> {
        let c = convert::<T, U>;
        FirstOrderActuator {
            tau: c(self.tau),
            inv_tau: c(self.inv_tau),
            rate_limit: c(self.rate_limit),
            position_limit: c(self.position_limit),
            limited_offset: c(self.limited_offset),
        }
    }

    /// Whether the rate limit is active for position `delta` and command
    /// `command` (`|command - delta| > tau r_max`, which needs no division).
    #[inline(always)]
    pub fn is_rate_limited(&self, delta: T, command: T) -> T::Mask {
        (command - delta).abs().gt(self.limited_offset)
    }

    /// `d delta / dt` for position `delta` and command `command` (the
    /// reciprocal of `tau` is kept, so the per-step path does not divide).
    #[inline(always)]
    pub fn rate(&self, delta: T, command: T) -> T {
        // At a position limit, only the rate back into the range is allowed:
        // the rate's bounds are selected, then applied by plain compares
        // (selects, lane by lane; no NaN fix-ups of min/max).
        let zero = T::zero();
        let upper = T::select(delta.ge(self.position_limit), zero, self.rate_limit);
        let lower = T::select(delta.le(-self.position_limit), zero, -self.rate_limit);
        let r = (command - delta) * self.inv_tau;
        let r = T::select(r.gt(upper), upper, r);
        T::select(r.lt(lower), lower, r)
    }
}

impl<T: Real> Actuator for FirstOrderActuator<T> {
    type State = SVector<T, 1>;
    type Command = SVector<T, 1>;
    type Output = SVector<T, 1>;

    #[inline(always)]
    fn output(&self, x: &SVector<T, 1>, _command: &SVector<T, 1>) -> SVector<T, 1> {
        *x
    }

    #[inline(always)]
    fn derivative(&self, x: &SVector<T, 1>, command: &SVector<T, 1>) -> SVector<T, 1> {
        SVector::<T, 1>::new(self.rate(x[0], command[0]))
    }
}
