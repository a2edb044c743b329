//! Bounds and paths: bounded analysis,
//! absurd values, outputs that never replace a stranger's file, one rule for
//! every output path, environment variables and messages. Each test is a
//! class, tried with several cases.

use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::Scenario;

/// A campaign of `runs` runs of `law` over a 2 s horizon into `out`, in
/// `root`, that must succeed; `extra` options after the command's.
fn campaign(root: &std::path::Path, law: &str, runs: &str, out: &str, extra: &[&str]) {
    let args = super::mc_args("program.horizon=2", law, runs, out, extra);
    let (code, err) = super::run_in(root, &args);
    assert_eq!(code, Some(0), "{args:?}: {err}");
}

/// The fields of the default TOML whose comment states a closed numeric
/// lower end, `range LO to ...`, with LO: (path, LO).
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
        // `range LO to`: a number alone (not `above LO`, an open end, nor
        // an expression such as `1e-4 mass0 length^2`).
        let mut words = range.split_whitespace();
        if let (Some(Ok(lo)), Some("to")) = (words.next().map(str::parse::<f64>), words.next()) {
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
    // The bound itself is taken: the comment states the domain's edge, not
    // a value inside it. (At its bound a field may break another one's
    // range, as vehicle.burn_time = 1 the default horizon's: that refusal
    // names the other field.)
    let mut taken = 0;
    for (path, lo) in &bounds {
        match Scenario::default()
            .with_set(&format!("{path}={lo:e}"))
            .and_then(|s| s.validate())
        {
            Ok(()) => taken += 1,
            Err(e) => assert!(
                !e.name().is_some_and(|n| n.is_key(path)),
                "{path} = {lo:e} (its stated bound) refused: {e}"
            ),
        }
    }
    assert!(taken >= 35, "only {taken} bounds validate alone");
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

/// SHA-256 in lower-case hexadecimal.
fn sha(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Rewrites the shard `dir`'s manifest with `edit`, its data files with
/// `rows` (each data row mapped to the rows it becomes), and the checksums
/// and row count recomputed: a shard that contradicts itself but whose
/// checksums hold.
fn forge(dir: &std::path::Path, edit: impl Fn(&mut serde_json::Value), rows: impl Fn(&str) -> Vec<String>) {
    let mut n = 0;
    for (file, key) in [("runs.csv", "runs_sha256"), ("traces.csv", "traces_sha256")] {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        let mut lines = text.lines();
        let mut out = format!("{}\n", lines.next().unwrap());
        n = 0;
        for l in lines {
            for r in rows(l) {
                out.push_str(&r);
                out.push('\n');
                n += 1;
            }
        }
        std::fs::write(dir.join(file), &out).unwrap();
        let m = dir.join("campaign.json");
        let mut j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
        j[key] = sha(out.as_bytes()).into();
        std::fs::write(&m, serde_json::to_string(&j).unwrap()).unwrap();
    }
    let m = dir.join("campaign.json");
    let mut j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    j["rows"] = n.into();
    edit(&mut j);
    std::fs::write(&m, serde_json::to_string(&j).unwrap()).unwrap();
}

/// A manifest whose fields contradict each other is refused by merge, even
/// with its rows and checksums made to agree with it; nothing is written.
#[test]
fn merge_refuses_a_manifest_that_contradicts_itself() {
    use super::{clean, entries, fresh, run_in};
    let root = fresh("r4-manifest");
    let mc = |law: &str, out: &str| campaign(&root, law, "6", out, &["--shard", "1/1"]);
    // The one law twice: every row doubled under the second copy.
    let doubled = |l: &str| vec![l.to_string(), l.to_string()];
    let same = |l: &str| vec![l.to_string()];
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    type Rows<'a> = &'a dyn Fn(&str) -> Vec<String>;
    let cases: Vec<(&str, Edit, Rows<'_>, &str)> = vec![
        (
            "csm",
            Box::new(|j| j["laws"] = serde_json::json!(["csm", "csm"])),
            &doubled,
            "[csm, csm]",
        ),
        (
            "both",
            Box::new(|j| j["laws"] = serde_json::json!(["dsm", "csm"])),
            &same,
            "[dsm, csm]",
        ),
        (
            "csm",
            Box::new(|j| j["scenario"] = "not a fingerprint".into()),
            &same,
            "scenario",
        ),
        (
            "csm",
            Box::new(|j| j["runs_sha256"] = "ABC".into()),
            &same,
            "runs_sha256",
        ),
    ];
    for (i, (law, edit, rows, names)) in cases.into_iter().enumerate() {
        let dir = format!("s{i}");
        mc(law, &dir);
        forge(&root.join(&dir), edit, rows);
        let (code, err) = run_in(&root, &["merge", &dir, "--out", "m"]);
        clean(code, &err, 2, names);
        assert!(err.contains("campaign.json"), "{err}");
        assert!(
            !root.join("m").exists(),
            "a refused merge wrote {:?}",
            entries(&root)
        );
    }
    // The library refuses a campaign that repeats or reorders its laws
    // before it flies.
    use alv_pitch::Autopilot::{Csm, Dsm};
    use alv_pitch_cli::campaign::{check_arguments, Campaign, Shard};
    for laws in [vec![Csm, Csm], vec![Dsm, Csm], vec![]] {
        let c = Campaign {
            laws: laws.clone(),
            runs: 4,
            seed: 1,
            shard: Shard::WHOLE,
        };
        let e = check_arguments(&c, 1).unwrap_err().to_string();
        assert!(e.starts_with("law = ["), "{laws:?}: {e}");
    }
    std::fs::remove_dir_all(&root).ok();
}

/// The dispatch variables take their documented values only: any other is
/// refused by every command, naming the variable and the values it takes,
/// before any work.
#[test]
fn unknown_dispatch_values_are_refused_naming_the_variable() {
    use super::{bin, clean, fresh};
    let root = fresh("r4-env");
    let run = |var: &str, value: &str, args: &[&str]| {
        let o = bin()
            .current_dir(&root)
            .env(var, value)
            .args(args)
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let short = ["--set", "program.horizon=1", "simulate", "--law", "csm"];
    // The variable that capped the lanes alone is retired: any value is
    // refused, naming the one that caps every flight now (never ignored).
    for old in ["baseline", "avx2", "avx512", "bogus"] {
        let (code, err) = run("ALV_PITCH_DISPATCH", old, &short);
        clean(code, &err, 2, "ALV_PITCH_DISPATCH");
        assert!(err.contains("VSC_DISPATCH"), "{err}");
    }
    let (code, err) = run("ALV_PITCH_DISPATCH", "", &short);
    assert_eq!(code, Some(0), "ALV_PITCH_DISPATCH empty: {err}");
    for var in ["ALV_PITCH_DISPATCH", "VSC_DISPATCH"] {
        for bad in ["AVX2", "bogus", "avx 2", "sse2", "avx512f", "\u{1b}[2J"] {
            for args in [&short[..], &["design", "--at", "40"], &["scenario"]] {
                let (code, err) = run(var, bad, args);
                clean(code, &err, 2, var);
                assert!(err.contains("baseline, avx2, avx512"), "{err}");
                assert!(
                    !err.contains('\u{1b}'),
                    "a raw escape reached the terminal: {err:?}"
                );
            }
        }
    }
    for good in ["baseline", "avx2", "avx512", ""] {
        let (code, err) = run("VSC_DISPATCH", good, &short);
        assert_eq!(code, Some(0), "VSC_DISPATCH={good:?}: {err}");
    }
    // The pool's size by rayon's variable: a whole number within --threads'
    // bound, or refused (rayon would ignore it, or start 100 000 threads).
    for bad in ["AVX2", "-1", "100000", "1.5"] {
        let (code, err) = run("RAYON_NUM_THREADS", bad, &short);
        clean(code, &err, 2, "RAYON_NUM_THREADS");
    }
    for good in ["0", "1", "2", ""] {
        let (code, err) = run("RAYON_NUM_THREADS", good, &short);
        assert_eq!(code, Some(0), "RAYON_NUM_THREADS={good:?}: {err}");
    }
    std::fs::remove_dir_all(&root).ok();
}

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
    use super::{clean, fresh, run_in};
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
    use super::{bin, fresh};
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
    use super::{clean, entries, fresh, run_in};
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
    use super::{fresh, run_in};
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
