//! Hardening of the command-line tool and the campaign layer: corrupt,
//! foreign or inconsistent shards are refused with exit code 2 and nothing
//! partial on disk; work and memory are bounded before anything is
//! allocated; campaign directories are written as sets under a lock; every
//! run is finite or flagged; options that do not apply are refused; one exit
//! code per kind of fault; messages in one line with shortest numbers.

use crate::support;
use support::{bin, fresh};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use alv_pitch::error::Error;
use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::{Autopilot, Scenario, Study};
use alv_pitch_cli::campaign::{self, Campaign, Shard};
use proptest::prelude::*;

mod bounds_and_paths;
mod silent_failures;

/// A campaign's arguments: `--set horizon` (`program.horizon=..`), then
/// `monte-carlo` of `law` with `runs` runs into `out`, then `extra`.
fn mc_args<'a>(
    horizon: &'a str,
    law: &'a str,
    runs: &'a str,
    out: &'a str,
    extra: &[&'a str],
) -> Vec<&'a str> {
    let mut a = vec![
        "--set",
        horizon,
        "monte-carlo",
        "--law",
        law,
        "--runs",
        runs,
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

/// Runs the tool in `dir` and returns (exit code, stderr).
fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let o: Output = bin().current_dir(dir).args(args).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// The default TOML with `key = value` in `[section]`.
fn with(section: &str, key: &str, value: &str) -> String {
    let mut out = String::new();
    let mut here = false;
    let mut done = false;
    for line in DEFAULT_TOML.lines() {
        if line.starts_with('[') {
            here = line.split('#').next().unwrap().trim() == format!("[{section}]");
        }
        if here && !done && line.split('=').next().map(str::trim) == Some(key) {
            out.push_str(&format!("{key} = {value}\n"));
            done = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(done, "{section}.{key} not in the default scenario");
    out
}

/// A clean failure: the exit code, one line, no panic, no debug dump.
fn clean(code: Option<i32>, err: &str, want: i32, names: &str) {
    assert_eq!(code, Some(want), "{err}");
    assert!(err.contains(names), "the message does not name {names}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    assert!(
        !err.contains("Os {") && !err.contains("kind:"),
        "a debug dump: {err}"
    );
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(lines.len(), 1, "{err}");
}

/// The entries of `dir` (names), sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn short_study() -> Study {
    let mut s = Scenario::default();
    s.program.horizon = 20.0;
    Study::new(s).unwrap()
}

/// Shards 1/2 and 2/2 of a 4-run campaign of both laws, and their merge.
fn shards(root: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let st = short_study();
    let c = Campaign {
        laws: vec![Autopilot::Csm, Autopilot::Dsm],
        runs: 4,
        seed: 7,
        shard: Shard::new(1, 2).unwrap(),
    };
    let (a, b, m) = (root.join("s1"), root.join("s2"), root.join("merged"));
    campaign::run(&st, &c, 1, &a, false, &|| {}).unwrap();
    campaign::run(
        &st,
        &Campaign {
            shard: Shard::new(2, 2).unwrap(),
            ..c
        },
        1,
        &b,
        false,
        &|| {},
    )
    .unwrap();
    campaign::merge(&[&a, &b], &m, false).unwrap();
    (a, b, m)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Rewrites `runs.csv` of `dir` with `edit` and its checksum in the manifest,
/// so that only the row checks can find the fault.
fn forge_runs(dir: &Path, edit: impl Fn(Vec<String>) -> Vec<String>) {
    let p = dir.join("runs.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let lines: Vec<String> = text.lines().map(String::from).collect();
    let new = edit(lines).join("\n") + "\n";
    let m = std::fs::read_to_string(dir.join("campaign.json")).unwrap();
    let m = m.replace(&sha256(text.as_bytes()), &sha256(new.as_bytes()));
    std::fs::write(dir.join("campaign.json"), m).unwrap();
    std::fs::write(p, new).unwrap();
}

#[derive(Clone, Debug)]
enum Corruption {
    Truncate(usize),
    Flip(usize, u8),
    Append(Vec<u8>),
}

fn corruption() -> impl Strategy<Value = (usize, Corruption)> {
    let c = prop_oneof![
        (0..100_000usize).prop_map(Corruption::Truncate),
        (0..100_000usize, 1..=255u8).prop_map(|(i, m)| Corruption::Flip(i, m)),
        proptest::collection::vec(any::<u8>(), 1..40).prop_map(Corruption::Append),
    ];
    (0..3usize, c)
}

/// Any truncation, flipped byte or appended garbage in any shard file gives
/// a clean input error and writes nothing, or (for a change that means
/// nothing, e.g. JSON whitespace) the very same merge. The shards are flown
/// once; each of the 64 cases corrupts its own copy (flying them again for
/// every case cost this binary 55 of its 60 CPU-seconds).
#[test]
fn a_corrupt_shard_is_refused_without_panic() {
    use proptest::test_runner::{Config, TestCaseError, TestRunner};
    let root = fresh("fuzz");
    let (a, b, merged) = shards(&root);
    let case = root.join("case");
    let mut runner = TestRunner::new(Config {
        cases: 64,
        ..Config::default()
    });
    let result = runner.run(&corruption(), |(file, c)| {
        if case.exists() {
            std::fs::remove_dir_all(&case).unwrap();
        }
        std::fs::create_dir_all(&case).unwrap();
        let bad = case.join("bad");
        copy_dir(&b, &bad);
        let name = ["campaign.json", "runs.csv", "traces.csv"][file];
        let p = bad.join(name);
        let mut bytes = std::fs::read(&p).unwrap();
        match &c {
            Corruption::Truncate(n) => bytes.truncate(n % bytes.len()),
            Corruption::Flip(i, m) => {
                let k = i % bytes.len();
                bytes[k] ^= m;
            }
            Corruption::Append(extra) => bytes.extend_from_slice(extra),
        }
        std::fs::write(&p, &bytes).unwrap();
        let out = case.join("out");
        match campaign::merge(&[&a, &bad], &out, false) {
            Err(Error::Input(e)) => {
                let msg = e.to_string();
                prop_assert!(msg.contains("bad"), "does not name the shard: {msg}");
                prop_assert!(!out.exists(), "a refused merge wrote {}", out.display());
                prop_assert!(
                    !entries(&case).iter().any(|n| n.starts_with(".out")),
                    "{:?}",
                    entries(&case)
                );
            }
            Err(e) => return Err(TestCaseError::fail(format!("not an input error: {e}"))),
            Ok(()) => {
                for f in ["runs.csv", "traces.csv", "summary.json"] {
                    prop_assert_eq!(
                        std::fs::read(out.join(f)).unwrap(),
                        std::fs::read(merged.join(f)).unwrap()
                    );
                }
            }
        }
        Ok(())
    });
    std::fs::remove_dir_all(&root).ok();
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn the_binary_refuses_a_truncated_shard_with_exit_2() {
    let root = fresh("trunc");
    let (a, b, _) = shards(&root);
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(b.join("runs.csv"))
        .unwrap();
    f.set_len(300).unwrap();
    let (code, err) = run_in(
        &root,
        &["merge", a.to_str().unwrap(), b.to_str().unwrap(), "--out", "m"],
    );
    clean(code, &err, 2, "s2/runs.csv");
    assert!(!root.join("m").exists());
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn shards_that_do_not_fit_together_are_refused_naming_shard_and_file() {
    let root = fresh("foreign");
    let (a, b, _) = shards(&root);
    let merge = |dirs: &[&Path]| campaign::merge(dirs, &root.join("out"), false).map_err(|e| e.to_string());
    // Another scenario (dsm.wn), the same campaign otherwise.
    let mut s = Scenario::default();
    s.program.horizon = 20.0;
    s.dsm.wn = 6.0;
    let other = root.join("other");
    let c = Campaign {
        laws: vec![Autopilot::Csm, Autopilot::Dsm],
        runs: 4,
        seed: 7,
        shard: Shard::new(2, 2).unwrap(),
    };
    campaign::run(&Study::new(s).unwrap(), &c, 1, &other, false, &|| {}).unwrap();
    let e = merge(&[&a, &other]).unwrap_err();
    assert!(
        e.contains("other/campaign.json") && e.contains("another scenario"),
        "{e}"
    );
    // Another seed.
    let seed = root.join("seed");
    campaign::run(
        &short_study(),
        &Campaign { seed: 8, ..c.clone() },
        1,
        &seed,
        false,
        &|| {},
    )
    .unwrap();
    let e = merge(&[&a, &seed]).unwrap_err();
    assert!(
        e.contains("seed/campaign.json") && e.contains("another campaign"),
        "{e}"
    );
    // A directory holding the other shard's files: that shard twice, named as given.
    let twin = root.join("twin");
    copy_dir(&a, &twin);
    let e = merge(&[&a, &twin]).unwrap_err();
    assert!(e.contains("shard 1/2 is given twice"), "{e}");
    let e = merge(&[&a]).unwrap_err();
    assert!(e.contains("2/2 missing"), "{e}");
    // Rows deleted, repeated, out of order or cut, with a forged checksum:
    // the row checks find them.
    type Edit = fn(Vec<String>) -> Vec<String>;
    let edits: [(&str, Edit, &str); 5] = [
        (
            "deleted",
            |mut l| {
                l.remove(2);
                l
            },
            "missing, repeated or out of order",
        ),
        (
            "repeated",
            |mut l| {
                let r = l[2].clone();
                l.insert(2, r);
                l
            },
            "missing, repeated or out of order",
        ),
        (
            "swapped",
            |mut l| {
                l.swap(1, 3);
                l
            },
            "missing, repeated or out of order",
        ),
        (
            "cut",
            |mut l| {
                let n = l.len() - 1;
                let half = l[n].len() / 2;
                l[n].truncate(half);
                l
            },
            "fields, expected",
        ),
        (
            "extra",
            |mut l| {
                let r = l[1].clone();
                l.push(r);
                l
            },
            "more rows than its shard holds",
        ),
    ];
    for (tag, edit, want) in edits {
        let d = root.join(tag);
        copy_dir(&b, &d);
        forge_runs(&d, edit);
        let e = merge(&[&a, &d]).unwrap_err();
        assert!(
            e.contains(&format!("{tag}/runs.csv")) && e.contains(want),
            "{tag}: {e}"
        );
    }
    // traces.csv cut in half.
    let half = root.join("half");
    copy_dir(&b, &half);
    let t = std::fs::read(half.join("traces.csv")).unwrap();
    std::fs::write(half.join("traces.csv"), &t[..t.len() / 2]).unwrap();
    let e = merge(&[&a, &half]).unwrap_err();
    assert!(e.contains("half/traces.csv"), "{e}");
    assert!(!root.join("out").exists());
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn merge_never_writes_into_or_over_an_input() {
    let root = fresh("merge-out");
    let (a, b, _) = shards(&root);
    let before = std::fs::read(a.join("runs.csv")).unwrap();
    for out in [
        a.clone(),
        a.join("inside"),
        root.clone(),
        root.join(".").join("s1"),
    ] {
        let (code, err) = run_in(
            &root,
            &[
                "merge",
                a.to_str().unwrap(),
                b.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        clean(code, &err, 2, "--out");
    }
    // Through a link to an input, too.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&a, root.join("link")).unwrap();
        let (code, err) = run_in(&root, &["merge", "s1", "s2", "--out", "link"]);
        clean(code, &err, 2, "--out");
    }
    assert_eq!(std::fs::read(a.join("runs.csv")).unwrap(), before);
    assert!(!a.join("inside").exists());
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn a_campaign_directory_is_written_as_a_set_under_a_lock() {
    let root = fresh("set");
    let scen = root.join("short.toml");
    std::fs::write(&scen, with("program", "horizon", "20.0")).unwrap();
    let s = scen.to_str().unwrap();
    let mc = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "--scenario",
            s,
            "monte-carlo",
            "--law",
            "both",
            "--runs",
            "4",
            "--out",
            out,
        ];
        a.extend_from_slice(extra);
        run_in(&root, &a)
    };
    let (code, err) = mc("camp", &[]);
    assert_eq!(code, Some(0), "{err}");
    let snapshot = |d: &Path| -> Vec<(String, Vec<u8>)> {
        entries(d)
            .into_iter()
            .map(|n| (n.clone(), std::fs::read(d.join(&n)).unwrap()))
            .collect()
    };
    let old = snapshot(&root.join("camp"));
    assert_eq!(old.len(), 8);
    // A rerun that fails part-way (a file-size limit) leaves the old set whole
    // and no temporary file or directory.
    let o = Command::new("sh")
        .current_dir(&root)
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 8; exec '{}' --scenario '{s}' monte-carlo --law both --runs 4 --out camp",
            env!("CARGO_BIN_EXE_alv-pitch")
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    clean(o.status.code(), &err, 1, "camp/");
    assert!(err.contains("too large"), "{err}");
    assert_eq!(snapshot(&root.join("camp")), old);
    assert_eq!(entries(&root), ["camp", "short.toml"]);
    // A directory of the user's is refused, and kept; --force replaces it.
    std::fs::create_dir(root.join("mine")).unwrap();
    std::fs::write(root.join("mine/notes.txt"), "keep me").unwrap();
    let (code, err) = mc("mine", &[]);
    clean(code, &err, 2, "--force");
    assert_eq!(
        std::fs::read_to_string(root.join("mine/notes.txt")).unwrap(),
        "keep me"
    );
    let (code, err) = mc("mine", &["--force"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(entries(&root.join("mine")).len(), 8);
    // A file as --out is refused.
    std::fs::write(root.join("a-file"), "mine").unwrap();
    let (code, err) = mc("a-file", &[]);
    clean(code, &err, 2, "not a directory");
    assert_eq!(std::fs::read_to_string(root.join("a-file")).unwrap(), "mine");
    // A shard written over a finished campaign is another campaign: refused
    // without --force; with it, the shard replaces the campaign whole (no
    // old summary or figures beside the shard's files).
    let (code, err) = mc("camp", &["--shard", "1/2"]);
    clean(code, &err, 2, "--force");
    assert_eq!(entries(&root.join("camp")).len(), 8);
    let (code, err) = mc("camp", &["--shard", "1/2", "--force"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        entries(&root.join("camp")),
        ["campaign.json", "runs.csv", "traces.csv"]
    );
    // A live writer's lock (held by this process, as flock) refuses a second
    // writer, which changes nothing; the lock's text is only shown.
    let lock = std::fs::File::create(root.join(".camp.lock")).unwrap();
    lock.lock().unwrap();
    std::fs::write(root.join(".camp.lock"), "held by pid 1\n").unwrap();
    let before = snapshot(&root.join("camp"));
    let (code, err) = mc("camp", &["--shard", "1/2"]);
    clean(code, &err, 2, "another run is writing it");
    assert!(err.contains("held by pid 1"), "{err}");
    assert_eq!(snapshot(&root.join("camp")), before);
    drop(lock);
    // The lock of a process that is gone (killed) is removed with its
    // temporary directory.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    if cfg!(target_os = "linux") && !Path::new(&format!("/proc/{dead}")).exists() {
        std::fs::write(root.join(".camp.lock"), format!("{dead}\n")).unwrap();
        std::fs::create_dir(root.join(format!(".camp.tmp-{dead}-0-1"))).unwrap();
        let (code, err) = mc("camp", &["--shard", "1/2"]);
        assert_eq!(code, Some(0), "{err}");
        assert_eq!(entries(&root), ["a-file", "camp", "mine", "short.toml"]);
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn two_concurrent_writers_into_one_out_do_not_mix() {
    let root = fresh("concurrent");
    let scen = root.join("short.toml");
    std::fs::write(&scen, with("program", "horizon", "20.0")).unwrap();
    let spawn = |seed: &str| {
        bin()
            .current_dir(&root)
            .args([
                "--scenario",
                "short.toml",
                "monte-carlo",
                "--law",
                "both",
                "--runs",
                "24",
                "--seed",
                seed,
            ])
            .args(["--out", "camp"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (p, q) = (spawn("1"), spawn("2"));
    let (p, q) = (p.wait_with_output().unwrap(), q.wait_with_output().unwrap());
    let codes = [p.status.code(), q.status.code()];
    // Either one was refused by the lock, or they ran one after the other.
    assert!(codes.iter().all(|c| *c == Some(0) || *c == Some(2)), "{codes:?}");
    assert!(codes.contains(&Some(0)));
    for o in [&p, &q] {
        if o.status.code() == Some(2) {
            assert!(String::from_utf8_lossy(&o.stderr).contains("another run is writing it"));
        }
    }
    // What is there is one whole campaign, checked by merge's verifier.
    let (code, err) = run_in(&root, &["merge", "camp", "--out", "check"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        std::fs::read(root.join("camp/runs.csv")).unwrap(),
        std::fs::read(root.join("check/runs.csv")).unwrap()
    );
    assert_eq!(entries(&root), ["camp", "check", "short.toml"]);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
#[cfg(unix)]
fn outputs_go_through_links_and_never_replace_special_files() {
    let root = fresh("links");
    // A link is followed: the target is written, the link stays a link.
    std::fs::write(
        root.join("target.csv"),
        format!("{}\nold\n", alv_pitch_cli::output::COEFFICIENT_COLUMNS.join(",")),
    )
    .unwrap();
    std::os::unix::fs::symlink("target.csv", root.join("link.csv")).unwrap();
    let (code, err) = run_in(&root, &["coefficients", "--sample-dt", "1", "--out", "link.csv"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(std::fs::symlink_metadata(root.join("link.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(root.join("target.csv"))
        .unwrap()
        .starts_with("t,"));
    // Devices and FIFOs are refused before any work, and left alone.
    let fifo = root.join("fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    for out in ["/dev/null", fifo.to_str().unwrap()] {
        for args in [
            vec!["simulate", "--law", "csm", "--out", out],
            vec!["simulate", "--law", "csm", "--metrics", out],
            vec!["coefficients", "--out", out],
        ] {
            let (code, err) = run_in(&root, &args);
            clean(code, &err, 2, "special file");
            assert!(!err.contains("flight"), "the refusal came after the work: {err}");
        }
    }
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    // `-` is standard output.
    let o = bin()
        .current_dir(&root)
        .args([
            "simulate",
            "--law",
            "csm",
            "--out",
            "-",
            "--every-steps",
            "5000",
            "--metrics",
            "m.json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("t_s,theta_c_rad,"));
    assert!(std::fs::read_to_string(root.join("m.json"))
        .unwrap()
        .contains("\"law\":\"csm\""));
    assert!(!root.join("-").exists());
    std::fs::remove_dir_all(&root).ok();
}

use std::os::unix::fs::FileTypeExt;

#[test]
fn runaway_sizes_are_refused_before_any_work() {
    let root = fresh("sizes");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["simulate", "--law", "csm", "--dt", "1e-9"], "--dt"),
        (vec!["coefficients", "--sample-dt", "1e-300"], "--sample-dt"),
        (
            vec!["monte-carlo", "--law", "dsm", "--runs", "1000000000000"],
            "--runs",
        ),
        (
            vec![
                "monte-carlo",
                "--law",
                "dsm",
                "--runs",
                "18446744073709551615",
                "--shard",
                "15/16",
            ],
            "--runs",
        ),
        (
            vec!["monte-carlo", "--law", "dsm", "--runs", "4", "--shard", "5/5"],
            "--shard",
        ),
        (
            vec!["monte-carlo", "--law", "dsm", "--runs", "4", "--shard", "0/2"],
            "--shard",
        ),
        (
            vec![
                "monte-carlo",
                "--law",
                "dsm",
                "--runs",
                "4",
                "--threads",
                "100000",
            ],
            "--threads",
        ),
        (
            vec!["monte-carlo", "--law", "both", "--runs", "10000001"],
            "--runs",
        ),
        (
            vec![
                "simulate",
                "--law",
                "csm",
                "--dt",
                "2e-6",
                "--every-steps",
                "1",
                "--out",
                "t.csv",
            ],
            "--every-steps",
        ),
    ]
    .into_iter()
    .map(|(a, f)| (a.into_iter().map(String::from).collect(), f))
    .collect();
    for (args, field) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, err) = run_in(&root, &a);
        clean(code, &err, 2, field);
    }
    // Scenario sizes name their field.
    for (sec, key, v) in [
        ("program", "table_dt", "1e-300"),
        ("program", "horizon", "1e11"),
        ("integrator", "dt", "1e-7"),
    ] {
        let e = Scenario::from_toml(&with(sec, key, v)).unwrap_err().to_string();
        assert!(e.contains(&format!("{sec}.{key}")), "{e}");
    }
    assert_eq!(
        entries(&root),
        Vec::<String>::new(),
        "a refused command wrote something"
    );
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn every_run_is_finite_or_flagged_with_a_reason() {
    // Gains that would overflow are out of their domain.
    for (sec, v) in [("csm", "1e308"), ("dsm", "1e308"), ("dsm", "1e7")] {
        let e = Scenario::from_toml(&with(sec, "rho", v)).unwrap_err().to_string();
        assert!(e.contains(&format!("{sec}.rho")), "{e}");
    }
    // Each reason, from a run that meets it.
    let short = |edit: &dyn Fn(&mut Scenario)| {
        let mut s = Scenario::default();
        s.program.horizon = 30.0;
        edit(&mut s);
        Study::new(s).unwrap()
    };
    let te = short(&|s| s.loss.theta_e_max_deg = 1e-4)
        .simulate(Autopilot::Csm, 0)
        .unwrap()
        .metrics;
    assert_eq!(te.lost_reason.map(|r| r.name()), Some("theta_e"));
    let al = short(&|s| s.loss.alpha_max_deg = 1e-3)
        .simulate(Autopilot::Dsm, 0)
        .unwrap()
        .metrics;
    assert_eq!(al.lost_reason.map(|r| r.name()), Some("alpha"));
    let nf = short(&|s| s.dsm.reading = alv_pitch::scenario::DsmReading::RateAllPoles)
        .simulate(Autopilot::Dsm, 0)
        .unwrap()
        .metrics;
    assert_eq!(nf.lost_reason.map(|r| r.name()), Some("non-finite"));
    for m in [&te, &al, &nf] {
        assert!(!m.completed && m.lost_at.is_some());
        for v in [
            m.max_abs_theta_e_deg,
            m.tv_delta_c_deg,
            m.itae_theta_e,
            m.rms_theta_e_deg,
        ] {
            assert!(v.is_finite(), "{m:?}");
        }
    }
    let ok = short(&|_| {}).simulate(Autopilot::Dsm, 0).unwrap().metrics;
    assert!(ok.completed && ok.lost_reason.is_none());
    // In the outputs: the JSON field and the last CSV column.
    let j = serde_json::to_value(&nf).unwrap();
    assert_eq!(j["lost_reason"], "non-finite");
    // The fields line up with the header: each value sits under its column.
    let header = alv_pitch::Metrics::CSV_COLUMNS;
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    for (m, reason, completed) in [(&nf, "non-finite", "false"), (&ok, "", "true")] {
        let f = m.csv_fields();
        let f: Vec<&str> = f.split(',').collect();
        assert_eq!(f.len(), header.len(), "{f:?}");
        assert_eq!(f[col("lost_reason")], reason);
        assert_eq!(f[col("completed")], completed);
        let theta: f64 = f[col("max_abs_theta_e_deg")].parse().unwrap();
        assert_eq!(theta, m.max_abs_theta_e_deg);
    }
}

#[test]
fn a_vehicle_that_cannot_lift_off_and_malformed_tables_are_bad_input() {
    let root = fresh("liftoff");
    for (name, text, names) in [
        ("heavy.toml", with("vehicle", "mass0", "1e308"), "mass0"),
        ("weak.toml", with("vehicle", "thrust_vac", "1000.0"), "thrust_vac"),
        (
            "junk.toml",
            with(
                "vehicle",
                "cn_alpha",
                r#"[[0.0, 0.3, "junk", [1, 2]], [1.0, 2.0]]"#,
            ),
            "cn_alpha",
        ),
        (
            "three.toml",
            with("vehicle", "cd", "[[0.0, 0.3, 5.0], [1.0, 0.4]]"),
            "exactly [x, y]",
        ),
        (
            "one.toml",
            with("vehicle", "x_cp", "[[0.0], [1.0, 20.0]]"),
            "exactly [x, y]",
        ),
    ] {
        std::fs::write(root.join(name), text).unwrap();
        let (code, err) = run_in(&root, &["--scenario", name, "simulate", "--law", "dsm"]);
        clean(code, &err, 2, names);
    }
    // A dispersion whose extreme draw cannot lift off is refused before the
    // first run, naming the dispersions and the draw.
    std::fs::write(root.join("disp.toml"), with("dispersions", "thrust_rel", "0.5")).unwrap();
    let (code, err) = run_in(
        &root,
        &[
            "--scenario",
            "disp.toml",
            "monte-carlo",
            "--law",
            "dsm",
            "--runs",
            "4",
            "--out",
            "mc",
        ],
    );
    clean(code, &err, 2, "dispersions: the extreme draw");
    assert!(
        err.contains("thrust_factor = 0.5") && err.contains("lift off"),
        "{err}"
    );
    assert!(!root.join("mc").exists());
    std::fs::remove_dir_all(&root).ok();
}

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

/// The Slurm and Kubernetes files map their 0-based indices to shards
/// 1..N: each is run with a stand-in `alv-pitch` that prints its arguments,
/// and every printed shard is accepted by the real parser.
#[test]
#[cfg(unix)]
fn the_deploy_files_map_0_based_indices_to_shards_from_1() {
    use std::os::unix::fs::PermissionsExt;
    let root = fresh("deploy");
    let fake = root.join("bin");
    std::fs::create_dir(&fake).unwrap();
    let stub = fake.join("alv-pitch");
    std::fs::write(&stub, "#!/bin/sh\necho \"$@\"\n").unwrap();
    std::fs::set_permissions(&stub, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", fake.display(), std::env::var("PATH").unwrap_or_default());
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let shard_of = |args: &str| -> String {
        let w: Vec<&str> = args.split_whitespace().collect();
        let i = w.iter().position(|a| *a == "--shard").expect("--shard");
        w[i + 1].trim_matches('"').to_string()
    };
    // Slurm: the script itself, with its array index.
    for (id, want) in [("0", "1/16"), ("15", "16/16")] {
        let o = Command::new("bash")
            .arg(repo.join("deploy/slurm-campaign.sh"))
            .current_dir(&root)
            .env("PATH", &path)
            .env("SLURM_ARRAY_TASK_ID", id)
            .env("SLURM_CPUS_PER_TASK", "2")
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(shard_of(&out), want, "{out}");
        assert!(
            out.contains(&format!("--out shards/{}", &want[..want.find('/').unwrap()])),
            "{out}"
        );
        campaign::parse_shard(&shard_of(&out)).unwrap();
    }
    // Kubernetes: the container's shell command, with its completion index.
    let yaml = std::fs::read_to_string(repo.join("deploy/k8s-campaign.yaml")).unwrap();
    let start = yaml.find("- >-").expect("a folded command") + 4;
    let block: Vec<&str> = yaml[start..]
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with("              "))
        .map(str::trim)
        .collect();
    let cmd = block.join(" ");
    for (id, want) in [("0", "1/16"), ("15", "16/16")] {
        let o = Command::new("sh")
            .args(["-c", &cmd])
            .current_dir(&root)
            .env("PATH", &path)
            .env("JOB_COMPLETION_INDEX", id)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(shard_of(&out), want, "{out}");
        campaign::parse_shard(&shard_of(&out)).unwrap();
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn nothing_a_user_wrote_is_replaced_without_being_asked() {
    let root = fresh("user-files");
    let short = with("program", "horizon", "20.0");
    std::fs::write(root.join("s.toml"), &short).unwrap();
    let mc = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "--scenario",
            "s.toml",
            "monte-carlo",
            "--law",
            "dsm",
            "--runs",
            "2",
            "--out",
            out,
        ];
        a.extend_from_slice(extra);
        run_in(&root, &a)
    };
    assert_eq!(mc("camp", &[]).0, Some(0));
    // A note of the user's inside a finished campaign makes it the user's.
    std::fs::write(root.join("camp/notes.txt"), "mine").unwrap();
    let (code, err) = mc("camp", &[]);
    clean(code, &err, 2, "--force");
    assert_eq!(
        std::fs::read_to_string(root.join("camp/notes.txt")).unwrap(),
        "mine"
    );
    // --force replaces files, never a tree of directories.
    std::fs::create_dir_all(root.join("tree/sub")).unwrap();
    let (code, err) = mc("tree", &["--force"]);
    clean(code, &err, 2, "holds directories");
    assert!(root.join("tree/sub").is_dir());
    // No output may overwrite the scenario file, or replace its directory.
    std::fs::create_dir(root.join("cfg")).unwrap();
    std::fs::write(root.join("cfg/s.toml"), &short).unwrap();
    for args in [
        vec![
            "--scenario",
            "s.toml",
            "simulate",
            "--law",
            "csm",
            "--out",
            "s.toml",
        ],
        vec![
            "--scenario",
            "s.toml",
            "simulate",
            "--law",
            "csm",
            "--metrics",
            "./s.toml",
        ],
        vec!["--scenario", "s.toml", "coefficients", "--out", "s.toml"],
        vec![
            "--scenario",
            "cfg/s.toml",
            "monte-carlo",
            "--law",
            "dsm",
            "--runs",
            "2",
            "--out",
            "cfg",
            "--force",
        ],
        vec![
            "--scenario",
            "cfg/s.toml",
            "sweep",
            "--param",
            "dsm.wn",
            "--values",
            "3",
            "--law",
            "dsm",
            "--out",
            "cfg",
            "--force",
        ],
    ] {
        let (code, err) = run_in(&root, &args);
        clean(code, &err, 2, "the scenario file");
    }
    assert_eq!(std::fs::read_to_string(root.join("s.toml")).unwrap(), short);
    assert_eq!(std::fs::read_to_string(root.join("cfg/s.toml")).unwrap(), short);
    // A sweep of a parameter that a sweep does not use is refused.
    let (code, err) = run_in(
        &root,
        &[
            "sweep",
            "--param",
            "dispersions.thrust_rel",
            "--values",
            "0.1",
            "--law",
            "dsm",
        ],
    );
    clean(code, &err, 2, "monte-carlo only");
    // A shard that is a file, not a directory, is bad input.
    let (code, err) = run_in(&root, &["merge", "s.toml", "camp", "--out", "m"]);
    clean(code, &err, 2, "s.toml");
    assert!(!root.join("m").exists());
    std::fs::remove_dir_all(&root).ok();
}
