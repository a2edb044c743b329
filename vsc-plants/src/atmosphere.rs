//! US Standard Atmosphere 1976, 0 to 84.852 km.
//!
//! Geometric altitude is taken as geopotential altitude (the difference is
//! below 1.4 % of the altitude at 85 km and irrelevant here). Seven layers
//! with base altitudes 0, 11, 20, 32, 47, 51, 71 km and lapse rates -6.5, 0,
//! +1.0, +2.8, 0, -2.8, -2.0 K/km; `T0 = 288.15 K`, `p0 = 101325 Pa`,
//! `R = 287.053 J/(kg K)`, `gamma = 1.4`, `g0 = 9.80665 m/s^2`. Within a layer
//! the pressure is hydrostatic:
//!
//! ```text
//!     p = p_b (T_b / T)^(g0 / (R L))      (L != 0)
//!     p = p_b exp(-g0 (h - h_b) / (R T_b)) (L = 0)
//! ```
//!
//! `rho = p / (R T)`, `a = sqrt(gamma R T)`. Below 0 m the first layer is
//! extrapolated; above 84.852 km the values at 84.852 km are held.

/// Standard gravity, m/s^2.
pub const G0: f64 = 9.80665;
/// Specific gas constant of air, J/(kg K).
pub const R_AIR: f64 = 287.053;
/// Ratio of specific heats of air.
pub const GAMMA: f64 = 1.4;
/// Top of the model, m.
pub const H_TOP: f64 = 84_852.0;

const BASE_H: [f64; 7] = [0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0];
const LAPSE: [f64; 7] = [-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3];

/// The state of the air at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    /// Temperature, K.
    pub temperature: f64,
    /// Pressure, Pa.
    pub pressure: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Speed of sound, m/s.
    pub sound_speed: f64,
}

/// Base temperatures and pressures of the seven layers, computed once.
#[derive(Clone, Debug)]
pub struct Us76 {
    base_t: [f64; 7],
    base_p: [f64; 7],
}

impl Default for Us76 {
    fn default() -> Self {
        Self::new()
    }
}

fn layer_pressure(pb: f64, tb: f64, l: f64, dh: f64) -> (f64, f64) {
    if l == 0.0 {
        (tb, pb * (-G0 * dh / (R_AIR * tb)).exp())
    } else {
        let t = tb + l * dh;
        (t, pb * (tb / t).powf(G0 / (R_AIR * l)))
    }
}

impl Us76 {
    /// Builds the layer table from `T0 = 288.15 K`, `p0 = 101325 Pa`.
    pub fn new() -> Self {
        let mut base_t = [288.15; 7];
        let mut base_p = [101_325.0; 7];
        for i in 1..7 {
            let (t, p) = layer_pressure(
                base_p[i - 1],
                base_t[i - 1],
                LAPSE[i - 1],
                BASE_H[i] - BASE_H[i - 1],
            );
            base_t[i] = t;
            base_p[i] = p;
        }
        Self { base_t, base_p }
    }

    /// The air at altitude `h` (m).
    pub fn at(&self, h: f64) -> Air {
        let h = h.min(H_TOP);
        let i = BASE_H.iter().rposition(|&b| h >= b).unwrap_or(0);
        let (t, p) = layer_pressure(self.base_p[i], self.base_t[i], LAPSE[i], h - BASE_H[i]);
        Air {
            temperature: t,
            pressure: p,
            density: p / (R_AIR * t),
            sound_speed: (GAMMA * R_AIR * t).sqrt(),
        }
    }
}
