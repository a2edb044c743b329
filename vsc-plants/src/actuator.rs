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

use vsc_core::blocks::Actuator;
use vsc_core::nalgebra::SVector;

use crate::PlantError;

/// A first-order actuator with rate limit and optional position limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderActuator {
    tau: f64,
    inv_tau: f64,
    rate_limit: f64,
    position_limit: f64,
    /// `tau r_max`: the command offset beyond which the rate is limited.
    limited_offset: f64,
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

    /// Whether the rate limit is active for position `delta` and command
    /// `command` (`|command - delta| > tau r_max`, which needs no division).
    #[inline(always)]
    pub fn is_rate_limited(&self, delta: f64, command: f64) -> bool {
        (command - delta).abs() > self.limited_offset
    }

    /// `d delta / dt` for position `delta` and command `command` (the
    /// reciprocal of `tau` is kept, so the per-step path does not divide).
    #[inline(always)]
    pub fn rate(&self, delta: f64, command: f64) -> f64 {
        // At a position limit, only the rate back into the range is allowed:
        // the rate's bounds are selected, then applied by plain compares
        // (no branches around the arithmetic, no NaN fix-ups of min/max).
        let upper = if delta >= self.position_limit {
            0.0
        } else {
            self.rate_limit
        };
        let lower = if delta <= -self.position_limit {
            0.0
        } else {
            -self.rate_limit
        };
        let r = (command - delta) * self.inv_tau;
        let r = if r > upper { upper } else { r };
        if r < lower {
            lower
        } else {
            r
        }
    }
}

impl Actuator for FirstOrderActuator {
    type State = SVector<f64, 1>;
    type Command = SVector<f64, 1>;
    type Output = SVector<f64, 1>;

    #[inline(always)]
    fn output(&self, x: &SVector<f64, 1>, _command: &SVector<f64, 1>) -> SVector<f64, 1> {
        *x
    }

    #[inline(always)]
    fn derivative(&self, x: &SVector<f64, 1>, command: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(self.rate(x[0], command[0]))
    }
}
