//! Hardening of the command-line tool and the campaign layer: corrupt,
//! foreign or inconsistent shards are refused with exit code 2 and nothing
//! partial on disk; work and memory are bounded before anything is
//! allocated; campaign directories are written as sets under a lock; every
//! run is finite or flagged; options that do not apply are refused; one exit
//! code per kind of fault; messages in one line with shortest numbers.

use crate::support;
use support::{bin, fresh, with};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use alv_pitch::error::Error;
use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::{Autopilot, Scenario, Study};
use alv_pitch_cli::campaign::{self, Campaign, Shard};
use proptest::prelude::*;

mod bounds_and_paths;
mod directories;
mod messages;
mod shards;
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

/// The Slurm and Kubernetes files map their 0-based indices to shards
/// 1..N: each is run with a stand-in `alv-pitch` that prints its arguments,
/// and every printed shard is accepted by the real parser; both run the one
/// command line of `deploy/shard.sh`, so with the same environment they ask
/// for the same campaign. (The real Slurm run: `cargo xtask test --deploy`.)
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
    let deploy = repo.join("deploy");
    // Slurm: the array task's script itself, with its array index.
    let slurm = |id: &str, env: &[(String, String)]| -> String {
        let o = Command::new("bash")
            .arg(deploy.join("slurm-campaign.sh"))
            .current_dir(&root)
            .env("PATH", &path)
            .env("ALV_DEPLOY", &deploy)
            .env("SLURM_ARRAY_TASK_ID", id)
            .env("SLURM_ARRAY_TASK_COUNT", "16")
            .env("SLURM_CPUS_PER_TASK", "2")
            .envs(env.iter().map(|(k, v)| (k, v)))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    for (id, want) in [("0", "1/16"), ("15", "16/16")] {
        let out = slurm(id, &[]);
        assert_eq!(shard_of(&out), want, "{out}");
        assert!(
            out.contains(&format!("--out shards/{}", &want[..want.find('/').unwrap()])),
            "{out}"
        );
        assert!(out.contains("--threads 2"), "the task's cores: {out}");
        campaign::parse_shard(&shard_of(&out)).unwrap();
    }
    // Kubernetes: the container's shell command, with its completion index,
    // its environment from the manifest and the ConfigMap's shard.sh.
    let yaml = std::fs::read_to_string(deploy.join("k8s-campaign.yaml")).unwrap();
    let start = yaml.find("- >-").expect("a folded command") + 4;
    let block: Vec<&str> = yaml[start..]
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with("              "))
        .map(str::trim)
        .collect();
    let cmd = block
        .join(" ")
        .replace("/config/shard.sh", &deploy.join("shard.sh").display().to_string());
    let env: Vec<(String, String)> = yaml
        .lines()
        .filter_map(|l| {
            let (k, v) = l.trim().strip_prefix("- { name: ")?.split_once(", value: ")?;
            Some((
                k.to_string(),
                v.trim_end_matches(" }").trim_matches('"').to_string(),
            ))
        })
        .collect();
    assert!(env.iter().any(|(k, _)| k == "ALV_RUNS"), "{env:?}");
    for (id, want) in [("0", "1/16"), ("15", "16/16")] {
        let o = Command::new("sh")
            .args(["-c", &cmd])
            .current_dir(&root)
            .env("PATH", &path)
            .env("JOB_COMPLETION_INDEX", id)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(shard_of(&out), want, "{out}");
        assert!(out.contains("--scenario /config/scenario.toml"), "{out}");
        campaign::parse_shard(&shard_of(&out)).unwrap();
        // One definition: the pod runs the Slurm task's command line.
        assert_eq!(out, slurm(id, &env), "the two recipes differ");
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
