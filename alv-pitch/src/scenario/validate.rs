//! The domain of every scenario field, checked once, naming the field.

use super::{Scenario, MAX_GAIN, MAX_STEPS, MAX_TABLE_POINTS};
use crate::error::{Allowed, InputError};

fn check(field: &'static str, v: f64, ok: bool, allowed: impl Into<Allowed>) -> Result<(), InputError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(InputError::field(field, v, allowed))
    }
}

/// `v` in `[lo, hi]` (in `unit`).
fn within(field: &'static str, v: f64, lo: f64, hi: f64, unit: &'static str) -> Result<(), InputError> {
    check(field, v, v >= lo && v <= hi, Allowed::Within { lo, hi, unit })
}

/// `v` in `(0, hi]` (in `unit`).
fn positive_to(field: &'static str, v: f64, hi: f64, unit: &'static str) -> Result<(), InputError> {
    check(field, v, v > 0.0 && v <= hi, Allowed::PositiveTo { hi, unit })
}

/// `step` divides `span` into a whole number of steps (to 1e-9 relative,
/// the framework's [`vsc_core::sim::whole_steps`]): a step that does not is
/// refused, never rounded behind the user's back.
fn divides(field: &'static str, step: f64, span_field: &'static str, span: f64) -> Result<(), InputError> {
    check(
        field,
        step,
        vsc_core::sim::whole_steps(span, step).is_some(),
        Allowed::WholeFraction {
            of: span_field,
            span,
            nearest: vsc_core::sim::nearest_steps(span, step),
        },
    )
}

impl Scenario {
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
            p.horizon >= 0.1 && p.horizon <= self.vehicle.burn_time,
            Allowed::bound("in [0.1, vehicle.burn_time = ", self.vehicle.burn_time, "] s"),
        )?;
        positive_to("program.t_kick", p.t_kick, 1000.0, "s")?;
        within("program.tau_kick", p.tau_kick, 0.1, 1000.0, "s")?;
        within("program.q_kick_deg_s", p.q_kick_deg_s, -10.0, 10.0, "deg/s")?;
        within("program.theta0_deg", p.theta0_deg, 0.0, 90.0, "deg")?;
        positive_to("program.table_dt", p.table_dt, 0.1, "s")?;
        check(
            "program.table_dt",
            p.table_dt,
            p.table_dt <= p.horizon / 10.0,
            Allowed::bound("at most program.horizon / 10 = ", p.horizon / 10.0, " s"),
        )?;
        check(
            "program.table_dt",
            p.table_dt,
            p.horizon / p.table_dt <= MAX_TABLE_POINTS,
            Allowed::bound(
                "at least program.horizon / 1e6 = ",
                p.horizon / MAX_TABLE_POINTS,
                " s (at most 1e6 table points)",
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
                "at least f11_step_start = ",
            ),
            (
                "disturbances.f12_step_end",
                d.f12_step_end,
                d.f12_step_start,
                "at least f12_step_start = ",
            ),
            (
                "disturbances.f12_sine_end",
                d.f12_sine_end,
                d.f12_sine_start,
                "at least f12_sine_start = ",
            ),
        ] {
            check(
                f,
                end,
                end >= start,
                Allowed::bound(sf, start, " s (a window ends after it starts)"),
            )?;
        }
        within(
            "disturbances.f11_gust_duration",
            d.f11_gust_duration,
            0.01,
            1e4,
            "s",
        )?;
        within("disturbances.f12_sine_period", d.f12_sine_period, 0.01, 1e4, "s")?;
        within("servo.tau", self.servo.tau, 1e-3, 1.0, "s")?;
        within(
            "servo.rate_limit_deg_s",
            self.servo.rate_limit_deg_s,
            0.1,
            1000.0,
            "deg/s",
        )?;
        within("gyro.wn", self.gyro.wn, 1.0, 1e4, "rad/s")?;
        within("gyro.zeta", self.gyro.zeta, 0.01, 5.0, "")?;
        // Explicit RK4 is stable for |h lambda| < 2.78 on the real axis; the
        // fastest modes are the gyro's (|lambda| = wn when zeta <= 1, its
        // fast real root when overdamped) and the servo's (1/tau). The
        // framework's check, which the Python module's loops use too: a
        // margin of two.
        let fastest =
            vsc_plants::sensor::fastest_rate(self.gyro.wn, self.gyro.zeta).max(1.0 / self.servo.tau);
        let h = self.integrator.dt;
        check(
            "integrator.dt",
            h,
            h > 0.0 && vsc_core::sim::check_rk4_step(h, &[fastest]).is_ok(),
            Allowed::bound(
                "in (0, 1.4 / max(the gyro's fastest mode, 1/servo.tau) = ",
                vsc_core::sim::RK4_STEP_BOUND / fastest,
                "] s (RK4's stability with a margin of two)",
            ),
        )?;
        check(
            "integrator.dt",
            h,
            h <= p.table_dt,
            Allowed::bound("at most program.table_dt = ", p.table_dt, " s"),
        )?;
        check(
            "integrator.dt",
            h,
            p.horizon / h <= MAX_STEPS,
            Allowed::bound(
                "at least program.horizon / 1e8 = ",
                p.horizon / MAX_STEPS,
                " s (at most 1e8 steps a flight)",
            ),
        )?;
        divides("integrator.dt", h, "program.horizon", p.horizon)?;
        within("csm.k", self.csm.k, 1e-3, 100.0, "1/s")?;
        within("csm.rho", self.csm.rho, 0.0, MAX_GAIN, "rad/s^2")?;
        within("csm.eps", self.csm.eps, 1e-6, 10.0, "rad/s")?;
        within("dsm.wn", self.dsm.wn, 0.1, 200.0, "rad/s")?;
        within("dsm.rho", self.dsm.rho, 0.0, MAX_GAIN, "rad")?;
        within("dsm.eps", self.dsm.eps, 1e-6, 1.0, "rad")?;
        within("dsm.max_cond", self.dsm.max_cond, 1.0, 1e16, "")?;
        within(
            "loss.theta_e_max_deg",
            self.loss.theta_e_max_deg,
            1e-4,
            180.0,
            "deg",
        )?;
        within("loss.alpha_max_deg", self.loss.alpha_max_deg, 1e-4, 90.0, "deg")?;
        within("loss.alpha_min_speed", self.loss.alpha_min_speed, 0.0, 1e4, "m/s")?;
        self.dispersions.validate()
    }
}
