//! Integration tests of vsc-plants: atmosphere, nominal flight, coefficient
//! schedule, servo and gyro.

use approx::assert_relative_eq;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::atmosphere::Us76;
use vsc_plants::launch::{Nominal, PitchProgram, Vehicle};
use vsc_plants::sensor::SecondOrderSensor;
use vsc_plants::table::Table1;
use vsc_plants::PlantError;

#[test]
fn us76_matches_published_values() {
    // US Standard Atmosphere 1976 tables (NOAA-S/T 76-1562).
    let atm = Us76::new();
    let a11 = atm.at(11_000.0);
    assert_relative_eq!(a11.temperature, 216.65, max_relative = 1e-3);
    assert_relative_eq!(a11.pressure, 22_632.0, max_relative = 1e-3);
    assert_relative_eq!(atm.at(20_000.0).pressure, 5_474.9, max_relative = 1e-3);
    assert_relative_eq!(atm.at(32_000.0).pressure, 868.02, max_relative = 1e-3);
    assert_relative_eq!(atm.at(47_000.0).pressure, 110.91, max_relative = 1e-3);
    assert_relative_eq!(atm.at(0.0).density, 1.2250, max_relative = 1e-3);
    assert_relative_eq!(atm.at(0.0).sound_speed, 340.29, max_relative = 1e-3);
    assert_relative_eq!(atm.at(5_000.0).temperature, 255.65, max_relative = 1e-4);
    // Held above the top.
    assert_eq!(atm.at(90_000.0), atm.at(84_852.0));
}

fn nominal() -> Nominal {
    Nominal::compute(&Vehicle::default(), &PitchProgram::default()).unwrap()
}

#[test]
fn nominal_trajectory_has_the_expected_shape() {
    let nom = nominal();
    let pts = nom.points();
    let pmax = pts.iter().max_by(|a, b| a.qbar.total_cmp(&b.qbar)).unwrap();
    assert!((40e3..55e3).contains(&pmax.qbar), "max qbar {}", pmax.qbar);
    assert!((1.5..2.0).contains(&pmax.mach), "Mach at max qbar {}", pmax.mach);
    let last = pts.last().unwrap();
    let th_end = last.theta_c.to_degrees();
    assert!((40.0..50.0).contains(&th_end), "theta at 100 s {th_end}");
    // Vertical before the kick, then monotonically falling.
    let prog = PitchProgram::default();
    for w in pts.windows(2) {
        if w[0].t < prog.t_kick {
            assert_relative_eq!(w[1].theta_c, 90f64.to_radians(), max_relative = 1e-12);
        } else {
            assert!(w[1].theta_c < w[0].theta_c, "theta not falling at {}", w[0].t);
        }
    }
    // q_c continuous: no jump beyond what one step of its derivative explains.
    let dt = nom.dt();
    let qdd_max = pts.iter().map(|p| p.qdot_c.abs()).fold(0.0, f64::max);
    for w in pts.windows(2) {
        let jump = (w[1].q_c - w[0].q_c).abs();
        assert!(
            jump <= 2.0 * qdd_max * dt + 1e-12,
            "q_c jumps by {jump} at {}",
            w[0].t
        );
    }
    // qdot_c is the derivative of q_c (central differences, independent).
    for i in (1..pts.len() - 1).step_by(97) {
        let fd = (pts[i + 1].q_c - pts[i - 1].q_c) / (2.0 * dt);
        assert!(
            (fd - pts[i].qdot_c).abs() < 1e-5,
            "qdot_c at {}: {} vs {}",
            pts[i].t,
            pts[i].qdot_c,
            fd
        );
    }
}

#[test]
fn coefficients_are_finite_and_signed_as_specified() {
    let nom = nominal();
    for p in nom.points() {
        let c = p.coeffs;
        for v in [c.zv, c.zq, c.ztheta, c.zdelta, c.mvz, c.mq, c.mdelta, c.c] {
            assert!(v.is_finite(), "non-finite coefficient at {}", p.t);
        }
        assert!(c.zv <= 0.0 && c.zq >= 0.0 && c.ztheta < 0.0 && c.zdelta > 0.0);
        assert!(c.mq < 0.0 && c.mdelta > 0.0);
        if p.v > 1.0 {
            assert!(c.mvz > 0.0, "statically unstable expected at {}", p.t);
        }
        assert_relative_eq!(c.zq, p.v);
    }
    // Interpolation returns the grid values at the grid points.
    let p = nom.points()[1234];
    assert_relative_eq!(nom.coefficients(p.t).mvz, p.coeffs.mvz, max_relative = 1e-12);
    let cmd = nom.command(p.t);
    assert_relative_eq!(cmd.theta, p.theta_c, max_relative = 1e-12);
}

#[test]
fn servo_step_has_time_constant_and_rate_limit() {
    let servo = FirstOrderActuator::new(0.1, 25f64.to_radians());
    // A small step stays linear: 63.2 % at t = tau.
    let h = 1e-4;
    let mut d = 0.0;
    let cmd = 0.01;
    let mut t = 0.0;
    while t < 0.1 - 1e-12 {
        // RK4 on the scalar servo.
        let k1 = servo.rate(d, cmd);
        let k2 = servo.rate(d + h / 2.0 * k1, cmd);
        let k3 = servo.rate(d + h / 2.0 * k2, cmd);
        let k4 = servo.rate(d + h * k3, cmd);
        d += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
    }
    assert_relative_eq!(d / cmd, 1.0 - (-1.0f64).exp(), max_relative = 1e-6);
    // A large step is rate limited: never faster than 25 deg/s.
    let big = 10f64.to_radians();
    let mut d = 0.0;
    let mut prev = 0.0;
    for _ in 0..20_000 {
        d += h * servo.rate(d, big);
        assert!((d - prev) / h <= 25f64.to_radians() * (1.0 + 1e-12));
        prev = d;
    }
    assert_relative_eq!(d, big, max_relative = 1e-6);
    let lim = FirstOrderActuator {
        position_limit: 0.05,
        ..servo
    };
    assert_eq!(lim.rate(0.05, 1.0), 0.0);
    assert!(lim.rate(0.05, -1.0) < 0.0);
}

#[test]
fn gyro_has_unit_gain_and_its_natural_frequency_and_damping() {
    let gyro = SecondOrderSensor::paper_gyro();
    let h = 1e-5;
    let (mut y, mut yd) = (0.0, 0.0);
    let mut peaks = Vec::new();
    let mut t = 0.0;
    let mut prev_yd = 0.0;
    while t < 0.2 {
        let d = |y: f64, yd: f64| gyro.derivative(y, yd, 1.0);
        let k1 = d(y, yd);
        let k2 = d(y + h / 2.0 * k1[0], yd + h / 2.0 * k1[1]);
        let k3 = d(y + h / 2.0 * k2[0], yd + h / 2.0 * k2[1]);
        let k4 = d(y + h * k3[0], yd + h * k3[1]);
        y += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
        yd += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
        t += h;
        if prev_yd > 0.0 && yd <= 0.0 {
            peaks.push((t, y));
        }
        prev_yd = yd;
    }
    assert_relative_eq!(y, 1.0, max_relative = 1e-6);
    // Damped period and overshoot give wn and zeta independently.
    let (t1, y1) = peaks[0];
    let (t2, _) = peaks[1];
    let wd = 2.0 * std::f64::consts::PI / (t2 - t1);
    let os = y1 - 1.0;
    let zeta = -os.ln() / (std::f64::consts::PI.powi(2) + os.ln().powi(2)).sqrt();
    let wn = wd / (1.0 - zeta * zeta).sqrt();
    assert_relative_eq!(zeta, 0.25, max_relative = 2e-3);
    assert_relative_eq!(wn, 80.0 * std::f64::consts::PI, max_relative = 2e-3);
}

#[test]
fn bad_vehicles_and_tables_are_named_errors() {
    let v = Vehicle {
        propellant: 60_000.0,
        ..Vehicle::default()
    };
    assert!(matches!(
        Nominal::compute(&v, &PitchProgram::default()),
        Err(PlantError::Field {
            field: "propellant",
            ..
        })
    ));
    let v = Vehicle {
        inertia0: f64::NAN,
        ..Vehicle::default()
    };
    assert!(matches!(
        v.validate(),
        Err(PlantError::Field {
            field: "inertia0",
            ..
        })
    ));
    assert!(matches!(
        Table1::new(&[[0.0, 1.0]]),
        Err(PlantError::Table { .. })
    ));
    assert!(matches!(
        Table1::new(&[[1.0, 1.0], [0.5, 2.0]]),
        Err(PlantError::Table { .. })
    ));
    let t = Table1::new(&[[0.0, 1.0], [1.0, 3.0]]).unwrap();
    assert_eq!((t.eval(-1.0), t.eval(0.5), t.eval(9.0)), (1.0, 2.0, 3.0));
}

#[test]
fn vehicle_round_trips_through_toml() {
    let v = Vehicle::default();
    let s = toml::to_string(&v).unwrap();
    let back: Vehicle = toml::from_str(&s).unwrap();
    assert_eq!(v, back);
    let bad = s.replace("cmq", "cmq_typo");
    assert!(toml::from_str::<Vehicle>(&bad).is_err());
}
