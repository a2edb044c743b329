//! Monte Carlo campaigns and sweeps: independence of the thread count and of sharding,
//! the declared dispersions, and an autopilot that designs from the nominal only.

use crate::support;
use support::fresh;

use std::path::{Path, PathBuf};
use std::process::Command;

use alv_pitch::{Autopilot, Scenario, Study};
use alv_pitch_cli::campaign::{self, Campaign, Shard};

fn short_study() -> Study {
    // A 40 s horizon keeps the test fast and still crosses the f11 and f12 steps.
    let mut s = Scenario::default();
    s.program.horizon = 40.0;
    Study::new(s).unwrap()
}

fn same(a: &Path, b: &Path) {
    for f in campaign::CAMPAIGN_FILES {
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
        laws: vec![Autopilot::Csm, Autopilot::Dsm],
        runs: 8,
        seed: 11,
        shard: Shard::WHOLE,
    };
    let (d1, d2) = (fresh("t1"), fresh("t2"));
    campaign::run(&st, &c, 1, &d1, false, &|| {}).unwrap();
    campaign::run(&st, &c, 2, &d2, false, &|| {}).unwrap();
    same(&d1, &d2);
    let shards: Vec<PathBuf> = (1..=4)
        .map(|k| {
            let d = fresh(&format!("s{k}"));
            campaign::run(
                &st,
                &Campaign {
                    shard: Shard::new(k, 4).unwrap(),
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
    let merged = fresh("merged");
    let refs: Vec<&Path> = shards.iter().rev().map(|p| p.as_path()).collect();
    campaign::merge(&refs, &merged, false).unwrap();
    same(&d1, &merged);
    // Incomplete or foreign shards are refused.
    assert!(campaign::merge(&refs[..3], &fresh("bad"), false).is_err());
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
    let d = st.scenario().dispersions.draw(1, 3);
    let truth_sc = d.apply(st.scenario());
    let truth = st.truth(&truth_sc).unwrap();
    // The truth is dispersed ...
    let (a, b) = (truth.flight.coefficients(30.0), st.nominal().coefficients(30.0));
    assert!(
        (a.mvz - b.mvz).abs() > 1e-3 * b.mvz.abs(),
        "truth not dispersed: {} vs {}",
        a.mvz,
        b.mvz
    );
    assert_ne!(truth.servo.tau, st.scenario().servo.tau);
    // ... while the DSM's on-line design is the nominal one at every instant.
    let every = 1000;
    let disp = st.simulate_against(Autopilot::Dsm, every, &truth).unwrap();
    let nom = st.simulate(Autopilot::Dsm, every).unwrap();
    use alv_pitch::trace::Channel;
    for c in [Channel::A1, Channel::A2, Channel::A3, Channel::B2, Channel::P] {
        assert!(disp.channel(c).is_some());
        assert_eq!(disp.channel(c), nom.channel(c), "{c:?} saw the dispersion");
    }
    assert_ne!(
        disp.channel(Channel::Theta),
        nom.channel(Channel::Theta),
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

mod selection {
    use alv_pitch_cli::campaign::summary::{from_key, order_key, Selection, COLLECT};
    use proptest::prelude::*;

    /// Nearest-rank percentiles by sorting, the definition.
    fn by_sorting(v: &[f64], qs: &[f64]) -> Vec<f64> {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        qs.iter()
            .map(|&q| {
                if s.is_empty() {
                    return 0.0;
                }
                let r = ((q / 100.0) * s.len() as f64).ceil() as usize;
                s[r.clamp(1, s.len()) - 1]
            })
            .collect()
    }

    /// The selection, fed every value in every pass until it is done.
    fn by_selection(v: &[f64], qs: &[f64]) -> (Vec<f64>, usize) {
        let mut sel = Selection::new(1, qs);
        let mut passes = 0;
        loop {
            for &x in v {
                sel.add(0, x);
            }
            sel.end_pass();
            passes += 1;
            if sel.done() {
                return (sel.results(0), passes);
            }
            assert!(passes <= 9, "no convergence");
        }
    }

    fn values() -> impl Strategy<Value = Vec<f64>> {
        prop_oneof![
            proptest::collection::vec(-1e3..1e3f64, 0..3000),
            // Many ties and a few distinct values.
            proptest::collection::vec(
                prop_oneof![Just(0.0), Just(-0.0), Just(1.5), Just(-2.25)],
                0..3000
            ),
            // Values clustered within a few ulps (the last bits decide).
            proptest::collection::vec(0..64u64, 0..3000).prop_map(|v| v
                .into_iter()
                .map(|k| f64::from_bits(1.0f64.to_bits() + k))
                .collect()),
            // Wide ranges of magnitude and sign.
            proptest::collection::vec(any::<f64>().prop_filter("finite", |x| x.is_finite()), 0..3000),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        #[test]
        fn radix_selection_is_the_sorted_nearest_rank(v in values(), q in 0.0..=100.0f64) {
            let qs = [q, 5.0, 50.0, 95.0, 99.0, 100.0];
            let (got, passes) = by_selection(&v, &qs);
            let want = by_sorting(&v, &qs);
            for (g, w) in got.iter().zip(&want) {
                prop_assert_eq!(g.to_bits(), w.to_bits(), "{:?} vs {:?}", got, want);
            }
            prop_assert!(passes <= 9);
        }

        #[test]
        fn the_order_key_orders_and_inverts(a in any::<f64>(), b in any::<f64>()) {
            prop_assume!(a.is_finite() && b.is_finite());
            prop_assert_eq!(from_key(order_key(a)).to_bits(), a.to_bits());
            prop_assert_eq!(order_key(a).cmp(&order_key(b)), a.total_cmp(&b));
        }
    }

    #[test]
    fn more_ties_than_can_be_collected_resolve_bit_by_bit() {
        let n = 10 * COLLECT as usize;
        let mut v = vec![0.125; n];
        v.extend([3.0, -7.0, 1e-300]);
        let qs = [1.0, 50.0, 99.99, 100.0];
        let (got, passes) = by_selection(&v, &qs);
        assert_eq!(got, by_sorting(&v, &qs));
        // The ties are found by all eight digits of their key.
        assert_eq!(passes, 8);
    }
}

#[test]
fn the_summary_is_the_sorted_percentiles_of_the_written_rows() {
    let st = short_study();
    let c = Campaign {
        laws: vec![Autopilot::Csm, Autopilot::Dsm],
        runs: 30,
        seed: 4,
        shard: Shard::WHOLE,
    };
    let d = fresh("summary");
    campaign::run(&st, &c, 2, &d, false, &|| {}).unwrap();
    let runs = std::fs::read_to_string(d.join("runs.csv")).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    for law in ["csm", "dsm"] {
        let rows: Vec<Vec<&str>> = runs
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|r| r[1] == law)
            .collect();
        assert_eq!(summary[law]["runs"], rows.len());
        for metric in ["max_abs_theta_e_deg", "max_abs_alpha_deg", "max_abs_delta_deg"] {
            let mut v: Vec<f64> = rows.iter().map(|r| r[col(metric)].parse().unwrap()).collect();
            v.sort_by(f64::total_cmp);
            let at = |q: f64| v[(((q / 100.0) * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
            for (key, q) in [("p50", 50.0), ("p95", 95.0), ("p99", 99.0), ("max", 100.0)] {
                assert_eq!(
                    summary[law][metric][key].as_f64().unwrap(),
                    at(q),
                    "{law} {metric} {key}"
                );
            }
        }
        let done = rows.iter().filter(|r| r[col("completed")] == "true").count();
        assert_eq!(
            summary[law]["completed_fraction"].as_f64().unwrap(),
            done as f64 / rows.len() as f64
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A short CSM campaign of `runs` runs flown by the CLI's engine with
/// `threads` and `lanes`; `row(i, n)` gets each row's run index `i` and the
/// runs flown so far `n`. Returns the engine's result and the runs flown.
fn fly_counting(
    runs: usize,
    threads: usize,
    lanes: usize,
    mut row: impl FnMut(usize, usize) -> Result<(), alv_pitch::error::Error>,
) -> (Result<campaign::Report, alv_pitch::error::Error>, usize) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut s = Scenario::default();
    s.program.horizon = 5.0;
    let st = Study::new(s).unwrap();
    let c = Campaign {
        laws: vec![Autopilot::Csm],
        runs,
        seed: 2,
        shard: Shard::WHOLE,
    };
    let flown = AtomicUsize::new(0);
    let r = campaign::fly_runs_in_lanes(
        &st,
        &c,
        threads,
        campaign::LaneCount::new(lanes).unwrap(),
        &|| {
            flown.fetch_add(1, Ordering::Relaxed);
        },
        |(runs, _)| {
            let i = runs.split(',').next().unwrap().parse::<usize>().unwrap();
            row(i, flown.load(Ordering::Relaxed))
        },
    );
    (r, flown.load(Ordering::Relaxed))
}

#[test]
fn rows_stream_out_in_index_order_while_the_campaign_flies() {
    for threads in [1, 2] {
        for lanes in [1, 4, 8] {
            let mut seen = Vec::new();
            let mut flown_at_first = None;
            let window = campaign::CHUNK_PER_THREAD * threads;
            let (report, _) = fly_counting(100, threads, lanes, |i, n| {
                if i == 0 {
                    // A slow disk: the workers would race ahead here.
                    std::thread::sleep(std::time::Duration::from_millis(300));
                }
                flown_at_first.get_or_insert(n);
                // No group starts a window or more past the rows written.
                assert!(
                    n <= i + window + lanes,
                    "row {i} written with {n} runs flown (threads {threads}, lanes {lanes})"
                );
                seen.push(i);
                Ok(())
            });
            let report = report.unwrap();
            // The first rows leave within a window, not after the campaign.
            let first = flown_at_first.unwrap();
            assert!(
                (1..=window + lanes).contains(&first),
                "first rows after {first} runs (threads {threads}, lanes {lanes})"
            );
            assert_eq!(seen, (0..100).collect::<Vec<_>>());
            assert_eq!(
                (report.runs, report.flights, report.threads, report.lanes),
                (100, 100, threads, lanes)
            );
        }
    }
}

#[test]
fn a_failing_write_stops_the_campaign_after_the_rows_before_it() {
    for threads in [1, 2] {
        for lanes in [1, 4, 8] {
            let mut seen = Vec::new();
            let (r, n) = fly_counting(150, threads, lanes, |i, _| {
                if i == 37 {
                    return Err(alv_pitch::error::Error::Io {
                        action: "write",
                        path: "full-disk".into(),
                        source: std::io::Error::other("no space left"),
                    });
                }
                seen.push(i);
                Ok(())
            });
            let e = r.expect_err("the sink's error comes back");
            assert!(e.to_string().contains("full-disk"), "{e}");
            // Every row before the failing one was written, in order, and none after.
            assert_eq!(
                seen,
                (0..37).collect::<Vec<_>>(),
                "threads {threads}, lanes {lanes}"
            );
            // No run was started a window or more past the failing one.
            let limit = 37 + campaign::CHUNK_PER_THREAD * threads + lanes;
            assert!(
                (38..=limit).contains(&n),
                "flown {n}, threads {threads}, lanes {lanes}"
            );
        }
    }
}

#[test]
fn the_truth_grid_has_a_default_and_a_domain() {
    // A scenario written before the field existed still reads, with the default.
    let old: String = alv_pitch::scenario::DEFAULT_TOML
        .lines()
        .filter(|l| !l.starts_with("truth_table_dt"))
        .collect::<Vec<_>>()
        .join("\n");
    let s = Scenario::from_toml(&old).unwrap();
    assert_eq!(s.dispersions.truth_table_dt, 0.1);
    // The truth of a draw is on that grid; the study keeps its own.
    let st = Study::new(s.clone()).unwrap();
    let truth = st
        .truth(&st.scenario().dispersions.draw(1, 0).apply(st.scenario()))
        .unwrap();
    assert!((truth.flight.dt() - 0.1).abs() < 1e-12 && (st.nominal().dt() - 0.01).abs() < 1e-12);
    for bad in ["0.0", "-0.1", "0.2", "nan"] {
        let text = alv_pitch::scenario::DEFAULT_TOML
            .replace("truth_table_dt = 0.1", &format!("truth_table_dt = {bad}"));
        let e = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("dispersions.truth_table_dt"), "{e}");
    }
}
