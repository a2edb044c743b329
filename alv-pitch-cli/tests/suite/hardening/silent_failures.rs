//! Silent failures: each test is a class of ways to make the tool lie
//! (wrong numbers with exit 0), lose a result, or hang,
//! tried with several cases (docs/campaigns.md, "What is promised, and how
//! it is tested").

use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::{bin, clean, entries, fresh, run_in, with};
use alv_pitch::scenario::DEFAULT_TOML;

mod outputs;
mod ranges;

/// Runs the tool in `dir` with a deadline: (exit code, stdout, stderr);
/// a run still going at the deadline is killed and fails the test (a hang).
fn run_within(dir: &Path, args: &[&str], secs: u64) -> (Option<i32>, String, String) {
    let mut child = bin()
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drained while it runs: a full pipe would stall it.
    let drain = |r: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut r) = r {
                let _ = r.read_to_string(&mut s);
            }
            s
        })
    };
    let out = drain(child.stdout.take().map(|r| Box::new(r) as _));
    let err = drain(child.stderr.take().map(|r| Box::new(r) as _));
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (status.code(), out.join().unwrap(), err.join().unwrap());
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("alv-pitch {args:?} hung (killed after {secs} s)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The stdout of a successful run.
fn ok_stdout(dir: &Path, args: &[&str]) -> String {
    let (code, out, err) = run_within(dir, args, 120);
    assert_eq!(code, Some(0), "{args:?}: {err}");
    out
}

/// A campaign's arguments over a 10 s horizon ([`super::mc_args`]).
fn mc_args<'a>(law: &'a str, runs: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    super::mc_args("program.horizon=10", law, runs, out, extra)
}

/// Every file of `dir`, with its bytes.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    entries(dir)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
        .collect()
}

#[test]
fn scenario_options_before_and_after_the_command_all_apply_in_order() {
    let root = fresh("r3-set");
    // The reported case: rho before the command, horizon after it.
    let split = ok_stdout(
        &root,
        &[
            "--set",
            "csm.rho=0.1",
            "simulate",
            "--law",
            "csm",
            "--set",
            "program.horizon=30",
        ],
    );
    let after = ok_stdout(
        &root,
        &[
            "simulate",
            "--law",
            "csm",
            "--set",
            "csm.rho=0.1",
            "--set",
            "program.horizon=30",
        ],
    );
    let dropped = ok_stdout(
        &root,
        &["simulate", "--law", "csm", "--set", "program.horizon=30"],
    );
    assert_eq!(split, after, "a --set before the command was dropped");
    assert_ne!(split, dropped, "rho = 0.1 flies differently from rho = 0.01");
    // The printed scenario holds both, and the later of two wins.
    let printed = ok_stdout(
        &root,
        &[
            "--set",
            "csm.rho=0.1",
            "--set",
            "dsm.wn=7",
            "scenario",
            "--set",
            "program.horizon=30",
            "--set",
            "dsm.wn=9",
        ],
    );
    let sc = alv_pitch::Scenario::from_toml(printed.split_once('\n').unwrap().1).unwrap();
    assert_eq!((sc.csm.rho, sc.program.horizon, sc.dsm.wn), (0.1, 30.0, 9.0));
    // A campaign's fingerprint is that of the whole scenario.
    for (out, args) in [
        (
            "a",
            vec![
                "--set",
                "csm.rho=0.1",
                "monte-carlo",
                "--law",
                "csm",
                "--runs",
                "2",
                "--out",
                "a",
                "--set",
                "program.horizon=10",
            ],
        ),
        (
            "b",
            vec![
                "monte-carlo",
                "--law",
                "csm",
                "--runs",
                "2",
                "--out",
                "b",
                "--set",
                "program.horizon=10",
                "--set",
                "csm.rho=0.1",
            ],
        ),
    ] {
        ok_stdout(&root, &args);
        assert!(root.join(out).join("campaign.json").is_file());
    }
    assert_eq!(contents(&root.join("a")), contents(&root.join("b")));
    // --scenario on both sides is refused, not silently one of them.
    std::fs::write(root.join("s.toml"), "[dsm]\nwn = 8.0\n").unwrap();
    let (code, err) = run_in(
        &root,
        &["--scenario", "s.toml", "scenario", "--scenario", "s.toml"],
    );
    clean(code, &err, 2, "--scenario");
    // A --set the command does not read would change nothing it reports.
    for (args, names) in [
        (
            vec!["simulate", "--law", "dsm", "--set", "csm.rho=0.1"],
            "csm.rho changes nothing here",
        ),
        (
            vec!["--set", "dispersions.mass_rel=0.3", "simulate", "--law", "csm"],
            "dispersions.mass_rel",
        ),
        (
            vec!["analyze", "--law", "csm", "--at", "10", "--set", "dsm.wn=8"],
            "dsm.wn",
        ),
        (
            vec!["coefficients", "--set", "dsm.wn=8"],
            "vehicle and the program only",
        ),
        (vec!["design", "--at", "10", "--set", "csm.k=2"], "csm.k"),
        (
            vec![
                "monte-carlo",
                "--law",
                "csm",
                "--runs",
                "1",
                "--out",
                "x",
                "--set",
                "dsm.rho=1",
            ],
            "the CSM only",
        ),
        (
            vec![
                "sweep", "--param", "dsm.wn", "--values", "3", "--law", "dsm", "--set", "dsm.wn=8",
            ],
            "--param",
        ),
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, names);
    }
    assert!(!root.join("x").exists());
    // An option and a --set of the same field: one would be dropped.
    for args in [
        vec!["--set", "dsm.wn=8", "simulate", "--law", "dsm", "--wn", "5"],
        vec!["simulate", "--law", "csm", "--rho", "0.2", "--set", "csm.rho=0.1"],
        vec![
            "simulate",
            "--law",
            "dsm",
            "--dt",
            "0.002",
            "--set",
            "integrator.dt=0.001",
        ],
        vec!["design", "--at", "10", "--wn", "5", "--set", "dsm.wn=8"],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "both set");
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn inputs_are_regular_files_of_bounded_size_and_never_hang() {
    let root = fresh("r3-read");
    let fifo = root.join("fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let f = fifo.to_str().unwrap();
    for (args, names) in [
        (
            vec!["--scenario", "/dev/zero", "scenario"],
            "special file (a device)",
        ),
        (
            vec!["--scenario", "/dev/zero", "simulate", "--law", "csm"],
            "special file",
        ),
        (vec!["scenario", "--check", "/dev/urandom"], "special file"),
        (vec!["--scenario", f, "scenario"], "special file (a FIFO)"),
        (
            vec!["simulate", "--law", "dsm", "--scenario", f],
            "special file (a FIFO)",
        ),
        (vec!["--scenario", ".", "scenario"], "directory"),
    ] {
        let (code, _, err) = run_within(&root, &args, 20);
        clean(code, &err, 2, names);
    }
    // A scenario larger than any real one is refused, not read whole; one
    // just under the limit is read.
    let mut big = String::from(DEFAULT_TOML);
    let pad = "# padding padding padding padding padding padding padding padding\n";
    while big.len() < (1 << 20) + 10 {
        big.push_str(pad);
    }
    std::fs::write(root.join("big.toml"), &big).unwrap();
    let (code, _, err) = run_within(&root, &["--scenario", "big.toml", "scenario"], 20);
    clean(code, &err, 2, "larger than 1048576 bytes");
    let mut fits = String::from(DEFAULT_TOML);
    while fits.len() + pad.len() <= 1 << 20 {
        fits.push_str(pad);
    }
    std::fs::write(root.join("fits.toml"), &fits).unwrap();
    ok_stdout(&root, &["--scenario", "fits.toml", "scenario"]);
    // A shard whose files are a FIFO or a link to a device: refused, at once.
    ok_stdout(&root, &mc_args("csm", "2", "s1", &["--shard", "1/2"]));
    ok_stdout(&root, &mc_args("csm", "2", "s2", &["--shard", "2/2"]));
    for (file, target) in [
        ("campaign.json", "fifo"),
        ("traces.csv", "fifo"),
        ("runs.csv", "/dev/zero"),
    ] {
        let bad = root.join("bad");
        let _ = std::fs::remove_dir_all(&bad);
        std::fs::create_dir(&bad).unwrap();
        for e in entries(&root.join("s1")) {
            if e != file {
                std::fs::copy(root.join("s1").join(&e), bad.join(&e)).unwrap();
            }
        }
        let t = if target.starts_with('/') {
            target.into()
        } else {
            root.join(target)
        };
        std::os::unix::fs::symlink(t, bad.join(file)).unwrap();
        let (code, _, err) = run_within(&root, &["merge", "bad", "s2", "--out", "m"], 20);
        clean(code, &err, 2, "special file");
        assert!(!root.join("m").exists());
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn the_lock_is_the_kernels_and_a_pid_in_it_decides_nothing() {
    let root = fresh("r3-lock");
    ok_stdout(&root, &mc_args("csm", "2", "camp", &[]));
    let before = contents(&root.join("camp"));
    // A lock file left by a run killed as PID 1 in a container, an empty one
    // (killed between creating and writing it), one of garbage: none is
    // held, so none blocks; the next run takes over and removes the debris.
    for text in ["1\n", "", "not a pid at all", "held by pid 4294967295\n"] {
        std::fs::write(root.join(".camp.lock"), text).unwrap();
        std::fs::create_dir(root.join(".camp.tmp-1-0-1")).unwrap();
        std::fs::write(root.join(".camp.tmp-1-0-1/runs.csv"), "partial").unwrap();
        ok_stdout(&root, &mc_args("csm", "2", "camp", &[]));
        assert_eq!(entries(&root), ["camp"], "lock text {text:?}");
        assert_eq!(contents(&root.join("camp")), before);
    }
    // A live writer is seen by its lock, wherever its PID lives: a writer in
    // another PID namespace (here: another process holding the lock, whose
    // file names a PID that does not exist here) keeps its directory.
    let lock = std::fs::File::create(root.join(".camp.lock")).unwrap();
    lock.lock().unwrap();
    (&lock).write_all(b"held by pid 999999999\n").unwrap();
    std::fs::create_dir(root.join(".camp.tmp-999999999-0-1")).unwrap();
    for extra in [&[][..], &["--force"][..]] {
        let (code, err) = run_in(&root, &mc_args("csm", "2", "camp", extra));
        clean(code, &err, 2, "another run is writing it");
        assert!(err.contains("held by pid 999999999"), "{err}");
        assert!(
            root.join(".camp.tmp-999999999-0-1").is_dir(),
            "a live writer's directory was removed"
        );
    }
    drop(lock);
    ok_stdout(&root, &mc_args("csm", "2", "camp", &[]));
    assert_eq!(entries(&root), ["camp"]);
    // Two writers started together: one writes, the other is refused, and
    // the directory is the one campaign whole.
    let spawn = || {
        bin()
            .current_dir(&root)
            .args(mc_args("dsm", "40", "race", &[]))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let codes = [a.status.code(), b.status.code()];
    assert!(
        codes == [Some(0), Some(0)] || codes.contains(&Some(2)) && codes.contains(&Some(0)),
        "{codes:?}"
    );
    assert_eq!(entries(&root.join("race")).len(), 8);
    assert_eq!(entries(&root), ["camp", "race"]);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn a_closed_or_full_standard_error_loses_no_result() {
    let root = fresh("r3-stderr");
    let full = || std::fs::File::create("/dev/full").unwrap();
    let run_full = |args: &[&str]| {
        bin()
            .current_dir(&root)
            .args(args)
            .stdout(Stdio::null())
            .stderr(full())
            .status()
            .unwrap()
            .code()
    };
    assert_eq!(
        run_full(&[
            "--set",
            "program.horizon=10",
            "simulate",
            "--law",
            "csm",
            "--metrics",
            "m.json"
        ]),
        Some(0)
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("m.json")).unwrap()).unwrap();
    assert_eq!(m["completed"], true);
    assert_eq!(run_full(&mc_args("csm", "2", "s1", &["--shard", "1/2"])), Some(0));
    assert_eq!(run_full(&mc_args("csm", "2", "s2", &["--shard", "2/2"])), Some(0));
    assert_eq!(run_full(&["merge", "s1", "s2", "--out", "m"]), Some(0));
    assert_eq!(entries(&root.join("m")).len(), 8);
    // A failure still exits with its code when its message cannot be shown.
    assert_eq!(run_full(&["simulate", "--law", "csm", "--rho", "-1"]), Some(2));
    assert_eq!(run_full(&["simulate", "--law"]), Some(2));
    // Help that cannot be written is a failure, not a success.
    for args in [&["--help"][..], &["simulate", "--help"][..], &["--version"][..]] {
        let o = bin()
            .args(args)
            .stdout(full())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        clean(o.status.code(), &err, 1, "standard output");
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn a_killed_run_leaves_nothing_the_next_run_does_not_clear() {
    let root = fresh("r3-debris");
    ok_stdout(&root, &mc_args("csm", "2", "camp", &[]));
    let first = contents(&root.join("camp"));
    // Killed between moving the old set aside and moving the new one in (the
    // two-step commit where no exchange is possible): `camp` is missing and
    // the old set is beside it. The next run restores it, then finds it is
    // another campaign and keeps it.
    std::fs::rename(root.join("camp"), root.join(".camp.old-77-0-5")).unwrap();
    std::fs::create_dir(root.join(".camp.tmp-77-1-6")).unwrap();
    let (code, err) = run_in(&root, &mc_args("csm", "3", "camp", &[]));
    clean(code, &err, 2, "--force");
    assert_eq!(entries(&root), ["camp"]);
    assert_eq!(contents(&root.join("camp")), first);
    // A finished rerun over it replaces it in one exchange: nothing beside.
    ok_stdout(&root, &mc_args("csm", "2", "camp", &[]));
    assert_eq!(entries(&root), ["camp"]);
    // A killed simulate left a temporary file; the next write of the same
    // output removes it. One that a live writer holds is kept.
    std::fs::write(root.join(".m.json.tmp-42-0-7"), "partial").unwrap();
    let held = std::fs::File::create(root.join(".m.json.tmp-43-0-8")).unwrap();
    held.lock().unwrap();
    std::fs::write(root.join(".other.json.tmp-44-0-9"), "another output's").unwrap();
    let sim = [
        "--set",
        "program.horizon=5",
        "simulate",
        "--law",
        "csm",
        "--metrics",
        "m.json",
    ];
    ok_stdout(&root, &sim);
    assert_eq!(
        entries(&root),
        [".m.json.tmp-43-0-8", ".other.json.tmp-44-0-9", "camp", "m.json"]
    );
    drop(held);
    ok_stdout(&root, &sim);
    assert!(!root.join(".m.json.tmp-43-0-8").exists());
    // A real kill in the middle of a campaign, then a rerun: the lock and
    // the temporary directory of the killed run are gone, the set is whole.
    let mut child = bin()
        .current_dir(&root)
        .args(mc_args("dsm", "2000", "big", &[]))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !entries(&root).iter().any(|e| e.starts_with(".big.tmp-")) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the campaign never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!root.join("big").exists());
    ok_stdout(&root, &mc_args("dsm", "2", "big", &[]));
    assert!(
        entries(&root).iter().all(|e| !e.starts_with(".big.")),
        "{:?}",
        entries(&root)
    );
    // A file-size limit (ulimit -f) with SIGXFSZ at its default: a clean
    // failure with its message (not a kill by signal), nothing left behind.
    let o = Command::new("sh")
        .current_dir(&root)
        .arg("-c")
        .arg(format!(
            "ulimit -f 8; exec '{}' --set program.horizon=10 monte-carlo --law both --runs 8 --out cut",
            env!("CARGO_BIN_EXE_alv-pitch")
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    clean(o.status.code(), &err, 1, "too large");
    assert!(
        entries(&root).iter().all(|e| !e.starts_with(".cut.")) && !root.join("cut").exists(),
        "{:?}",
        entries(&root)
    );
    std::fs::remove_dir_all(&root).ok();
}
