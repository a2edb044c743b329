//! Dispersions of the truth model for Monte Carlo campaigns.
//!
//! Each dispersed quantity is drawn uniformly: a relative factor `1 + U(-r, r)` for
//! `CN_alpha` (the whole table), thrust, mass (mass, propellant and inertias together) and
//! the servo time constant; a shift `U(-a, a)` (m) of the whole `x_cp` table; a factor
//! `U(min, max)` for each of the four disturbance amplitudes; a shift `U(-g, g)` (s) of the
//! gust. Only the truth model is dispersed: the autopilots keep designing from the nominal
//! coefficients, as a real autopilot would.
//!
//! Run `i` of a campaign with seed `s` draws from ChaCha8 seeded with `s` on stream `i`,
//! in a fixed order, so its draw depends only on `(s, i)`: not on the thread count, the
//! shard, or the other runs.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Allowed, InputError};
use crate::scenario::Scenario;

/// The declared dispersions (half-widths of uniform distributions).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dispersions {
    /// Relative half-width of the `CN_alpha` factor.
    pub cn_alpha_rel: f64,
    /// Half-width of the `x_cp` shift, m.
    pub x_cp_m: f64,
    /// Relative half-width of the thrust factor.
    pub thrust_rel: f64,
    /// Relative half-width of the mass factor.
    pub mass_rel: f64,
    /// Relative half-width of the servo time-constant factor.
    pub servo_tau_rel: f64,
    /// Smallest disturbance amplitude factor.
    pub disturbance_min: f64,
    /// Largest disturbance amplitude factor.
    pub disturbance_max: f64,
    /// Half-width of the gust timing shift, s.
    pub gust_timing_s: f64,
    /// Grid of each dispersed truth trajectory and its coefficients, s
    /// (the study's own nominal keeps `program.table_dt`). At 0.1 s a truth
    /// costs about 0.25 ms and the metrics of the default campaign move by at
    /// most 1e-4 relative from a 0.01 s grid (`examples/truth_grid.rs`).
    #[serde(default = "default_truth_table_dt")]
    pub truth_table_dt: f64,
}

fn default_truth_table_dt() -> f64 {
    0.1
}

impl Default for Dispersions {
    fn default() -> Self {
        Self {
            cn_alpha_rel: 0.10,
            x_cp_m: 0.5,
            thrust_rel: 0.03,
            mass_rel: 0.02,
            servo_tau_rel: 0.20,
            disturbance_min: 0.5,
            disturbance_max: 1.5,
            gust_timing_s: 5.0,
            truth_table_dt: default_truth_table_dt(),
        }
    }
}

/// One draw: the factors and shifts applied to the truth model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// `CN_alpha` factor.
    pub cn_alpha: f64,
    /// `x_cp` shift, m.
    pub x_cp: f64,
    /// Thrust factor.
    pub thrust: f64,
    /// Mass factor.
    pub mass: f64,
    /// Servo time-constant factor.
    pub servo_tau: f64,
    /// Factors of `f11_step`, `f11_gust`, `f12_step`, `f12_sine`.
    pub disturbance: [f64; 4],
    /// Gust shift, s.
    pub gust_shift: f64,
}

/// Names of the draw's columns in `runs.csv`.
pub const DRAW_COLUMNS: [&str; 10] = [
    "cn_alpha_factor",
    "x_cp_shift_m",
    "thrust_factor",
    "mass_factor",
    "servo_tau_factor",
    "f11_step_factor",
    "f11_gust_factor",
    "f12_step_factor",
    "f12_sine_factor",
    "gust_shift_s",
];

impl Draw {
    /// The identity draw (the nominal truth).
    pub fn nominal() -> Self {
        Self {
            cn_alpha: 1.0,
            x_cp: 0.0,
            thrust: 1.0,
            mass: 1.0,
            servo_tau: 1.0,
            disturbance: [1.0; 4],
            gust_shift: 0.0,
        }
    }

    /// The values in the order of [`DRAW_COLUMNS`].
    pub fn values(&self) -> [f64; 10] {
        let d = self.disturbance;
        [
            self.cn_alpha,
            self.x_cp,
            self.thrust,
            self.mass,
            self.servo_tau,
            d[0],
            d[1],
            d[2],
            d[3],
            self.gust_shift,
        ]
    }

    /// The draw as `name = value` pairs, for messages.
    pub fn describe(&self) -> String {
        DRAW_COLUMNS
            .iter()
            .zip(self.values())
            .map(|(n, v)| format!("{n} = {v:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The truth scenario of this draw, on the truth grid
    /// `dispersions.truth_table_dt`.
    pub fn apply(&self, s: &Scenario) -> Scenario {
        let mut t = s.clone();
        t.program.table_dt = s.dispersions.truth_table_dt;
        let v = &mut t.vehicle;
        v.cn_alpha = scale_table(&v.cn_alpha, |y| y * self.cn_alpha);
        v.x_cp = scale_table(&v.x_cp, |y| y + self.x_cp);
        v.thrust_vac *= self.thrust;
        v.mass0 *= self.mass;
        v.propellant *= self.mass;
        v.inertia0 *= self.mass;
        v.inertia1 *= self.mass;
        t.servo.tau *= self.servo_tau;
        let d = &mut t.disturbances;
        d.f11_step *= self.disturbance[0];
        d.f11_gust *= self.disturbance[1];
        d.f12_step *= self.disturbance[2];
        d.f12_sine *= self.disturbance[3];
        d.f11_gust_start += self.gust_shift;
        t
    }
}

fn scale_table(t: &vsc_plants::table::Table1, f: impl Fn(f64) -> f64) -> vsc_plants::table::Table1 {
    let pts: Vec<[f64; 2]> = t.points().into_iter().map(|[x, y]| [x, f(y)]).collect();
    vsc_plants::table::Table1::new(&pts).expect("a shifted or scaled valid table stays valid")
}

impl Dispersions {
    /// Checks the declared widths.
    ///
    /// # Errors
    /// [`InputError::Field`] naming the field.
    pub fn validate(&self) -> Result<(), InputError> {
        for (f, v, max) in [
            ("dispersions.cn_alpha_rel", self.cn_alpha_rel, 0.9),
            ("dispersions.thrust_rel", self.thrust_rel, 0.5),
            ("dispersions.mass_rel", self.mass_rel, 0.5),
            ("dispersions.servo_tau_rel", self.servo_tau_rel, 0.9),
            ("dispersions.x_cp_m", self.x_cp_m, 5.0),
            ("dispersions.gust_timing_s", self.gust_timing_s, 20.0),
            ("dispersions.truth_table_dt", self.truth_table_dt, 0.1),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(InputError::field(
                    f,
                    v,
                    Allowed::Within {
                        lo: 0.0,
                        hi: max,
                        unit: "",
                    },
                ));
            }
        }
        if !(self.truth_table_dt >= 1e-3) {
            return Err(InputError::field(
                "dispersions.truth_table_dt",
                self.truth_table_dt,
                Allowed::Within {
                    lo: 1e-3,
                    hi: 0.1,
                    unit: "s",
                },
            ));
        }
        let (a, b) = (self.disturbance_min, self.disturbance_max);
        if !(a.is_finite() && (0.0..=10.0).contains(&a)) {
            return Err(InputError::field("dispersions.disturbance_min", a, "in [0, 10]"));
        }
        if !(b.is_finite() && b >= a && b <= 10.0) {
            return Err(InputError::field(
                "dispersions.disturbance_max",
                b,
                "in [disturbance_min, 10]",
            ));
        }
        Ok(())
    }

    /// The draw at the corner of the declared widths that is hardest to
    /// fly: least thrust, most mass, fastest servo (the step's stability
    /// bound), largest disturbances, with the `x_cp` and gust shifts at
    /// their upper ends. Every draw of a campaign lies between this corner
    /// and [`Dispersions::lightest`].
    pub fn extreme(&self) -> Draw {
        Draw {
            cn_alpha: 1.0 + self.cn_alpha_rel,
            x_cp: self.x_cp_m,
            thrust: 1.0 - self.thrust_rel,
            mass: 1.0 + self.mass_rel,
            servo_tau: 1.0 - self.servo_tau_rel,
            disturbance: [self.disturbance_max; 4],
            gust_shift: self.gust_timing_s,
        }
    }

    /// The opposite corner of the declared widths: most thrust, least mass
    /// and `CN_alpha`, slowest servo, smallest disturbances, and the `x_cp`
    /// and gust shifts at their other ends. With [`Dispersions::extreme`]
    /// it bounds every dispersed parameter from both sides, so a campaign
    /// whose two corners validate flies only truths within the ranges.
    pub fn lightest(&self) -> Draw {
        Draw {
            cn_alpha: 1.0 - self.cn_alpha_rel,
            x_cp: -self.x_cp_m,
            thrust: 1.0 + self.thrust_rel,
            mass: 1.0 - self.mass_rel,
            servo_tau: 1.0 + self.servo_tau_rel,
            disturbance: [self.disturbance_min; 4],
            gust_shift: -self.gust_timing_s,
        }
    }

    /// The draw of run `index` of a campaign with `seed`, from the run's
    /// own stream ([`vsc_core::campaign::run_rng`]).
    pub fn draw(&self, seed: u64, index: u64) -> Draw {
        let mut rng = vsc_core::campaign::run_rng(seed, index);
        let mut sym = |h: f64| if h > 0.0 { rng.random_range(-h..h) } else { 0.0 };
        let cn_alpha = 1.0 + sym(self.cn_alpha_rel);
        let x_cp = sym(self.x_cp_m);
        let thrust = 1.0 + sym(self.thrust_rel);
        let mass = 1.0 + sym(self.mass_rel);
        let servo_tau = 1.0 + sym(self.servo_tau_rel);
        let gust_shift = sym(self.gust_timing_s);
        let (a, b) = (self.disturbance_min, self.disturbance_max);
        let mut disturbance = [a; 4];
        if b > a {
            for d in &mut disturbance {
                *d = rng.random_range(a..b);
            }
        }
        Draw {
            cn_alpha,
            x_cp,
            thrust,
            mass,
            servo_tau,
            disturbance,
            gust_shift,
        }
    }
}
