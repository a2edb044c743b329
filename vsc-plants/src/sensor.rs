//! Sensors: a second-order measurement lag (the rate gyro of the paper's
//! eq. 17).
//!
//! ```text
//!     y / u = wn^2 / (s^2 + 2 zeta wn s + wn^2),   state [y, y']
//! ```
//!
//! with unit steady-state gain; `wn` in rad/s.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// A second-order sensor `y / u = wn^2 / (s^2 + 2 zeta wn s + wn^2)` (the
/// rate gyro of the paper's eq. 17 has `wn = 80 pi rad/s`, `zeta = 0.25`),
/// with state `[y, y']`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
pub struct SecondOrderSensor {
    /// Natural frequency, rad/s.
    pub wn: f64,
    /// Damping ratio.
    pub zeta: f64,
}

impl SecondOrderSensor {
    /// The rate gyro of the paper's eq. 17: `(80 pi)^2 / (s^2 + 40 pi s + (80 pi)^2)`.
    pub fn paper_gyro() -> Self {
        Self {
            wn: 80.0 * core::f64::consts::PI,
            zeta: 0.25,
        }
    }

    /// `[y', y'']` for state `[y, y']` and measured input `u`.
    #[inline]
    pub fn derivative(&self, y: f64, ydot: f64, u: f64) -> [f64; 2] {
        [
            ydot,
            self.wn * self.wn * (u - y) - 2.0 * self.zeta * self.wn * ydot,
        ]
    }
}
