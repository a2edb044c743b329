//! Integration tests of the ALV pitch study: the paper's claim at its
//! constants, step-size convergence, the on-line design against an
//! independent root computation, and the command-line interface.

use crate::support;
use support::bin;

use alv_pitch::scenario::{DsmReading, DEFAULT_TOML};
use alv_pitch::{Autopilot, Scenario, Study};
use vsc_core::design::Prototype;

fn study(s: Scenario) -> Study {
    Study::new(s).expect("valid scenario")
}

#[test]
fn default_toml_is_the_default_scenario() {
    assert_eq!(Scenario::from_toml(DEFAULT_TOML).unwrap(), Scenario::default());
}

#[test]
fn dsm_withstands_what_the_paper_csm_does_not() {
    let st = study(Scenario::default());
    let dsm = st.simulate(Autopilot::Dsm, 0).unwrap().metrics;
    let csm = st.simulate(Autopilot::Csm, 0).unwrap().metrics;
    assert!(dsm.completed, "{dsm:?}");
    assert!(dsm.max_abs_alpha_deg < 10.0, "{dsm:?}");
    assert!(
        dsm.max_abs_theta_e_deg * 10.0 < csm.max_abs_theta_e_deg,
        "dsm {} vs csm {}",
        dsm.max_abs_theta_e_deg,
        csm.max_abs_theta_e_deg
    );
    // The CSM's drift is the ramp (f12 - rho)/K of the spec: over the 30 s of
    // the f12 step that is at most (0.05 - 0.01) * 30 rad = 68.8 deg.
    let ramp = (0.05f64 - 0.01) * 30.0;
    assert!(csm.max_abs_theta_e_deg <= ramp.to_degrees() * 1.01, "{csm:?}");
    assert!(csm.max_abs_theta_e_deg >= ramp.to_degrees() * 0.9, "{csm:?}");
    assert_eq!(dsm.held_steps, 0);
}

#[test]
fn csm_with_rho_above_f12_copes() {
    // Honest comparison: f12 is matched to delta in the q equation.
    let mut s = Scenario::default();
    s.csm.rho = 0.1;
    let m = study(s).simulate(Autopilot::Csm, 0).unwrap().metrics;
    assert!(m.completed && m.max_abs_theta_e_deg < 0.1, "{m:?}");
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-12)
}

#[test]
fn halving_the_step_changes_the_metrics_by_less_than_two_percent() {
    for law in [Autopilot::Csm, Autopilot::Dsm] {
        let a = study(Scenario::default()).simulate(law, 0).unwrap().metrics;
        let mut s = Scenario::default();
        s.integrator.dt /= 2.0;
        let b = study(s).simulate(law, 0).unwrap().metrics;
        for (name, x, y) in [
            ("max theta_e", a.max_abs_theta_e_deg, b.max_abs_theta_e_deg),
            ("rms theta_e", a.rms_theta_e_deg, b.rms_theta_e_deg),
            ("max q_e", a.max_abs_q_e_deg_s, b.max_abs_q_e_deg_s),
            ("itae", a.itae_theta_e, b.itae_theta_e),
            ("max delta", a.max_abs_delta_deg, b.max_abs_delta_deg),
            ("max alpha", a.max_abs_alpha_deg, b.max_abs_alpha_deg),
            ("tv delta_c", a.tv_delta_c_deg, b.tv_delta_c_deg),
        ] {
            assert!(rel(x, y) < 0.02, "{law:?} {name}: {x} vs {y}");
        }
    }
}

#[test]
fn design_places_four_poles_on_the_itae_roots() {
    for wn in [2.0, 5.0] {
        // Independent reference: the ITAE-4 roots by faer.
        let expect = vsc_core::eigen::roots(&Prototype::Itae(4).polynomial(wn).unwrap()).unwrap();
        for t in [5.0, 20.0, 40.0, 55.0, 80.0, 100.0] {
            let out = bin()
                .args(["design", "--at", &t.to_string(), "--wn", &wn.to_string()])
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            assert_eq!(j["held"], false);
            let poles: Vec<(f64, f64)> = j["poles"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                .collect();
            assert_eq!(poles.len(), 5);
            for r in &expect {
                let best = poles
                    .iter()
                    .map(|(re, im)| ((re - r.re).powi(2) + (im - r.im).powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    best < 1e-8 * wn,
                    "t = {t}, wn = {wn}: ITAE root {r} missed by {best}"
                );
            }
            // The fifth is the free pole -p, next to the slow plant zero -n0/Mdelta.
            let p = j["p"].as_f64().unwrap();
            assert!(
                poles
                    .iter()
                    .any(|(re, im)| (re + p).abs() < 1e-8 && im.abs() < 1e-12),
                "free pole {p} not found"
            );
            let pl = &j["plant"];
            let f = |k: &str| pl[k].as_f64().unwrap();
            let zero = (f("Mvz") * f("Zdelta") - f("Mdelta") * f("Zv")) / f("Mdelta");
            assert!(
                (p - zero).abs() < 0.2 * zero.abs() + 1e-3,
                "t = {t}: p = {p}, zero = {zero}"
            );
            let cond = j["cond"].as_f64().unwrap();
            assert!(cond.is_finite() && cond < 1e4, "cond {cond}");
        }
    }
}

#[test]
fn rejected_reading_is_lost_within_seconds() {
    let mut s = Scenario::default();
    s.dsm.reading = DsmReading::RateAllPoles;
    let m = study(s).simulate(Autopilot::Dsm, 0).unwrap().metrics;
    assert!(!m.completed, "{m:?}");
    assert!(m.lost_at.unwrap() < 15.0, "{m:?}");
    assert!(
        m.held_steps > 0,
        "the near-singular early designs are held: {m:?}"
    );
}

#[test]
fn paper_wn_is_lost_at_the_f12_step() {
    let mut s = Scenario::default();
    s.dsm.wn = 20.0 * std::f64::consts::PI;
    let m = study(s).simulate(Autopilot::Dsm, 0).unwrap().metrics;
    assert!(!m.completed);
    let t = m.lost_at.unwrap();
    assert!((30.0..40.0).contains(&t), "lost at {t}");
}

#[test]
fn cli_outputs_have_the_specified_columns_and_keys() {
    let out = bin().args(["coefficients", "--sample-dt", "5"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,V,h,mach,qbar,theta_c,q_c,qdot_c,Zv,Zq,Ztheta,Zdelta,Mvz,Mq,Mdelta,c"
    );
    assert_eq!(lines.count(), 21);

    let dir = std::env::temp_dir().join(format!("alv-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("trace.csv");
    let metrics = dir.join("m.json");
    let out = bin()
        .args(["simulate", "--law", "dsm", "--every-steps", "1000", "--out"])
        .arg(&trace)
        .arg("--metrics")
        .arg(&metrics)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let t = std::fs::read_to_string(&trace).unwrap();
    assert_eq!(
        t.lines().next().unwrap(),
        "t_s,theta_c_rad,theta_rad,q_c_rad_s,q_rad_s,q_m_rad_s,v_z_m_s,alpha_rad,delta_rad,delta_c_rad,\
         theta_e_rad,q_e_rad_s,sigma_rad,f11_m_s2,f12_rad_s2,a1,a2_1_s,a3_1_s2,b2_1_s,p_1_s"
    );
    assert_eq!(t.lines().count(), 102);
    // No output shows a sign its value does not have: delta_c is -0.0 at
    // lift-off, written 0.0.
    let fields: Vec<&str> = t.lines().skip(1).flat_map(|l| l.split(',')).collect();
    assert!(fields.iter().all(|f| *f != "-0.0" && f.parse::<f64>().is_ok()));
    assert!(
        t.lines().nth(1).unwrap().split(',').nth(9) == Some("0.0"),
        "delta_c at t = 0"
    );
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    let keys: Vec<&str> = m.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        &keys[..12],
        &[
            "law",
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
            "steps"
        ]
    );
    // A lost run is a result: exit 0, completed false, a warning.
    let out = bin()
        .args(["simulate", "--law", "dsm", "--wn", "62.83185307179586"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(m["completed"], false);
    assert!(String::from_utf8_lossy(&out.stderr).contains("warning"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_arguments_exit_2_with_the_field_named() {
    for (args, field) in [
        (vec!["simulate", "--law", "dsm", "--wn", "-1"], "--wn"),
        (vec!["simulate", "--law", "dsm", "--dt", "0.05"], "--dt"),
        (vec!["simulate", "--law", "xyz"], "--law"),
        (vec!["design", "--at", "500"], "--at"),
        (vec!["coefficients", "--sample-dt", "nan"], "--sample-dt"),
    ] {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(field), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn closed_form_design_equals_the_general_sylvester_solver_along_the_flight() {
    use vsc_core::nalgebra::Vector3;
    use vsc_core::plant::{RegularForm, ServoAugmented};
    use vsc_laws::dsm::{ClosedFormDesigner, CompensatorDesigner, PolePlacementDesigner};
    use vsc_plants::launch::PitchModel;
    let st = study(Scenario::default());
    let model = ServoAugmented::new(PitchModel { flight: st.nominal() }, [st.scenario().servo.tau]).unwrap();
    let h = Vector3::new(0.0, 0.0, 1.0);
    for wn in [1.0, 5.0, 20.0] {
        let t4 = Prototype::Itae(4).polynomial(wn).unwrap();
        let general: PolePlacementDesigner<3, 2> =
            PolePlacementDesigner::new(h, [0.0], t4.coeffs(), wn, f64::INFINITY).unwrap();
        let closed = ClosedFormDesigner::itae(h, wn, f64::INFINITY).unwrap();
        for pt in st.nominal().points().iter().step_by(250) {
            let m = model.model(pt.t);
            let g = general.design(pt.t, &m).unwrap();
            let c = closed.design(pt.t, &m).unwrap();
            let (gi, ci) = (g.w.indices(), c.w.indices());
            for (k, name) in ["a1", "a2", "a3", "b2"].iter().enumerate() {
                assert!(
                    (ci[k] - gi[k]).abs() <= 1e-9 * gi[k].abs().max(1.0),
                    "wn {wn} t {}: {name} {} vs {}",
                    pt.t,
                    ci[k],
                    gi[k]
                );
            }
            assert!(
                (c.free[0] - g.free[0]).abs() <= 1e-9 * g.free[0].abs().max(1e-3),
                "wn {wn} t {}: p {} vs {}",
                pt.t,
                c.free[0],
                g.free[0]
            );
            assert!(
                (c.cond - g.cond).abs() <= 1e-9 * g.cond,
                "cond {} vs {}",
                c.cond,
                g.cond
            );
        }
    }
}

#[test]
fn the_pitch_planes_declared_zeros_give_the_same_designs_bit_for_bit() {
    use vsc_core::linalg::{siso_transfer3_row, siso_transfer3_zeros, OutputRow};
    use vsc_core::nalgebra::Vector3;
    use vsc_core::plant::{RegularForm, ServoAugmented};
    use vsc_laws::dsm::{ClosedFormDesigner, CompensatorDesigner};
    use vsc_plants::launch::{PitchModel, PitchZeros};
    let st = study(Scenario::default());
    let model = ServoAugmented::new(PitchModel { flight: st.nominal() }, [st.scenario().servo.tau]).unwrap();
    let h = Vector3::new(0.0, 0.0, 1.0);
    let dense = ClosedFormDesigner::itae(h, st.scenario().dsm.wn, st.scenario().dsm.max_cond).unwrap();
    let zeros = dense.clone().with_zeros::<PitchZeros>();
    let row = OutputRow::new(h);
    let (mut designs, mut held) = (0, 0);
    // Every grid point and every midpoint between two.
    let pts = st.nominal().points();
    let times = pts
        .iter()
        .map(|p| p.t)
        .chain(pts.windows(2).map(|w| 0.5 * (w[0].t + w[1].t)));
    for t in times {
        let m = model.model(t);
        let b = m.a12.column(0).into_owned();
        let (n, d) = siso_transfer3_zeros::<PitchZeros, f64>(&m.a11, &b, &row);
        let (nd, dd) = siso_transfer3_row(&m.a11, &b, &row);
        // The same values; only a zero's sign may differ (d0 = -Z_theta M_vz
        // is a signed zero at lift-off, where M_vz = 0).
        assert_eq!((n, d), (nd, dd), "t = {t}: transfer function");
        let bits = |v: [f64; 3]| v.map(|x| if x == 0.0 { 0 } else { x.to_bits() });
        assert_eq!(
            (bits(n), bits(d)),
            (bits(nd), bits(dd)),
            "t = {t}: transfer function's bits"
        );
        match (dense.design(t, &m), zeros.design(t, &m)) {
            (Ok(a), Ok(b)) => {
                let w = |d: &vsc_laws::dsm::Design<2>| d.w.indices().map(f64::to_bits);
                assert_eq!(w(&a), w(&b), "t = {t}: W");
                assert_eq!(a.free[0].to_bits(), b.free[0].to_bits(), "t = {t}: p");
                assert_eq!(a.cond.to_bits(), b.cond.to_bits(), "t = {t}: cond");
                designs += 1;
            }
            (Err(a), Err(b)) => {
                assert_eq!(a, b, "t = {t}");
                held += 1;
            }
            (a, b) => panic!("t = {t}: {a:?} vs {b:?}"),
        }
    }
    assert!(designs > 1000, "{designs} designs, {held} refused");
}

#[test]
fn badly_conditioned_designs_are_held_and_counted_without_nan() {
    // At wn = 5 the normalised condition number falls from about 925 at lift-off to 250 at
    // 100 s: with max_cond = 600 the early redesigns are refused and the first good design
    // (found on the grid) is held, then the redesigns are taken.
    let mut s = Scenario::default();
    s.dsm.max_cond = 600.0;
    let st = study(s);
    let run = st.simulate(Autopilot::Dsm, 1000).unwrap();
    let m = &run.metrics;
    assert!(m.completed, "{m:?}");
    assert!(
        m.held_steps > 1000 && m.held_steps < m.steps / 2,
        "held {} of {}",
        m.held_steps,
        m.steps
    );
    let a1 = run.channel(alv_pitch::trace::Channel::A1).unwrap();
    let tr = run.trace.unwrap();
    assert!(tr.rows().all(|r| r.iter().all(|v| v.is_finite())));
    // The held design is constant while held: a1 does not move over the first seconds.
    assert_eq!(a1[0], a1[5]);
    assert_ne!(a1[5], a1[90]);
    // A threshold no design meets is bad input, not a panic.
    let mut s = Scenario::default();
    s.dsm.max_cond = 10.0;
    assert!(study(s).dsm().is_err());
}

#[test]
fn the_relay_regime_begins_where_the_sampled_layer_has_q_t_two() {
    // Variant (b) cancels the servo, so inside the layer the sampled
    // sliding variable steps as s(k+1) = (1 - q T) s(k) with the layer's
    // gain q = rho / (tau eps) (vsc_laws::discrete): stable for q T < 2, a
    // relay beyond. The defaults sit at q T = 1 (rho 0.1, tau 0.1 s,
    // eps 1e-3, T = 1 ms) and the paper's rho = 1 at q T = 10. The flights
    // switch regime where the discrete analysis says, in rho and in T.
    let tv = |rho: f64, dt: f64| {
        let mut s = Scenario::default();
        s.dsm.rho = rho;
        s.integrator.dt = dt;
        let q_t = rho / (s.servo.tau * s.dsm.eps) * dt;
        let m = study(s).simulate(Autopilot::Dsm, 0).unwrap().metrics;
        assert!(m.completed, "{m:?}");
        (q_t, m.tv_delta_c_deg)
    };
    let smooth = tv(0.1, 1e-3).1;
    for (rho, dt) in [(0.195, 1e-3), (0.205, 1e-3), (1.0, 1e-3), (1.0, 1.6e-4)] {
        let (q_t, v) = tv(rho, dt);
        println!("rho = {rho}, T = {dt}: q T = {q_t:.3}, total variation of delta_c {v:.1} deg");
        if q_t < 2.0 {
            assert!(
                (v - smooth).abs() < 0.01 * smooth,
                "q T = {q_t}: {v} deg, the defaults {smooth} deg"
            );
        } else {
            assert!(v > 1e4 * smooth, "q T = {q_t}: {v} deg, no relay");
        }
    }
}
