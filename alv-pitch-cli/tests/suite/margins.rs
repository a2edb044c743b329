//! `monte-carlo-margins`: the frozen-time margins of every dispersed run.
//! Checked against `analyze` (the nominal bit for bit when nothing is
//! dispersed; each run, the worst included, through `analyze --run`),
//! against the summary recomputed from `margins.csv`, and for the same bytes
//! across threads and shards.

use std::collections::BTreeMap;
use std::path::Path;

use crate::support;
use support::{bin, fresh};

/// Runs the tool in `dir` and asserts that it succeeds.
fn ok(dir: &Path, args: &[&str]) {
    let o = bin().current_dir(dir).args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The data rows of a CSV file (without the header).
fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A short flight (40 s) to keep the campaigns small.
const SHORT: [&str; 2] = ["--set", "program.horizon=40"];

#[test]
fn without_dispersions_every_run_is_the_nominal_analysis_bit_for_bit() {
    let root = fresh("margins-zero");
    // Nothing dispersed, and each truth on the nominal's own grid.
    let mut args: Vec<&str> = SHORT.to_vec();
    for s in [
        "dispersions.cn_alpha_rel=0",
        "dispersions.x_cp_m=0",
        "dispersions.thrust_rel=0",
        "dispersions.mass_rel=0",
        "dispersions.servo_tau_rel=0",
        "dispersions.disturbance_min=1",
        "dispersions.disturbance_max=1",
        "dispersions.gust_timing_s=0",
        "dispersions.truth_table_dt=0.01",
    ] {
        args.extend(["--set", s]);
    }
    for law in ["csm", "dsm"] {
        let mut a = args.clone();
        a.extend([
            "monte-carlo-margins",
            "--law",
            law,
            "--runs",
            "3",
            "--every",
            "5",
            "--out",
            law,
        ]);
        ok(&root, &a);
        let nominal = {
            let mut n: Vec<&str> = SHORT.to_vec();
            n.extend(["analyze", "--law", law, "--every", "5", "--out", "nominal.csv"]);
            ok(&root, &n);
            rows(&root.join("nominal.csv"))
        };
        let m = rows(&root.join(law).join("margins.csv"));
        assert_eq!(m.len(), 3 * nominal.len(), "{law}: every instant of every run");
        for (k, r) in m.iter().enumerate() {
            let (index, rest) = r.split_once(',').unwrap();
            assert_eq!(index, (k / nominal.len()).to_string());
            assert_eq!(rest, nominal[k % nominal.len()], "{law}: run {index}, row {k}");
        }
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn the_worst_run_and_every_run_are_reproduced_by_analyze_run() {
    let root = fresh("margins-worst");
    let mut a: Vec<&str> = SHORT.to_vec();
    a.extend([
        "monte-carlo-margins",
        "--law",
        "dsm",
        "--runs",
        "6",
        "--seed",
        "11",
        "--every",
        "4",
        "--out",
        "m",
    ]);
    ok(&root, &a);
    let m = rows(&root.join("m/margins.csv"));
    let s = json(&root.join("m/margins_summary.json"));
    let header: Vec<String> = std::fs::read_to_string(root.join("m/margins.csv"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // The worst phase margin, found in the table independently.
    let (pm, t) = (col("pm_deg"), col("t_s"));
    let (mut best, mut at) = (f64::INFINITY, (0usize, 0.0));
    for r in &m {
        let f: Vec<&str> = r.split(',').collect();
        let v: f64 = f[pm].parse().unwrap();
        if v < best {
            best = v;
            at = (f[0].parse().unwrap(), f[t].parse().unwrap());
        }
    }
    let w = &s["worst"]["pm_deg"];
    assert_eq!(w["run"].as_u64().unwrap() as usize, at.0);
    assert_eq!(w["t_s"].as_f64().unwrap(), at.1);
    assert_eq!(w["value"].as_f64().unwrap(), best);
    // The summary's draw of that run is monte-carlo's draw of it.
    let mut mc: Vec<&str> = SHORT.to_vec();
    mc.extend([
        "monte-carlo",
        "--law",
        "dsm",
        "--runs",
        "6",
        "--seed",
        "11",
        "--out",
        "mc",
    ]);
    ok(&root, &mc);
    let runs = std::fs::read_to_string(root.join("mc/runs.csv")).unwrap();
    let mut lines = runs.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.nth(at.0).unwrap().split(',').collect();
    for (k, v) in w["draw"].as_object().unwrap() {
        let j = head.iter().position(|h| h == k).unwrap();
        assert_eq!(row[j].parse::<f64>().unwrap(), v.as_f64().unwrap(), "{k}");
    }
    // analyze --run reproduces each run's rows, the worst's included.
    for i in 0..6 {
        let out = format!("run{i}.csv");
        let mut b: Vec<&str> = SHORT.to_vec();
        let (index, seed) = (i.to_string(), "11".to_string());
        b.extend([
            "analyze", "--law", "dsm", "--every", "4", "--run", &index, "--seed", &seed, "--out", &out,
        ]);
        ok(&root, &b);
        let want: Vec<String> = m
            .iter()
            .filter(|r| r.split(',').next() == Some(index.as_str()))
            .map(|r| r.split_once(',').unwrap().1.to_string())
            .collect();
        let got = rows(&root.join(&out));
        // A lost run's rows stop at its loss; analyze analyses every instant.
        assert!(!want.is_empty() && got.len() >= want.len(), "run {i}");
        assert_eq!(got[..want.len()], want[..], "run {i}");
    }
    std::fs::remove_dir_all(&root).ok();
}

/// The numpy `linear` percentile of `v` (sorted here).
fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let r = p / 100.0 * (v.len() - 1) as f64;
    let (lo, hi) = (r.floor() as usize, r.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (r - lo as f64)
}

#[test]
fn the_summary_is_the_tables_percentiles_and_the_bytes_do_not_depend_on_threads_or_shards() {
    let root = fresh("margins-summary");
    let mut base: Vec<&str> = SHORT.to_vec();
    base.extend([
        "monte-carlo-margins",
        "--law",
        "csm",
        "--runs",
        "9",
        "--seed",
        "5",
        "--every",
        "8",
    ]);
    let run = |extra: &[&str]| {
        let mut a = base.clone();
        a.extend_from_slice(extra);
        ok(&root, &a);
    };
    run(&["--threads", "1", "--out", "one"]);
    run(&["--threads", "2", "--out", "two"]);
    for f in [
        "margins.csv",
        "margins_summary.json",
        "margins.json",
        "margins_envelope.png",
    ] {
        assert_eq!(
            std::fs::read(root.join("one").join(f)).unwrap(),
            std::fs::read(root.join("two").join(f)).unwrap(),
            "{f}"
        );
    }
    // Three shards, stacked, are the whole table.
    let mut stacked = Vec::new();
    for k in 1..=3 {
        let (shard, out) = (format!("{k}/3"), format!("s{k}"));
        run(&["--shard", &shard, "--out", &out]);
        stacked.extend(rows(&root.join(&out).join("margins.csv")));
        assert!(
            !root.join(&out).join("margins_envelope.png").exists(),
            "a shard has no figure"
        );
    }
    assert_eq!(stacked, rows(&root.join("one/margins.csv")));
    // merge joins them into the whole campaign's directory, byte for byte.
    ok(&root, &["merge", "s3", "s1", "s2", "--out", "merged"]);
    for f in alv_pitch_cli::campaign::margins::MARGINS_FILES {
        assert_eq!(
            std::fs::read(root.join("one").join(f)).unwrap(),
            std::fs::read(root.join("merged").join(f)).unwrap(),
            "{f}"
        );
    }
    // What merge refuses: a changed row, another scenario file, a missing
    // shard, another spacing; each naming the shard and the file.
    let refused = |dirs: &[&str], want: &str| {
        let mut a = vec!["merge"];
        a.extend_from_slice(dirs);
        a.extend(["--out", "refused"]);
        let o = bin().current_dir(&root).args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{dirs:?}: {err}");
        assert!(err.contains(want), "{dirs:?}: {err}");
        assert!(!root.join("refused").exists());
    };
    refused(&["s1", "s3"], "shard(s) 2/3 missing");
    let copy = |from: &str, to: &str| {
        std::fs::create_dir_all(root.join(to)).unwrap();
        for f in std::fs::read_dir(root.join(from)).unwrap() {
            let f = f.unwrap();
            std::fs::copy(f.path(), root.join(to).join(f.file_name())).unwrap();
        }
    };
    copy("s2", "s2-row");
    let csv = std::fs::read_to_string(root.join("s2-row/margins.csv")).unwrap();
    std::fs::write(
        root.join("s2-row/margins.csv"),
        csv.replacen(",csm,", ",csm,1", 1),
    )
    .unwrap();
    refused(
        &["s1", "s2-row", "s3"],
        "s2-row/margins.csv: does not match its checksum",
    );
    copy("s2", "s2-scenario");
    let toml = std::fs::read_to_string(root.join("s2-scenario/margins_scenario.toml")).unwrap();
    std::fs::write(
        root.join("s2-scenario/margins_scenario.toml"),
        toml.replacen("wn = ", "wn = 1", 1),
    )
    .unwrap();
    refused(
        &["s1", "s2-scenario", "s3"],
        "s2-scenario/margins_scenario.toml: is not the scenario",
    );
    let mut other = base.clone();
    other.truncate(other.len() - 1);
    other.extend(["7", "--shard", "2/3", "--out", "s2-every"]);
    ok(&root, &other);
    refused(
        &["s1", "s2-every", "s3"],
        "s2-every/margins.json: was analysed every 7 s",
    );
    // The summary against the table, measure by measure and instant by instant.
    let text = std::fs::read_to_string(root.join("one/margins.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut by: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        for name in ["pm_deg", "delay_margin_ms", "gm_low_db", "w_pm_rad_s"] {
            let v: f64 = f[header.iter().position(|h| *h == name).unwrap()]
                .parse()
                .unwrap();
            if v.is_finite() {
                by.entry((f[1].to_string(), name.to_string()))
                    .or_default()
                    .push(v);
            }
        }
    }
    let s = json(&root.join("one/margins_summary.json"));
    let levels: Vec<f64> = s["levels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(levels, [0.0, 1.0, 5.0, 50.0, 95.0, 99.0, 100.0]);
    let mut checked = 0;
    for i in s["instants"].as_array().unwrap() {
        let t = alv_pitch::output::number(i["t_s"].as_f64().unwrap());
        for name in ["pm_deg", "delay_margin_ms", "gm_low_db", "w_pm_rad_s"] {
            let Some(v) = by.get_mut(&(t.clone(), name.to_string())) else {
                continue;
            };
            assert_eq!(i[name]["count"].as_u64().unwrap() as usize, v.len());
            for (p, got) in levels.iter().zip(i[name]["percentiles"].as_array().unwrap()) {
                let want = percentile(v, *p);
                let got = got.as_f64().unwrap();
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{name} at {t} s, p{p}: {got} vs {want}"
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "{checked}");
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn bad_arguments_are_refused_naming_the_option() {
    let root = fresh("margins-bad");
    for (args, names) in [
        (vec!["--every", "0"], "--every"),
        (vec!["--every", "-1"], "--every"),
        (vec!["--every", "1e-4"], "--every"),
        (vec!["--shard", "3/2"], "--shard"),
        (vec!["--runs", "0"], "--runs"),
    ] {
        let mut a = vec!["monte-carlo-margins", "--law", "dsm", "--out", "x"];
        if !args.contains(&"--runs") {
            a.extend(["--runs", "2"]);
        }
        a.extend(args.iter().copied());
        let o = bin().current_dir(&root).args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(names), "{a:?}: {err}");
        assert!(!root.join("x").exists(), "{a:?} wrote its output");
    }
    // The other law's settings do not apply.
    let o = bin()
        .current_dir(&root)
        .args([
            "--set",
            "csm.rho=2",
            "monte-carlo-margins",
            "--law",
            "dsm",
            "--runs",
            "2",
            "--out",
            "x",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn the_passes_select_numpys_linear_percentiles_exactly_past_what_they_collect() {
    use alv_pitch_cli::campaign::summary::Selection;
    // Three columns: 5000 spread values with repeats and signs, 3000 values
    // in one narrow band (deep radix passes), and 1 value.
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let cols: Vec<Vec<f64>> = vec![
        (0..5000)
            .map(|k| if k % 7 == 0 { 1.5 } else { (next() - 0.5) * 1e3 })
            .collect(),
        (0..3000).map(|_| 1.0 + next() * 1e-12).collect(),
        vec![42.0],
    ];
    let levels = [0.0, 1.0, 5.0, 50.0, 95.0, 99.0, 100.0];
    let mut sel = Selection::linear(cols.len(), &levels);
    let mut passes = 0;
    loop {
        for (c, v) in cols.iter().enumerate() {
            for &x in v {
                if passes == 0 || sel.wants(c) {
                    sel.add(c, x);
                }
            }
        }
        sel.end_pass();
        passes += 1;
        if sel.done() {
            break;
        }
    }
    assert!(passes >= 3, "deep passes taken: {passes}");
    for (c, v) in cols.iter().enumerate() {
        let mut sorted = v.clone();
        sorted.sort_by(f64::total_cmp);
        let want: Vec<f64> = levels
            .iter()
            .map(|&p| vsc_core::campaign::percentile(&sorted, p))
            .collect();
        assert_eq!(sel.linear_results(c), want, "column {c}");
    }
}
