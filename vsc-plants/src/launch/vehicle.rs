//! Vehicle data: mass properties, thrust and aerodynamic tables.

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

use crate::table::Table1;
use crate::PlantError;

/// A launch vehicle for atmospheric pitch-plane flight.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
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

pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), PlantError> {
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

    /// Checks every field against the range a real launch vehicle can
    /// have (from a sounding rocket to a heavy launcher; the commented
    /// default scenario states each range).
    ///
    /// | field | range |
    /// |---|---|
    /// | `mass0` | 1 to 1e7 kg |
    /// | `propellant` | at least 1 kg and at most `0.99 mass0` |
    /// | `burn_time` | 1 to 1000 s |
    /// | `thrust_vac` | > 0 N, the sea-level thrust above the lift-off weight and at most 100 times it |
    /// | `exit_area` | 0 to 100 m^2 |
    /// | `length` | 1 to 200 m |
    /// | `diameter` | 0.05 m to `length` |
    /// | `x_cg0`, `x_cg1`, `x_gimbal`, `x_exit` | stations in (0, `length`] m, the gimbal aft of the centre of mass, the exit at or aft of the gimbal |
    /// | `inertia0`, `inertia1` | at least `1e-4 m length^2` (a radius of gyration of 1 % of the length) and at most `m length^2 / 4` (all the mass at the two ends) |
    /// | `cmq` | -1000 to 0 |
    /// | `cn_alpha` | 0 to 20 per rad |
    /// | `x_cp` | stations in [0, `length`] m |
    /// | `cd` | 0 to 5 |
    /// | the tables' Mach numbers | 0 to 50 |
    ///
    /// # Errors
    /// [`PlantError::Field`] naming the first bad field (its name in the
    /// struct and in TOML); [`PlantError::NoLiftOff`] when the sea-level
    /// thrust at t = 0 is not above the lift-off weight `mass0 g0`.
    pub fn validate(&self) -> Result<(), PlantError> {
        let within = |field: &'static str, v: f64, lo: f64, hi: f64, allowed: &'static str| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(PlantError::Field {
                    field,
                    value: v,
                    allowed,
                })
            }
        };
        within("mass0", self.mass0, 1.0, 1e7, "in [1, 1e7] kg")?;
        within("propellant", self.propellant, 1.0, f64::MAX, "at least 1 kg")?;
        if !(self.propellant <= 0.99 * self.mass0) {
            return Err(PlantError::Field {
                field: "propellant",
                value: self.propellant,
                allowed: "at most 0.99 mass0 (a structure of at least 1 % of the lift-off mass)",
            });
        }
        within("burn_time", self.burn_time, 1.0, 1000.0, "in [1, 1000] s")?;
        positive("thrust_vac", self.thrust_vac)?;
        within("exit_area", self.exit_area, 0.0, 100.0, "in [0, 100] m^2")?;
        within("length", self.length, 1.0, 200.0, "in [1, 200] m")?;
        within(
            "diameter",
            self.diameter,
            0.05,
            self.length,
            "in [0.05 m, length]",
        )?;
        for (f, v) in [
            ("x_cg0", self.x_cg0),
            ("x_cg1", self.x_cg1),
            ("x_gimbal", self.x_gimbal),
            ("x_exit", self.x_exit),
        ] {
            positive(f, v)?;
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
        if self.x_exit < self.x_gimbal {
            return Err(PlantError::Field {
                field: "x_exit",
                value: self.x_exit,
                allowed: "at or aft of the gimbal (at least x_gimbal)",
            });
        }
        let burnt_out = self.mass0 - self.propellant;
        for (f, v, m) in [
            ("inertia0", self.inertia0, self.mass0),
            ("inertia1", self.inertia1, burnt_out),
        ] {
            // A radius of gyration of at least 1 % of the length (a uniform
            // rod has 29 %): a smaller inertia is no real vehicle's, and it
            // would make the pitch dynamics arbitrarily fast.
            if !(v >= 1e-4 * m * self.length * self.length) {
                return Err(PlantError::Field {
                    field: f,
                    value: v,
                    allowed: "at least 1e-4 m length^2 kg m^2 (a radius of gyration of at least 1 % of the length; m = mass0 at lift-off, mass0 - propellant at burn-out)",
                });
            }
            if v > m * self.length * self.length / 4.0 {
                return Err(PlantError::Field {
                    field: f,
                    value: v,
                    allowed: "at most m length^2 / 4 kg m^2 (all the mass at the two ends; m = mass0 at lift-off, mass0 - propellant at burn-out)",
                });
            }
        }
        within("cmq", self.cmq, -1000.0, 0.0, "in [-1000, 0] (damping)")?;
        for (f, t, lo, hi, allowed) in [
            ("cn_alpha", &self.cn_alpha, 0.0, 20.0, "values in [0, 20] per rad"),
            ("x_cp", &self.x_cp, 0.0, self.length, "stations in [0, length] m"),
            ("cd", &self.cd, 0.0, 5.0, "values in [0, 5]"),
        ] {
            for [mach, y] in t.points() {
                within(f, mach, 0.0, 50.0, "Mach numbers in [0, 50]")?;
                within(f, y, lo, hi, allowed)?;
            }
        }
        let thrust = self.thrust(0.0, crate::atmosphere::Us76::new().at(0.0).pressure);
        let weight = self.mass0 * crate::atmosphere::G0;
        if !(thrust > weight) {
            return Err(PlantError::NoLiftOff { thrust, weight });
        }
        if thrust > 100.0 * weight {
            return Err(PlantError::Field {
                field: "thrust_vac",
                value: self.thrust_vac,
                allowed: "a lift-off thrust of at most 100 times the lift-off weight mass0 g0",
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
