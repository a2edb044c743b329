//! Bad input, faults and determinism: every malformed scenario gets exit
//! code 2 and names its field; random mutations never panic; runs are
//! byte-for-byte reproducible; a failed write keeps the previous file.

use crate::support;
use support::{bin, fresh, with};

use std::path::Path;
use std::process::Command;

use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::{Autopilot, Scenario, Study};
use alv_pitch_cli::output::write_atomic;
use proptest::prelude::*;

fn run_with(text: &str, dir: &Path, i: usize) -> (Option<i32>, String) {
    let p = dir.join(format!("case{i}.toml"));
    std::fs::write(&p, text).unwrap();
    let out = bin()
        .arg("--scenario")
        .arg(&p)
        .args(["simulate", "--law", "dsm"])
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn malformed_scenarios_exit_2_and_name_the_field() {
    let dir = fresh("bad");
    let cases: Vec<(String, &str)> = vec![
        (with("vehicle", "mass0", "-1.0"), "vehicle.mass0"),
        (with("vehicle", "mass0", "0.0"), "vehicle.mass0"),
        (with("vehicle", "propellant", "60000.0"), "vehicle.propellant"),
        (with("vehicle", "inertia0", "nan"), "vehicle.inertia0"),
        (with("vehicle", "thrust_vac", "inf"), "vehicle.thrust_vac"),
        (with("vehicle", "diameter", "\"two\""), "diameter"),
        (with("vehicle", "burn_time", "-110.0"), "vehicle.burn_time"),
        (with("vehicle", "x_gimbal", "10.0"), "vehicle.x_gimbal"),
        (with("vehicle", "cmq", "5.0"), "vehicle.cmq"),
        (
            with("vehicle", "cn_alpha", "[[0.0, 2.2], [1.0, 2.6], [0.5, 3.0]]"),
            "cn_alpha",
        ),
        (with("vehicle", "cn_alpha", "[[0.0, 2.2]]"), "cn_alpha"),
        (with("vehicle", "x_cp", "[]"), "x_cp"),
        (with("vehicle", "cd", "[[0.0, nan], [1.0, 0.3]]"), "cd"),
        (
            DEFAULT_TOML.replace("cmq = -20.0", "cmq = -20.0\ncolour = 1"),
            "colour",
        ),
        (format!("{DEFAULT_TOML}\n[foo]\nbar = 1\n"), "foo"),
        (with("program", "t_kick", "0.0"), "program.t_kick"),
        (with("program", "tau_kick", "-1.0"), "program.tau_kick"),
        (with("program", "horizon", "200.0"), "program.horizon"),
        (with("program", "table_dt", "1.0"), "program.table_dt"),
        (with("program", "theta0_deg", "120.0"), "program.theta0_deg"),
        (with("program", "q_kick_deg_s", "inf"), "program.q_kick_deg_s"),
        (with("disturbances", "f11_step", "nan"), "disturbances.f11_step"),
        (
            with("disturbances", "f11_gust_duration", "0.0"),
            "disturbances.f11_gust_duration",
        ),
        (
            with("disturbances", "f12_sine_period", "-8.0"),
            "disturbances.f12_sine_period",
        ),
        (with("servo", "tau", "0.0"), "servo.tau"),
        (
            with("servo", "rate_limit_deg_s", "-25.0"),
            "servo.rate_limit_deg_s",
        ),
        (with("gyro", "wn", "0.0"), "gyro.wn"),
        (with("gyro", "zeta", "-0.25"), "gyro.zeta"),
        (with("integrator", "dt", "0.05"), "integrator.dt"),
        (with("integrator", "dt", "-0.001"), "integrator.dt"),
        (with("csm", "k", "0.0"), "csm.k"),
        (with("csm", "rho", "-1.0"), "csm.rho"),
        (with("csm", "eps", "0.0"), "csm.eps"),
        (with("dsm", "wn", "0.0"), "dsm.wn"),
        (with("dsm", "eps", "nan"), "dsm.eps"),
        (with("dsm", "variant", "\"c\""), "variant"),
        (with("dsm", "reading", "\"x\""), "reading"),
        (with("dsm", "max_cond", "0.5"), "dsm.max_cond"),
        (with("loss", "alpha_max_deg", "100.0"), "loss.alpha_max_deg"),
        // A file cut inside a value (a file cut between lines is a valid
        // partial scenario: the rest keeps its defaults).
        (
            DEFAULT_TOML[..DEFAULT_TOML.find("rho = 0.1").unwrap() + 5].to_string(),
            "scenario",
        ),
    ];
    assert!(cases.len() >= 30);
    for (i, (text, field)) in cases.iter().enumerate() {
        let (code, err) = run_with(text, &dir, i);
        assert_eq!(code, Some(2), "case {i} ({field}): {err}");
        assert!(
            err.contains(field),
            "case {i}: message does not name {field}: {err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("backtrace"),
            "case {i}: {err}"
        );
    }
    // A missing scenario file is bad input too.
    let out = bin()
        .args(["--scenario", "/nonexistent/s.toml", "simulate", "--law", "csm"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/s.toml"));
    std::fs::remove_dir_all(&dir).ok();
}

#[derive(Debug, Clone)]
enum Mutation {
    Value(usize, String),
    Key(usize, String),
    Truncate(usize),
    DropLine(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let value = prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0.0".to_string()),
        Just("-1.0".to_string()),
        Just("1e300".to_string()),
        Just("1e308".to_string()),
        Just("1e-300".to_string()),
        Just("-1e308".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        Just("true".to_string()),
        (-1e6..1e6f64).prop_map(|v| format!("{v:?}")),
        (0.0..2.0f64).prop_map(|v| format!("{v:?}")),
    ];
    prop_oneof![
        (0..200usize, value).prop_map(|(i, v)| Mutation::Value(i, v)),
        (0..200usize, "[a-z_]{1,8}").prop_map(|(i, k)| Mutation::Key(i, k)),
        (0..DEFAULT_TOML.len()).prop_map(Mutation::Truncate),
        (0..200usize).prop_map(Mutation::DropLine),
    ]
}

fn apply(m: &Mutation) -> String {
    let lines: Vec<&str> = DEFAULT_TOML.lines().collect();
    let kv: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    match m {
        Mutation::Value(i, v) => {
            let j = kv[i % kv.len()];
            let key = lines[j].split('=').next().unwrap().trim().to_string();
            out[j] = format!("{key} = {v}");
        }
        Mutation::Key(i, k) => {
            let j = kv[i % kv.len()];
            let rest = lines[j].split_once('=').unwrap().1;
            out[j] = format!("{k} ={rest}");
        }
        Mutation::Truncate(n) => {
            let mut n = *n;
            while !DEFAULT_TOML.is_char_boundary(n) {
                n -= 1;
            }
            return DEFAULT_TOML[..n].to_string();
        }
        Mutation::DropLine(i) => {
            out.remove(i % lines.len());
        }
    }
    out.join("\n")
}

/// What a message about mutation `m` must name: the mutated key (or the
/// key put in its place) or its table; for a cut or a dropped line, a
/// line number or one of the scenario's keys.
fn must_name(m: &Mutation) -> Vec<String> {
    let lines: Vec<&str> = DEFAULT_TOML.lines().collect();
    let kv: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
    let table_of = |j: usize| {
        lines[..j]
            .iter()
            .rev()
            .find_map(|l| {
                let l = l.split('#').next().unwrap().trim();
                l.strip_prefix('[').and_then(|t| t.strip_suffix(']'))
            })
            .unwrap_or("")
            .to_string()
    };
    let key_of = |j: usize| lines[j].split('=').next().unwrap().trim().to_string();
    match m {
        Mutation::Value(i, _) => {
            let j = kv[i % kv.len()];
            vec![key_of(j), table_of(j)]
        }
        Mutation::Key(i, k) => {
            let j = kv[i % kv.len()];
            vec![k.clone(), key_of(j), table_of(j)]
        }
        Mutation::Truncate(_) | Mutation::DropLine(_) => {
            let mut v: Vec<String> = kv.iter().map(|&j| key_of(j)).collect();
            v.push("line".into());
            v
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
    #[test]
    fn mutated_scenarios_run_or_fail_cleanly(m in mutation()) {
        let text = apply(&m);
        let names = must_name(&m);
        let named = |e: &str| names.iter().any(|n| !n.is_empty() && e.contains(n.as_str()));
        match Scenario::from_toml(&text) {
            Err(e) => {
                let e = alv_pitch::error::chain(&e);
                prop_assert!(named(&e), "{:?}: the message names none of {:?}: {}", m, names, e);
            }
            Ok(mut s) => {
                // A valid mutation runs (over a short horizon to keep the test fast).
                s.program.horizon = s.program.horizon.min(2.0);
                s.program.table_dt = s.program.table_dt.min(0.2);
                s.integrator.dt = s.integrator.dt.min(s.program.table_dt);
                let loss = s.loss;
                match Study::new(s) {
                    Err(e) => {
                        let e = alv_pitch::error::chain(&e);
                        prop_assert!(named(&e), "{:?}: the message names none of {:?}: {}", m, names, e);
                    }
                    Ok(st) => {
                        let span = st.span();
                        for law in [Autopilot::Csm, Autopilot::Dsm] {
                            let run = match st.simulate(law, 0) {
                                Ok(run) => run,
                                // Only the DSM can fail to be built (no good design), and it says so.
                                Err(e) => {
                                    let e = alv_pitch::error::chain(&e);
                                    prop_assert!(law == Autopilot::Dsm && e.contains("dsm"), "{:?} {:?}: {}", m, law, e);
                                    continue;
                                }
                            };
                            let m = run.metrics;
                            // Every step up to the horizon, or up to the loss, is counted once.
                            match m.lost_at {
                                None => prop_assert_eq!(m.steps as usize, span.steps + 1),
                                Some(t) => {
                                    prop_assert!(t <= span.t_end());
                                    prop_assert_eq!(m.steps, (t / span.h).round() as u64);
                                }
                            }
                            // Every metric is finite, or the run is lost for a stated reason.
                            for v in m.floats() {
                                prop_assert!(v.is_finite() || m.lost_reason.is_some(), "{:?}", m);
                            }
                            // The metrics cover the steps before a loss: what they saw is
                            // within the loss thresholds (else the loss came earlier), and a
                            // run lost for theta_e or alpha was lost by the step after them.
                            if m.max_abs_theta_e_deg.is_finite() {
                                prop_assert!(m.max_abs_theta_e_deg <= loss.theta_e_max_deg, "{:?}", m);
                            }
                            if m.max_abs_alpha_deg.is_finite() {
                                prop_assert!(m.max_abs_alpha_deg <= loss.alpha_max_deg, "{:?}", m);
                            }
                            prop_assert_eq!(m.completed, m.lost_at.is_none());
                            // RMS <= max.
                            prop_assert!(m.rms_theta_e_deg <= m.max_abs_theta_e_deg * (1.0 + 1e-12));
                            // (A lost run also tried a design at the step where it was lost.)
                            prop_assert!(m.held_steps <= m.steps + 1 && m.rate_limited_steps <= m.steps);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn every_command_is_byte_for_byte_reproducible() {
    let dir = fresh("det");
    let runs: Vec<Vec<String>> = vec![
        vec!["scenario".into(), "--print-default".into()],
        vec!["coefficients".into(), "--sample-dt".into(), "1".into()],
        vec!["design".into(), "--at".into(), "37.5".into()],
        vec!["simulate".into(), "--law".into(), "csm".into()],
        vec![
            "simulate".into(),
            "--law".into(),
            "dsm".into(),
            "--every-steps".into(),
            "500".into(),
            "--out".into(),
            "TRACE".into(),
        ],
    ];
    for args in runs {
        let mut outs = Vec::new();
        for k in 0..2 {
            let trace = dir.join(format!("trace{k}.csv"));
            let a: Vec<String> = args
                .iter()
                .map(|s| {
                    if s == "TRACE" {
                        trace.display().to_string()
                    } else {
                        s.clone()
                    }
                })
                .collect();
            let o = bin().args(&a).output().unwrap();
            assert!(o.status.success(), "{a:?}");
            let file = std::fs::read(&trace).unwrap_or_default();
            outs.push((o.stdout, file));
        }
        assert_eq!(outs[0], outs[1], "{args:?} differs between runs");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
#[cfg(unix)]
fn a_failed_write_leaves_the_previous_file_intact() {
    let dir = fresh("atomic");
    let p = dir.join("coefficients.csv");
    // An earlier table of the command (its header), which a rerun replaces.
    let old = format!(
        "{}\nold and good\n",
        alv_pitch_cli::output::COEFFICIENT_COLUMNS.join(",")
    );
    std::fs::write(&p, &old).unwrap();
    // A file-size limit of 512 bytes (SIGXFSZ ignored, so the write fails
    // with EFBIG instead of killing the process) stops the write part-way.
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 1; exec '{}' coefficients --sample-dt 0.01 --out '{}'",
            env!("CARGO_BIN_EXE_alv-pitch"),
            p.display()
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&*p.to_string_lossy()) && err.contains("too large"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&p).unwrap(), old);
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "a temporary file survived: {left:?}");
    write_atomic(&p, b"new").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"new");
    // A missing output directory is a clear error (exit 1), not a crash.
    let out = bin()
        .args(["simulate", "--law", "csm", "--metrics", "/nonexistent/dir/m.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/dir") && !err.contains("panicked"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The scenario is validated once, after the command's own options: an
/// option given in place of a file's bad value is the value checked (the
/// flight is that of the option, to the byte); the file's bad value alone
/// is still refused, naming its field, by every command that reads it.
#[test]
fn an_option_replaces_a_bad_file_value_before_the_one_validation() {
    let dir = fresh("validate-once");
    let bad_wn = dir.join("wn.toml");
    std::fs::write(&bad_wn, with("dsm", "wn", "-4.0")).unwrap();
    let bad_dt = dir.join("dt.toml");
    std::fs::write(&bad_dt, with("integrator", "dt", "0.5")).unwrap();
    let good = dir.join("good.toml");
    std::fs::write(&good, DEFAULT_TOML).unwrap();
    let run = |scenario: &Path, args: &[&str]| {
        let o = bin().arg("--scenario").arg(scenario).args(args).output().unwrap();
        (
            o.status.code(),
            o.stdout,
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    for (file, option, value) in [(&bad_wn, "--wn", "3"), (&bad_dt, "--dt", "0.001")] {
        let short = [
            "--set",
            "program.horizon=20",
            "simulate",
            "--law",
            "dsm",
            option,
            value,
        ];
        let (code, fixed, err) = run(file, &short);
        assert_eq!(code, Some(0), "{option}: {err}");
        let (_, from_good, _) = run(&good, &short);
        assert_eq!(fixed, from_good, "{option}: the flight of the option");
        // Without the option the file's value is refused, by name.
        let field = if option == "--wn" {
            "dsm.wn"
        } else {
            "integrator.dt"
        };
        for args in [
            vec!["simulate", "--law", "dsm"],
            vec!["design", "--at", "10"],
            vec!["coefficients"],
            vec!["scenario"],
        ] {
            let (code, _, err) = run(file, &args);
            assert_eq!(code, Some(2), "{args:?}: {err}");
            assert!(
                err.contains(field) && !err.contains("panicked"),
                "{args:?}: {err}"
            );
        }
    }
    // `design --wn` too.
    let (code, _, err) = run(&bad_wn, &["design", "--at", "10", "--wn", "3"]);
    assert_eq!(code, Some(0), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
