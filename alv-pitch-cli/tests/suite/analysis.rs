//! Frozen-time analysis of the autopilots: the design recovered from the
//! frozen loop, the frozen matrix against the loop's own response, the
//! margins against python-control's polynomial method, Nyquist against the
//! eigenvalues, and the `analyze` command.

use crate::support;
use support::{bin, fresh};

use alv_pitch::analysis::{analyse, instants, state_names, CSV_COLUMNS};
use alv_pitch::autopilot::PitchAutopilot;
use alv_pitch::{Autopilot, Flight, Scenario, Study};
use nalgebra::{Complex, DMatrix, DVector, SVector};
use vsc_core::blocks::PassThrough;
use vsc_core::design::Prototype;
use vsc_core::eigen::{eigenvalues, roots};
use vsc_core::feedback::FeedbackLoop;
use vsc_core::frozen::{linearize, FrozenTime};
use vsc_core::margins::{margins, polynomial_crossings, transfer_function};
use vsc_core::poly::Polynomial;
use vsc_core::sim::{simulate, ClosedLoop, Flow, Rk4, Span};
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::launch::PitchPlane;
use vsc_plants::signal::Signal;

fn study() -> Study {
    Study::new(Scenario::default()).unwrap()
}

/// Sorted for comparison: by real, then imaginary part.
fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    v
}

#[test]
fn the_dsm_design_is_recovered_from_the_frozen_loop() {
    // The DSM on its own design model (servo as modelled, perfect
    // measurement): the frozen closed loop must have the designed poles,
    // ITAE4(wn) (s + p) from the pole placement and -rho/(tau eps) from the
    // boundary layer, found here by another path: linearising the loop.
    let st = study();
    let sc = st.scenario();
    let controller = st.dsm().unwrap();
    let plant = PitchPlane {
        flight: st.nominal(),
        f11: Signal::zero(),
        f12: Signal::zero(),
    };
    let sys = FeedbackLoop::new(plant, controller)
        .with_actuator(FirstOrderActuator::new(sc.servo.tau, f64::INFINITY).unwrap())
        .with_sensor(PassThrough::<SVector<f64, 3>>::new());
    let itae = Prototype::Itae(4).polynomial(sc.dsm.wn).unwrap();
    for t in [10.0, 40.0, 75.0] {
        let s = sys.sample(t);
        let cmd = <alv_pitch::autopilot::DsmController as PitchAutopilot>::command(&s.controller);
        let mut x0 = SVector::<f64, 6>::zeros();
        x0[1] = cmd.q;
        x0[2] = cmd.theta;
        let f = linearize(&sys, t, sc.integrator.dt, &x0).unwrap();
        // The design in force at t, and its free pole.
        let mut probe = sys.clone();
        let p = probe.preview(t);
        probe.control(t, &s, &p, &x0, sc.integrator.dt);
        let design = probe.controller.design().unwrap();
        assert_eq!(design.held_steps, 0);
        let free = design.current.free[0];
        let layer = sc.dsm.rho / (sc.servo.tau * sc.dsm.eps);
        let target =
            &(&itae * &Polynomial::from_real_roots(&[-free])) * &Polynomial::from_real_roots(&[-layer]);
        let want = sorted(roots(&target).unwrap());
        let got = sorted(eigenvalues(&f.closed()).unwrap());
        assert_eq!(got.len(), 6);
        for (g, w) in got.iter().zip(&want) {
            assert!(
                (g - w).norm() <= 1e-6 * w.norm().max(1.0),
                "t = {t}: {got:?} vs {want:?}"
            );
        }
    }
}

/// The frozen matrix against the frozen loop's own response to a small
/// perturbation: two flights of the loop with its time frozen, from the
/// reference state and from a perturbed one, differ by the linear response
/// (the loop is affine inside its boundary layer).
fn frozen_response_matches(law: Autopilot, t: f64) {
    let st = study();
    let a = analyse(&st, law, &[t]).unwrap();
    let f = &a.rows[0].frozen;
    let cl = f.closed();
    let mut flight = st.prepare(law, None).unwrap();
    let servo = FirstOrderActuator::new(st.scenario().servo.tau, f64::INFINITY).unwrap();
    let h = 1e-5;
    let n = f.states();
    // Small against the layer: the DSM's sigma moves by hundreds of times
    // its compensator states.
    let dx: Vec<f64> = (0..n)
        .map(|i| 1e-8 * (1.0 + i as f64 * 0.3) * if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let cl_inv = cl.clone().try_inverse().unwrap();
    macro_rules! check {
        ($l:expr) => {{
            $l.actuator = servo;
            let base = $l.clone();
            let eps = base.controller.boundary_layer();
            // The flights start from the frozen loop's equilibrium x_eq = x0
            // - A_cl^-1 F(x0), so that nothing but the perturbation moves,
            // when it lies inside the boundary layer (the DSM's integral
            // action puts it there); else from the reference state x0, for
            // 10 ms (the CSM's equilibrium under the gravity terms sits at
            // the layer's edge).
            let sigma_at = |x: &[f64]| {
                let xs = vsc_core::state::StateVector::from_slice(x);
                let mut c = base.clone();
                let (s, pv) = (c.sample(t), c.preview(t));
                let u = c.control(t, &s, &pv, &xs, h);
                (c.controller.sigma(), c.derivative(&s, &xs, &u))
            };
            let x0: Vec<f64> = f.x0.iter().copied().collect();
            let step = &cl_inv * DVector::from_column_slice(sigma_at(&x0).1.as_slice());
            let x_eq: Vec<f64> = (0..n).map(|i| x0[i] - step[i]).collect();
            let (start, t_end) = if sigma_at(&x_eq).0.abs() < 0.5 * eps {
                (x_eq, 0.05)
            } else {
                (x0, 0.01)
            };
            let span = Span::new(0.0, t_end, h).unwrap();
            let lin = (&cl * t_end).exp() * DVector::from_column_slice(&dx);
            let fly = |x0: &[f64]| {
                let mut s = FrozenTime {
                    inner: base.clone(),
                    t,
                };
                let x = vsc_core::state::StateVector::from_slice(x0);
                let mut worst: f64 = 0.0;
                let out = simulate(&mut s, &Rk4, x, &span, |st| {
                    worst = worst.max(st.system.inner.controller.sigma().abs() / eps);
                    Flow::Continue
                });
                assert!(worst < 1.0, "{law:?}: sigma left the boundary layer ({worst})");
                out.x
            };
            let xp: Vec<f64> = start.iter().zip(&dx).map(|(a, b)| a + b).collect();
            let (b0, b1) = (fly(&start), fly(&xp));
            let scale = lin.amax();
            for i in 0..n {
                let diff = b1[i] - b0[i];
                assert!(
                    (diff - lin[i]).abs() <= 2e-3 * scale,
                    "{law:?} state {} ({}): flights differ by {diff:e}, the frozen matrix says {:e}",
                    i,
                    state_names(law)[i],
                    lin[i]
                );
            }
        }};
    }
    match &mut flight {
        Flight::Csm(l) => check!(l),
        Flight::Dsm(l) => check!(l),
        Flight::RateDsm(_) => unreachable!(),
    }
}

#[test]
fn the_frozen_matrix_predicts_the_frozen_loop_inside_the_boundary_layer() {
    for t in [20.0, 50.0] {
        frozen_response_matches(Autopilot::Csm, t);
        frozen_response_matches(Autopilot::Dsm, t);
    }
}

#[test]
fn margins_agree_with_the_polynomial_method_and_nyquist_with_the_eigenvalues() {
    let st = study();
    for law in [Autopilot::Csm, Autopilot::Dsm] {
        let a = analyse(&st, law, &instants(&st, 5.0, 15.0)).unwrap();
        assert!(a.skipped.is_empty(), "{:?}", a.skipped);
        for row in &a.rows {
            let l = row.frozen.loop_at_input(0).unwrap();
            let m = &row.margins;
            // python-control's polynomial crossings, on the transfer function
            // from eigenvalues (another path to L), scaled to the crossover.
            let tf = transfer_function(&l).unwrap();
            // At several frequency scales (each balances the coefficients
            // for the roots near it); the polynomials of degree 2n also give
            // roots of their rounding (where |L| is 1e-15 or 1e8): keep the
            // roots that L confirms.
            let at = |w: f64| l.eval_complex(Complex::new(0.0, w)).unwrap();
            let wgc = m.phase_margin().map_or(1.0, |g| g.w);
            let (mut wg, mut wp) = (Vec::<f64>::new(), Vec::<f64>::new());
            for ws in [1.0, wgc.sqrt(), wgc] {
                let (g, p) = polynomial_crossings(&tf, ws).unwrap();
                wg.extend(g.into_iter().filter(|&w| (at(w).norm() - 1.0).abs() < 1e-6));
                wp.extend(p.into_iter().filter(|&w| at(w).im.abs() < 1e-6 * at(w).norm()));
            }
            let dedup = |mut v: Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v.dedup_by(|a, b| (*a - *b).abs() <= 1e-6 * b.abs());
                v
            };
            let (wg, wp) = (dedup(wg), dedup(wp));
            let (gc, pc) = m.frequencies();
            assert_eq!(gc.len(), wg.len(), "{law:?} t = {}: {gc:?} vs {wg:?}", row.t);
            assert_eq!(pc.len(), wp.len(), "{law:?} t = {}: {pc:?} vs {wp:?}", row.t);
            for (x, y) in gc.iter().zip(&wg).chain(pc.iter().zip(&wp)) {
                assert!((x - y).abs() <= 1e-6 * y, "{law:?} t = {}: {x} vs {y}", row.t);
            }
            // The margins at those frequencies, from L itself.
            for g in &m.gain_crossovers {
                let v = tf.eval_complex(Complex::new(0.0, g.w));
                assert!((v.norm() - 1.0).abs() <= 1e-6);
                let pm = (180.0 + v.arg().to_degrees() + 180.0).rem_euclid(360.0) - 180.0;
                assert!(
                    (pm - g.phase_margin_deg).abs() <= 1e-6 * 180.0,
                    "{pm} vs {}",
                    g.phase_margin_deg
                );
            }
            // Nyquist agrees with the closed-loop eigenvalues: stable.
            assert_eq!(m.nyquist_closed_loop_unstable(), m.closed_loop_unstable as i64);
            assert!(m.is_stable(), "{law:?} t = {}: {m:?}", row.t);
            assert!(
                row.slowness() < 0.1,
                "{law:?} t = {}: frozen-time not justified",
                row.t
            );
        }
    }
}

#[test]
fn analyze_writes_the_margins_and_the_loop_that_python_control_reads() {
    let d = fresh("cli");
    let (csv, json) = (d.join("m.csv"), d.join("l.json"));
    let out = bin()
        .args(["analyze", "--law", "dsm", "--every", "10", "--out"])
        .arg(&csv)
        .args(["--loop-at", "40", "--loop-out"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.ends_with('\n'));
    let lines: Vec<&str> = text.lines().collect();
    let head: Vec<&str> = lines[0].split(',').collect();
    // The header a python-control script reads, spelled out (not the
    // writer's constant), then the real and imaginary part of one pole per
    // closed-loop state; docs/analysis.md lists every column.
    let expected = "t_s,law,gm_low_db,w_gm_low_rad_s,gm_high_db,w_gm_high_rad_s,pm_deg,w_pm_rad_s,\
                    delay_margin_ms,w_delay_margin_rad_s,gain_crossovers,phase_crossovers,ol_unstable_poles,\
                    nyquist_ccw,cl_unstable_poles,stable,min_damping,wn_min_damping_rad_s,slowest_pole_rad_s,\
                    fastest_pole_rad_s,plant_rate_1_s,gain_rate_1_s,slowness,design_held,eig_cond";
    let expected: Vec<&str> = expected.split(',').collect();
    assert_eq!(&head[..expected.len()], &expected[..]);
    let states = state_names(Autopilot::Dsm);
    assert_eq!(
        states.len(),
        8,
        "v_z, q, theta, delta, the gyro's two and W's two"
    );
    assert_eq!(head.len(), expected.len() + 2 * states.len());
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/analysis.md")).unwrap();
    for c in &expected {
        assert!(
            doc.contains(&format!("`{c}`")),
            "docs/analysis.md does not list `{c}`"
        );
    }
    assert_eq!(lines.len(), 1 + 11);
    assert!(lines[1..].iter().all(|l| l.split(',').count() == head.len()));
    // The exported loop: its closed loop a - b c has the CSV's poles.
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(j["t"], 40.0);
    assert_eq!(j["law"], "dsm");
    let rows = |k: &str| -> Vec<Vec<f64>> {
        j[k].as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect()
            })
            .collect()
    };
    let (a, b, c) = (rows("a"), rows("b"), rows("c"));
    let n = a.len();
    let am = DMatrix::from_fn(n, n, |i, k| a[i][k]);
    let bm = DMatrix::from_fn(n, 1, |i, _| b[i][0]);
    let cm = DMatrix::from_fn(1, n, |_, k| c[0][k]);
    let ev = sorted(eigenvalues(&(&am - &bm * &cm)).unwrap());
    let row40 = lines.iter().find(|l| l.starts_with("40.0,")).unwrap();
    let fields: Vec<f64> = row40
        .split(',')
        .skip(CSV_COLUMNS.len())
        .map(|v| v.parse().unwrap())
        .collect();
    let poles = sorted(fields.chunks(2).map(|p| Complex::new(p[0], p[1])).collect());
    for (x, y) in ev.iter().zip(&poles) {
        assert!((x - y).norm() <= 1e-9 * y.norm().max(1.0), "{ev:?} vs {poles:?}");
    }
    // The JSON's margins are those of the exported matrices.
    let l = vsc_core::poly::StateSpace {
        a: am,
        b: DVector::from_column_slice(bm.as_slice()),
        c: DVector::from_column_slice(cm.as_slice()),
        d: 0.0,
    };
    let m = margins(&l).unwrap();
    assert_eq!(
        j["margins"]["pm_deg"].as_f64().unwrap(),
        m.phase_margin().unwrap().phase_margin_deg
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn analyze_refuses_bad_instants_with_exit_2_naming_the_option() {
    for (args, name) in [
        (vec!["--at", "1000"], "--at"),
        (vec!["--at", "-1"], "--at"),
        (vec!["--every", "0"], "--every"),
        (vec!["--every", "-2"], "--every"),
        (vec!["--every", "1e-9"], "--every"),
        (vec!["--loop-at", "500", "--loop-out", "-"], "--loop-at"),
    ] {
        let out = bin()
            .args(["analyze", "--law", "csm"])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(name), "{args:?}: {err}");
    }
    // Half of the loop export, or both outputs on standard output.
    for args in [
        vec!["--loop-at", "40"],
        vec!["--loop-out", "x.json"],
        vec!["--at", "40", "--loop-at", "40", "--loop-out", "-"],
    ] {
        let out = bin()
            .args(["analyze", "--law", "csm"])
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

/// The largest entrywise `|a - b| / max(|b|, floor)` over the matrices.
fn matrix_gap(a: &DMatrix<f64>, b: &DMatrix<f64>, floor: f64) -> f64 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / y.abs().max(floor))
        .fold(0.0, f64::max)
}

#[test]
fn exact_jacobians_agree_with_the_differences_to_the_differences_own_error() {
    use alv_pitch::analysis::{analyse_with, csv, Jacobians};
    let s = study();
    let times = instants(&s, 0.0, 1.0);
    for law in [Autopilot::Csm, Autopilot::Dsm] {
        let diff = analyse_with(&s, law, &times, Jacobians::Differences).unwrap();
        let exact = analyse_with(&s, law, &times, Jacobians::Exact).unwrap();
        // The same instants analysed and skipped.
        let at = |a: &alv_pitch::analysis::Analysis| a.rows.iter().map(|r| r.t).collect::<Vec<_>>();
        assert_eq!(at(&diff), at(&exact), "{law:?}");
        let skipped = |a: &alv_pitch::analysis::Analysis| a.skipped.iter().map(|s| s.0).collect::<Vec<_>>();
        assert_eq!(skipped(&diff), skipped(&exact), "{law:?}");
        let mut worst = [0.0f64; 3];
        for (d, e) in diff.rows.iter().zip(&exact.rows) {
            let (d, e) = (&d.frozen, &e.frozen);
            assert_eq!(d.u0, e.u0, "{law:?} at {}: the same base command", d.t);
            // Relative to each matrix's largest entry: entries that are zero
            // exactly are rounding-sized in the differences.
            for (w, (x, y)) in worst.iter_mut().zip([(&d.a, &e.a), (&d.b, &e.b), (&d.k, &e.k)]) {
                let scale = y.amax().max(1e-300);
                *w = w.max(matrix_gap(x, y, scale));
            }
        }
        println!("{law:?}: differences within {worst:?} of the exact A, B, K (relative to each matrix's largest entry)");
        for w in worst {
            assert!(w <= 1e-8, "{law:?}: {worst:?}");
        }
        // The margins' columns, entry by entry.
        let rows = |a: &alv_pitch::analysis::Analysis| -> Vec<Vec<f64>> {
            csv(law, &a.rows)
                .lines()
                .skip(1)
                .map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect())
                .collect()
        };
        let (rd, re) = (rows(&diff), rows(&exact));
        // The worst relative gap of each column (the law's column is not a
        // number, so numeric column c is CSV column c + 1 from the second on).
        let mut worst_col = vec![(0.0f64, 0.0f64); rd[0].len()];
        for (a, b) in rd.iter().zip(&re) {
            assert_eq!(a.len(), b.len());
            for (c, (x, y)) in a.iter().zip(b).enumerate() {
                if x.is_finite() && y.is_finite() {
                    let g = (x - y).abs() / y.abs().max(1e-6);
                    if g > worst_col[c].0 {
                        worst_col[c] = (g, b[0]);
                    }
                } else {
                    assert_eq!(x.is_nan(), y.is_nan(), "{law:?} column {c}");
                }
            }
        }
        let name = |c: usize| {
            if c == 0 {
                "t_s".to_string()
            } else {
                CSV_COLUMNS.get(c + 1).map_or_else(
                    || format!("pole column {}", c + 1 - CSV_COLUMNS.len()),
                    |s| s.to_string(),
                )
            }
        };
        for (c, (g, t)) in worst_col.iter().enumerate() {
            if *g > 1e-9 {
                println!("{law:?}: {} within {g:e} (worst at t = {t} s)", name(c));
            }
        }
        // The high-frequency margins (gain, phase, delay and their
        // frequencies) to 1e-9. What the slowest pole governs is
        // ill-conditioned: about 1e-3 rad/s in entries up to 1e5, it moves
        // by up to 1e-5 of itself at t = 98 s, and with it the low-frequency
        // gain margin (1e-8) and its frequency (1e-6).
        let col = |name: &str| CSV_COLUMNS.iter().position(|&s| s == name).unwrap() - 1;
        for name in [
            "gm_high_db",
            "w_gm_high_rad_s",
            "pm_deg",
            "w_pm_rad_s",
            "delay_margin_ms",
            "w_delay_margin_rad_s",
        ] {
            assert!(
                worst_col[col(name)].0 <= 1e-9,
                "{law:?} {name}: {:?}",
                worst_col[col(name)]
            );
        }
        for (name, tol) in [
            ("gm_low_db", 1e-7),
            ("w_gm_low_rad_s", 1e-5),
            ("slowest_pole_rad_s", 1e-4),
        ] {
            assert!(
                worst_col[col(name)].0 <= tol,
                "{law:?} {name}: {:?}",
                worst_col[col(name)]
            );
        }
        assert!(worst_col.iter().all(|w| w.0 <= 1e-4), "{law:?}: {worst_col:?}");
    }
}
