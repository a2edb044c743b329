//! Campaigns flown in the vector lanes: the same bytes for every lane count,
//! thread count and sharding, short groups, and lanes lost while the others
//! fly on.

use crate::support;
use support::fresh;

use std::path::{Path, PathBuf};
use std::process::Command;

use alv_pitch::{Autopilot, Scenario, Study};
use alv_pitch_cli::campaign::{self, Campaign, LaneCount, Rows, Shard};

fn study(horizon: f64) -> Study {
    let mut s = Scenario::default();
    s.program.horizon = horizon;
    Study::new(s).unwrap()
}

/// The rows of a campaign flown with `lanes` lanes on `threads` threads.
fn rows(st: &Study, c: &Campaign, threads: usize, lanes: usize) -> Vec<Rows> {
    let mut out = Vec::new();
    let report = campaign::fly_runs_in_lanes(st, c, threads, LaneCount::new(lanes).unwrap(), &|| {}, |r| {
        out.push(r.clone());
        Ok(())
    })
    .unwrap();
    assert_eq!(
        report.lanes,
        if lanes == 0 { campaign::best_lanes() } else { lanes }
    );
    out
}

fn campaign(laws: &[&str], runs: usize, seed: u64) -> Campaign {
    Campaign {
        laws: laws
            .iter()
            .map(|l| match *l {
                "csm" => Autopilot::Csm,
                _ => Autopilot::Dsm,
            })
            .collect(),
        runs,
        seed,
        shard: Shard::WHOLE,
    }
}

#[test]
fn every_lane_count_thread_count_and_sharding_gives_the_same_bytes() {
    let st = study(20.0);
    // 13 runs: groups of 4 and 8 end short, and the chunks do not divide
    // into groups.
    let c = campaign(&["csm", "dsm"], 13, 5);
    let scalar = rows(&st, &c, 1, 1);
    assert_eq!(scalar.len(), 13);
    for (threads, lanes) in [(1, 4), (2, 4), (1, 8), (2, 8), (2, 0)] {
        let r = rows(&st, &c, threads, lanes);
        assert!(
            r == scalar,
            "{lanes} lanes on {threads} thread(s) differ from the scalar flight"
        );
    }
    // Shards flown in lanes, merged: the directory of the scalar campaign.
    let whole = fresh("whole");
    campaign::run_in_lanes(&st, &c, 1, LaneCount::One, &whole, false, &|| {}).unwrap();
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = fresh(&format!("shard{k}"));
            let s = Campaign {
                shard: Shard::new(k, 3).unwrap(),
                ..c.clone()
            };
            campaign::run_in_lanes(
                &st,
                &s,
                2,
                [LaneCount::Four, LaneCount::Eight, LaneCount::Four][k - 1],
                &d,
                false,
                &|| {},
            )
            .unwrap();
            d
        })
        .collect();
    let merged = fresh("merged");
    let refs: Vec<&Path> = shards.iter().map(|p| p.as_path()).collect();
    campaign::merge(&refs, &merged, false).unwrap();
    for f in ["runs.csv", "traces.csv", "summary.json", "campaign.json"] {
        let (a, b) = (
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "{f} of the merged lane shards differs from the scalar campaign"
        );
    }
    for d in shards.iter().chain([&whole, &merged]) {
        std::fs::remove_dir_all(d).ok();
    }
}

/// The `lost_at_s` field of each row of `runs.csv` text (empty: completed).
fn lost_at(rows: &[Rows]) -> Vec<Option<f64>> {
    rows.iter()
        .flat_map(|(r, _)| r.lines())
        .map(|l| l.split(',').nth(3).unwrap().parse().ok())
        .collect()
}

#[test]
fn lanes_lost_early_keep_their_metrics_while_the_others_fly_on() {
    // The largest |theta_e| of the first 8 CSM runs, scalar, on a short
    // flight; a loss threshold at their median loses about half of them,
    // each at its own time.
    let st = study(30.0);
    let c = campaign(&["csm"], 8, 21);
    let free = rows(&st, &c, 1, 1);
    let max_te: Vec<f64> = free
        .iter()
        .map(|(r, _)| r.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    assert!(
        lost_at(&free).iter().all(Option::is_none),
        "the free flights complete"
    );
    let mut sorted = max_te.clone();
    sorted.sort_by(f64::total_cmp);
    let threshold = 0.5 * (sorted[3] + sorted[4]);
    assert!(sorted[3] < sorted[4], "the draws give distinct errors");
    let mut s = st.scenario().clone();
    s.loss.theta_e_max_deg = threshold;
    let tight = Study::new(s).unwrap();
    let scalar = rows(&tight, &c, 1, 1);
    let lost = lost_at(&scalar);
    let n_lost = lost.iter().filter(|l| l.is_some()).count();
    assert_eq!(n_lost, 4, "half the runs are lost: {lost:?}");
    for (l, m) in lost.iter().zip(&max_te) {
        assert_eq!(l.is_some(), *m > threshold);
        if let Some(t) = l {
            assert!(*t < 30.0, "lost before the end");
        }
    }
    // Lost and live lanes side by side in one register: the same bytes,
    // the lost lanes' traces ending where they were lost.
    for lanes in [4, 8] {
        let r = rows(&tight, &c, 1, lanes);
        assert!(
            r == scalar,
            "{lanes} lanes with lost runs differ from the scalar flights"
        );
    }
    for ((_, trace), l) in scalar.iter().zip(&lost) {
        let empty = trace
            .trim_end()
            .split(',')
            .skip(2)
            .filter(|f| f.is_empty())
            .count();
        assert_eq!(empty > 0, l.is_some(), "a lost run's later samples are empty");
    }
}

#[test]
fn the_lane_count_is_checked_by_name() {
    for bad in ["0", "3", "16", "-4", "x"] {
        let out = Command::new(env!("CARGO_BIN_EXE_alv-pitch"))
            .args([
                "monte-carlo",
                "--law",
                "csm",
                "--runs",
                "2",
                "--lanes",
                bad,
                "--out",
            ])
            .arg(std::env::temp_dir().join(format!("alv-lanes-never-{}", std::process::id())))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "--lanes {bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--lanes"), "--lanes {bad}: {err}");
        assert!(!err.contains("panicked"), "--lanes {bad}: {err}");
        // Every count out of range gets one sentence, which does not offer
        // the 0 it refuses.
        if bad.parse::<usize>().is_ok() {
            assert!(
                err.contains(&format!(
                    "--lanes = {bad}: must be 1, 4 or 8 (absent: the best for this CPU)"
                )),
                "--lanes {bad}: {err}"
            );
        }
    }
    for (n, count) in [
        (0, LaneCount::Best),
        (1, LaneCount::One),
        (4, LaneCount::Four),
        (8, LaneCount::Eight),
    ] {
        assert_eq!(LaneCount::new(n).ok(), Some(count));
    }
    assert_eq!(LaneCount::Best.get(), campaign::best_lanes());
    // The documented counts are the enum's, each flown as itself.
    for n in campaign::LANE_COUNTS {
        assert_eq!(LaneCount::new(n).map(LaneCount::get).ok(), Some(n));
    }
    assert_eq!(LaneCount::Four.get(), 4);
    for n in [2, 3, 5, 7, 9, 16] {
        assert!(LaneCount::new(n).is_err(), "{n}");
    }
}

#[test]
fn truths_on_different_grids_fly_in_lanes_each_on_its_own_table() {
    // Two truths whose coefficient tables have different grids cannot be
    // packed into one table: each lane looks its own up, and still flies
    // its scalar flight bit for bit.
    let st = study(10.0);
    let mut fine = st.scenario().clone();
    fine.program.table_dt = 0.005;
    let truths = [st.truth(st.scenario()).unwrap(), st.truth(&fine).unwrap()];
    let l = st.lanes_loop(st.csm(), [&truths[0], &truths[1]]).unwrap();
    assert!(!l.plant.is_packed(), "different grids are not packed");
    let same = st.lanes_loop(st.csm(), [&truths[0], &truths[0]]).unwrap();
    assert!(same.plant.is_packed(), "one grid is packed");
    let ap = st
        .autopilots(&[alv_pitch::Autopilot::Csm, alv_pitch::Autopilot::Dsm])
        .unwrap();
    for law in [alv_pitch::Autopilot::Csm, alv_pitch::Autopilot::Dsm] {
        let mut traces = [Vec::new(), Vec::new()];
        let lanes = ap
            .fly_group(&st, law, &[&truths[0], &truths[1]], 0, &mut traces)
            .unwrap();
        for (k, t) in truths.iter().enumerate() {
            let scalar = st.simulate_against(law, 0, t).unwrap().metrics;
            assert_eq!(lanes[k], scalar, "{law:?} lane {k}");
        }
    }
}

#[test]
fn a_group_holds_one_to_eight_truths_and_each_flies_its_own_flight() {
    // The one call site of the flight in lanes: fewer truths than lanes
    // fill the spare lanes with copies, whose results are dropped; none,
    // or more than the lanes, is an error naming the lanes.
    let st = study(5.0);
    let ap = st.autopilots(&[alv_pitch::Autopilot::Dsm]).unwrap();
    let truth = st.truth(st.scenario()).unwrap();
    let scalar = st
        .simulate_against(alv_pitch::Autopilot::Dsm, 0, &truth)
        .unwrap()
        .metrics;
    for n in [1, 3, 8] {
        let refs = vec![&truth; n];
        let mut traces = vec![Vec::new(); n];
        let m = ap
            .fly_group(&st, alv_pitch::Autopilot::Dsm, &refs, 100, &mut traces)
            .unwrap();
        assert_eq!(m.len(), n);
        assert!(m.iter().all(|x| *x == scalar), "{n} truths");
        assert!(
            traces.iter().all(|t| t.len() == traces[0].len() && t.len() > 40),
            "{n}"
        );
    }
    for n in [0, 9] {
        let refs = vec![&truth; n];
        let e = ap
            .fly_group(&st, alv_pitch::Autopilot::Dsm, &refs, 0, &mut [])
            .unwrap_err();
        assert!(e.to_string().contains("lanes"), "{n}: {e}");
    }
}

#[test]
fn the_rate_reading_flies_its_group_one_by_one_with_the_bytes_of_its_scalar_flights() {
    // The DSM of the rejected rate reading has no copy in lanes: its group
    // flies one truth after the other in the scalar flight, and gives each
    // truth's metrics and theta_e trace as its own flight does; it is lost
    // within seconds, so the traces also cover a flight that stops.
    let mut s = Scenario::default();
    s.program.horizon = 20.0;
    s.dsm.reading = alv_pitch::scenario::DsmReading::RateAllPoles;
    let st = Study::new(s).unwrap();
    assert!(!st.flies_in_lanes(Autopilot::Dsm) && st.flies_in_lanes(Autopilot::Csm));
    assert!(
        study(1.0).flies_in_lanes(Autopilot::Dsm),
        "the attitude DSM has its lanes"
    );
    let other = st.scenario().dispersions.draw(7, 3).apply(st.scenario());
    let truths = [st.truth(st.scenario()).unwrap(), st.truth(&other).unwrap()];
    let ap = st.autopilots(&[Autopilot::Dsm]).unwrap();
    let refs = [&truths[0], &truths[1], &truths[0]];
    let mut traces = vec![Vec::new(); 2];
    let m = ap.fly_group(&st, Autopilot::Dsm, &refs, 50, &mut traces).unwrap();
    assert_eq!(m.len(), 3);
    for (k, t) in refs.iter().enumerate() {
        let r = st.simulate_against(Autopilot::Dsm, 50, t).unwrap();
        assert_eq!(m[k], r.metrics, "truth {k}");
        if let Some(tr) = traces.get(k) {
            let te = r.channel(alv_pitch::trace::Channel::ThetaE).unwrap();
            assert!(te.len() > 10, "{}", te.len());
            assert_eq!(tr, &te, "trace {k}");
        }
    }
    assert_ne!(m[0], m[1], "two truths, two flights");
    assert!(m.iter().all(|x| !x.completed), "lost within seconds: {m:?}");
}

mod sweeps {
    use alv_pitch::{Autopilot, Scenario};
    use alv_pitch_cli::campaign::LaneCount;
    use alv_pitch_cli::sweep;

    /// The sweep of `param` over `values` flown with `lanes` lanes: its CSV
    /// and the lanes it flew in.
    fn flown(param: &str, values: &[f64], law: Autopilot, lanes: usize) -> (String, usize) {
        let mut base = Scenario::default();
        base.program.horizon = 40.0;
        let scenarios = sweep::scenarios(&base, param, values, law).unwrap();
        let m = sweep::manifest(&base, param, values, law);
        let mut seen = Vec::new();
        let (s, used) =
            sweep::fly_values_in_lanes(m, scenarios, LaneCount::new(lanes).unwrap(), |i, _| seen.push(i))
                .unwrap();
        assert_eq!(
            seen,
            (0..values.len()).collect::<Vec<_>>(),
            "progress once per value, in order"
        );
        assert_eq!(s.metrics.len(), values.len());
        (s.csv(), used)
    }

    #[test]
    fn a_sweep_of_a_disturbance_flies_in_lanes_with_the_bytes_of_one_by_one() {
        // Seven values: a group of 4 and a short one of 3, or one short
        // group of 8; the strongest f12 steps lose the CSM at their own
        // times while the weaker values of the same register fly on.
        let values = [0.0, 0.02, 0.05, 0.1, 0.4, 1.0, 3.0];
        for law in [Autopilot::Csm, Autopilot::Dsm] {
            let (one, used1) = flown("disturbances.f12_step", &values, law, 1);
            assert_eq!(used1, 1);
            for lanes in [4, 8] {
                let (csv, used) = flown("disturbances.f12_step", &values, law, lanes);
                assert_eq!(used, lanes);
                assert_eq!(csv, one, "{law:?} in {lanes} lanes");
            }
            if law == Autopilot::Csm {
                let kept: Vec<&str> = one
                    .lines()
                    .skip(1)
                    .map(|r| r.split(',').nth(1).unwrap())
                    .collect();
                assert!(kept.contains(&"true") && kept.contains(&"false"), "{one}");
            }
        }
        // The default (0) is the best lane count.
        assert_eq!(
            flown("disturbances.f11_gust", &[0.0, 1.0], Autopilot::Dsm, 0).1,
            alv_pitch_cli::campaign::best_lanes()
        );
    }

    #[test]
    fn a_sweep_of_the_autopilot_flies_one_by_one() {
        assert_eq!(flown("dsm.wn", &[2.0, 5.0], Autopilot::Dsm, 4).1, 1);
        assert_eq!(
            flown("disturbances.f12_sine", &[0.01, 0.03], Autopilot::Dsm, 4).1,
            4
        );
        let (csv, used) = flown("csm.rho", &[0.05, 0.1], Autopilot::Csm, 4);
        assert_eq!(used, 1);
        assert_eq!(csv, flown("csm.rho", &[0.05, 0.1], Autopilot::Csm, 1).0);
    }
}
