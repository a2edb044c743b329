//! Scenario files and tables, as a user first meets them: scenario files
//! that hold only what they change, `--set`, `scenario --check`, rectangular
//! CSVs with integers as integers, and one line from every writer.

use crate::support;
use support::{bin, fresh};

use std::path::PathBuf;
use std::process::Output;

use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::Scenario;

fn run(args: &[&str], dir: &PathBuf) -> (Option<i32>, String, String) {
    let o: Output = bin().current_dir(dir).args(args).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Rows of a CSV, each split into fields (no quoting in these files).
fn csv(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn a_one_line_scenario_changes_one_value_and_keeps_every_other_default() {
    let s = Scenario::from_toml("[dsm]\nwn = 8.0\n").unwrap();
    let mut want = Scenario::default();
    want.dsm.wn = 8.0;
    assert_eq!(s, want);
    // Any cut between lines of the commented default is the default.
    let lines: Vec<&str> = DEFAULT_TOML.lines().collect();
    for n in [0, lines.len() / 3, lines.len() / 2, lines.len()] {
        let text = lines[..n].join("\n");
        assert_eq!(
            Scenario::from_toml(&text).unwrap(),
            Scenario::default(),
            "first {n} lines"
        );
    }
    // Unknown keys are still refused, with their line.
    let e = Scenario::from_toml("[dsm]\nwn = 8.0\nwnn = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3") && e.contains("wnn"), "{e}");
}

#[test]
fn set_changes_any_field_with_the_same_checks_as_a_file() {
    let d = fresh("set");
    let (code, out, err) = run(&["--set", "dsm.wn=8", "--set", "dsm.variant=a", "scenario"], &d);
    assert_eq!(code, Some(0), "{err}");
    let s = Scenario::from_toml(&out).unwrap();
    assert_eq!(
        (s.dsm.wn, s.dsm.variant),
        (8.0, alv_pitch::scenario::DsmVariant::A)
    );
    // The effective scenario round-trips: what it prints is what it uses.
    let mut want = Scenario::default();
    want.dsm.wn = 8.0;
    want.dsm.variant = alv_pitch::scenario::DsmVariant::A;
    assert_eq!(s, want);
    for (set, name) in [
        ("dsm.wn=-1", "dsm.wn"),
        ("servo.tau=0", "servo.tau"),
        ("dsm.wnn=3", "dsm.wnn"),
        ("dsm=3", "dsm"),
        ("dsm.wn=abc", "dsm.wn"),
        ("dsm.variant=zz", "dsm.variant"),
        ("nonsense", "--set"),
        ("vehicle.cn_alpha=[[0.0, 2.0]]", "cn_alpha"),
    ] {
        let (code, _, err) = run(&["--set", set, "scenario"], &d);
        assert_eq!(code, Some(2), "--set {set}: {err}");
        assert!(err.contains(name), "--set {set}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // An integer for a float field, and --set over a file, in order.
    std::fs::write(d.join("one.toml"), "[dsm]\nwn = 8.0\nrho = 0.05\n").unwrap();
    let (code, out, err) = run(&["--scenario", "one.toml", "--set", "dsm.wn=3", "scenario"], &d);
    assert_eq!(code, Some(0), "{err}");
    let s = Scenario::from_toml(&out).unwrap();
    assert_eq!((s.dsm.wn, s.dsm.rho), (3.0, 0.05));
    // Merge has no scenario of its own to change.
    let (code, _, err) = run(&["--set", "dsm.wn=3", "merge", "a", "--out", "b"], &d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--set"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn scenario_check_prints_the_effective_scenario_or_the_error() {
    let d = fresh("check");
    std::fs::write(d.join("ok.toml"), "[csm]\nrho = 0.1\n").unwrap();
    std::fs::write(d.join("bad.toml"), "[csm]\nrho = -0.1\n").unwrap();
    let (code, out, err) = run(&["scenario", "--check", "ok.toml", "--set", "dsm.wn=6"], &d);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.starts_with("# the effective scenario: ok.toml with --set dsm.wn=6\n"),
        "{out}"
    );
    let s = Scenario::from_toml(&out).unwrap();
    assert_eq!((s.csm.rho, s.dsm.wn), (0.1, 6.0));
    let (code, _, err) = run(&["scenario", "--check", "bad.toml"], &d);
    assert_eq!(code, Some(2));
    assert!(err.contains("csm.rho = -0.1"), "{err}");
    // Without a flag: the effective scenario (the defaults here).
    let (code, out, _) = run(&["scenario"], &d);
    assert_eq!(code, Some(0));
    assert_eq!(Scenario::from_toml(&out).unwrap(), Scenario::default());
    let (code, out, _) = run(&["scenario", "--print-default"], &d);
    assert_eq!((code, out.as_str()), (Some(0), DEFAULT_TOML));
    let (code, _, err) = run(&["--set", "dsm.wn=6", "scenario", "--print-default"], &d);
    assert_eq!(code, Some(2), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn campaign_csvs_are_rectangular_with_integers_as_integers() {
    let d = fresh("csv");
    // Seed 1 at paper-like gains loses some CSM runs: ragged rows would show.
    let (code, _, err) = run(
        &["monte-carlo", "--law", "both", "--runs", "6", "--out", "mc"],
        &d,
    );
    assert_eq!(code, Some(0), "{err}");
    for f in ["runs.csv", "traces.csv"] {
        let text = std::fs::read_to_string(d.join("mc").join(f)).unwrap();
        assert!(text.ends_with('\n'));
        let rows = csv(&text);
        let width = rows[0].len();
        assert!(rows.iter().all(|r| r.len() == width), "{f} is ragged");
        assert_eq!(rows.len(), 1 + 12, "{f}");
    }
    let runs = csv(&std::fs::read_to_string(d.join("mc/runs.csv")).unwrap());
    let col = |name: &str| {
        runs[0]
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (held, lost, done) = (col("held_steps"), col("lost_at_s"), col("completed"));
    assert!(
        runs[1..].iter().all(|r| r[held].parse::<u64>().is_ok()),
        "held_steps as integers"
    );
    let traces = csv(&std::fs::read_to_string(d.join("mc/traces.csv")).unwrap());
    assert_eq!(
        &traces[0][..4],
        &["index", "law", "theta_e_deg_at_0s", "theta_e_deg_at_0.5s"]
    );
    assert_eq!(traces[0].last().unwrap(), "theta_e_deg_at_100s");
    // A lost run's trace stops at the loss: empty fields after it.
    for (r, t) in runs[1..].iter().zip(&traces[1..]) {
        assert_eq!((&r[0], &r[1]), (&t[0], &t[1]));
        let filled = t[2..].iter().take_while(|v| !v.is_empty()).count();
        if r[done] == "true" {
            assert_eq!(filled, t.len() - 2);
        } else {
            let lost_at: f64 = r[lost].parse().unwrap();
            assert!(
                filled < t.len() - 2 && (filled as f64 - 1.0) * 0.5 <= lost_at,
                "{lost_at} {filled}"
            );
            assert!(t[2 + filled..].iter().all(String::is_empty));
        }
    }
    // Merge keeps it so, and says what it wrote.
    let (code, _, err) = run(&["merge", "mc", "--out", "merged"], &d);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("merged 1 shard(s) into merged"), "{err}");
    assert_eq!(
        std::fs::read(d.join("mc/traces.csv")).unwrap(),
        std::fs::read(d.join("merged/traces.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_writer_says_what_it_wrote() {
    let d = fresh("writers");
    for (args, says) in [
        (
            vec![
                "simulate",
                "--law",
                "csm",
                "--out",
                "t.csv",
                "--metrics",
                "m.json",
                "--every-steps",
                "1000",
            ],
            "wrote the trace (101 rows",
        ),
        (
            vec!["coefficients", "--sample-dt", "10", "--out", "c.csv"],
            "wrote 11 rows of the coefficients to c.csv",
        ),
        (
            vec![
                "sweep", "--param", "csm.k", "--values", "1,2", "--law", "csm", "--out", "sw",
            ],
            "wrote sweep.csv (2 rows)",
        ),
        (
            vec!["analyze", "--law", "dsm", "--every", "25", "--out", "a.csv"],
            "wrote 5 instants of the dsm loop to a.csv",
        ),
    ] {
        let (code, _, err) = run(&args, &d);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(std::fs::read_to_string(d.join("m.json"))
        .unwrap()
        .ends_with("}\n"));
    let sweep = std::fs::read_to_string(d.join("sw/sweep.csv")).unwrap();
    assert!(sweep.starts_with("csm.k,completed,lost_at_s,"), "{sweep}");
    // Every CSV a command wrote: a newline at the end, every row the
    // header's width, no field a header lacks (what csv.DictReader needs).
    for f in ["t.csv", "c.csv", "sw/sweep.csv", "a.csv"] {
        let text = std::fs::read_to_string(d.join(f)).unwrap();
        assert!(text.ends_with('\n'), "{f}");
        let rows = csv(&text);
        assert!(rows.len() > 1, "{f}");
        assert!(rows.iter().all(|r| r.len() == rows[0].len()), "{f} is ragged");
        assert!(rows[0].iter().all(|h| !h.is_empty()), "{f} has an unnamed column");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn simulate_help_names_every_column_the_trace_writes() {
    // The help lists the columns by name; a renamed column must change it.
    let dir = fresh("help");
    let (code, help, _) = run(&["simulate", "--help"], &dir);
    assert_eq!(code, Some(0));
    // clap wraps the text: compare it with its line breaks as spaces.
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    for law in [alv_pitch::Autopilot::Csm, alv_pitch::Autopilot::Dsm] {
        for column in alv_pitch::trace::trace_columns(law) {
            let named = help
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|w| w == column);
            assert!(
                named,
                "simulate --help does not name the {law:?} trace column {column}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_option_name_means_one_thing_and_the_old_names_point_to_the_new() {
    // --every is seconds (analyze), --every-steps steps (simulate); --dt is
    // the integration step (simulate), --sample-dt a table's spacing
    // (coefficients). The names they replaced are refused with the new one.
    let dir = fresh("renames");
    for (args, new) in [
        (
            vec!["simulate", "--law", "csm", "--out", "t.csv", "--every", "5"],
            "--every-steps",
        ),
        (vec!["coefficients", "--dt", "0.5"], "--sample-dt"),
    ] {
        let (code, _, err) = run(&args, &dir);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(new), "{args:?} does not point to {new}: {err}");
    }
    let (code, _, err) = run(&["coefficients", "--sample-dt", "50", "--out", "c.csv"], &dir);
    assert_eq!(code, Some(0), "{err}");
    let (code, _, err) = run(
        &[
            "simulate",
            "--law",
            "csm",
            "--out",
            "t.csv",
            "--every-steps",
            "10000",
        ],
        &dir,
    );
    assert_eq!(code, Some(0), "{err}");
    let rows = std::fs::read_to_string(dir.join("t.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        rows,
        1 + 100_000 / 10_000 + 1,
        "header, every 10 000th step and the last"
    );
    for (cmd, option, unit) in [
        ("analyze", "--every", "seconds"),
        ("simulate", "--every-steps", "integration step"),
        ("simulate", "--dt", "Integration and control step, s"),
        ("coefficients", "--sample-dt", "Sampling interval of the table, s"),
    ] {
        let (_, help, _) = run(&[cmd, "--help"], &dir);
        let para = help
            .split("\n\n")
            .find(|p| p.trim_start().starts_with(&format!("{option} ")))
            .unwrap_or_default();
        let para = para.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            para.contains(unit),
            "{cmd} {option}'s help does not say {unit:?}: {para}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
