//! Integration tests of vsc-plants: atmosphere, nominal flight, coefficient
//! schedule, servo and gyro.

use approx::assert_relative_eq;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::atmosphere::Us76;
use vsc_plants::launch::{Nominal, PitchProgram, Vehicle};
use vsc_plants::sensor::SecondOrderSensor;
use vsc_plants::table::Table1;
use vsc_plants::{PlantError, TableError};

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
    }
    // Interpolation returns the grid values at the grid points.
    let p = nom.points()[1234];
    assert_relative_eq!(nom.coefficients(p.t).mvz, p.coeffs.mvz, max_relative = 1e-12);
    let cmd = nom.command(p.t);
    assert_relative_eq!(cmd.theta, p.theta_c, max_relative = 1e-12);
}

#[test]
fn the_command_is_clamped_and_finite_at_any_time() {
    // Every time, far outside the horizon, infinite or NaN, lands on an
    // interval of the grid (the coefficient table's `locate`), at its
    // clamped end, and `sample` gives the same command.
    let nom = nominal();
    let (first, last) = (nom.points()[0], *nom.points().last().unwrap());
    let t_end = nom.horizon();
    for t in [f64::NEG_INFINITY, -1e300, -1.0, -0.0, f64::NAN] {
        let c = nom.command(t);
        assert_eq!(
            (c.theta, c.q, c.qdot),
            (first.theta_c, first.q_c, first.qdot_c),
            "t = {t}"
        );
    }
    for t in [t_end, t_end + 1.0, 1e300, f64::INFINITY, f64::MAX] {
        let c = nom.command(t);
        assert_relative_eq!(c.theta, last.theta_c, max_relative = 1e-12);
        assert_relative_eq!(c.q, last.q_c, max_relative = 1e-12);
        assert_relative_eq!(c.qdot, last.qdot_c, max_relative = 1e-12);
        assert_eq!(nom.sample(t).1, c, "t = {t}");
    }
    // Between grid points, within the bracket of its two ends (theta_c is
    // monotone between the points of a pitch-over).
    for k in (0..nom.points().len() - 1).step_by(997) {
        let (a, b) = (nom.points()[k], nom.points()[k + 1]);
        let c = nom.command(0.5 * (a.t + b.t));
        let (lo, hi) = (a.theta_c.min(b.theta_c), a.theta_c.max(b.theta_c));
        assert!(c.theta >= lo - 1e-12 && c.theta <= hi + 1e-12, "k = {k}");
    }
}

#[test]
fn lift_off_coefficients_match_the_spec_data_by_hand() {
    // At t = 0 (V = 0): T = T_vac - p0 A_e = 0.85e6 - 101325 * 0.98 N,
    // m = 50 000 kg, x_cg = 17 m, I = 3.9e6 kg m^2, x_g = 29 m, x_e = 30 m,
    // mdot = 36 000 / 110 kg/s; the aerodynamic terms vanish with V.
    let c = nominal().points()[0].coeffs;
    let thrust = 0.85e6 - 101_325.0 * 0.98;
    assert_relative_eq!(c.zdelta, thrust / 50_000.0, max_relative = 1e-12);
    assert_relative_eq!(c.mdelta, thrust * (29.0 - 17.0) / 3.9e6, max_relative = 1e-12);
    assert_relative_eq!(
        c.mq,
        -(36_000.0 / 110.0) * 13.0f64.powi(2) / 3.9e6,
        max_relative = 1e-12
    );
    assert_eq!((c.zv, c.mvz, c.zq), (0.0, 0.0, 0.0));
    assert_relative_eq!(c.ztheta, -9.80665, max_relative = 1e-12);
    // c = g cos(theta) - Z_theta theta at theta = 90 deg.
    assert_relative_eq!(c.c, 9.80665 * std::f64::consts::FRAC_PI_2, max_relative = 1e-9);
}

#[test]
fn servo_step_has_time_constant_and_rate_limit() {
    let servo = FirstOrderActuator::new(0.1, 25f64.to_radians()).unwrap();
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
    let lim = servo.with_position_limit(0.05).unwrap();
    assert_eq!(lim.rate(0.05, 1.0), 0.0);
    assert!(lim.rate(0.05, -1.0) < 0.0);
    assert_eq!(lim.rate(-0.05, -1.0), 0.0);
    assert!(lim.rate(-0.05, 1.0) > 0.0);
    // The rate limit is active exactly when |delta_c - delta| / tau > r_max.
    assert!(servo.is_rate_limited(0.0, 0.05) && !servo.is_rate_limited(0.0, 0.04));
    for (tau, rate) in [(0.0, 1.0), (f64::NAN, 1.0), (0.1, 0.0), (0.1, -1.0)] {
        assert!(matches!(
            FirstOrderActuator::new(tau, rate),
            Err(PlantError::Field { .. })
        ));
    }
    assert!(servo.with_position_limit(0.0).is_err());
}

#[test]
fn signals_are_the_closed_form_pulses_and_zero_outside() {
    use std::f64::consts::PI;
    use vsc_plants::signal::{Pulse, Signal};
    let s = Signal::sum(&[
        Pulse::Step {
            value: 2.0,
            start: 20.0,
            end: 45.0,
        },
        Pulse::Gust {
            peak: 3.0,
            start: 55.0,
            duration: 10.0,
        },
        Pulse::Sine {
            amplitude: 0.5,
            start: 70.0,
            period: 8.0,
            end: 86.0,
        },
    ])
    .unwrap();
    for t in [0.0, 19.999, 45.0, 50.0, 65.0, 86.0, 99.0, f64::NAN] {
        assert_eq!(s.at(t), 0.0, "t = {t}");
    }
    assert_eq!(s.at(20.0), 2.0);
    assert_eq!(s.at(44.999), 2.0);
    for t in [55.0, 57.5, 60.0, 63.0] {
        let g = 3.0 * 0.5 * (1.0 - (2.0 * PI * (t - 55.0) / 10.0).cos());
        assert!((s.at(t) - g).abs() < 1e-14, "gust at {t}");
    }
    assert!((s.at(60.0) - 3.0).abs() < 1e-14);
    for t in [70.0, 72.0, 77.7, 85.9] {
        let v = 0.5 * (2.0 * PI * (t - 70.0) / 8.0).sin();
        assert!((s.at(t) - v).abs() < 1e-14, "sine at {t}");
    }
    assert_eq!(s.pulses().len(), 3);
    assert!(Signal::sum(&[Pulse::Zero; 5]).is_none());
    assert_eq!(Signal::zero().at(3.0), 0.0);
    let p = Pulse::sine_from(2.0, 3.0, 1.0);
    assert!((p.at(1.5) - 2.0 * (3.0f64 * 0.5).sin()).abs() < 1e-14);
    assert_eq!(Pulse::step_from(4.0, 1.0).switch_times(), [Some(1.0), None]);
}

#[test]
fn channel_sensor_reads_one_channel_through_the_gyro() {
    use vsc_core::blocks::Sensor;
    use vsc_core::nalgebra::SVector;
    use vsc_plants::sensor::ChannelSensor;
    let gyro = SecondOrderSensor::new(50.0, 0.5).unwrap();
    let s: ChannelSensor<_, 3, 1> = ChannelSensor::new(gyro);
    let x = SVector::<f64, 3>::new(1.0, 2.0, 3.0);
    let xs = SVector::<f64, 2>::new(1.5, -4.0);
    assert_eq!(s.output(&xs, &x), SVector::<f64, 3>::new(1.0, 1.5, 3.0));
    // The gyro sees channel 1: y'' = wn^2 (q - y) - 2 zeta wn y'.
    let d = s.derivative(&xs, &x);
    assert_eq!(d[0], -4.0);
    assert_relative_eq!(d[1], 2500.0 * (2.0 - 1.5) - 50.0 * -4.0, max_relative = 1e-15);
    assert!(SecondOrderSensor::new(0.0, 0.5).is_err());
    assert!(SecondOrderSensor::new(1.0, f64::NAN).is_err());
}

#[test]
fn gyro_has_unit_gain_and_its_natural_frequency_and_damping() {
    let gyro = SecondOrderSensor::paper_gyro();
    assert_eq!(
        gyro,
        SecondOrderSensor::new(80.0 * std::f64::consts::PI, 0.25).unwrap()
    );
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
    // Each way a table is malformed is its own typed reason, with the
    // values that make it so (and the message the CLI shows).
    let table = |p: &[[f64; 2]]| match Table1::new(p) {
        Err(PlantError::Table { reason }) => reason,
        other => panic!("{other:?}"),
    };
    assert_eq!(table(&[[0.0, 1.0]]), TableError::TooFew { points: 1 });
    let e = table(&[[1.0, 1.0], [0.5, 2.0]]);
    assert_eq!(
        e,
        TableError::NotIncreasing {
            index: 1,
            x: 0.5,
            previous: 1.0
        }
    );
    assert_eq!(
        PlantError::Table { reason: e }.to_string(),
        "bad table: abscissae must strictly increase: point 1 has x = 0.5 after 1.0"
    );
    assert!(matches!(
        table(&[[0.0, 1.0], [1.0, f64::NAN]]),
        TableError::NotFinite { index: 1, x, y } if x == 1.0 && y.is_nan()
    ));
    assert!(matches!(
        Table1::try_from(vec![vec![0.0, 1.0], vec![1.0, 2.0, 3.0]]),
        Err(PlantError::Table {
            reason: TableError::Shape {
                index: 1,
                elements: 3
            }
        })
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

/// The pitch equations are stated once in matrix form (`pitch_blocks`) and
/// once as the truth's ordered sums (`pitch_rates`); the design models are
/// read from the blocks. They must agree: the truth without disturbances is
/// `A x + B delta + c`, the rate model is its `(v_z, q)` part, and the
/// attitude-rate regular form is the same equations reordered.
#[test]
fn the_truth_and_every_design_model_are_the_same_pitch_equations() {
    use vsc_core::nalgebra::{Vector1, Vector2, Vector3};
    use vsc_core::plant::{LinearPlant, RegularForm};
    use vsc_plants::launch::{
        pitch_blocks, pitch_rates, AttitudeRateModel, PitchModel, PitchRateModel, PitchSample,
    };
    let n = nominal();
    let (x, delta) = (Vector3::new(3.0, -0.02, 1.1), 0.013);
    for t in [0.0, 17.5, 60.0, 99.0] {
        let c = n.coefficients(t);
        let s = PitchSample {
            coeffs: c,
            f11: 0.0,
            f12: 0.0,
        };
        let truth = pitch_rates(&s, &x, delta);
        let (a, b, k) = pitch_blocks(&c);
        let blocks = a * x + b * delta + k;
        assert_relative_eq!(truth, blocks, max_relative = 1e-14, epsilon = 1e-14);
        // The models read the same blocks.
        let m = LinearPlant::<3, 1>::linear(&PitchModel { flight: &n }, t);
        assert_eq!((m.a, m.b, m.c), (a, b, k));
        let r = LinearPlant::<2, 1>::linear(&PitchRateModel { flight: &n }, t);
        let xr = Vector2::new(x[0], x[1]);
        let rate = r.a * xr + r.b * delta;
        // Without theta, v_z' loses Z_theta theta + c; q' is all there.
        assert_relative_eq!(rate[1], truth[1], max_relative = 1e-14);
        assert_relative_eq!(rate[0], truth[0] - c.ztheta * x[2] - c.c, max_relative = 1e-12);
        let g = RegularForm::<2, 1>::model(&AttitudeRateModel { flight: &n }, t);
        let (x1, x2) = (Vector2::new(x[0], x[2]), Vector1::new(x[1]));
        let x1_dot = g.a11 * x1 + g.a12 * x2 + g.c1;
        let x2_dot = g.a21 * x1 + g.a22 * x2 + g.b2 * delta + g.c2;
        // The regular form leaves Z_delta delta out of v_z' (module docs).
        assert_relative_eq!(x1_dot[0], truth[0] - c.zdelta * delta, max_relative = 1e-12);
        assert_relative_eq!(x1_dot[1], truth[2], max_relative = 1e-14);
        assert_relative_eq!(x2_dot[0], truth[1], max_relative = 1e-14);
    }
}

/// `PitchZeros` declares exactly the entries of `pitch_blocks` that are
/// zero by construction: with every coefficient non-zero, an entry is zero
/// if and only if it is declared (a declared entry that could be non-zero
/// would make the designer fall back; an undeclared zero costs operations).
#[test]
fn the_pitch_zeros_are_the_zeros_of_the_pitch_blocks() {
    use vsc_core::linalg::Zeros3;
    use vsc_plants::launch::{pitch_blocks, PitchCoefficients, PitchZeros};
    let c = PitchCoefficients {
        zv: -0.01,
        zq: 1.5,
        ztheta: -9.7,
        zdelta: 3.2,
        mvz: 0.002,
        mq: -0.05,
        mdelta: 1.9,
        c: 0.4,
    };
    let (a, b, _) = pitch_blocks(&c);
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(
                a[(i, j)] == 0.0,
                PitchZeros::A[i][j],
                "A[{i}][{j}] = {}",
                a[(i, j)]
            );
        }
        assert_eq!(b[i] == 0.0, PitchZeros::B[i], "B[{i}] = {}", b[i]);
    }
}

#[test]
fn a_pulse_names_the_window_in_which_it_acts() {
    use vsc_plants::signal::Pulse;
    let cases = [
        (Pulse::Zero, None),
        (
            Pulse::Step {
                value: 2.0,
                start: 1.0,
                end: 3.0,
            },
            Some((1.0, 3.0)),
        ),
        (
            Pulse::Step {
                value: 0.0,
                start: 1.0,
                end: 3.0,
            },
            None,
        ),
        (
            Pulse::Step {
                value: 1.0,
                start: 3.0,
                end: 3.0,
            },
            None,
        ),
        (
            Pulse::Gust {
                peak: -1.0,
                start: 5.0,
                duration: 2.0,
            },
            Some((5.0, 7.0)),
        ),
        (
            Pulse::Sine {
                amplitude: 0.1,
                start: 2.0,
                period: 4.0,
                end: 10.0,
            },
            Some((2.0, 10.0)),
        ),
    ];
    for (p, want) in cases {
        assert_eq!(p.window(), want, "{p:?}");
        // Outside its window a pulse is zero; inside, somewhere not.
        if let Some((s, e)) = want {
            assert_eq!(p.at(s - 1e-9), 0.0);
            assert_eq!(p.at(e), 0.0);
            assert!((0..100).any(|k| p.at(s + (e - s) * k as f64 / 100.0) != 0.0));
        }
    }
}
