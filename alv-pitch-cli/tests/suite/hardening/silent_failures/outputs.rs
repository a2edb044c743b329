//! Outputs and messages: only a rerun of the same output replaces it without
//! --force, messages are one bounded line with one exit code per kind, and
//! concurrent writers of one file leave one whole file.

use super::*;

#[test]
fn only_a_rerun_of_the_same_output_replaces_it_without_force() {
    let root = fresh("r3-replace");
    ok_stdout(&root, &mc_args("both", "6", "mc", &[]));
    let whole = contents(&root.join("mc"));
    // Another law, other runs, another seed, one shard of it, another
    // scenario: each is another campaign.
    for (args, why) in [
        (mc_args("csm", "1", "mc", &[]), "law and runs"),
        (mc_args("both", "5", "mc", &[]), "runs"),
        (mc_args("both", "6", "mc", &["--seed", "2"]), "seed"),
        (mc_args("both", "6", "mc", &["--shard", "1/2"]), "shard"),
        (mc_args("both", "6", "mc", &["--set", "dsm.wn=6"]), "scenario"),
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "--force");
        assert_eq!(contents(&root.join("mc")), whole, "replaced by another {why}");
    }
    // The same campaign again replaces it (with the same bytes).
    ok_stdout(&root, &mc_args("both", "6", "mc", &[]));
    assert_eq!(contents(&root.join("mc")), whole);
    // The typo `--shard 2/4 --out s1` over shard 1/4 is refused.
    ok_stdout(&root, &mc_args("csm", "4", "s1", &["--shard", "1/4"]));
    let s1 = contents(&root.join("s1"));
    let (code, err) = run_in(&root, &mc_args("csm", "4", "s1", &["--shard", "2/4"]));
    clean(code, &err, 2, "--force");
    assert_eq!(contents(&root.join("s1")), s1);
    // A merge over another campaign is refused; over its own result it is
    // the same campaign.
    ok_stdout(&root, &mc_args("csm", "2", "a", &["--shard", "1/2"]));
    ok_stdout(&root, &mc_args("csm", "2", "b", &["--shard", "2/2"]));
    let (code, err) = run_in(&root, &["merge", "a", "b", "--out", "mc"]);
    clean(code, &err, 2, "--force");
    assert_eq!(contents(&root.join("mc")), whole);
    ok_stdout(&root, &["merge", "a", "b", "--out", "m"]);
    ok_stdout(&root, &["merge", "a", "b", "--out", "m"]);
    ok_stdout(&root, &mc_args("csm", "2", "m", &[]));
    // A sweep: only the same parameter, values, law and scenario.
    let sweep = |values: &str, extra: &[&str]| {
        let mut a = vec![
            "--set",
            "program.horizon=5",
            "sweep",
            "--param",
            "dsm.wn",
            "--values",
            values,
            "--law",
            "dsm",
            "--out",
            "sw",
        ];
        a.extend_from_slice(extra);
        run_in(&root, &a)
    };
    assert_eq!(sweep("4,5", &[]).0, Some(0));
    let sw = contents(&root.join("sw"));
    for (values, extra) in [("4,6", &[][..]), ("4,5", &["--set", "dsm.rho=0.2"][..])] {
        let (code, err) = sweep(values, extra);
        clean(code, &err, 2, "--force");
        assert_eq!(contents(&root.join("sw")), sw);
    }
    assert_eq!(sweep("4,5", &[]).0, Some(0));
    assert_eq!(sweep("4,6", &["--force"]).0, Some(0));
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn messages_are_one_bounded_line_with_one_exit_code_per_kind() {
    let root = fresh("r3-messages");
    // A huge value is not echoed whole (an argument is at most 128 KiB; a
    // scenario file carries more).
    let huge = "x".repeat(100_000);
    let set = format!("dsm.variant={huge}");
    let (code, err) = run_in(&root, &["--set", &set, "scenario"]);
    clean(code, &err, 2, "dsm.variant");
    assert!(err.len() < 3000, "{} bytes", err.len());
    std::fs::write(
        root.join("huge.toml"),
        format!("[dsm]\nvariant = \"{}\"\n", "y".repeat(900_000)),
    )
    .unwrap();
    let (code, err) = run_in(&root, &["--scenario", "huge.toml", "scenario"]);
    clean(code, &err, 2, "huge.toml");
    assert!(err.len() < 3000, "{} bytes", err.len());
    // Merging one shard of 100 000: the missing ones as ranges.
    ok_stdout(&root, &mc_args("csm", "2", "one", &["--shard", "1/2"]));
    let m = root.join("one/campaign.json");
    let mut j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    j["runs"] = 100_000.into();
    j["shard"] = serde_json::json!([1, 100_000]);
    j["range"] = serde_json::json!([0, 1]);
    j["rows"] = 1.into();
    std::fs::write(&m, serde_json::to_string(&j).unwrap()).unwrap();
    let (code, err) = run_in(&root, &["merge", "one", "--out", "m"]);
    clean(
        code,
        &err,
        2,
        "shard(s) 2/100000 to 100000/100000 missing (99999 of 100000)",
    );
    assert!(err.len() < 300, "{err}");
    // A loop of links as --out is bad input for every command.
    ok_stdout(&root, &mc_args("csm", "2", "s1", &["--shard", "1/2"]));
    ok_stdout(&root, &mc_args("csm", "2", "s2", &["--shard", "2/2"]));
    std::os::unix::fs::symlink("loop", root.join("loop")).unwrap();
    for args in [
        vec!["simulate", "--law", "csm", "--metrics", "loop/m.json"],
        vec!["simulate", "--law", "csm", "--out", "loop"],
        vec!["coefficients", "--out", "loop"],
        vec!["monte-carlo", "--law", "csm", "--runs", "1", "--out", "loop"],
        vec!["monte-carlo", "--law", "csm", "--runs", "1", "--out", "loop/x"],
        vec![
            "sweep", "--param", "dsm.wn", "--values", "5", "--law", "dsm", "--out", "loop",
        ],
        vec!["merge", "s1", "s2", "--out", "loop"],
        vec!["analyze", "--law", "csm", "--at", "1", "--out", "loop"],
        vec!["--scenario", "loop", "scenario"],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "loop");
    }
    // A missing shard directory is missing, not "not a directory".
    let (code, err) = run_in(&root, &["merge", "no-such-shard", "--out", "m"]);
    clean(code, &err, 2, "does not exist");
    // The extreme draw's failure names the field and the bound it breaks.
    let (code, err) = run_in(
        &root,
        &[
            "--set",
            "program.horizon=0.5",
            "monte-carlo",
            "--law",
            "csm",
            "--runs",
            "1",
            "--out",
            "x",
        ],
    );
    clean(
        code,
        &err,
        2,
        "dispersions.truth_table_dt (the dispersed truth's program.table_dt) = 0.1: must be at most program.horizon / 10 = 0.05 s",
    );
    // Names up to the file system's 255 bytes are outputs like any other.
    let long = format!("{}.json", "n".repeat(250));
    ok_stdout(
        &root,
        &[
            "--set",
            "program.horizon=2",
            "simulate",
            "--law",
            "csm",
            "--metrics",
            &long,
        ],
    );
    assert!(root.join(&long).is_file());
    let long_dir = "d".repeat(255);
    ok_stdout(&root, &mc_args("csm", "1", &long_dir, &[]));
    assert_eq!(entries(&root.join(&long_dir)).len(), 8);
    // clap's errors on one line, exit 2; a count that is negative is about
    // that option.
    for (args, names) in [
        (vec!["monte-carlo", "--law", "csm", "--runs", "-5"], "--runs"),
        (
            vec!["monte-carlo", "--law", "csm", "--runs", "1", "--threads", "-1"],
            "--threads",
        ),
        (
            vec![
                "simulate",
                "--law",
                "csm",
                "--out",
                "t.csv",
                "--every-steps",
                "-10",
            ],
            "--every-steps",
        ),
        (vec!["simulate", "--law", "pid"], "pid"),
        (vec!["simulate", "--bogus"], "--bogus"),
        (vec!["simulate"], "--law"),
        (vec![], "a command is needed"),
        (vec!["fly"], "fly"),
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, names);
        assert_eq!(err.lines().filter(|l| !l.trim().is_empty()).count(), 1, "{err}");
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn concurrent_writers_of_one_file_all_succeed_and_leave_one_whole_file() {
    let root = fresh("r3-concurrent");
    let target = root.join("out.csv");
    std::thread::scope(|s| {
        for w in 0..6 {
            let target = &target;
            s.spawn(move || {
                for i in 0..60 {
                    let body = format!("writer {w} write {i}\n").repeat(200);
                    alv_pitch_cli::output::write_atomic(target, body.as_bytes())
                        .unwrap_or_else(|e| panic!("writer {w} write {i}: {}", alv_pitch::error::chain(&e)));
                }
            });
        }
    });
    // One whole write of one writer, and no temporary left by anyone.
    let text = std::fs::read_to_string(&target).unwrap();
    let first = text.lines().next().unwrap().to_string();
    assert!(
        text.lines().all(|l| l == first) && text.lines().count() == 200,
        "a mixed file"
    );
    assert_eq!(entries(&root), ["out.csv"]);
    std::fs::remove_dir_all(&root).ok();
}
