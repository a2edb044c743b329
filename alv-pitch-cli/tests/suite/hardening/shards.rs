//! Shards: corrupt, truncated, foreign or repeated shards are refused with
//! exit code 2, naming the shard and the file, and a merge never writes into
//! or over an input.

use super::*;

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
