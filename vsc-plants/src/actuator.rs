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
//! rad/s, positions in rad.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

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
