//! The pitch-plane launch-vehicle model: vehicle data, nominal trajectory
//! and pitch program, and the time-varying pitch coefficients.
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

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use crate::atmosphere::{Us76, G0};
use crate::table::{Lerp, Table1, UniformSeries};
use crate::PlantError;

/// A launch vehicle for atmospheric pitch-plane flight.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Vehicle {
    /// Lift-off mass, kg.
    pub mass0: f64,
    /// Propellant mass, kg.
    pub propellant: f64,
    /// Burn time at constant rate, s.
    pub burn_time: f64,
    /// Vacuum thrust, N.
    pub thrust_vac: f64,
    /// Nozzle exit area, m^2.
    pub exit_area: f64,
    /// Length, m.
    pub length: f64,
    /// Reference diameter, m.
    pub diameter: f64,
    /// Centre of mass from the nose at lift-off, m.
    pub x_cg0: f64,
    /// Centre of mass from the nose at burn-out, m.
    pub x_cg1: f64,
    /// Pitch inertia at lift-off, kg m^2.
    pub inertia0: f64,
    /// Pitch inertia at burn-out, kg m^2.
    pub inertia1: f64,
    /// Gimbal station from the nose, m.
    pub x_gimbal: f64,
    /// Nozzle exit station from the nose, m.
    pub x_exit: f64,
    /// Normal-force slope against Mach, per rad.
    pub cn_alpha: Table1,
    /// Centre of pressure from the nose against Mach, m.
    pub x_cp: Table1,
    /// Drag coefficient against Mach.
    pub cd: Table1,
    /// Pitch damping derivative `Cmq` (per rad, on `q d / (2 V)`).
    pub cmq: f64,
}

fn table(points: &[[f64; 2]]) -> Table1 {
    Table1::new(points).expect("built-in table is valid")
}

impl Default for Vehicle {
    /// The generic single-stage vehicle "ALV-1" of the reproduction spec.
    fn default() -> Self {
        Self {
            mass0: 50_000.0,
            propellant: 36_000.0,
            burn_time: 110.0,
            thrust_vac: 0.85e6,
            exit_area: 0.98,
            length: 30.0,
            diameter: 2.0,
            x_cg0: 17.0,
            x_cg1: 14.0,
            inertia0: 3.9e6,
            inertia1: 1.1e6,
            x_gimbal: 29.0,
            x_exit: 30.0,
            cn_alpha: table(&[
                [0.0, 2.2],
                [0.6, 2.2],
                [1.0, 2.6],
                [1.3, 3.0],
                [2.0, 2.6],
                [3.5, 2.3],
            ]),
            x_cp: table(&[[0.0, 8.0], [0.8, 8.0], [1.2, 9.5], [3.0, 11.0]]),
            cd: table(&[[0.0, 0.30], [0.6, 0.30], [1.1, 0.55], [2.0, 0.45], [4.0, 0.30]]),
            cmq: -20.0,
        }
    }
}

/// Mass properties at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassState {
    /// Mass, kg.
    pub mass: f64,
    /// Mass flow, kg/s (zero after burn-out).
    pub mdot: f64,
    /// Centre of mass from the nose, m.
    pub x_cg: f64,
    /// Pitch inertia, kg m^2.
    pub inertia: f64,
}

fn positive(field: &'static str, v: f64) -> Result<(), PlantError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PlantError::Field {
            field,
            value: v,
            allowed: "a finite number > 0",
        })
    }
}

impl Vehicle {
    /// Reference area `pi d^2 / 4`, m^2.
    pub fn s_ref(&self) -> f64 {
        core::f64::consts::PI * self.diameter * self.diameter / 4.0
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`PlantError::Field`] naming the first bad field (its name in the
    /// struct and in TOML).
    pub fn validate(&self) -> Result<(), PlantError> {
        for (f, v) in [
            ("mass0", self.mass0),
            ("propellant", self.propellant),
            ("burn_time", self.burn_time),
            ("thrust_vac", self.thrust_vac),
            ("length", self.length),
            ("diameter", self.diameter),
            ("x_cg0", self.x_cg0),
            ("x_cg1", self.x_cg1),
            ("inertia0", self.inertia0),
            ("inertia1", self.inertia1),
            ("x_gimbal", self.x_gimbal),
            ("x_exit", self.x_exit),
        ] {
            positive(f, v)?;
        }
        if !(self.exit_area.is_finite() && self.exit_area >= 0.0) {
            return Err(PlantError::Field {
                field: "exit_area",
                value: self.exit_area,
                allowed: "a finite number >= 0",
            });
        }
        if self.propellant >= self.mass0 {
            return Err(PlantError::Field {
                field: "propellant",
                value: self.propellant,
                allowed: "less than mass0",
            });
        }
        if !self.cmq.is_finite() || self.cmq > 0.0 {
            return Err(PlantError::Field {
                field: "cmq",
                value: self.cmq,
                allowed: "a finite number <= 0 (damping)",
            });
        }
        for (f, v) in [
            ("x_cg0", self.x_cg0),
            ("x_cg1", self.x_cg1),
            ("x_gimbal", self.x_gimbal),
            ("x_exit", self.x_exit),
        ] {
            if v > self.length {
                return Err(PlantError::Field {
                    field: f,
                    value: v,
                    allowed: "a station within the vehicle length",
                });
            }
        }
        if self.x_gimbal <= self.x_cg0.max(self.x_cg1) {
            return Err(PlantError::Field {
                field: "x_gimbal",
                value: self.x_gimbal,
                allowed: "aft of the centre of mass (larger than x_cg0 and x_cg1)",
            });
        }
        Ok(())
    }

    /// Mass properties at time `t` (s): propellant burnt at a constant rate,
    /// centre of mass and inertia linear in the propellant burnt.
    pub fn mass_state(&self, t: f64) -> MassState {
        let mdot_nom = self.propellant / self.burn_time;
        let burnt = (mdot_nom * t.max(0.0)).min(self.propellant);
        let f = burnt / self.propellant;
        MassState {
            mass: self.mass0 - burnt,
            mdot: if t < self.burn_time { mdot_nom } else { 0.0 },
            x_cg: self.x_cg0 + (self.x_cg1 - self.x_cg0) * f,
            inertia: self.inertia0 + (self.inertia1 - self.inertia0) * f,
        }
    }

    /// Thrust at ambient pressure `p` (Pa), N; zero after burn-out.
    pub fn thrust(&self, t: f64, p: f64) -> f64 {
        if t < self.burn_time {
            (self.thrust_vac - p * self.exit_area).max(0.0)
        } else {
            0.0
        }
    }
}

/// The pitch-over program.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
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

/// The time-varying pitch coefficients at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PitchCoefficients {
    /// `Z_v`, 1/s.
    pub zv: f64,
    /// `Z_q`, m/s.
    pub zq: f64,
    /// `Z_theta`, m/s^2.
    pub ztheta: f64,
    /// `Z_delta`, m/s^2.
    pub zdelta: f64,
    /// `M_vz`, 1/(m s).
    pub mvz: f64,
    /// `M_q`, 1/s.
    pub mq: f64,
    /// `M_delta`, 1/s^2.
    pub mdelta: f64,
    /// Gravity term `c`, m/s^2.
    pub c: f64,
}

impl Lerp for PitchCoefficients {
    #[inline]
    fn lerp(&self, o: &Self, f: f64) -> Self {
        Self {
            zv: self.zv.lerp(&o.zv, f),
            zq: self.zq.lerp(&o.zq, f),
            ztheta: self.ztheta.lerp(&o.ztheta, f),
            zdelta: self.zdelta.lerp(&o.zdelta, f),
            mvz: self.mvz.lerp(&o.mvz, f),
            mq: self.mq.lerp(&o.mq, f),
            mdelta: self.mdelta.lerp(&o.mdelta, f),
            c: self.c.lerp(&o.c, f),
        }
    }
}

/// The nominal state at one grid instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NominalPoint {
    /// Time, s.
    pub t: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Altitude, m.
    pub h: f64,
    /// Down-range distance, m.
    pub x: f64,
    /// Mach number.
    pub mach: f64,
    /// Dynamic pressure, Pa.
    pub qbar: f64,
    /// Commanded (nominal) pitch attitude, rad.
    pub theta_c: f64,
    /// Commanded pitch rate, rad/s.
    pub q_c: f64,
    /// Its time derivative, rad/s^2.
    pub qdot_c: f64,
    /// Thrust, N.
    pub thrust: f64,
    /// Mass, kg.
    pub mass: f64,
    /// The pitch coefficients.
    pub coeffs: PitchCoefficients,
}

/// The program and the coefficients on a uniform time grid.
#[derive(Clone, Debug)]
pub struct Nominal {
    points: Vec<NominalPoint>,
    coeffs: UniformSeries<PitchCoefficients>,
    dt: f64,
}

/// The reference of the pitch loop at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// `theta_c`, rad.
    pub theta: f64,
    /// `q_c`, rad/s.
    pub q: f64,
    /// `q_c'`, rad/s^2.
    pub qdot: f64,
}

struct Flight<'a> {
    vehicle: &'a Vehicle,
    program: &'a PitchProgram,
    atm: Us76,
}

/// `(q_c, q_c')` of the program at `t` for nominal state `(V, theta)` with
/// `V' = vdot`.
fn program_rate(p: &PitchProgram, t: f64, v: f64, theta: f64, vdot: f64) -> (f64, f64) {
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

impl Flight<'_> {
    /// `[V', h', x', theta']` and the instantaneous quantities.
    fn rates(&self, t: f64, s: &[f64; 4]) -> ([f64; 4], NominalPoint) {
        let [v, h, _x, theta] = *s;
        let air = self.atm.at(h);
        let ms = self.vehicle.mass_state(t);
        let mach = v / air.sound_speed;
        let qbar = 0.5 * air.density * v * v;
        let sref = self.vehicle.s_ref();
        let thrust = self.vehicle.thrust(t, air.pressure);
        let drag = qbar * sref * self.vehicle.cd.eval(mach);
        let vdot = (thrust - drag) / ms.mass - G0 * theta.sin();
        let (q_c, qdot_c) = program_rate(self.program, t, v, theta, vdot);
        let cna = self.vehicle.cn_alpha.eval(mach);
        let xcp = self.vehicle.x_cp.eval(mach);
        let d = self.vehicle.diameter;
        let rvs = air.density * v * sref;
        let ztheta = -G0 * theta.sin();
        let coeffs = PitchCoefficients {
            zv: -rvs * cna / (2.0 * ms.mass),
            zq: v,
            ztheta,
            zdelta: thrust / ms.mass,
            mvz: rvs * cna * (ms.x_cg - xcp) / (2.0 * ms.inertia),
            mq: rvs * d * d * self.vehicle.cmq / (4.0 * ms.inertia)
                - ms.mdot * (self.vehicle.x_exit - ms.x_cg).powi(2) / ms.inertia,
            mdelta: thrust * (self.vehicle.x_gimbal - ms.x_cg) / ms.inertia,
            c: G0 * theta.cos() - ztheta * theta,
        };
        let point = NominalPoint {
            t,
            v,
            h,
            x: s[2],
            mach,
            qbar,
            theta_c: theta,
            q_c,
            qdot_c,
            thrust,
            mass: ms.mass,
            coeffs,
        };
        // Before the thrust lifts the vehicle, hold it on the pad.
        let vdot = if v <= 0.0 { vdot.max(0.0) } else { vdot };
        ([vdot, v * theta.sin(), v * theta.cos(), q_c], point)
    }
}

impl Nominal {
    /// Integrates the nominal trajectory with RK4 on the program's grid.
    ///
    /// # Errors
    /// [`PlantError::Field`] for a bad vehicle or program.
    pub fn compute(vehicle: &Vehicle, program: &PitchProgram) -> Result<Self, PlantError> {
        vehicle.validate()?;
        for (f, v) in [
            ("t_kick", program.t_kick),
            ("tau_kick", program.tau_kick),
            ("horizon", program.horizon),
            ("table_dt", program.table_dt),
        ] {
            positive(f, v)?;
        }
        if !program.q_kick_deg_s.is_finite()
            || !program.theta0_deg.is_finite()
            || !(0.0..=90.0).contains(&program.theta0_deg)
        {
            return Err(PlantError::Field {
                field: "theta0_deg",
                value: program.theta0_deg,
                allowed: "a finite angle in [0, 90] deg (and a finite q_kick_deg_s)",
            });
        }
        if program.table_dt > 0.1 || program.table_dt > program.horizon / 10.0 {
            return Err(PlantError::Field {
                field: "table_dt",
                value: program.table_dt,
                allowed: "at most 0.1 s and horizon/10",
            });
        }
        let flight = Flight {
            vehicle,
            program,
            atm: Us76::new(),
        };
        let n = (program.horizon / program.table_dt).round() as usize;
        let dt = program.horizon / n as f64;
        let mut s = [0.0, 0.0, 0.0, program.theta0_deg.to_radians()];
        let mut points = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let t = k as f64 * dt;
            let (k1, p) = flight.rates(t, &s);
            points.push(p);
            if k == n {
                break;
            }
            let add = |a: &[f64; 4], b: &[f64; 4], f: f64| -> [f64; 4] {
                [a[0] + f * b[0], a[1] + f * b[1], a[2] + f * b[2], a[3] + f * b[3]]
            };
            let (k2, _) = flight.rates(t + dt / 2.0, &add(&s, &k1, dt / 2.0));
            let (k3, _) = flight.rates(t + dt / 2.0, &add(&s, &k2, dt / 2.0));
            let (k4, _) = flight.rates(t + dt, &add(&s, &k3, dt));
            for i in 0..4 {
                s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            if !s.iter().all(|v| v.is_finite()) {
                return Err(PlantError::Trajectory { t });
            }
        }
        let coeffs = UniformSeries::new(0.0, dt, points.iter().map(|p| p.coeffs).collect())?;
        Ok(Self { points, coeffs, dt })
    }

    /// The grid points.
    pub fn points(&self) -> &[NominalPoint] {
        &self.points
    }

    /// The grid step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The horizon, s.
    pub fn horizon(&self) -> f64 {
        self.coeffs.t_end()
    }

    /// Coefficients at `t`, linear between grid points, clamped outside.
    #[inline]
    pub fn coefficients(&self, t: f64) -> PitchCoefficients {
        self.coeffs.eval(t)
    }

    /// The nominal point nearest below `t` blended linearly with the next.
    pub fn point(&self, t: f64) -> NominalPoint {
        let (i, f) = self.coeffs.locate(t);
        let (a, b) = (&self.points[i], &self.points[i + 1]);
        let l = |x: f64, y: f64| x + f * (y - x);
        NominalPoint {
            t: l(a.t, b.t),
            v: l(a.v, b.v),
            h: l(a.h, b.h),
            x: l(a.x, b.x),
            mach: l(a.mach, b.mach),
            qbar: l(a.qbar, b.qbar),
            theta_c: l(a.theta_c, b.theta_c),
            q_c: l(a.q_c, b.q_c),
            qdot_c: l(a.qdot_c, b.qdot_c),
            thrust: l(a.thrust, b.thrust),
            mass: l(a.mass, b.mass),
            coeffs: a.coeffs.lerp(&b.coeffs, f),
        }
    }

    /// Coefficients and command at `t` with one grid lookup (the per-step path).
    #[inline]
    pub fn sample(&self, t: f64) -> (PitchCoefficients, Command) {
        let (i, f) = self.coeffs.locate(t);
        let s = self.coeffs.samples();
        (s[i].lerp(&s[i + 1], f), self.hermite(i, f))
    }

    #[inline]
    fn hermite(&self, i: usize, f: f64) -> Command {
        let (a, b) = (&self.points[i], &self.points[i + 1]);
        let h = self.dt;
        let f2 = f * f;
        let f3 = f2 * f;
        let h00 = 2.0 * f3 - 3.0 * f2 + 1.0;
        let h10 = f3 - 2.0 * f2 + f;
        let h01 = -2.0 * f3 + 3.0 * f2;
        let h11 = f3 - f2;
        Command {
            theta: h00 * a.theta_c + h10 * h * a.q_c + h01 * b.theta_c + h11 * h * b.q_c,
            q: h00 * a.q_c + h10 * h * a.qdot_c + h01 * b.q_c + h11 * h * b.qdot_c,
            qdot: a.qdot_c + f * (b.qdot_c - a.qdot_c),
        }
    }

    /// The command at `t`: `theta_c` and `q_c` by cubic Hermite
    /// interpolation with their exact derivatives `q_c`, `q_c'` at the grid
    /// points (so `theta_c` and `q_c` stay consistent between points),
    /// `q_c'` linearly; clamped outside the horizon.
    #[inline]
    pub fn command(&self, t: f64) -> Command {
        let (i, f) = self.coeffs.locate(t);
        self.hermite(i, f)
    }
}
