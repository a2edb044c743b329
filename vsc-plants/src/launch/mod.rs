//! The pitch-plane launch-vehicle model: vehicle data ([`vehicle`]), the
//! pitch program ([`program`]), the nominal trajectory and the time-varying
//! pitch coefficients ([`nominal`]), and the pitch plane as a truth plant and
//! as the design models of the two autopilots ([`pitch`]).
//!
//! # Nominal trajectory (flat, non-rotating Earth, zero angle of attack)
//!
//! ```text
//!     V' = (T(h) - D) / m - g sin(theta),   D = qbar S_ref CD(Mach)
//!     h' = V sin(theta),   x' = V cos(theta),   theta' = q_c(t)
//! ```
//!
//! `theta` is the pitch attitude from the local horizontal (90 deg at lift-off),
//! `T(h) = T_vac - p(h) A_e`, `m(t) = m0 - mdot t` while propellant lasts.
//! The pitch-rate program `q_c` is zero before the kick at `t_k`, then
//!
//! ```text
//!     q_c = -q_k sin^2(pi (t - t_k) / tau_k) + w(t) (-g cos(theta) / V)
//! ```
//!
//! with `w = 0` over the first half of the kick and the smoothstep
//! `3u^2 - 2u^3`, `u = (t - t_k - tau_k/2) / (tau_k/2)`, over the second; after
//! the kick it is the gravity turn `q_c = -g cos(theta) / V`. Its derivative
//! `q_c'` is taken analytically along the nominal.
//!
//! # Pitch coefficients (the paper's eq. 15 and Figure 1)
//!
//! With `qbar = rho V^2 / 2`, `N_a = qbar S_ref CN_alpha`:
//!
//! | coefficient | expression | unit |
//! |---|---|---|
//! | `Z_v` | `-rho V S_ref CN_alpha / (2 m)` | 1/s |
//! | `Z_q` | `V` | m/s |
//! | `Z_theta` | `-g sin(theta)` | m/s^2 |
//! | `Z_delta` | `T / m` | m/s^2 |
//! | `M_vz` | `rho V S_ref CN_alpha (x_cg - x_cp) / (2 I)` | 1/(m s) |
//! | `M_q` | `rho V S_ref d^2 Cmq / (4 I) - mdot (x_e - x_cg)^2 / I` | 1/s |
//! | `M_delta` | `T (x_g - x_cg) / I` | 1/s^2 |
//! | `c` | `g cos(theta) - Z_theta theta` | m/s^2 |
//!
//! Body axes: x forward, z toward the belly; `q` positive nose-up; a
//! positive `delta` gives a +z force at the tail and a nose-up moment.
//! `M_vz > 0` means statically unstable (centre of pressure ahead of the
//! centre of mass). Lengths are measured from the nose. Every expression is
//! finite at `V = 0`.

pub mod nominal;
pub mod pitch;
pub mod program;
pub mod vehicle;

pub use nominal::{Command, Nominal, NominalPoint, PitchCoefficients};
pub use pitch::{
    pitch_blocks, pitch_rates, AttitudeRate, AttitudeRateModel, PitchModel, PitchPlane, PitchPlaneIn,
    PitchPlanes, PitchRateModel, PitchReference, PitchSample, PitchZeros, ServoAttitude, ServoRate,
};
pub use program::PitchProgram;
pub use vehicle::{MassState, Vehicle};
