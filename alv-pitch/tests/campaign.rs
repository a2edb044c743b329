//! Monte Carlo campaigns and sweeps: independence of the thread count and of sharding,
//! the declared dispersions, and an autopilot that designs from the nominal only.

use std::path::{Path, PathBuf};
use std::process::Command;

use alv_pitch::campaign::{self, Campaign};
use alv_pitch::{Law, Scenario, Study};

const FILES: [&str; 8] = [
    "campaign.json",
    "runs.csv",
    "traces.csv",
    "summary.json",
    "envelope.svg",
    "envelope.png",
    "histogram.svg",
    "histogram.png",
];

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("alv-mc-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn short_study() -> Study {
    // A 40 s horizon keeps the test fast and still crosses the f11 and f12 steps.
    let mut s = Scenario::default();
    s.program.horizon = 40.0;
    Study::new(s).unwrap()
}

fn same(a: &Path, b: &Path) {
    for f in FILES {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
    }
}

#[test]
fn thread_count_and_sharding_do_not_change_a_byte() {
    let st = short_study();
    let c = Campaign {
        laws: vec!["csm".into(), "dsm".into()],
        runs: 8,
        seed: 11,
        shard: [1, 1],
    };
    let (d1, d2) = (tmp("t1"), tmp("t2"));
    campaign::run(&st, &c, 1, &d1, false, &|| {}).unwrap();
    campaign::run(&st, &c, 2, &d2, false, &|| {}).unwrap();
    same(&d1, &d2);
    let shards: Vec<PathBuf> = (1..=4)
        .map(|k| {
            let d = tmp(&format!("s{k}"));
            campaign::run(
                &st,
                &Campaign {
                    shard: [k, 4],
                    ..c.clone()
                },
                2,
                &d,
                false,
                &|| {},
            )
            .unwrap();
            d
        })
        .collect();
    let merged = tmp("merged");
    let refs: Vec<&Path> = shards.iter().rev().map(|p| p.as_path()).collect();
    campaign::merge(&refs, &merged, false).unwrap();
    same(&d1, &merged);
    // Incomplete or foreign shards are refused.
    assert!(campaign::merge(&refs[..3], &tmp("bad"), false).is_err());
    let runs = std::fs::read_to_string(d1.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 8 * 2);
    for d in shards.iter().chain([&d1, &d2, &merged]) {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn draws_follow_the_declared_distributions() {
    let d = Scenario::default().dispersions;
    let n = 4000;
    let draws: Vec<_> = (0..n).map(|i| d.draw(5, i)).collect();
    // Uniform on [c - h, c + h]: mean c, variance h^2/3; the sample mean has standard
    // error h / sqrt(3 n), the sample variance about 0.9 h^2 / (3 sqrt(n)) (kurtosis 1.8).
    // Columns as in DRAW_COLUMNS.
    for (name, c, h, k) in [
        ("cn_alpha", 1.0, d.cn_alpha_rel, 0),
        ("x_cp", 0.0, d.x_cp_m, 1),
        ("thrust", 1.0, d.thrust_rel, 2),
        ("servo_tau", 1.0, d.servo_tau_rel, 4),
        ("f12_step", 1.0, 0.5, 7),
        ("gust_shift", 0.0, d.gust_timing_s, 9),
    ] {
        let v: Vec<f64> = draws.iter().map(|x| x.values()[k]).collect();
        let m = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        let se_m = h / (3.0 * n as f64).sqrt();
        assert!((m - c).abs() < 4.0 * se_m, "{name}: mean {m}");
        let v0 = h * h / 3.0;
        assert!(
            (var - v0).abs() < 4.0 * 0.9 * v0 / (n as f64).sqrt(),
            "{name}: variance {var} vs {v0}"
        );
        assert!(
            v.iter().all(|x| (c - h..=c + h).contains(x)),
            "{name}: outside [{}, {}]",
            c - h,
            c + h
        );
    }
    // A draw depends only on (seed, index).
    assert_eq!(d.draw(5, 17), draws[17]);
    assert_ne!(d.draw(6, 17), draws[17]);
}

#[test]
fn the_autopilot_designs_from_the_nominal_only() {
    let st = short_study();
    let d = st.scenario.dispersions.draw(1, 3);
    let truth_sc = d.apply(&st.scenario);
    let truth = st.truth(&truth_sc).unwrap();
    // The truth is dispersed ...
    let (a, b) = (truth.nominal.coefficients(30.0), st.nominal.coefficients(30.0));
    assert!(
        (a.mvz - b.mvz).abs() > 1e-3 * b.mvz.abs(),
        "truth not dispersed: {} vs {}",
        a.mvz,
        b.mvz
    );
    assert_ne!(truth.servo.tau, st.scenario.servo.tau);
    // ... while the DSM's on-line design is the nominal one at every instant.
    let every = 1000;
    let disp = st.simulate_against(Law::Dsm, every, &truth).unwrap();
    let nom = st.simulate(Law::Dsm, every).unwrap();
    let (td, tn) = (disp.trace.unwrap(), nom.trace.unwrap());
    for name in ["a1", "a2", "a3", "b2", "p"] {
        assert_eq!(td.channel(name), tn.channel(name), "{name} saw the dispersion");
    }
    assert_ne!(
        td.channel("theta"),
        tn.channel("theta"),
        "the flight itself must differ"
    );
}

#[test]
fn sweep_reports_one_row_per_value_and_names_a_bad_parameter() {
    let bin = env!("CARGO_BIN_EXE_alv-pitch");
    let out = Command::new(bin)
        .args(["sweep", "--param", "dsm.wn", "--values", "2,5", "--law", "dsm"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[1].starts_with("2.0,true,") && rows[2].starts_with("5.0,true,"));
    // wn = 2 tracks worse than wn = 5 (the documented trade).
    let peak = |r: &str| r.split(',').nth(3).unwrap().parse::<f64>().unwrap();
    assert!(peak(rows[1]) > peak(rows[2]));
    for (param, values) in [("dsm.nothing", "1"), ("dsm.variant", "1"), ("dsm.wn", "-3")] {
        let out = Command::new(bin)
            .args(["sweep", "--param", param, "--values", values, "--law", "dsm"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{param}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--param") || err.contains("dsm.wn"),
            "{param}: {err}"
        );
    }
}
