//! Snapshot regression tests (insta) of the study at its defaults.
//!
//! What is snapshotted:
//! - `coefficients`: the nominal flight and the seven coefficients plus `c`, every 5 s;
//! - `trajectory_csm`, `trajectory_dsm`: theta_e, q_e, delta, delta_c, alpha, sigma every 1 s;
//! - `w_indices`: the DSM's a1, a2, a3, b2 and free pole p every 5 s;
//! - `metrics`: the metrics of both laws, with the structural facts (steps, held designs,
//!   sign changes of sigma, rate-limited steps) exact.
//!
//! Floats are printed with 5 significant digits (metrics and coefficients 6) in scientific
//! notation, and values below a stated floor (1e-9 in their unit) as 0, so that a one-ulp
//! change of a libm cannot move them but a change of behaviour does.
//!
//! To review an intended change: `cargo insta test -p alv-pitch --review` (or run the tests,
//! then `cargo insta review`), inspect each diff, accept, and commit the `.snap` files with the
//! change that caused them. CI runs with `CI=true`/`INSTA_UPDATE=no`: a missing or different
//! snapshot fails and nothing is written.

use std::fmt::Write as _;

use alv_pitch::{Autopilot, Scenario, Study};
use vsc_core::sim::SnapshotText;

/// `v` with `sig` significant digits, 0 below `floor`: the framework's
/// snapshot form ([`SnapshotText`]), which users' own snapshots use too.
fn r(v: f64, sig: usize, floor: f64) -> String {
    SnapshotText {
        digits: sig,
        floor,
        every: 1,
        columns: &[],
    }
    .value(v)
}

fn table(header: &[&str], rows: impl Iterator<Item = Vec<String>>) -> String {
    let mut s = header.join(" ");
    s.push('\n');
    for row in rows {
        s.push_str(&row.join(" "));
        s.push('\n');
    }
    s
}

fn study() -> Study {
    Study::new(Scenario::default()).unwrap()
}

#[test]
fn coefficients() {
    let st = study();
    let stride = (5.0 / st.nominal().dt()).round() as usize;
    let rows = st.nominal().points().iter().step_by(stride).map(|p| {
        let c = p.coeffs;
        [
            p.t, p.v, p.h, p.mach, p.qbar, p.theta_c, p.q_c, p.qdot_c, c.zv, c.zq, c.ztheta, c.zdelta, c.mvz,
            c.mq, c.mdelta, c.c,
        ]
        .iter()
        .map(|&v| r(v, 6, 1e-9))
        .collect()
    });
    let t = table(
        &[
            "t", "V", "h", "mach", "qbar", "theta_c", "q_c", "qdot_c", "Zv", "Zq", "Ztheta", "Zdelta", "Mvz",
            "Mq", "Mdelta", "c",
        ],
        rows,
    );
    insta::assert_snapshot!("coefficients", t);
}

fn trajectory(law: Autopilot) -> (String, alv_pitch::Run) {
    let st = study();
    let every = (1.0 / st.scenario().integrator.dt).round() as usize;
    let run = st.simulate(law, every).unwrap();
    let tr = run.trace.as_ref().unwrap();
    let text = SnapshotText {
        digits: 5,
        floor: 1e-9,
        every: 1,
        columns: &[
            "t_s",
            "theta_e_rad",
            "q_e_rad_s",
            "delta_rad",
            "delta_c_rad",
            "alpha_rad",
            if law == Autopilot::Csm {
                "sigma_rad_s"
            } else {
                "sigma_rad"
            },
        ],
    };
    (text.render(tr).unwrap(), run)
}

#[test]
fn trajectory_csm() {
    let (t, _) = trajectory(Autopilot::Csm);
    insta::assert_snapshot!("trajectory_csm", t);
}

#[test]
fn trajectory_dsm_and_w_indices() {
    let (t, run) = trajectory(Autopilot::Dsm);
    insta::assert_snapshot!("trajectory_dsm", t);
    let tr = run.trace.as_ref().unwrap();
    let text = SnapshotText {
        digits: 5,
        floor: 1e-9,
        every: 5,
        columns: &["t_s", "a1", "a2_1_s", "a3_1_s2", "b2_1_s", "p_1_s"],
    };
    insta::assert_snapshot!("w_indices", text.render(tr).unwrap());
}

#[test]
fn metrics() {
    let st = study();
    let mut s = String::new();
    for law in [Autopilot::Csm, Autopilot::Dsm] {
        let m = st.simulate(law, 0).unwrap().metrics;
        let lost = m.lost_at.map_or("none".to_string(), |t| r(t, 6, 0.0));
        writeln!(s, "law: {}", m.law).unwrap();
        writeln!(s, "  completed: {} lost_at: {lost}", m.completed).unwrap();
        for (k, v) in [
            ("max_abs_theta_e_deg", m.max_abs_theta_e_deg),
            ("rms_theta_e_deg", m.rms_theta_e_deg),
            ("max_abs_q_e_deg_s", m.max_abs_q_e_deg_s),
            ("itae_theta_e", m.itae_theta_e),
            ("max_abs_delta_deg", m.max_abs_delta_deg),
            ("max_abs_alpha_deg", m.max_abs_alpha_deg),
            ("tv_delta_c_deg", m.tv_delta_c_deg),
        ] {
            writeln!(s, "  {k}: {}", r(v, 6, 1e-9)).unwrap();
        }
        writeln!(
            s,
            "  steps: {} held_steps: {} sigma_sign_changes: {} rate_limited_steps: {}",
            m.steps, m.held_steps, m.sigma_sign_changes, m.rate_limited_steps
        )
        .unwrap();
    }
    insta::assert_snapshot!("metrics", s);
}

/// The frozen-time margins of both laws every 10 s, with the structural
/// facts (open-loop unstable poles, Nyquist encirclements, crossings) exact.
#[test]
fn margins() {
    let st = study();
    let times = alv_pitch::analysis::instants(&st, 0.0, 10.0);
    let mut out = String::new();
    for law in [Autopilot::Csm, Autopilot::Dsm] {
        let a = alv_pitch::analysis::analyse(&st, law, &times).unwrap();
        assert!(a.skipped.is_empty());
        let opt = |v: Option<f64>| v.map_or("none".to_string(), |x| r(x, 5, 1e-9));
        let rows = a.rows.iter().map(|f| {
            let m = &f.margins;
            let z = f.least_damped().unwrap();
            vec![
                r(f.t, 5, 1e-9),
                opt(m.gain_margin_low().map(|p| p.gain_margin_db())),
                opt(m.gain_margin_high().map(|p| p.gain_margin_db())),
                opt(m.phase_margin().map(|g| g.phase_margin_deg)),
                opt(m.phase_margin().map(|g| g.w)),
                opt(m.delay_margin().map(|d| d.1 * 1e3)),
                r(z.zeta, 5, 1e-9),
                r(z.wn, 5, 1e-9),
                format!("{}/{}", m.gain_crossovers.len(), m.phase_crossovers.len()),
                format!(
                    "{}/{}/{}",
                    m.open_loop_unstable, m.nyquist_ccw, m.closed_loop_unstable
                ),
            ]
        });
        let _ = writeln!(out, "{}", law.name());
        out.push_str(&table(
            &[
                "t_s",
                "gm_low_db",
                "gm_high_db",
                "pm_deg",
                "w_pm_rad_s",
                "dm_ms",
                "min_zeta",
                "wn_min_zeta",
                "crossings_g/p",
                "P/ccw/Z",
            ],
            rows,
        ));
    }
    insta::assert_snapshot!(out);
}

/// The data behind the CSM-vs-DSM figure (Figure 9), every 5 s, and the
/// shaded disturbance windows: what the figure shows, not its pixels.
#[test]
fn figure_data() {
    let st = study();
    let every = (0.1 / st.scenario().integrator.dt).round() as usize;
    let (csm, dsm) = (
        st.simulate(Autopilot::Csm, every).unwrap(),
        st.simulate(Autopilot::Dsm, every).unwrap(),
    );
    let c = alv_pitch::cases::Comparison::of(&csm, &dsm);
    let (t, dc, dd) = (&c.t, &c.delta_c_csm_deg, &c.delta_c_dsm_deg);
    let (ac, ad) = (c.abs_theta_e_csm_deg(), c.abs_theta_e_dsm_deg());
    let rows = (0..t.len()).step_by(50).map(|k| {
        [t[k], ac[k], ad[k], dc[k], dd[k]]
            .iter()
            .map(|&v| r(v, 4, 1e-9))
            .collect()
    });
    let mut out = table(
        &[
            "t_s",
            "abs_theta_e_csm_deg",
            "abs_theta_e_dsm_deg",
            "delta_c_csm_deg",
            "delta_c_dsm_deg",
        ],
        rows,
    );
    let _ = writeln!(out, "windows_s {:?}", st.scenario().disturbances.windows());
    insta::assert_snapshot!(out);
}
