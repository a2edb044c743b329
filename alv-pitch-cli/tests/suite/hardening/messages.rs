//! Options and messages: options that do not apply are refused, numbers
//! parse and print in shortest form, one exit code per kind of fault, and a
//! figure that cannot be written is a sentence with its path.

use super::*;

#[test]
fn options_that_do_not_apply_are_refused() {
    let root = fresh("options");
    std::fs::write(root.join("s.toml"), DEFAULT_TOML).unwrap();
    let cases: [(&[&str], &str); 9] = [
        (&["simulate", "--law", "csm", "--wn", "5"], "--wn"),
        (
            &[
                "sweep", "--param", "csm.rho", "--values", "0.1,0.2", "--law", "dsm",
            ],
            "other autopilot",
        ),
        (
            &["sweep", "--param", "dsm.wn", "--values", "3", "--law", "csm"],
            "other autopilot",
        ),
        (
            &["simulate", "--law", "csm", "--out", "x.csv", "--metrics", "x.csv"],
            "--metrics",
        ),
        (
            &[
                "simulate",
                "--law",
                "csm",
                "--out",
                "x.csv",
                "--metrics",
                "./x.csv",
            ],
            "--metrics",
        ),
        (&["simulate", "--law", "csm", "--out", "-"], "--metrics"),
        (
            &["simulate", "--law", "csm", "--every-steps", "5"],
            "--every-steps",
        ),
        (
            &["--scenario", "s.toml", "merge", "a", "b", "--out", "m"],
            "--scenario",
        ),
        (
            &["--scenario", "s.toml", "scenario", "--print-default"],
            "--scenario",
        ),
    ];
    for (args, names) in cases {
        let (code, err) = run_in(&root, args);
        clean(code, &err, 2, names);
    }
    let (code, err) = run_in(
        &root,
        &[
            "sweep", "--param", "dsm.wn", "--values", "3", "--law", "dsm", "--force",
        ],
    );
    clean(code, &err, 2, "--force");
    assert_eq!(entries(&root), ["s.toml"]);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn negative_numbers_parse_and_the_error_names_the_field() {
    let root = fresh("negative");
    let o = bin()
        .current_dir(&root)
        .args([
            "sweep",
            "--param",
            "vehicle.cmq",
            "--values",
            "-40,0",
            "--law",
            "csm",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.lines().nth(1).unwrap().starts_with("-40.0,"), "{text}");
    for (args, names) in [
        (vec!["design", "--at", "-1e-3"], "--at = -0.001"),
        (vec!["design", "--at", "10", "--wn", "-3"], "--wn = -3.0"),
        (vec!["simulate", "--law", "dsm", "--rho", "-1"], "--rho = -1.0"),
        (vec!["simulate", "--law", "dsm", "--dt", "-1e-3"], "--dt = -0.001"),
        (vec!["coefficients", "--sample-dt", "-0.5"], "--sample-dt = -0.5"),
        (
            vec!["sweep", "--param", "dsm.wn", "--values", "-5", "--law", "dsm"],
            "dsm.wn (--values) = -5.0",
        ),
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, names);
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn one_exit_code_per_kind_of_fault_from_every_command() {
    let root = fresh("codes");
    std::fs::write(root.join("cond.toml"), with("dsm", "max_cond", "1.0001")).unwrap();
    // No good design: bad input, from each command that designs.
    for args in [
        vec!["--scenario", "cond.toml", "design", "--at", "10"],
        vec!["--scenario", "cond.toml", "simulate", "--law", "dsm"],
        vec![
            "--scenario",
            "cond.toml",
            "sweep",
            "--param",
            "dsm.eps",
            "--values",
            "0.1",
            "--law",
            "dsm",
        ],
        vec![
            "--scenario",
            "cond.toml",
            "monte-carlo",
            "--law",
            "dsm",
            "--runs",
            "2",
            "--out",
            "mc",
        ],
        vec![
            "--scenario",
            "cond.toml",
            "monte-carlo-margins",
            "--law",
            "dsm",
            "--runs",
            "2",
            "--out",
            "mm",
        ],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "dsm.max_cond = 1.0001");
    }
    // A missing scenario file: bad input, from each command that reads one.
    for args in [
        vec!["--scenario", "none.toml", "design", "--at", "10"],
        vec!["--scenario", "none.toml", "simulate", "--law", "csm"],
        vec!["--scenario", "none.toml", "coefficients"],
        vec![
            "--scenario",
            "none.toml",
            "sweep",
            "--param",
            "dsm.eps",
            "--values",
            "0.1",
            "--law",
            "dsm",
        ],
        vec![
            "--scenario",
            "none.toml",
            "monte-carlo",
            "--law",
            "dsm",
            "--runs",
            "2",
        ],
        vec![
            "--scenario",
            "none.toml",
            "monte-carlo-margins",
            "--law",
            "dsm",
            "--runs",
            "2",
        ],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "cannot read the scenario none.toml");
    }
    // An output directory that does not exist: a fault of the system, with
    // the path and the OS's words.
    for args in [
        vec!["simulate", "--law", "csm", "--metrics", "/nonexistent/m.json"],
        vec!["coefficients", "--out", "/nonexistent/c.csv"],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 1, "cannot write /nonexistent/");
    }
    assert_eq!(entries(&root), ["cond.toml"]);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn messages_print_numbers_in_shortest_form() {
    for (sec, key, v, shown) in [
        ("dsm", "wn", "1e-300", "1e-300"),
        ("program", "table_dt", "1e-300", "1e-300"),
        ("csm", "rho", "1e300", "1e300"),
        ("vehicle", "mass0", "-1e-200", "-1e-200"),
    ] {
        let text = with(sec, key, v);
        let e = match Scenario::from_toml(&text) {
            Err(e) => alv_pitch::error::chain(&e),
            Ok(s) => match Study::new(s) {
                Err(e) => alv_pitch::error::chain(&e),
                Ok(st) => match st.dsm() {
                    Err(e) => alv_pitch::error::chain(&e),
                    Ok(_) => panic!("{sec}.{key} = {v} was accepted"),
                },
            },
        };
        assert!(e.contains(shown) && e.len() < 300, "{e}");
    }
}

#[test]
fn a_figure_that_cannot_be_written_is_a_sentence_with_its_path() {
    let root = fresh("figure");
    let o = Command::new("sh")
        .current_dir(&root)
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 60; exec '{}' sweep --param dsm.wn --values 3,4 --law dsm --out sw",
            env!("CARGO_BIN_EXE_alv-pitch")
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    clean(o.status.code(), &err, 1, "cannot write sw/sweep.");
    assert!(err.contains("File too large"), "{err}");
    assert_eq!(entries(&root), Vec::<String>::new());
    std::fs::remove_dir_all(&root).ok();
}
