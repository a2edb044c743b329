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

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};
use vsc_core::blocks::Actuator;
use vsc_core::nalgebra::SVector;

use crate::PlantError;

/// A first-order actuator with rate limit and optional position limit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
pub struct FirstOrderActuator {
    /// Time constant `tau`, s.
    pub tau: f64,
    /// Rate limit `r_max`, rad/s (infinite for none).
    pub rate_limit: f64,
    /// Position limit `p_max`, rad (infinite for none).
    pub position_limit: f64,
}

impl FirstOrderActuator {
    /// A lag with rate limit and no position limit.
    pub fn new(tau: f64, rate_limit: f64) -> Self {
        Self {
            tau,
            rate_limit,
            position_limit: f64::INFINITY,
        }
    }

    /// The same actuator with a position limit `p_max` (rad).
    pub fn with_position_limit(mut self, p_max: f64) -> Self {
        self.position_limit = p_max;
        self
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`PlantError::Field`] for `tau` not finite and > 0, or limits not > 0
    /// (infinite is allowed: no limit).
    pub fn validate(&self) -> Result<(), PlantError> {
        if !(self.tau.is_finite() && self.tau > 0.0) {
            return Err(PlantError::Field {
                field: "tau",
                value: self.tau,
                allowed: "a finite number > 0",
            });
        }
        for (field, v) in [
            ("rate_limit", self.rate_limit),
            ("position_limit", self.position_limit),
        ] {
            if !(v > 0.0) {
                return Err(PlantError::Field {
                    field,
                    value: v,
                    allowed: "a number > 0 (infinite for none)",
                });
            }
        }
        Ok(())
    }

    /// Whether the rate limit is active for position `delta` and command `command`.
    #[inline]
    pub fn is_rate_limited(&self, delta: f64, command: f64) -> bool {
        ((command - delta) / self.tau).abs() > self.rate_limit
    }

    /// `d delta / dt` for position `delta` and command `command`.
    #[inline]
    pub fn rate(&self, delta: f64, command: f64) -> f64 {
        let r = ((command - delta) / self.tau).clamp(-self.rate_limit, self.rate_limit);
        if (delta >= self.position_limit && r > 0.0) || (delta <= -self.position_limit && r < 0.0) {
            0.0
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
