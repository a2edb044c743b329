//! Single-file outputs: each replaces only its own kind, a trace and its
//! metrics are written as a pair, one rule for every output path, and
//! infinities keep their sign in JSON.

use super::*;

/// The single-file outputs of every command, `(args, option, kind's
/// message)`: each writes `out.*` in the directory it runs in.
fn file_outputs() -> Vec<(Vec<&'static str>, &'static str)> {
    let h = ["--set", "program.horizon=2"];
    let with = |rest: &[&'static str]| h.iter().chain(rest).copied().collect::<Vec<_>>();
    vec![
        (
            with(&[
                "simulate",
                "--law",
                "csm",
                "--out",
                "out.x",
                "--metrics",
                "m.json",
            ]),
            "--out",
        ),
        (
            with(&["simulate", "--law", "dsm", "--metrics", "out.x"]),
            "--metrics",
        ),
        (
            with(&["analyze", "--law", "dsm", "--at", "1", "--out", "out.x"]),
            "--out",
        ),
        (
            with(&["analyze", "--law", "csm", "--loop-at", "1", "--loop-out", "out.x"]),
            "--loop-out",
        ),
        (
            with(&["coefficients", "--sample-dt", "1", "--out", "out.x"]),
            "--out",
        ),
    ]
}

/// A single-file output replaces only a file its command wrote (a rerun);
/// a file of the user's, another command's output or a campaign's file is
/// refused before any work and left as it was, unless `--force`.
#[test]
fn single_file_outputs_replace_only_their_own_kind() {
    use crate::hardening::{clean, fresh, run_in};
    let root = fresh("r4-files");
    campaign(&root, "csm", "2", "camp", &[]);
    let runs_csv = std::fs::read(root.join("camp/runs.csv")).unwrap();
    let outputs = file_outputs();
    for (i, (args, option)) in outputs.iter().enumerate() {
        // A stranger's file: the user's notes, and each other command's
        // output.
        let mut strangers: Vec<Vec<u8>> = vec![b"my notes\n".to_vec(), Vec::new(), runs_csv.clone()];
        for (j, (other, _)) in outputs.iter().enumerate() {
            if j != i {
                let _ = std::fs::remove_file(root.join("out.x"));
                let (code, err) = run_in(&root, other);
                assert_eq!(code, Some(0), "{other:?}: {err}");
                strangers.push(std::fs::read(root.join("out.x")).unwrap());
            }
        }
        for stranger in strangers {
            std::fs::write(root.join("out.x"), &stranger).unwrap();
            let (code, err) = run_in(&root, args);
            clean(code, &err, 2, "--force");
            assert!(
                err.contains("out.x") && err.contains(option.trim_start_matches("--")),
                "{err}"
            );
            assert!(!err.contains("flight"), "refused after the work: {err}");
            assert_eq!(std::fs::read(root.join("out.x")).unwrap(), stranger, "{args:?}");
        }
        // Its own output is replaced by a rerun, and --force replaces a
        // stranger's.
        let _ = std::fs::remove_file(root.join("out.x"));
        for _ in 0..2 {
            let (code, err) = run_in(&root, args);
            assert_eq!(code, Some(0), "{args:?}: {err}");
        }
        let own = std::fs::read(root.join("out.x")).unwrap();
        std::fs::write(root.join("out.x"), "my notes\n").unwrap();
        let forced: Vec<&str> = args.iter().copied().chain(["--force"]).collect();
        let (code, err) = run_in(&root, &forced);
        assert_eq!(code, Some(0), "{forced:?}: {err}");
        assert_eq!(std::fs::read(root.join("out.x")).unwrap(), own);
    }
    // A campaign's file is a stranger to simulate, and the campaign stays
    // whole (merge still verifies it).
    let (code, err) = run_in(
        &root,
        &[
            "--set",
            "program.horizon=2",
            "simulate",
            "--law",
            "csm",
            "--out",
            "camp/runs.csv",
        ],
    );
    clean(code, &err, 2, "--force");
    assert_eq!(std::fs::read(root.join("camp/runs.csv")).unwrap(), runs_csv);
    let (code, err) = run_in(&root, &["merge", "camp", "--out", "again"]);
    assert_eq!(code, Some(0), "{err}");
    std::fs::remove_dir_all(&root).ok();
}

/// The trace and the metrics of one `simulate` are written as a set:
/// concurrent runs into the same two files, each of another flight, leave
/// the pair of one of them (the trace's rows are the metrics' steps, its
/// columns the metrics' law).
#[test]
fn a_trace_and_its_metrics_are_written_as_a_pair() {
    use crate::hardening::{bin, fresh};
    let root = fresh("r4-pair");
    let flights = [("csm", "1"), ("dsm", "1.5"), ("csm", "2"), ("dsm", "2.5")];
    for round in 0..4 {
        let children: Vec<_> = flights
            .iter()
            .map(|(law, h)| {
                bin()
                    .current_dir(&root)
                    .args([
                        "--set",
                        &format!("program.horizon={h}"),
                        "simulate",
                        "--law",
                        law,
                        "--out",
                        "t.csv",
                        "--metrics",
                        "m.json",
                        "--every-steps",
                        "1",
                    ])
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        }
        let trace = std::fs::read_to_string(root.join("t.csv")).unwrap();
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(root.join("m.json")).unwrap()).unwrap();
        let rows = trace.lines().count() - 1;
        assert_eq!(Some(rows as u64), m["steps"].as_u64(), "round {round}: {m}");
        let law = m["law"].as_str().unwrap();
        let law = if law == "csm" {
            alv_pitch::Autopilot::Csm
        } else {
            alv_pitch::Autopilot::Dsm
        };
        assert_eq!(
            trace.lines().next().unwrap(),
            alv_pitch::trace::trace_columns(law).join(","),
            "round {round}"
        );
        let mut left: Vec<String> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["m.json", "t.csv"], "debris left");
    }
    std::fs::remove_dir_all(&root).ok();
}

/// One rule for every output path: a link to nothing, a name with a
/// control character, and `-` where a directory is written are refused by
/// every command (exit 2, one line, nothing created); `-` is standard
/// output where a single file is written.
#[test]
#[cfg(unix)]
fn one_rule_for_every_output_path() {
    use crate::hardening::{clean, entries, fresh, run_in};
    let root = fresh("r4-paths");
    let h = "program.horizon=2";
    campaign(&root, "csm", "2", "shard", &[]);
    let commands = |out: &str| -> Vec<Vec<String>> {
        let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        vec![
            v(&["--set", h, "simulate", "--law", "csm", "--out", out]),
            v(&["--set", h, "simulate", "--law", "csm", "--metrics", out]),
            v(&["--set", h, "analyze", "--law", "csm", "--at", "1", "--out", out]),
            v(&[
                "--set",
                h,
                "analyze",
                "--law",
                "csm",
                "--loop-at",
                "1",
                "--loop-out",
                out,
            ]),
            v(&["--set", h, "coefficients", "--out", out]),
            v(&[
                "--set",
                h,
                "monte-carlo",
                "--law",
                "csm",
                "--runs",
                "2",
                "--out",
                out,
            ]),
            v(&[
                "--set", h, "sweep", "--param", "dsm.wn", "--values", "5", "--law", "dsm", "--out", out,
            ]),
            v(&["merge", "shard", "--out", out]),
        ]
    };
    std::os::unix::fs::symlink("nowhere/deeper", root.join("dangling")).unwrap();
    std::os::unix::fs::symlink("absent", root.join("dangling2")).unwrap();
    for (out, names) in [
        ("dangling", "does not exist"),
        ("dangling2", "does not exist"),
        ("a\nb", "control character"),
        ("a\tb", "control character"),
        ("x\u{1b}[2Jy", "control character"),
        ("\u{202e}txt.csv", "control character"),
    ] {
        for args in commands(out) {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let (code, err) = run_in(&root, &args);
            clean(code, &err, 2, names);
            assert!(!err.contains('\u{1b}') && !err.contains('\u{202e}'), "{err:?}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
        }
    }
    // `-`: standard output for a file; refused for a directory.
    for args in commands("-").into_iter().skip(5) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "standard output");
    }
    assert_eq!(entries(&root), ["dangling", "dangling2", "shard"]);
    std::fs::remove_dir_all(&root).ok();
}

/// Every JSON output writes a number that is not finite as the string the
/// CSV's spelling implies (`"inf"`, `"-inf"`, `"nan"`), never `null`: the
/// loop's infinite gain-increase margin keeps its sign, as in the CSV, and
/// reads back as the CSV's float.
#[test]
fn infinities_keep_their_sign_in_json() {
    use crate::hardening::{fresh, run_in};
    use alv_pitch_cli::output::{json_float, json_number};
    for v in [f64::INFINITY, f64::NEG_INFINITY, 1.5, -0.25, 0.0] {
        assert_eq!(json_float(&json_number(v)), Some(v));
    }
    assert!(json_float(&json_number(f64::NAN)).is_some_and(f64::is_nan));
    assert_eq!(json_float(&serde_json::json!("csm")), None);
    assert_eq!(json_float(&serde_json::Value::Null), None);
    let root = fresh("r4-json");
    let (code, err) = run_in(
        &root,
        &[
            "analyze",
            "--law",
            "dsm",
            "--at",
            "1",
            "--out",
            "m.csv",
            "--loop-at",
            "1",
            "--loop-out",
            "l.json",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let csv = std::fs::read_to_string(root.join("m.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("l.json")).unwrap()).unwrap();
    let text = std::fs::read_to_string(root.join("l.json")).unwrap();
    assert!(!text.contains("null"), "{text}");
    let mut infinite = 0;
    for (col, key, scale) in [
        ("gm_low_db", "gm_low_db", 1.0),
        ("gm_high_db", "gm_high_db", 1.0),
        ("pm_deg", "pm_deg", 1.0),
        ("delay_margin_ms", "delay_margin_s", 1e3),
    ] {
        let from_csv: f64 = row[head.iter().position(|h| *h == col).unwrap()].parse().unwrap();
        let from_json =
            json_float(&j["margins"][key]).unwrap_or_else(|| panic!("{key}: {}", j["margins"][key]));
        if from_csv.is_infinite() {
            infinite += 1;
            assert_eq!(from_json, from_csv, "{key}");
        } else {
            assert!(
                (from_json * scale - from_csv).abs() <= 1e-12 * from_csv.abs(),
                "{key}"
            );
        }
    }
    assert!(
        infinite >= 1,
        "the DSM at 1 s has no gain-increase margin: {row:?}"
    );
    assert_eq!(j["margins"]["gm_high_db"], "inf");
    // The keys the outputs are recognised by are the keys they write.
    let keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, alv_pitch::analysis::LOOP_JSON_KEYS);
    let (code, err) = run_in(
        &root,
        &[
            "--set",
            "program.horizon=1",
            "simulate",
            "--law",
            "csm",
            "--metrics",
            "m.json",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("m.json")).unwrap()).unwrap();
    let keys: Vec<&str> = m.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, alv_pitch::Metrics::JSON_KEYS);
    std::fs::remove_dir_all(&root).ok();
}
