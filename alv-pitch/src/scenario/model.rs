//! The sections of the scenario: one serde type per TOML table.
//!
//! Units are SI with angles in radians, except where a name ends in `_deg`
//! or `_deg_s`.

use serde::{Deserialize, Serialize};
use vsc_plants::signal::{Pulse, Signal};

/// The unmatched disturbances (the paper's Figure 3), entering the `v_z`
/// (`f11`, m/s^2) and `q` (`f12`, rad/s^2) equations.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Disturbances {
    /// Step in `f11`, m/s^2.
    pub f11_step: f64,
    /// Its start, s.
    pub f11_step_start: f64,
    /// Its end, s.
    pub f11_step_end: f64,
    /// Peak of the `1 - cos` gust in `f11`, m/s^2.
    pub f11_gust: f64,
    /// Gust start, s.
    pub f11_gust_start: f64,
    /// Gust duration, s.
    pub f11_gust_duration: f64,
    /// Step in `f12`, rad/s^2.
    pub f12_step: f64,
    /// Its start, s.
    pub f12_step_start: f64,
    /// Its end, s.
    pub f12_step_end: f64,
    /// Amplitude of the sine in `f12`, rad/s^2.
    pub f12_sine: f64,
    /// Sine start, s.
    pub f12_sine_start: f64,
    /// Sine period, s.
    pub f12_sine_period: f64,
    /// Sine end, s.
    pub f12_sine_end: f64,
}

impl Default for Disturbances {
    fn default() -> Self {
        Self {
            f11_step: 2.0,
            f11_step_start: 20.0,
            f11_step_end: 45.0,
            f11_gust: 3.0,
            f11_gust_start: 55.0,
            f11_gust_duration: 10.0,
            f12_step: 0.05,
            f12_step_start: 30.0,
            f12_step_end: 60.0,
            f12_sine: 0.03,
            f12_sine_start: 70.0,
            f12_sine_period: 8.0,
            f12_sine_end: 86.0,
        }
    }
}

impl Disturbances {
    /// The four disturbances as the framework's pulses, each named as the
    /// figures name it, in the order step f11, gust f11, step f12, sine
    /// f12. The flat fields are the TOML file's form; everything the tool
    /// computes from them goes through these pulses.
    pub fn pulses(&self) -> [(&'static str, Pulse); 4] {
        [
            (
                "f11 step",
                Pulse::Step {
                    value: self.f11_step,
                    start: self.f11_step_start,
                    end: self.f11_step_end,
                },
            ),
            (
                "f11 gust",
                Pulse::Gust {
                    peak: self.f11_gust,
                    start: self.f11_gust_start,
                    duration: self.f11_gust_duration,
                },
            ),
            (
                "f12 step",
                Pulse::Step {
                    value: self.f12_step,
                    start: self.f12_step_start,
                    end: self.f12_step_end,
                },
            ),
            (
                "f12 sine",
                Pulse::Sine {
                    amplitude: self.f12_sine,
                    start: self.f12_sine_start,
                    period: self.f12_sine_period,
                    end: self.f12_sine_end,
                },
            ),
        ]
    }

    /// `(f11, f12)` as the framework's signals: `f11` a step and a `1 - cos`
    /// gust, `f12` a step and a windowed sine.
    pub fn signals(&self) -> (Signal, Signal) {
        let [(_, a), (_, b), (_, c), (_, d)] = self.pulses();
        // Two pulses always fit in a signal.
        let sum = |p: [Pulse; 2]| Signal::sum(&p).expect("a signal holds at least two pulses");
        (sum([a, b]), sum([c, d]))
    }

    /// `(f11, f12)` at `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let (a, b) = self.signals();
        (a.at(t), b.at(t))
    }

    /// The windows `(start, end)` (s) in which a disturbance of non-zero
    /// amplitude acts ([`Pulse::window`]), in the order of
    /// [`Disturbances::pulses`].
    pub fn windows(&self) -> Vec<(f64, f64)> {
        self.pulses().iter().filter_map(|(_, p)| p.window()).collect()
    }

    /// The named windows of [`Disturbances::windows`]: `(name, start, end)`.
    pub fn named_windows(&self) -> Vec<(&'static str, f64, f64)> {
        self.pulses()
            .iter()
            .filter_map(|(n, p)| p.window().map(|(s, e)| (*n, s, e)))
            .collect()
    }

    /// Times at which a disturbance starts or ends, in increasing order.
    pub fn switch_times(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .pulses()
            .iter()
            .flat_map(|(_, p)| p.switch_times())
            .flatten()
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }
}

/// The thrust-vector servo (eq. 16).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Servo {
    /// Time constant, s.
    pub tau: f64,
    /// Rate limit, deg/s.
    pub rate_limit_deg_s: f64,
}

impl Default for Servo {
    fn default() -> Self {
        Self {
            tau: 0.1,
            rate_limit_deg_s: 25.0,
        }
    }
}

/// The rate gyro (eq. 17).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gyro {
    /// Natural frequency, rad/s.
    pub wn: f64,
    /// Damping ratio.
    pub zeta: f64,
}

impl Default for Gyro {
    fn default() -> Self {
        Self {
            wn: 80.0 * std::f64::consts::PI,
            zeta: 0.25,
        }
    }
}

/// The step of the fixed-step integrator (the `[integrator]` table; the
/// method is RK4, [`vsc_core::sim::Rk4`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Integrator {
    /// Step `h` of RK4 and of the zero-order-hold control, s.
    pub dt: f64,
}

impl Default for Integrator {
    fn default() -> Self {
        Self { dt: 1e-3 }
    }
}

/// The conventional sliding manifold autopilot (eq. 18-20).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Csm {
    /// Manifold slope `K`, 1/s.
    pub k: f64,
    /// Switching gain `rho`, rad/s^2.
    pub rho: f64,
    /// Boundary layer `eps`, rad/s.
    pub eps: f64,
}

impl Default for Csm {
    fn default() -> Self {
        Self {
            k: 1.0,
            rho: 0.01,
            eps: 1e-3,
        }
    }
}

/// Which control law realises the dynamic manifold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DsmVariant {
    /// The paper's eq. 25: `delta_c = -rho sat(Im / eps)`.
    A,
    /// With the equivalent control of eq. 13 for the servo-augmented form:
    /// `delta_c = delta - tau_s d(W e)/dt - rho sat(Im / eps)`.
    B,
}

/// Which design plant and error the dynamic manifold uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DsmReading {
    /// Attitude error, three-state design plant, ITAE-4 times a free pole
    /// (the spec's well-posed reading, the default).
    Attitude,
    /// Pitch-rate error, two-state design plant, all four poles at ITAE-4
    /// (the rejected reading, kept as a comparison).
    RateAllPoles,
}

/// The dynamic sliding manifold autopilot (eq. 21-25).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dsm {
    /// Natural frequency of the ITAE prototype, rad/s.
    pub wn: f64,
    /// Switching gain `rho`, rad.
    pub rho: f64,
    /// Boundary layer `eps`, rad.
    pub eps: f64,
    /// Control variant.
    pub variant: DsmVariant,
    /// Design reading.
    pub reading: DsmReading,
    /// Designs whose normalised condition number exceeds this are held.
    pub max_cond: f64,
}

impl Default for Dsm {
    fn default() -> Self {
        Self {
            wn: 5.0,
            rho: 0.1,
            eps: 1e-3,
            variant: DsmVariant::B,
            reading: DsmReading::Attitude,
            max_cond: 1e8,
        }
    }
}

/// When a run counts as lost.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Loss {
    /// Largest tolerated |theta_e|, deg.
    pub theta_e_max_deg: f64,
    /// Largest tolerated |alpha|, deg.
    pub alpha_max_deg: f64,
    /// Speed above which alpha is checked and measured, m/s.
    pub alpha_min_speed: f64,
}

impl Default for Loss {
    fn default() -> Self {
        Self {
            theta_e_max_deg: 90.0,
            alpha_max_deg: 45.0,
            alpha_min_speed: 50.0,
        }
    }
}
