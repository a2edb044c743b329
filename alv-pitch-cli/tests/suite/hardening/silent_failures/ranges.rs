//! Stated ranges: absurd physics refused by name at every range a comment
//! states, and values honoured or refused, never changed.

use super::*;

/// The numeric keys of the default scenario with the range its comment
/// states: `(table, key, lo, hi)`, a bound that names another field is
/// `None`.
fn stated_ranges() -> Vec<(String, String, Option<f64>, Option<f64>)> {
    let mut table = String::new();
    let mut out = Vec::new();
    for line in DEFAULT_TOML.lines() {
        let code = line.split('#').next().unwrap().trim();
        if let Some(t) = code.strip_prefix('[').and_then(|c| c.strip_suffix(']')) {
            table = t.to_string();
            continue;
        }
        let Some((key, value)) = code.split_once('=') else {
            continue;
        };
        if value.trim().parse::<f64>().is_err() {
            continue;
        }
        let comment = line.split_once('#').map_or("", |c| c.1);
        let Some(range) = comment.split("range ").nth(1) else {
            continue;
        };
        let (lo, hi) = range.split_once(" to ").unwrap();
        out.push((
            table.clone(),
            key.trim().to_string(),
            lo.trim().parse().ok(),
            hi.trim().parse().ok(),
        ));
    }
    out
}

#[test]
fn absurd_physics_is_refused_by_name_at_every_stated_range() {
    let ranges = stated_ranges();
    // Every numeric parameter states its range (thrust_vac states it in
    // words: a thrust-to-weight ratio).
    let numeric = DEFAULT_TOML
        .lines()
        .filter(|l| {
            let code = l.split('#').next().unwrap();
            code.split_once('=')
                .is_some_and(|(_, v)| v.trim().parse::<f64>().is_ok())
        })
        .count();
    assert_eq!(ranges.len() + 1, numeric, "{ranges:?}");
    let mut tried = 0;
    for (table, key, lo, hi) in &ranges {
        let field = format!("{table}.{key}");
        let mut outside = Vec::new();
        if let Some(lo) = lo {
            outside.push(lo - 1.0 - lo.abs());
        }
        if let Some(hi) = hi {
            outside.push(hi + 1.0 + hi.abs());
        }
        for v in outside {
            let e = alv_pitch::Scenario::from_toml(&with(table, key, &format!("{v:?}")))
                .err()
                .unwrap_or_else(|| panic!("{field} = {v:?} accepted"));
            let text = alv_pitch::error::chain(&e);
            // A range on another field's value is checked on its own name;
            // the vehicle's come through the plant with their prefix.
            assert!(text.contains(&format!("{field} = ")), "{field} = {v:?}: {text}");
            tried += 1;
        }
    }
    assert!(tried > 70, "{tried}");
    // The reported cases, and the tables' values.
    for (table, key, value, names) in [
        ("servo", "tau", "1e300", "servo.tau = 1e300"),
        ("vehicle", "thrust_vac", "1e308", "vehicle.thrust_vac"),
        (
            "vehicle",
            "x_cp",
            "[[0.0, 8.0], [3.0, 1e6]]",
            "vehicle.x_cp = 1000000.0",
        ),
        ("vehicle", "cd", "[[0.0, 0.3], [4.0, -0.3]]", "vehicle.cd = -0.3"),
        (
            "vehicle",
            "cn_alpha",
            "[[0.0, -2.2], [3.5, 2.3]]",
            "vehicle.cn_alpha = -2.2",
        ),
        (
            "vehicle",
            "cd",
            "[[0.0, 0.3], [400.0, 0.3]]",
            "Mach numbers in [0, 50]",
        ),
        ("vehicle", "inertia0", "3.9e12", "vehicle.inertia0"),
        ("vehicle", "x_exit", "28.0", "at or aft of the gimbal"),
        (
            "disturbances",
            "f12_step_end",
            "10.0",
            "a window ends after it starts",
        ),
    ] {
        let e = alv_pitch::Scenario::from_toml(&with(table, key, value)).unwrap_err();
        let text = alv_pitch::error::chain(&e);
        assert!(text.contains(names), "{table}.{key} = {value}: {text}");
    }
    // Through the command line too, exit 2 before any flight.
    let root = fresh("r3-physics");
    let (code, err) = run_in(&root, &["--set", "servo.tau=1e300", "simulate", "--law", "csm"]);
    clean(code, &err, 2, "servo.tau = 1e300: must be in [0.001, 1.0] s");
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn values_are_honoured_or_refused_never_changed() {
    let root = fresh("r3-values");
    // The coefficients' spacing: a multiple of the nominal grid is honoured
    // exactly, anything else is refused with the grid.
    let csv = ok_stdout(&root, &["coefficients", "--sample-dt", "0.02"]);
    let t: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(t.len(), 5001);
    for (k, w) in t.windows(2).enumerate() {
        assert!((w[1] - w[0] - 0.02).abs() < 1e-9, "row {k}: {w:?}");
    }
    for dt in ["0.015", "1e-4", "0.0333"] {
        let (code, err) = run_in(&root, &["coefficients", "--sample-dt", dt]);
        clean(code, &err, 2, "whole multiple of the nominal's grid");
    }
    // Steps that do not divide the horizon would move its end.
    for args in [
        vec!["simulate", "--law", "csm", "--dt", "0.0015"],
        vec!["--set", "program.table_dt=0.03", "simulate", "--law", "csm"],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "whole fraction of program.horizon");
    }
    // A campaign's trace columns are named by their time: a step that does
    // not divide the 0.5 s spacing is refused.
    let (code, err) = run_in(
        &root,
        &[
            "--set",
            "program.horizon=3",
            "--set",
            "integrator.dt=0.003",
            "monte-carlo",
            "--law",
            "csm",
            "--runs",
            "1",
            "--out",
            "mc",
        ],
    );
    clean(code, &err, 2, "trace spacing 0.5 s");
    // One --set is one value: a line break or a second assignment is refused.
    for set in [
        "dsm.wn=5\nrho=0.9",
        "dsm.wn=5\r",
        "dsm.wn=5 \n dsm.rho = 0.9",
        "dsm.wn = 5\u{7}",
    ] {
        let (code, err) = run_in(&root, &["--set", set, "scenario"]);
        clean(code, &err, 2, "--set");
    }
    let (code, err) = run_in(&root, &["--set", "dsm.wn={a = 1, b = 2}", "scenario"]);
    assert_eq!(code, Some(2), "{err}");
    std::fs::remove_dir_all(&root).ok();
}
