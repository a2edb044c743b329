//! Bounds and paths: bounded analysis,
//! absurd values, outputs that never replace a stranger's file, one rule for
//! every output path, environment variables and messages. Each test is a
//! class, tried with several cases.

use alv_pitch::scenario::DEFAULT_TOML;
use alv_pitch::Scenario;

mod outputs;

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
