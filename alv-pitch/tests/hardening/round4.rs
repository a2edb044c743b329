//! The fourth round of the adversarial suite (issue 38): bounded analysis,
//! absurd values, outputs that never replace a stranger's file, one rule for
//! every output path, environment variables and messages. Each test is a
//! class, tried with several cases.

use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::Scenario;

/// The fields of the default TOML whose comment states a numeric range
/// `range LO to ...`, with LO: (path, LO).
fn stated_lower_bounds() -> Vec<(String, f64)> {
    let mut table = String::new();
    let mut out = Vec::new();
    for line in DEFAULT_TOML.lines() {
        let code = line.split('#').next().unwrap().trim();
        if code.starts_with('[') {
            table = code.trim_matches(|c| c == '[' || c == ']').to_string();
            continue;
        }
        let Some((key, _)) = code.split_once('=') else {
            continue;
        };
        let Some(comment) = line.split_once('#').map(|(_, c)| c) else {
            continue;
        };
        let Some(range) = comment.split("range ").nth(1) else {
            continue;
        };
        let lo = range.split_whitespace().next().unwrap();
        if let Ok(lo) = lo.parse::<f64>() {
            out.push((format!("{table}.{}", key.trim()), lo));
        }
    }
    out
}

/// Every numeric range of the default scenario has the lower bound its
/// comment states: a value just below it is refused naming the field, and
/// no field of a physical scale accepts an absurdly small value (1e-300).
#[test]
fn every_range_has_the_lower_bound_its_comment_states() {
    let bounds = stated_lower_bounds();
    assert!(bounds.len() >= 40, "{bounds:?}");
    for (path, lo) in &bounds {
        let below = if *lo == 0.0 { -1e-9 } else { lo - 1e-6 * lo.abs() };
        let e = Scenario::default()
            .with_set(&format!("{path}={below:e}"))
            .and_then(|s| s.validate())
            .expect_err(&format!("{path} = {below:e} (below {lo}) was accepted"));
        assert!(e.to_string().contains(path.as_str()), "{path}: {e}");
    }
    // No range starts at 0 for a scale whose zero no real system has: the
    // fields of the boundary layers, durations, periods, frequencies,
    // damping and inertia all state a positive bound.
    for path in [
        "csm.eps",
        "csm.k",
        "dsm.eps",
        "dsm.wn",
        "disturbances.f12_sine_period",
        "disturbances.f11_gust_duration",
        "program.tau_kick",
        "program.horizon",
        "servo.tau",
        "servo.rate_limit_deg_s",
        "gyro.wn",
        "gyro.zeta",
        "loss.theta_e_max_deg",
        "loss.alpha_max_deg",
        "dispersions.truth_table_dt",
        "vehicle.propellant",
    ] {
        let lo = bounds
            .iter()
            .find(|(p, _)| p == path)
            .unwrap_or_else(|| panic!("{path} states no numeric range"))
            .1;
        assert!(lo > 0.0, "{path} starts at {lo}");
        let e = Scenario::default()
            .with_set(&format!("{path}=1e-300"))
            .and_then(|s| s.validate())
            .unwrap_err();
        assert!(e.to_string().contains(path), "{e}");
    }
    // The inertias are bounded below by a radius of gyration of 1 % of the
    // length.
    for path in ["vehicle.inertia0", "vehicle.inertia1"] {
        let e = Scenario::default()
            .with_set(&format!("{path}=1e-300"))
            .and_then(|s| s.validate())
            .unwrap_err();
        assert!(e.to_string().contains("radius of gyration"), "{e}");
    }
    // The defaults sit inside every range.
    Scenario::default().validate().unwrap();
}
