//! The scenario: every parameter of the study in one serde type.
//!
//! Units are SI with angles in radians, except where a name ends in `_deg`
//! or `_deg_s`. [`DEFAULT_TOML`] is the commented default that
//! `alv-pitch scenario --print-default` prints; it parses to
//! [`Scenario::default`] (a test checks it). Unknown keys are rejected.

use serde::{Deserialize, Serialize};
use vsc_plants::launch::{PitchProgram, Vehicle};
use vsc_plants::signal::{Pulse, Signal};

use crate::error::InputError;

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
    /// `(f11, f12)` as the framework's signals: `f11` a step and a `1 - cos`
    /// gust, `f12` a step and a windowed sine.
    pub fn signals(&self) -> (Signal, Signal) {
        let pair = |a: Pulse, b: Pulse| {
            let mut s = Signal::pulse(a);
            // Two pulses always fit in a signal.
            if let Some(both) = Signal::sum(&[a, b]) {
                s = both;
            }
            s
        };
        (
            pair(
                Pulse::Step {
                    value: self.f11_step,
                    start: self.f11_step_start,
                    end: self.f11_step_end,
                },
                Pulse::Gust {
                    peak: self.f11_gust,
                    start: self.f11_gust_start,
                    duration: self.f11_gust_duration,
                },
            ),
            pair(
                Pulse::Step {
                    value: self.f12_step,
                    start: self.f12_step_start,
                    end: self.f12_step_end,
                },
                Pulse::Sine {
                    amplitude: self.f12_sine,
                    start: self.f12_sine_start,
                    period: self.f12_sine_period,
                    end: self.f12_sine_end,
                },
            ),
        )
    }

    /// `(f11, f12)` at `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let (a, b) = self.signals();
        (a.at(t), b.at(t))
    }

    /// The windows `(start, end)` (s) in which a disturbance of non-zero
    /// amplitude acts, in the order step f11, gust f11, step f12, sine f12.
    pub fn windows(&self) -> Vec<(f64, f64)> {
        [
            (self.f11_step, self.f11_step_start, self.f11_step_end),
            (
                self.f11_gust,
                self.f11_gust_start,
                self.f11_gust_start + self.f11_gust_duration,
            ),
            (self.f12_step, self.f12_step_start, self.f12_step_end),
            (self.f12_sine, self.f12_sine_start, self.f12_sine_end),
        ]
        .into_iter()
        .filter(|(a, s, e)| *a != 0.0 && e > s)
        .map(|(_, s, e)| (s, e))
        .collect()
    }

    /// Times at which a disturbance starts or ends, in increasing order.
    pub fn switch_times(&self) -> Vec<f64> {
        let (a, b) = self.signals();
        let mut v: Vec<f64> = a
            .pulses()
            .iter()
            .chain(b.pulses())
            .flat_map(|p| p.switch_times())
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
pub struct IntegratorStep {
    /// Step `h` of RK4 and of the zero-order-hold control, s.
    pub dt: f64,
}

impl Default for IntegratorStep {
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

/// The unit of the scenario parameter at the TOML path `param` (`dsm.wn`:
/// `rad/s`), as the commented default states it, or `None` where it states
/// none.
pub fn unit_of(param: &str) -> Option<String> {
    let (table, key) = param.rsplit_once('.')?;
    let mut current = String::new();
    for line in DEFAULT_TOML.lines() {
        let code = line.split('#').next().unwrap_or("").trim();
        if let Some(name) = code.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
            current = name.trim().to_string();
        } else if current == table && code.split('=').next().map(str::trim) == Some(key) {
            // `what, unit; range LO to HI`: the unit ends the text before
            // the range.
            let comment = line.split_once('#')?.1.trim();
            let comment = comment.split(';').next().unwrap_or(comment);
            let unit = comment.rsplit_once(", ").map(|(_, u)| u)?;
            let unit = unit.split(" (").next().unwrap_or(unit).trim();
            return (!unit.is_empty()).then(|| unit.to_string());
        }
    }
    None
}

/// Every parameter of a run.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The vehicle.
    pub vehicle: Vehicle,
    /// The pitch program and horizon.
    pub program: PitchProgram,
    /// The unmatched disturbances.
    pub disturbances: Disturbances,
    /// The servo.
    pub servo: Servo,
    /// The rate gyro.
    pub gyro: Gyro,
    /// The integrator.
    pub integrator: IntegratorStep,
    /// The CSM autopilot.
    pub csm: Csm,
    /// The DSM autopilot.
    pub dsm: Dsm,
    /// Loss-of-control thresholds.
    pub loss: Loss,
    /// Dispersions of the truth model for Monte Carlo campaigns.
    pub dispersions: crate::dispersion::Dispersions,
}

/// Most integration steps of one flight (`program.horizon / integrator.dt`):
/// bounds the work of a run (about 10 s a flight at this size).
pub const MAX_STEPS: f64 = 1e8;

/// Most points of the nominal tables (`program.horizon / program.table_dt`):
/// bounds their memory (about 0.2 GB).
pub const MAX_TABLE_POINTS: f64 = 1e6;

/// Largest switching gain `rho` of either law (rad/s^2 for the CSM, rad
/// for the DSM): far beyond anything the servo's rate limit can follow, and
/// small enough that every product in the law stays finite.
pub const MAX_GAIN: f64 = 1e6;

/// The default scenario as commented TOML.
pub const DEFAULT_TOML: &str = include_str!("default_scenario.toml");

fn check(field: &str, v: f64, ok: bool, allowed: &str) -> Result<(), InputError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(InputError::field(field, v, allowed))
    }
}

/// `v` in `[lo, hi]`, the message stating the range in `unit`.
fn within(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), InputError> {
    check(
        field,
        v,
        v >= lo && v <= hi,
        &format!(
            "in [{lo:?}, {hi:?}]{}{unit}",
            if unit.is_empty() { "" } else { " " }
        ),
    )
}

/// `v` in `(0, hi]`, the message stating the range in `unit`.
fn positive_to(field: &str, v: f64, hi: f64, unit: &str) -> Result<(), InputError> {
    check(
        field,
        v,
        v > 0.0 && v <= hi,
        &format!("in (0, {hi:?}]{}{unit}", if unit.is_empty() { "" } else { " " }),
    )
}

/// The number of steps `step` makes of `span`, when it is a whole number
/// (to 1e-9 relative) of at least one: the one test of "a whole fraction"
/// behind every step, spacing and grid the tool accepts.
pub fn whole_steps(span: f64, step: f64) -> Option<usize> {
    let n = (span / step).round();
    (n >= 1.0 && (n * step - span).abs() <= 1e-9 * span).then_some(n as usize)
}

/// `step` divides `span` into a whole number of steps (to 1e-9 relative):
/// a step that does not is refused, never rounded behind the user's back.
fn divides(field: &str, step: f64, span_field: &str, span: f64) -> Result<(), InputError> {
    let n = (span / step).round();
    check(
        field,
        step,
        whole_steps(span, step).is_some(),
        &format!(
            "a whole fraction of {span_field} = {span:?} s (the nearest are {:?} and {:?} s)",
            span / n.max(1.0),
            span / (n + 1.0)
        ),
    )
}

impl Scenario {
    /// Parses TOML and validates.
    ///
    /// # Errors
    /// [`InputError`] naming the TOML path of the bad field.
    pub fn from_toml(text: &str) -> Result<Self, InputError> {
        Self::from_toml_named(text, "text")
    }

    /// Parses TOML read from `origin` (a file name, for messages) and
    /// validates.
    ///
    /// # Errors
    /// [`InputError::Parse`] naming `origin` and the key, or the first bad
    /// field.
    pub fn from_toml_named(text: &str, origin: &str) -> Result<Self, InputError> {
        let s: Scenario = toml::from_str(text).map_err(|e| InputError::parse(origin, Some(text), e))?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario parsed from `text` (reported as `origin`), not yet
    /// validated: fields it does not hold keep their defaults.
    ///
    /// # Errors
    /// [`InputError::Parse`] with the line, column and table of the error.
    pub fn parse_toml_named(text: &str, origin: &str) -> Result<Self, InputError> {
        toml::from_str(text).map_err(|e| InputError::parse(origin, Some(text), e))
    }

    /// The scenario with one parameter changed by `assignment`, `PATH=VALUE`
    /// (the option `--set`): `PATH` is the TOML path of the field
    /// (`dsm.wn`, `servo.tau`, `dsm.variant`), `VALUE` a TOML value (`8`,
    /// `1e-3`, `"b"`; a bare word is read as text). Not validated: the
    /// caller validates once every assignment is applied, and the message of
    /// a bad value names the field (`dsm.wn`).
    ///
    /// # Errors
    /// [`InputError::Option`] for an assignment without `=`, an unknown
    /// path (with the keys that exist there) or a table given a value;
    /// [`InputError::Parse`] for a value of the wrong type.
    pub fn with_set(&self, assignment: &str) -> Result<Self, InputError> {
        let (path, value) = assignment.split_once('=').ok_or_else(|| {
            InputError::option(
                "--set",
                &format!("{assignment:?}: give PATH=VALUE, for instance --set dsm.wn=8"),
            )
        })?;
        let (path, value) = (path.trim(), value.trim());
        // One value, on one line: a line break would let the TOML parser
        // read a second assignment, which would then be dropped.
        if assignment.chars().any(char::is_control) {
            return Err(InputError::option(
                "--set",
                &format!(
                    "{assignment:?} holds a line break or another control character; give one PATH=VALUE per --set"
                ),
            ));
        }
        let parsed = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
            Ok(mut t) if t.len() == 1 => t.remove("v"),
            Ok(_) => {
                return Err(InputError::option(
                    "--set",
                    &format!("{assignment:?}: VALUE must be one TOML value"),
                ))
            }
            Err(_) => None,
        }
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
        self.assign("--set", path, parsed, false)
    }

    /// The scenario with the field at the TOML path `path` replaced by
    /// `value` (an integer for a float field is taken as the float), not
    /// validated; `option` is the command-line option named in messages,
    /// and with `numeric` only a number may be replaced.
    ///
    /// # Errors
    /// [`InputError::Option`] for an unknown path (with the keys that exist
    /// there), a table given a value, or a field that is not a number when
    /// `numeric`; [`InputError::Parse`] for a value of the wrong type.
    pub fn assign(
        &self,
        option: &str,
        path: &str,
        value: toml::Value,
        numeric: bool,
    ) -> Result<Self, InputError> {
        let bad = |why: String| InputError::option(option, &why);
        let mut root = toml::Value::try_from(self).map_err(|e| {
            InputError::parse(
                &format!("serialised for {option}"),
                None,
                serde::de::Error::custom(e),
            )
        })?;
        let mut cur = &mut root;
        let mut walked = String::new();
        for key in path.split('.') {
            let here = if walked.is_empty() {
                "the scenario".to_string()
            } else {
                walked.clone()
            };
            let table = cur
                .as_table_mut()
                .ok_or_else(|| bad(format!("{path}: {here} is a value, not a table")))?;
            let keys: Vec<String> = table.keys().cloned().collect();
            cur = table.get_mut(key).ok_or_else(|| {
                bad(format!(
                    "{path}: {here} has no {key:?}; it has {}",
                    keys.join(", ")
                ))
            })?;
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(key);
        }
        if let Some(t) = cur.as_table() {
            let keys: Vec<&str> = t.keys().map(String::as_str).collect();
            return Err(bad(format!(
                "{path} is a table; set one of its keys: {}",
                keys.join(", ")
            )));
        }
        let is_number = matches!(cur, toml::Value::Float(_) | toml::Value::Integer(_));
        if numeric && !is_number {
            return Err(bad(format!(
                "{path} is not a number ({cur}); give a numeric parameter"
            )));
        }
        let shown = value.to_string();
        *cur = match (&*cur, value) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (_, v) => v,
        };
        root.try_into()
            .map_err(|e: toml::de::Error| InputError::parse(&format!("{option} {path}={shown}"), None, e))
    }

    /// Checks every field against its domain.
    ///
    /// # Errors
    /// [`InputError::Field`] for the first bad field.
    pub fn validate(&self) -> Result<(), InputError> {
        self.vehicle
            .validate()
            .map_err(|e| InputError::plant("vehicle.", "vehicle", e))?;
        let p = &self.program;
        check(
            "program.horizon",
            p.horizon,
            p.horizon > 0.0 && p.horizon <= self.vehicle.burn_time,
            &format!("in (0, vehicle.burn_time = {:?}] s", self.vehicle.burn_time),
        )?;
        positive_to("program.t_kick", p.t_kick, 1000.0, "s")?;
        positive_to("program.tau_kick", p.tau_kick, 1000.0, "s")?;
        within("program.q_kick_deg_s", p.q_kick_deg_s, -10.0, 10.0, "deg/s")?;
        within("program.theta0_deg", p.theta0_deg, 0.0, 90.0, "deg")?;
        positive_to("program.table_dt", p.table_dt, 0.1, "s")?;
        check(
            "program.table_dt",
            p.table_dt,
            p.table_dt <= p.horizon / 10.0,
            &format!("at most program.horizon / 10 = {:?} s", p.horizon / 10.0),
        )?;
        check(
            "program.table_dt",
            p.table_dt,
            p.horizon / p.table_dt <= MAX_TABLE_POINTS,
            &format!(
                "at least program.horizon / 1e6 = {:?} s (at most 1e6 table points)",
                p.horizon / MAX_TABLE_POINTS
            ),
        )?;
        divides("program.table_dt", p.table_dt, "program.horizon", p.horizon)?;
        let d = &self.disturbances;
        for (f, v) in [
            ("disturbances.f11_step", d.f11_step),
            ("disturbances.f11_gust", d.f11_gust),
        ] {
            within(f, v, -100.0, 100.0, "m/s^2 (10 g)")?;
        }
        for (f, v) in [
            ("disturbances.f12_step", d.f12_step),
            ("disturbances.f12_sine", d.f12_sine),
        ] {
            within(f, v, -10.0, 10.0, "rad/s^2")?;
        }
        for (f, v) in [
            ("disturbances.f11_step_start", d.f11_step_start),
            ("disturbances.f11_step_end", d.f11_step_end),
            ("disturbances.f11_gust_start", d.f11_gust_start),
            ("disturbances.f12_step_start", d.f12_step_start),
            ("disturbances.f12_step_end", d.f12_step_end),
            ("disturbances.f12_sine_start", d.f12_sine_start),
            ("disturbances.f12_sine_end", d.f12_sine_end),
        ] {
            within(f, v, -1e4, 1e4, "s")?;
        }
        for (f, end, start, sf) in [
            (
                "disturbances.f11_step_end",
                d.f11_step_end,
                d.f11_step_start,
                "f11_step_start",
            ),
            (
                "disturbances.f12_step_end",
                d.f12_step_end,
                d.f12_step_start,
                "f12_step_start",
            ),
            (
                "disturbances.f12_sine_end",
                d.f12_sine_end,
                d.f12_sine_start,
                "f12_sine_start",
            ),
        ] {
            check(
                f,
                end,
                end >= start,
                &format!("at least {sf} = {start:?} s (a window ends after it starts)"),
            )?;
        }
        positive_to("disturbances.f11_gust_duration", d.f11_gust_duration, 1e4, "s")?;
        positive_to("disturbances.f12_sine_period", d.f12_sine_period, 1e4, "s")?;
        within("servo.tau", self.servo.tau, 1e-3, 1.0, "s")?;
        positive_to(
            "servo.rate_limit_deg_s",
            self.servo.rate_limit_deg_s,
            1000.0,
            "deg/s",
        )?;
        positive_to("gyro.wn", self.gyro.wn, 1e4, "rad/s")?;
        positive_to("gyro.zeta", self.gyro.zeta, 5.0, "")?;
        // Explicit RK4 is stable for |h lambda| < 2.78 on the real axis; the
        // fastest modes are the gyro's (|lambda| = wn) and the servo's
        // (1/tau). Ask for a margin of two, and a step that resolves the
        // table grid.
        let fastest = self.gyro.wn.max(1.0 / self.servo.tau);
        let h = self.integrator.dt;
        check(
            "integrator.dt",
            h,
            h > 0.0 && h * fastest <= 1.4,
            &format!(
                "in (0, 1.4 / max(gyro.wn, 1/servo.tau) = {:?}] s (RK4's stability with a margin of two)",
                1.4 / fastest
            ),
        )?;
        check(
            "integrator.dt",
            h,
            h <= p.table_dt,
            &format!("at most program.table_dt = {:?} s", p.table_dt),
        )?;
        check(
            "integrator.dt",
            h,
            p.horizon / h <= MAX_STEPS,
            &format!(
                "at least program.horizon / 1e8 = {:?} s (at most 1e8 steps a flight)",
                p.horizon / MAX_STEPS
            ),
        )?;
        divides("integrator.dt", h, "program.horizon", p.horizon)?;
        positive_to("csm.k", self.csm.k, 100.0, "1/s")?;
        within("csm.rho", self.csm.rho, 0.0, MAX_GAIN, "rad/s^2")?;
        positive_to("csm.eps", self.csm.eps, 10.0, "rad/s")?;
        positive_to("dsm.wn", self.dsm.wn, 200.0, "rad/s")?;
        within("dsm.rho", self.dsm.rho, 0.0, MAX_GAIN, "rad")?;
        positive_to("dsm.eps", self.dsm.eps, 1.0, "rad")?;
        within("dsm.max_cond", self.dsm.max_cond, 1.0, 1e16, "")?;
        positive_to("loss.theta_e_max_deg", self.loss.theta_e_max_deg, 180.0, "deg")?;
        positive_to("loss.alpha_max_deg", self.loss.alpha_max_deg, 90.0, "deg")?;
        within("loss.alpha_min_speed", self.loss.alpha_min_speed, 0.0, 1e4, "m/s")?;
        self.dispersions.validate()
    }
}
