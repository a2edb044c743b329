//! The pitch-over program (the paper's Figure 2): vertical rise, a
//! `sin^2` kick blended into the gravity turn.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use crate::atmosphere::G0;

/// The pitch-over program.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PitchProgram {
    /// Start of the kick `t_k`, s.
    pub t_kick: f64,
    /// Kick duration `tau_k`, s.
    pub tau_kick: f64,
    /// Kick amplitude `q_k`, deg/s.
    pub q_kick_deg_s: f64,
    /// Initial pitch attitude, deg.
    pub theta0_deg: f64,
    /// Horizon, s.
    pub horizon: f64,
    /// Step of the nominal integration and of the coefficient tables, s.
    pub table_dt: f64,
}

impl Default for PitchProgram {
    fn default() -> Self {
        Self {
            t_kick: 8.0,
            tau_kick: 12.0,
            q_kick_deg_s: 1.0,
            theta0_deg: 90.0,
            horizon: 100.0,
            table_dt: 0.01,
        }
    }
}

/// `(q_c, q_c')` of the program at `t` for nominal state `(V, theta)` with
/// `V' = vdot`.
pub(crate) fn program_rate(p: &PitchProgram, t: f64, v: f64, theta: f64, vdot: f64) -> (f64, f64) {
    use core::f64::consts::PI;
    let qk = p.q_kick_deg_s.to_radians();
    let tk = p.t_kick;
    let tau = p.tau_kick;
    if t < tk {
        return (0.0, 0.0);
    }
    // Gravity-turn rate G = -g cos(theta)/V and its derivative along the nominal.
    let gturn = |q: f64| -> (f64, f64) {
        if v <= 0.0 {
            return (0.0, 0.0);
        }
        let g = -G0 * theta.cos() / v;
        let gd = G0 * theta.sin() * q / v + G0 * theta.cos() * vdot / (v * v);
        (g, gd)
    };
    if t < tk + tau {
        let phi = PI * (t - tk) / tau;
        let kick = -qk * phi.sin().powi(2);
        let kick_d = -qk * 2.0 * phi.sin() * phi.cos() * PI / tau;
        let half = tau / 2.0;
        let u = (t - tk - half) / half;
        if u <= 0.0 {
            return (kick, kick_d);
        }
        let w = 3.0 * u * u - 2.0 * u * u * u;
        let wd = (6.0 * u - 6.0 * u * u) / half;
        // q_c appears on both sides through theta' = q_c in G'; solve the
        // linear relation q = kick + w G(q) exactly: G does not depend on q,
        // only G' does.
        let (g, _) = gturn(0.0);
        let q = kick + w * g;
        let (_, gd) = gturn(q);
        return (q, kick_d + wd * g + w * gd);
    }
    let (g, _) = gturn(0.0);
    let (_, gd) = gturn(g);
    (g, gd)
}
