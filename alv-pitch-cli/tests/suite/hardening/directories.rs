//! Output directories: a campaign directory is written as a set under a
//! lock, concurrent writers do not mix, and outputs go through links without
//! replacing special files.

use super::*;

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
