//! The closed loop of the study, its runs and their metrics.
//!
//! The truth model (spec section 5) is integrated with RK4 at step `h`, the
//! autopilot's command held over each step:
//!
//! ```text
//!     v_z'   = Z_v v_z + Z_q q + Z_theta theta + Z_delta delta + c + f11
//!     q'     = M_vz v_z + M_q q + M_delta delta + f12
//!     theta' = q
//!     delta' = clamp((delta_c - delta)/tau_s, -r_max, r_max)          (servo, eq. 16)
//!     q_m''  = wg^2 (q - q_m) - 2 zeta wg q_m'                         (gyro, eq. 17)
//!     z'     = compensator states (DSM only)
//! ```
//!
//! with the coefficients interpolated at every RK4 stage.

use nalgebra::SVector;
use serde::Serialize;
use vsc_core::sim::{zoh_step, ClosedLoop, Recorder, Rk4};
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::launch::Nominal;
use vsc_plants::sensor::SecondOrderSensor;

use crate::autopilot::{idx, Autopilot, CsmAutopilot, DsmAutopilot, Sample, NX};
use crate::error::InputError;
use crate::scenario::{Disturbances, Scenario};

/// Which autopilot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// Conventional sliding manifold.
    Csm,
    /// Dynamic sliding manifold.
    Dsm,
}

impl Law {
    /// `"csm"` or `"dsm"`.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Csm => "csm",
            Law::Dsm => "dsm",
        }
    }
}

/// A validated scenario with its nominal flight.
#[derive(Clone, Debug)]
pub struct Study {
    /// The scenario.
    pub scenario: Scenario,
    /// The nominal flight and coefficient schedule.
    pub nominal: Nominal,
}

impl Study {
    /// Validates the scenario and computes the nominal flight.
    ///
    /// # Errors
    /// [`InputError`] for a bad scenario.
    pub fn new(scenario: Scenario) -> Result<Self, InputError> {
        scenario.validate()?;
        let nominal = Nominal::compute(&scenario.vehicle, &scenario.program)
            .map_err(|e| InputError::Other(e.to_string()))?;
        Ok(Self { scenario, nominal })
    }

    /// The CSM autopilot of the scenario.
    pub fn csm(&self) -> CsmAutopilot {
        CsmAutopilot::new(&self.scenario.csm)
    }

    /// The DSM autopilot of the scenario.
    ///
    /// # Errors
    /// [`InputError`] when no good design exists.
    pub fn dsm(&self) -> Result<DsmAutopilot, InputError> {
        DsmAutopilot::new(&self.scenario.dsm, self.scenario.servo.tau, &self.nominal)
    }

    /// The closed loop with autopilot `ap` on the nominal truth.
    pub fn closed_loop<A: Autopilot>(&self, ap: A) -> AlvLoop<'_, A> {
        self.closed_loop_against(ap, None)
    }

    /// The closed loop with autopilot `ap` on `truth` (the nominal when `None`).
    /// The autopilot always reads the nominal coefficients and command.
    pub fn closed_loop_against<'a, A: Autopilot>(
        &'a self,
        ap: A,
        truth: Option<&'a Truth>,
    ) -> AlvLoop<'a, A> {
        let s = &self.scenario;
        let (nominal, servo, disturbances) = match truth {
            Some(t) => (&t.nominal, t.servo, t.disturbances),
            None => (&self.nominal, s.servo, s.disturbances),
        };
        AlvLoop {
            truth: nominal,
            reference: &self.nominal,
            disturbances,
            servo: FirstOrderActuator::new(servo.tau, servo.rate_limit_deg_s.to_radians()),
            gyro: SecondOrderSensor {
                wn: s.gyro.wn,
                zeta: s.gyro.zeta,
            },
            autopilot: ap,
        }
    }

    /// The truth model of a (dispersed) scenario, against which this
    /// study's autopilots can fly.
    ///
    /// # Errors
    /// [`InputError`] when the truth scenario is not valid.
    pub fn truth(&self, truth: &Scenario) -> Result<Truth, InputError> {
        truth.validate()?;
        let nominal =
            Nominal::compute(&truth.vehicle, &truth.program).map_err(|e| InputError::Other(e.to_string()))?;
        Ok(Truth {
            nominal,
            servo: truth.servo,
            disturbances: truth.disturbances,
        })
    }

    /// Runs one law against a truth model.
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn simulate_against(&self, law: Law, every: usize, truth: &Truth) -> Result<Run, InputError> {
        Ok(match law {
            Law::Csm => self.run_against(law, self.csm(), every, Some(truth)),
            Law::Dsm => self.run_against(law, self.dsm()?, every, Some(truth)),
        })
    }

    /// The initial state: at rest on the pad, `theta = theta0`.
    pub fn initial_state(&self) -> SVector<f64, NX> {
        let mut x = SVector::<f64, NX>::zeros();
        x[idx::THETA] = self.scenario.program.theta0_deg.to_radians();
        x
    }

    /// Runs one law over the horizon, recording every `every`-th step
    /// (`0` records nothing).
    ///
    /// # Errors
    /// [`InputError`] when the DSM has no good design.
    pub fn simulate(&self, law: Law, every: usize) -> Result<Run, InputError> {
        Ok(match law {
            Law::Csm => self.run(law, self.csm(), every),
            Law::Dsm => self.run(law, self.dsm()?, every),
        })
    }

    /// Runs a given autopilot on the nominal truth.
    pub fn run<A: Autopilot>(&self, law: Law, ap: A, every: usize) -> Run {
        self.run_against(law, ap, every, None)
    }

    /// Runs a given autopilot against `truth` (the nominal when `None`).
    pub fn run_against<A: Autopilot>(&self, law: Law, ap: A, every: usize, truth: Option<&Truth>) -> Run {
        let h = self.scenario.integrator.dt;
        let n = (self.scenario.program.horizon / h).round() as usize;
        let mut sys = self.closed_loop_against(ap, truth);
        let mut x = self.initial_state();
        let mut acc = Accumulator::new(&self.scenario, sys.autopilot.boundary_layer());
        let mut trace = (every > 0).then(|| Recorder::new(trace_columns(law), n / every + 2));
        let mut lost_at = None;
        let mut row = [0.0; 20];
        let mut s0 = sys.stage(0.0);
        for k in 0..=n {
            let t = s0.t;
            let (model, cmd) = (s0.model, s0.cmd);
            let delta_c = sys.control_with(t, &x, h, &model, &cmd);
            let (f11, f12) = s0.f;
            let v = s0.coeffs.zq;
            let obs = Observation {
                t,
                theta_e: cmd.theta - x[idx::THETA],
                q_e: cmd.q - x[idx::QM],
                delta: x[idx::DELTA],
                delta_c,
                alpha: if v > 0.0 { x[idx::VZ] / v } else { 0.0 },
                speed: v,
                sigma: sys.autopilot.sigma(),
                rate_limited: sys.servo.is_rate_limited(x[idx::DELTA], delta_c),
            };
            let finite = x.iter().all(|v| v.is_finite()) && delta_c.is_finite();
            if !finite || acc.lost(&obs) {
                lost_at = Some(t);
                break;
            }
            acc.add(&obs, h);
            if let Some(tr) = trace.as_mut() {
                if k % every == 0 {
                    let vals = [
                        t,
                        cmd.theta,
                        x[idx::THETA],
                        cmd.q,
                        x[idx::Q],
                        x[idx::QM],
                        x[idx::VZ],
                        obs.alpha,
                        obs.delta,
                        delta_c,
                        obs.theta_e,
                        obs.q_e,
                        obs.sigma,
                        f11,
                        f12,
                    ];
                    row[..15].copy_from_slice(&vals);
                    let mut w = 15;
                    if let Some(d) = sys.autopilot.design() {
                        let [a1, a2, a3, b2] = crate::autopilot::w_indices(&d.current.w);
                        row[15..20].copy_from_slice(&[a1, a2, a3, b2, d.current.free[0]]);
                        w = 20;
                    }
                    tr.push(&row[..w]);
                }
            }
            if k == n {
                break;
            }
            // The held command is the one just computed; the integrator
            // step does not call the autopilot again.
            let s1 = sys.stage((k + 1) as f64 * h);
            x = sys.rk4_staged(&s0, &s1, &x, delta_c);
            s0 = s1;
        }
        let held = sys.autopilot.design().map_or(0, |d| d.held_steps);
        Run {
            metrics: acc.finish(law, lost_at, held),
            trace,
        }
    }
}

/// The names of the trace columns of a law.
pub fn trace_columns(law: Law) -> Vec<&'static str> {
    let mut v = vec![
        "t", "theta_c", "theta", "q_c", "q", "q_m", "vz", "alpha", "delta", "delta_c", "theta_e", "q_e",
        "sigma", "f11", "f12",
    ];
    if law == Law::Dsm {
        v.extend(["a1", "a2", "a3", "b2", "p"]);
    }
    v
}

/// A truth model: its own flight and coefficients, servo and disturbances.
#[derive(Clone, Debug)]
pub struct Truth {
    /// The truth vehicle's flight and coefficients.
    pub nominal: Nominal,
    /// The truth servo.
    pub servo: crate::scenario::Servo,
    /// The truth disturbances.
    pub disturbances: Disturbances,
}

/// The ALV pitch loop with an autopilot.
#[derive(Clone, Debug)]
pub struct AlvLoop<'a, A> {
    /// The truth flight, whose coefficients drive the plant.
    pub truth: &'a Nominal,
    /// The nominal flight, whose coefficients and command the autopilot reads.
    pub reference: &'a Nominal,
    /// The disturbances.
    pub disturbances: Disturbances,
    /// The servo.
    pub servo: FirstOrderActuator,
    /// The gyro.
    pub gyro: SecondOrderSensor,
    /// The autopilot.
    pub autopilot: A,
}

/// Everything the loop reads from the schedule at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Stage {
    /// Time, s.
    pub t: f64,
    /// Truth coefficients (the plant's).
    pub coeffs: vsc_plants::launch::PitchCoefficients,
    /// Nominal coefficients (the autopilot's).
    pub model: vsc_plants::launch::PitchCoefficients,
    /// Command.
    pub cmd: vsc_plants::launch::Command,
    /// `(f11, f12)`.
    pub f: (f64, f64),
}

impl<A: Autopilot> AlvLoop<'_, A> {
    /// The schedule at `t`.
    #[inline]
    pub fn stage(&self, t: f64) -> Stage {
        let (model, cmd) = self.reference.sample(t);
        let coeffs = if std::ptr::eq(self.truth, self.reference) {
            model
        } else {
            self.truth.coefficients(t)
        };
        Stage {
            t,
            coeffs,
            model,
            cmd,
            f: self.disturbances.at(t),
        }
    }

    /// The closed-loop derivative with the schedule already evaluated.
    #[inline]
    pub fn derivative_at(&self, st: &Stage, x: &SVector<f64, NX>, delta_c: f64) -> SVector<f64, NX> {
        let c = &st.coeffs;
        let (f11, f12) = st.f;
        let (vz, q, th, de) = (x[idx::VZ], x[idx::Q], x[idx::THETA], x[idx::DELTA]);
        let g = self.gyro.derivative(x[idx::QM], x[idx::QMD], q);
        let z = self.autopilot.z_rate(x, &st.cmd);
        SVector::<f64, NX>::from([
            c.zv * vz + c.zq * q + c.ztheta * th + c.zdelta * de + c.c + f11,
            c.mvz * vz + c.mq * q + c.mdelta * de + f12,
            q,
            self.servo.rate(de, delta_c),
            g[0],
            g[1],
            z[0],
            z[1],
        ])
    }

    /// One RK4 step with `delta_c` held, from the schedule at the start
    /// (`s0`) and the end (`s1`) of the step; the midpoint is evaluated
    /// once for both middle stages. The caller carries `s1` into the next
    /// step as its `s0`.
    #[inline]
    pub fn rk4_staged(&self, s0: &Stage, s1: &Stage, x: &SVector<f64, NX>, delta_c: f64) -> SVector<f64, NX> {
        let h = s1.t - s0.t;
        let h2 = 0.5 * h;
        let sm = self.stage(s0.t + h2);
        let k1 = self.derivative_at(s0, x, delta_c);
        let k2 = self.derivative_at(&sm, &(x + k1 * h2), delta_c);
        let k3 = self.derivative_at(&sm, &(x + k2 * h2), delta_c);
        let k4 = self.derivative_at(s1, &(x + k3 * h), delta_c);
        x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    }

    /// The command at `t` for already interpolated coefficients and command.
    #[inline]
    pub fn control_with(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        h: f64,
        coeffs: &vsc_plants::launch::PitchCoefficients,
        cmd: &vsc_plants::launch::Command,
    ) -> f64 {
        self.autopilot.command(&Sample { t, x, coeffs, cmd, h })
    }
}

impl<A: Autopilot> ClosedLoop<NX> for AlvLoop<'_, A> {
    type Control = f64;

    #[inline]
    fn control(&mut self, t: f64, x: &SVector<f64, NX>, h: f64) -> f64 {
        let (model, cmd) = self.reference.sample(t);
        self.control_with(t, x, h, &model, &cmd)
    }

    #[inline]
    fn derivative(&self, t: f64, x: &SVector<f64, NX>, delta_c: &f64) -> SVector<f64, NX> {
        self.derivative_at(&self.stage(t), x, *delta_c)
    }
}

/// One zero-order-hold step through the generic loop interface (for
/// benchmarks and users who drive the loop themselves).
pub fn step<A: Autopilot>(
    sys: &mut AlvLoop<'_, A>,
    t: f64,
    x: &SVector<f64, NX>,
    h: f64,
) -> (SVector<f64, NX>, f64) {
    zoh_step(sys, &Rk4, t, x, h)
}

/// What the metrics see of one step.
#[derive(Clone, Copy, Debug)]
struct Observation {
    t: f64,
    theta_e: f64,
    q_e: f64,
    delta: f64,
    delta_c: f64,
    alpha: f64,
    speed: f64,
    sigma: f64,
    rate_limited: bool,
}

/// The metrics of one run (spec section 8 and 9).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// `"csm"` or `"dsm"`.
    pub law: &'static str,
    /// Whether the run reached the horizon.
    pub completed: bool,
    /// When control was lost, s.
    pub lost_at: Option<f64>,
    /// max |theta_e|, deg.
    pub max_abs_theta_e_deg: f64,
    /// RMS of theta_e, deg.
    pub rms_theta_e_deg: f64,
    /// max |q_e|, deg/s.
    pub max_abs_q_e_deg_s: f64,
    /// Integral of t |theta_e| dt, rad s^2.
    pub itae_theta_e: f64,
    /// max |delta|, deg.
    pub max_abs_delta_deg: f64,
    /// max |alpha| = max |v_z / V| where V > the loss speed, deg.
    pub max_abs_alpha_deg: f64,
    /// Total variation of delta_c, deg.
    pub tv_delta_c_deg: f64,
    /// Control steps at which the DSM held its design.
    pub held_steps: u64,
    /// Steps taken.
    pub steps: u64,
    /// Switchings of the sliding variable: sign changes counted with a
    /// hysteresis of 1 % of the boundary layer (`sigma` going from above
    /// `+eps/100` to below `-eps/100` or back), so that rounding-level
    /// wiggles around zero do not count (without it the count moved by 6 %
    /// when the design changed by one ulp).
    pub sigma_sign_changes: u64,
    /// Steps at which the servo ran at its rate limit.
    pub rate_limited_steps: u64,
}

impl Metrics {
    /// The CSV columns of [`Metrics::csv_fields`].
    pub const CSV_COLUMNS: [&'static str; 10] = [
        "completed",
        "lost_at",
        "max_abs_theta_e_deg",
        "rms_theta_e_deg",
        "max_abs_q_e_deg_s",
        "itae_theta_e",
        "max_abs_delta_deg",
        "max_abs_alpha_deg",
        "tv_delta_c_deg",
        "held_steps",
    ];

    /// The metrics as CSV fields (no newline), floats in shortest round-trip form and an
    /// empty `lost_at` for a completed run.
    pub fn csv_fields(&self) -> String {
        let lost = self.lost_at.map(|t| format!("{t:?}")).unwrap_or_default();
        let mut s = format!("{},{lost},", self.completed);
        crate::output::push_row(
            &mut s,
            &[
                self.max_abs_theta_e_deg,
                self.rms_theta_e_deg,
                self.max_abs_q_e_deg_s,
                self.itae_theta_e,
                self.max_abs_delta_deg,
                self.max_abs_alpha_deg,
                self.tv_delta_c_deg,
                self.held_steps as f64,
            ],
        );
        s.pop();
        s
    }
}

#[derive(Clone, Debug)]
struct Accumulator {
    max_te: f64,
    sum_te2: f64,
    max_qe: f64,
    itae: f64,
    max_delta: f64,
    max_alpha: f64,
    tv: f64,
    last_dc: Option<f64>,
    last_side: f64,
    band: f64,
    sign_changes: u64,
    steps: u64,
    rate_limited: u64,
    theta_e_max: f64,
    alpha_max: f64,
    alpha_speed: f64,
}

impl Accumulator {
    fn new(s: &Scenario, layer: f64) -> Self {
        Self {
            max_te: 0.0,
            sum_te2: 0.0,
            max_qe: 0.0,
            itae: 0.0,
            max_delta: 0.0,
            max_alpha: 0.0,
            tv: 0.0,
            last_dc: None,
            last_side: 0.0,
            band: 0.01 * layer,
            sign_changes: 0,
            steps: 0,
            rate_limited: 0,
            theta_e_max: s.loss.theta_e_max_deg.to_radians(),
            alpha_max: s.loss.alpha_max_deg.to_radians(),
            alpha_speed: s.loss.alpha_min_speed,
        }
    }

    fn lost(&self, o: &Observation) -> bool {
        o.theta_e.abs() > self.theta_e_max || (o.speed > self.alpha_speed && o.alpha.abs() > self.alpha_max)
    }

    fn add(&mut self, o: &Observation, h: f64) {
        self.max_te = self.max_te.max(o.theta_e.abs());
        self.sum_te2 += o.theta_e * o.theta_e;
        self.max_qe = self.max_qe.max(o.q_e.abs());
        self.itae += o.t * o.theta_e.abs() * h;
        self.max_delta = self.max_delta.max(o.delta.abs());
        if o.speed > self.alpha_speed {
            self.max_alpha = self.max_alpha.max(o.alpha.abs());
        }
        if let Some(l) = self.last_dc {
            self.tv += (o.delta_c - l).abs();
        }
        self.last_dc = Some(o.delta_c);
        if o.sigma.abs() > self.band {
            let side = o.sigma.signum();
            if self.last_side != 0.0 && side != self.last_side {
                self.sign_changes += 1;
            }
            self.last_side = side;
        }
        self.rate_limited += u64::from(o.rate_limited);
        self.steps += 1;
    }

    fn finish(&self, law: Law, lost_at: Option<f64>, held: u64) -> Metrics {
        let n = self.steps.max(1) as f64;
        Metrics {
            law: law.name(),
            completed: lost_at.is_none(),
            lost_at,
            max_abs_theta_e_deg: self.max_te.to_degrees(),
            rms_theta_e_deg: (self.sum_te2 / n).sqrt().to_degrees(),
            max_abs_q_e_deg_s: self.max_qe.to_degrees(),
            itae_theta_e: self.itae,
            max_abs_delta_deg: self.max_delta.to_degrees(),
            max_abs_alpha_deg: self.max_alpha.to_degrees(),
            tv_delta_c_deg: self.tv.to_degrees(),
            held_steps: held,
            steps: self.steps,
            sigma_sign_changes: self.sign_changes,
            rate_limited_steps: self.rate_limited,
        }
    }
}

/// The result of one run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Its metrics.
    pub metrics: Metrics,
    /// Its trace, if recorded.
    pub trace: Option<Recorder>,
}
