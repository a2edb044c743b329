//! The framework's campaign engine (`vsc_core::campaign`): a plant with a
//! closed-form answer for every draw, the same bytes for any threads and
//! shards, losses, bad plans, interruption, and the scheduler's window.

use std::sync::Mutex;

use vsc_core::campaign::rand::Rng;
use vsc_core::campaign::{
    fly, fly_dispersed, fly_groups, fly_loops, in_order, merge, run_rng, Autonomous, CampaignError, Channels,
    CsvSink, Dispersed, Fold, Manifest, Measures, MergeError, Plan, RunRecord, Shard,
};
use vsc_core::nalgebra::SVector;
use vsc_core::scalar::Real;
use vsc_core::sim::cancel::Cancel;
use vsc_core::sim::{Dynamics, Rk4, Span};

/// `x' = -k x + 1` from rest: `x(t) = (1 - e^{-k t}) / k`.
struct Lag {
    k: f64,
}

impl Dynamics for Lag {
    type State = SVector<f64, 1>;
    type Sample = ();
    fn sample(&self, _t: f64) {}
    fn derivative(&self, _: &(), x: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(-self.k * x[0] + 1.0)
    }
}

type Sys = Autonomous<Lag>;

const T: f64 = 10.0;

fn span() -> Span {
    Span {
        t0: 0.0,
        h: 0.01,
        steps: 1000,
    }
}

/// The gain of run `i`: uniform on [1, 2) from the run's stream.
fn gain(rng: &mut vsc_core::campaign::ChaCha8Rng) -> f64 {
    rng.random_range(1.0..2.0)
}

fn measures() -> Measures<Sys> {
    Measures::<Sys>::new()
        .final_value("k", |s| s.system.0.k)
        .final_value("x_end", |s| s.x[0])
        .peak("x_peak", |s| s.x[0])
        .integral("x_int", |s| s.x[0])
        .rms("x_rms", |s| s.x[0])
        .at("x_at_1", 1.0, |s| s.x[0])
        .at("x_at_20", 20.0, |s| s.x[0])
}

/// The CSV of `plan`'s shard and the records, in the order the sink got them.
fn flown(plan: &Plan, m: &Measures<Sys>) -> (String, Vec<RunRecord>) {
    let mut csv = CsvSink::new(Vec::new(), m);
    let mut records = Vec::new();
    fly_loops(
        plan,
        &span(),
        &Rk4,
        m,
        |_, rng| Ok::<_, std::io::Error>((Autonomous(Lag { k: gain(rng) }), SVector::<f64, 1>::zeros())),
        |r| {
            records.push(r.clone());
            csv.write(r)
        },
    )
    .unwrap();
    (String::from_utf8(csv.finish().unwrap()).unwrap(), records)
}

#[test]
fn each_run_meets_its_closed_form_and_the_percentiles_their_distribution() {
    let n = 4000;
    let plan = Plan {
        runs: n,
        seed: 11,
        threads: 2,
        ..Plan::default()
    };
    let (_, r) = flown(&plan, &measures());
    assert_eq!(r.len(), n);
    let mut finals = Vec::with_capacity(n);
    for (i, rec) in r.iter().enumerate() {
        assert_eq!(rec.run, i, "run order");
        assert_eq!(rec.lost_at, None);
        let v: Vec<f64> = rec.values[..6].iter().map(|v| v.unwrap()).collect();
        let k = v[0];
        assert!((1.0..2.0).contains(&k));
        // The draw is the run's own stream's, whoever flew it.
        assert_eq!(k, gain(&mut run_rng(11, i as u64)));
        let x = |t: f64| (1.0 - (-k * t).exp()) / k;
        // RK4 at h = 0.01 on a pole at most 2: 1e-9.
        assert!((v[1] - x(T)).abs() < 1e-9, "x_end {} vs {}", v[1], x(T));
        assert!((v[2] - x(T)).abs() < 1e-9, "monotone: the peak is the end");
        assert!((v[5] - x(1.0)).abs() < 1e-9, "x at 1 s");
        // Left rectangles of an increasing x: below the integral by about
        // h (x(T) - x(0)) / 2.
        let exact = T / k - (1.0 - (-k * T).exp()) / (k * k);
        let gap = exact - v[3];
        assert!(
            gap > 0.0 && (gap - 0.005 * x(T)).abs() < 1e-4,
            "integral gap {gap}"
        );
        assert!(v[4] > 0.0 && v[4] < x(T));
        assert_eq!(rec.values[6], None, "20 s is past the span");
        finals.push(v[1]);
    }
    // x_end = 1/k (to e^{-10}) with k uniform on [1, 2): its p-quantile is
    // 1 / (2 - p), its mean ln 2 (standard error 0.0022 at 4000 runs).
    finals.sort_by(f64::total_cmp);
    for p in [0.01, 0.05, 0.5, 0.95, 0.99] {
        let q = finals[((p * n as f64) as usize).min(n - 1)];
        let exact = 1.0 / (2.0 - p);
        assert!((q - exact).abs() < 0.01, "p {p}: {q} vs {exact}");
    }
    let mean = finals.iter().sum::<f64>() / n as f64;
    assert!((mean - std::f64::consts::LN_2).abs() < 0.009, "mean {mean}");
}

#[test]
fn the_bytes_do_not_depend_on_threads_or_shards() {
    let m = measures();
    let whole = Plan {
        runs: 103,
        seed: 5,
        threads: 1,
        ..Plan::default()
    };
    let (one, _) = flown(&whole, &m);
    let (two, _) = flown(&Plan { threads: 2, ..whole }, &m);
    assert_eq!(one, two);
    for n in [2, 3, 7] {
        let mut joined = String::new();
        for k in 1..=n {
            let (s, r) = flown(
                &Plan {
                    shard: Shard::new(k, n).unwrap(),
                    threads: 2,
                    ..whole
                },
                &m,
            );
            assert_eq!(
                r.first().map(|r| r.run),
                Some(Shard::new(k, n).unwrap().range(103).start)
            );
            let body = if k == 1 {
                s.as_str()
            } else {
                s.split_once('\n').unwrap().1
            };
            joined.push_str(body);
        }
        assert_eq!(joined, one, "{n} shards");
    }
    // Another seed, other draws.
    assert_ne!(flown(&Plan { seed: 6, ..whole }, &m).0, one);
}

#[test]
fn a_lost_run_keeps_its_measures_up_to_the_loss() {
    let m = measures().lost_when(|s| s.x[0] > 0.6);
    let (csv, r) = flown(
        &Plan {
            runs: 200,
            seed: 3,
            ..Plan::default()
        },
        &m,
    );
    let mut lost = 0;
    for rec in &r {
        let k = rec.values[0].unwrap();
        if 1.0 / k > 0.6 + 1e-3 {
            // x crosses 0.6 at t = -ln(1 - 0.6 k) / k: the first step past it.
            let t = -(1.0 - 0.6 * k).ln() / k;
            let at = rec.lost_at.expect("lost");
            assert!(
                at >= t - 1e-9 && at < t + 0.01 + 1e-9,
                "lost at {at}, crossing {t}"
            );
            let peak = rec.values[2].unwrap();
            assert!(peak > 0.6 && peak < 0.6 + 0.01, "peak {peak}");
            assert_eq!(rec.values[1], rec.values[2], "the final value is the loss's");
            lost += 1;
        } else if 1.0 / k < 0.6 - 1e-3 {
            assert_eq!(rec.lost_at, None);
        }
    }
    assert!(lost > 50 && lost < 150, "{lost} of 200 lost");
    // The CSV says when, and leaves the lost run's later instants empty.
    let row = csv
        .lines()
        .skip(1)
        .find(|l| !l.split(',').nth(1).unwrap().is_empty())
        .unwrap();
    assert!(row.ends_with(','), "{row}");
}

#[test]
fn a_peak_is_nan_once_its_channel_is() {
    use vsc_core::campaign::peak;
    assert_eq!(peak(0.0, -3.0), 3.0);
    assert_eq!(peak(3.0, 1.0), 3.0);
    assert!(peak(3.0, f64::NAN).is_nan());
    assert!(peak(f64::NAN, 1.0).is_nan(), "a diverged run stays NaN");
}

#[test]
fn a_bad_plan_is_refused_naming_the_field_and_the_value() {
    let go = |p: Plan| fly(&p, |i, _| Ok::<_, String>(i), |_, _| Ok(())).map(|r| r.runs);
    for (p, field, value) in [
        (
            Plan {
                runs: 0,
                ..Plan::default()
            },
            "runs",
            "0",
        ),
        (
            Plan {
                runs: 2_000_000_000,
                ..Plan::default()
            },
            "runs",
            "2000000000",
        ),
        (
            Plan {
                threads: 257,
                ..Plan::default()
            },
            "threads",
            "257",
        ),
    ] {
        let e = go(p).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(value), "{e}");
    }
    for bad in ["0/3", "4/3", "1/0", "a/b", "3", "", "1/2/3"] {
        let e = bad.parse::<Shard>().unwrap_err();
        assert_eq!(e.field, "shard");
        assert_eq!(e.value, bad);
        assert!(e.to_string().contains("k/N"), "{e}");
    }
    assert_eq!("2/8".parse::<Shard>().unwrap(), Shard::new(2, 8).unwrap());
    assert_eq!(Shard::new(2, 8).unwrap().to_string(), "2/8");
    // The shards cover every run once, in order, whatever the count.
    for runs in [1, 7, 100, 1001] {
        for n in [1, 2, 3, 8, 13] {
            let mut next = 0;
            for k in 1..=n {
                let r = Shard::new(k, n).unwrap().range(runs);
                assert_eq!(r.start, next);
                next = r.end;
            }
            assert_eq!(next, runs);
        }
    }
}

#[test]
fn a_failing_run_comes_back_after_the_runs_before_it() {
    for threads in [1, 2] {
        let got = Mutex::new(Vec::new());
        let e = fly(
            &Plan {
                runs: 500,
                threads,
                ..Plan::default()
            },
            |i, _| {
                if i == 37 {
                    Err(format!("no plant for run {i}"))
                } else {
                    Ok(i)
                }
            },
            |i, r| {
                assert_eq!(i, r);
                got.lock().unwrap().push(i);
                Ok(())
            },
        )
        .unwrap_err();
        assert!(matches!(e, CampaignError::Run { run: 37, .. }), "{e:?}");
        assert_eq!(e.to_string(), "run 37: no plant for run 37");
        assert_eq!(*got.lock().unwrap(), (0..37).collect::<Vec<_>>());
    }
}

#[test]
fn a_cancelled_token_interrupts_the_campaign() {
    let c = Cancel::new();
    c.cancel();
    let mut n = 0;
    let e = c
        .scope(|| {
            fly(
                &Plan {
                    runs: 100,
                    threads: 2,
                    ..Plan::default()
                },
                |i, _| Ok::<_, String>(i),
                |_, _| {
                    n += 1;
                    Ok(())
                },
            )
        })
        .unwrap_err();
    assert!(matches!(e, CampaignError::Interrupted), "{e:?}");
    assert_eq!(n, 0);
}

#[test]
fn the_scheduler_writes_in_order_within_its_window_and_stops_on_errors_and_panics() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        // A window of 0 is taken as 1 (a group at a time), a huge one as no bound.
        for (groups, size, window) in [
            (0, 4, 8),
            (1, 4, 4),
            (50, 4, 8),
            (37, 1, 1),
            (20, 8, 64),
            (9, 3, 0),
            (30, 2, usize::MAX),
        ] {
            let first = |g: usize| 100 + g * size;
            let started = AtomicUsize::new(0);
            let mut written = Vec::new();
            in_order(
                &pool,
                groups,
                first,
                window,
                |g| {
                    started.fetch_add(1, Ordering::SeqCst);
                    // Later groups are faster: they finish out of order.
                    std::thread::sleep(Duration::from_micros(((groups - g) % 5) as u64 * 200));
                    Ok::<_, String>(g)
                },
                |g| {
                    if g == 0 {
                        // A slow write: the workers would race ahead here.
                        std::thread::sleep(Duration::from_millis(15));
                    }
                    // Nothing starts a window or more past the first unwritten run.
                    let n = started.load(Ordering::SeqCst);
                    let bound = (window.max(1).div_ceil(size).saturating_add(threads)).max(1);
                    assert!(
                        n <= g + bound,
                        "group {g} written with {n} started ({threads} threads)"
                    );
                    written.push(g);
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(written, (0..groups).collect::<Vec<_>>(), "{threads} threads");
        }
        // An error of a group, or of a write, comes back after the groups before it.
        for failing_write in [false, true] {
            let started = AtomicUsize::new(0);
            let mut written = Vec::new();
            let e = in_order(
                &pool,
                1000,
                |g| g,
                4,
                |g| {
                    started.fetch_add(1, Ordering::SeqCst);
                    if g == 9 && !failing_write {
                        return Err(format!("group {g} failed"));
                    }
                    Ok(g)
                },
                |g| {
                    if g == 9 {
                        return Err(format!("write {g} failed"));
                    }
                    written.push(g);
                    Ok(())
                },
            )
            .unwrap_err();
            assert!(e.contains(" 9 failed"), "{e}");
            assert_eq!(written, (0..9).collect::<Vec<_>>());
            let n = started.load(Ordering::SeqCst);
            assert!((10..=9 + 4 + threads).contains(&n), "{n} started");
        }
        // A panicking group while the others wait at the window: the panic
        // comes back (no worker waits for ever).
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            in_order(
                &pool,
                100,
                |g| g,
                2,
                |g| {
                    if g == 0 {
                        std::thread::sleep(Duration::from_millis(20));
                        panic!("group 0 broke");
                    }
                    Ok::<_, String>(g)
                },
                |_| Ok(()),
            )
        }));
        let payload = caught.expect_err("the panic is resumed");
        let text = payload.downcast_ref::<&str>().copied().unwrap_or_default();
        assert_eq!(text, "group 0 broke");
    }
}

#[test]
fn groups_of_runs_reach_the_sink_run_by_run_as_single_runs_do() {
    // A caller that flies several runs at once (lanes) gets ranges of
    // consecutive runs; the sink sees the same sequence as `fly`'s.
    let draw = |i: usize| gain(&mut run_rng(21, i as u64));
    for threads in [1, 2] {
        for shard in [Shard::WHOLE, Shard::new(2, 3).unwrap()] {
            let plan = Plan {
                runs: 50,
                seed: 21,
                shard,
                threads,
            };
            let mut single = Vec::new();
            fly(
                &plan,
                |_, rng| Ok::<_, String>(gain(rng)),
                |i, k| {
                    single.push((i, k));
                    Ok(())
                },
            )
            .unwrap();
            for size in [1, 3, 8, 64] {
                let mut grouped = Vec::new();
                let seen = Mutex::new(Vec::new());
                let r = fly_groups(
                    &plan,
                    size,
                    |runs| {
                        assert!(runs.len() <= size && !runs.is_empty());
                        seen.lock().unwrap().push(runs.clone());
                        Ok::<_, String>(runs.map(draw).collect())
                    },
                    |i, k| {
                        grouped.push((i, k));
                        Ok(())
                    },
                )
                .unwrap();
                assert_eq!(r.runs, plan.range().len());
                assert_eq!(grouped, single, "size {size}, {threads} threads, shard {shard}");
                let mut starts: Vec<usize> = seen.into_inner().unwrap().iter().map(|g| g.start).collect();
                starts.sort_unstable();
                let expected: Vec<usize> = plan.range().step_by(size).collect();
                assert_eq!(starts, expected, "groups start every {size} runs of the shard");
            }
        }
    }
    // A group's error is its first run's; a size of 0 is refused by name.
    let plan = Plan {
        runs: 20,
        threads: 2,
        ..Plan::default()
    };
    let e = fly_groups(
        &plan,
        4,
        |runs| {
            if runs.contains(&9) {
                Err("bad group")
            } else {
                Ok(runs.collect())
            }
        },
        |_, _| Ok(()),
    )
    .unwrap_err();
    assert!(matches!(e, CampaignError::Run { run: 8, .. }), "{e:?}");
    let e = fly_groups(
        &plan,
        0,
        |runs| Ok::<_, String>(runs.collect()),
        |_, _: usize| Ok(()),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("group size") && e.to_string().contains('0'),
        "{e}"
    );
}

#[test]
fn shards_with_manifests_merge_into_the_whole_campaign_and_refuse_what_does_not_fit() {
    let m = measures();
    let whole = Plan {
        runs: 57,
        seed: 8,
        threads: 2,
        ..Plan::default()
    };
    let (one, _) = flown(&whole, &m);
    let fp = "lag x' = -k x + 1, k ~ U[1, 2), RK4 h 0.01, 10 s";
    let shard = |k: usize, n: usize| {
        let plan = Plan {
            shard: Shard::new(k, n).unwrap(),
            ..whole
        };
        let (csv, _) = flown(&plan, &m);
        let man = Manifest::of(&plan, fp, csv.as_bytes()).unwrap();
        // Through its text, as a file beside the table would be.
        assert_eq!(Manifest::parse(&man.to_text()).unwrap(), man);
        (man, csv.into_bytes())
    };
    let mut parts: Vec<_> = (1..=4).map(|k| shard(k, 4)).collect();
    assert_eq!(merge(&parts).unwrap(), one.as_bytes(), "in order");
    parts.reverse();
    assert_eq!(merge(&parts).unwrap(), one.as_bytes(), "in any order");
    // A changed byte, a table cut short.
    let mut changed = parts.clone();
    changed[1].1[30] ^= 1;
    let e = merge(&changed).unwrap_err();
    assert!(
        matches!(e, MergeError::Table { .. }) && e.to_string().contains("SHA-256"),
        "{e}"
    );
    let mut cut = parts.clone();
    let len = cut[0].1.len();
    cut[0].1.truncate(len - 5);
    assert!(merge(&cut).unwrap_err().to_string().contains("SHA-256"));
    // A missing shard, one given twice, one of another campaign.
    let e = merge(&parts[1..]).unwrap_err().to_string();
    assert!(e.contains("missing shard(s) 4/4"), "{e}");
    let mut twice = parts.clone();
    twice[0] = parts[1].clone();
    assert!(merge(&twice).unwrap_err().to_string().contains("given twice"));
    let other = {
        let plan = Plan {
            shard: Shard::new(2, 4).unwrap(),
            seed: 9,
            ..whole
        };
        let (csv, _) = flown(&plan, &m);
        (Manifest::of(&plan, fp, csv.as_bytes()).unwrap(), csv.into_bytes())
    };
    let mut mixed = parts.clone();
    let at = mixed.iter().position(|(m, _)| m.shard.k() == 2).unwrap();
    mixed[at] = other;
    let e = merge(&mixed).unwrap_err();
    assert!(matches!(e, MergeError::Mismatch { field: "seed", .. }), "{e}");
    let mut foreign = parts.clone();
    foreign[0].0.fingerprint = "another loop".into();
    let e = merge(&foreign).unwrap_err();
    assert!(
        matches!(
            e,
            MergeError::Mismatch {
                field: "fingerprint",
                ..
            }
        ),
        "{e}"
    );
    let mut thirds = parts.clone();
    thirds[0] = shard(1, 3);
    assert!(matches!(
        merge(&thirds).unwrap_err(),
        MergeError::Mismatch { field: "shards", .. }
    ));
    assert!(matches!(merge(&[]).unwrap_err(), MergeError::Cover(_)));
    // A table whose rows are not its shard's runs has no manifest.
    let plan = Plan {
        shard: Shard::new(1, 4).unwrap(),
        ..whole
    };
    assert!(Manifest::of(&plan, fp, one.as_bytes())
        .unwrap_err()
        .to_string()
        .contains("rows for its"));
    assert!(Manifest::of(&plan, "two\nlines", b"h\n").is_err());
}

#[test]
fn a_manifest_is_read_strictly_naming_the_line() {
    let plan = Plan {
        runs: 2,
        seed: 1,
        ..Plan::default()
    };
    let text = Manifest::of(&plan, "fp", b"run,x\n0,1\n1,2\n").unwrap().to_text();
    for (bad, line) in [
        (text.replacen("vsc-campaign-shard 1", "something else", 1), 1),
        (text.replacen("runs = 2", "runs = two", 1), 2),
        (text.replacen("shard = 1/1", "shard = 2/1", 1), 4),
        (text.replacen("rows = 2", "rows: 2", 1), 7),
        (text.lines().take(5).collect::<Vec<_>>().join("\n"), 6),
        (format!("{text}extra = 1\n"), 9),
    ] {
        match Manifest::parse(&bad) {
            Err(MergeError::Manifest { line: l, why }) => assert_eq!(l, line, "{why}"),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    let sha = text.lines().last().unwrap().to_owned();
    let upper = text.replace(&sha, &sha.to_uppercase().replace("SHA256 = ", "sha256 = "));
    assert!(matches!(
        Manifest::parse(&upper),
        Err(MergeError::Manifest { line: 8, .. })
    ));
}

/// `x' = -k x + 1` over any scalar: `f64` for one run, `Lanes<8>` for eight.
struct LagOf<T> {
    k: T,
}

impl<T: vsc_core::scalar::Real> Dynamics for LagOf<T> {
    type State = SVector<T, 1>;
    type Sample = ();
    fn sample(&self, _t: f64) {}
    fn derivative(&self, _: &(), x: &SVector<T, 1>) -> SVector<T, 1> {
        SVector::<T, 1>::new(-self.k * x[0] + vsc_core::scalar::convert::<f64, T>(1.0))
    }
}

/// The columns of [`measures`], in order, and their folds.
const NAMES: [&str; 7] = ["k", "x_end", "x_peak", "x_int", "x_rms", "x_at_1", "x_at_20"];
const FOLDS: [Fold; 7] = [
    Fold::Final,
    Fold::Final,
    Fold::Peak,
    Fold::Integral,
    Fold::Rms,
    Fold::At(1.0),
    Fold::At(20.0),
];

/// The lag of [`measures`] as a family generic over the scalar: the same
/// columns, a gain a run, lost (when `lost_above` is set) once `x` exceeds
/// it, and a draw refused at run `refuse`.
struct Lags {
    lost_above: Option<f64>,
    refuse: Option<usize>,
}

impl Dispersed<7> for Lags {
    type Draw = f64;
    type Error = String;
    type Loop<T: Real> = Autonomous<LagOf<T>>;
    fn names(&self) -> [&str; 7] {
        NAMES
    }
    fn folds(&self) -> [Fold; 7] {
        FOLDS
    }
    fn draw(&self, run: usize, rng: &mut vsc_core::campaign::ChaCha8Rng) -> Result<f64, String> {
        if self.refuse == Some(run) {
            return Err(format!("run {run} refused"));
        }
        Ok(gain(rng))
    }
    fn build<T: Real>(&self, draws: &[&f64]) -> (Autonomous<LagOf<T>>, SVector<T, 1>) {
        (
            Autonomous(LagOf {
                k: T::from_lanes(|l| *draws[l]),
            }),
            SVector::zeros(),
        )
    }
    fn channels<T: Real>(&self, s: &vsc_core::sim::Step<'_, Autonomous<LagOf<T>>>) -> [T; 7] {
        let x = s.x[0];
        [s.system.0.k, x, x, x, x, x, x]
    }
    fn lost<T: Real>(&self, s: &vsc_core::sim::Step<'_, Autonomous<LagOf<T>>>) -> T::Mask {
        match self.lost_above {
            Some(b) => s.x[0].gt(T::from_f64(b)),
            None => <T::Mask as vsc_core::scalar::Mask>::splat(false),
        }
    }
}

/// The CSV of the family's campaign flown `lanes` at a time.
fn dispersed(plan: &Plan, family: &Lags, lanes: usize) -> Result<String, CampaignError<String>> {
    let mut csv = CsvSink::with_columns(Vec::new(), &family.names());
    fly_dispersed(plan, &span(), &Rk4, family, lanes, |r| {
        csv.write(r).map_err(|e| e.to_string())
    })?;
    Ok(String::from_utf8(csv.finish().unwrap()).unwrap())
}

#[test]
fn a_family_generic_over_the_scalar_flies_in_lanes_with_the_bytes_of_its_runs_flown_alone() {
    // The reference: the boxed measures over the f64 loop, one run at a
    // time (another flight and another fold than the family's).
    for lost_above in [None, Some(0.6)] {
        let mut m = measures();
        if let Some(b) = lost_above {
            m = m.lost_when(move |s| s.x[0] > b);
        }
        let plan = Plan {
            runs: 61,
            seed: 17,
            threads: 2,
            ..Plan::default()
        };
        let (alone, records) = flown(&plan, &m);
        if lost_above.is_some() {
            // Some lanes of a group are lost (k < 1/0.6) and others fly on.
            let lost = records.iter().filter(|r| r.lost_at.is_some()).count();
            assert!(lost > 5 && lost < 56, "{lost} of 61 lost");
        }
        let family = Lags {
            lost_above,
            refuse: None,
        };
        for lanes in [0, 1, 3, 4, 8] {
            for threads in [1, 2] {
                let plan = Plan { threads, ..plan };
                assert_eq!(
                    dispersed(&plan, &family, lanes).unwrap(),
                    alone,
                    "lanes {lanes}, threads {threads}, lost above {lost_above:?}"
                );
            }
        }
        // Shards of the lanes, joined, are the whole campaign.
        let mut joined = String::new();
        for k in 1..=3 {
            let plan = Plan {
                shard: Shard::new(k, 3).unwrap(),
                ..plan
            };
            let text = dispersed(&plan, &family, 8).unwrap();
            let body = text.split_once('\n').unwrap();
            if k == 1 {
                joined.push_str(body.0);
                joined.push('\n');
            }
            joined.push_str(body.1);
        }
        assert_eq!(joined, alone);
    }
}

#[test]
fn a_refused_draw_stops_the_lanes_at_its_run_after_the_runs_before_it() {
    for lanes in [1, 8] {
        let family = Lags {
            lost_above: None,
            refuse: Some(13),
        };
        let plan = Plan {
            runs: 40,
            seed: 3,
            threads: 2,
            ..Plan::default()
        };
        let mut got = Vec::new();
        let e = fly_dispersed(&plan, &span(), &Rk4, &family, lanes, |r| {
            got.push(r.run);
            Ok::<_, String>(())
        })
        .unwrap_err();
        match e {
            CampaignError::Run { run, source } => {
                assert_eq!(run, 13);
                assert_eq!(source, "run 13 refused");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(got, (0..13).collect::<Vec<_>>(), "lanes {lanes}");
    }
    let family = Lags {
        lost_above: None,
        refuse: None,
    };
    match dispersed(&Plan::default(), &family, 9) {
        Err(CampaignError::Plan(e)) => {
            assert_eq!((e.field, e.value.as_str()), ("lanes", "9"));
            assert!(e.to_string().contains("lanes = 9"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn typed_channels_fold_to_the_bytes_of_boxed_measures() {
    // The fast form (one closure a step, compiled into the loop) and the
    // boxed columns give the same records, losses included.
    for lost in [false, true] {
        let boxed = if lost {
            measures().lost_when(|s| s.x[0] > 0.6)
        } else {
            measures()
        };
        let plan = Plan {
            runs: 80,
            seed: 13,
            threads: 2,
            ..Plan::default()
        };
        let (a, _) = flown(&plan, &boxed);
        let typed = Channels::new(NAMES, FOLDS, |s: &vsc_core::sim::Step<'_, Sys>| {
            let x = s.x[0];
            [s.system.0.k, x, x, x, x, x, x]
        });
        let mut csv = CsvSink::new(Vec::new(), &boxed);
        let make = |_: usize, rng: &mut vsc_core::campaign::ChaCha8Rng| {
            Ok::<_, std::io::Error>((Autonomous(Lag { k: gain(rng) }), SVector::<f64, 1>::zeros()))
        };
        if lost {
            let typed = typed.lost_when(|s: &vsc_core::sim::Step<'_, Sys>| s.x[0] > 0.6);
            fly_loops(&plan, &span(), &Rk4, &typed, make, |r| csv.write(r)).unwrap();
        } else {
            fly_loops(&plan, &span(), &Rk4, &typed, make, |r| csv.write(r)).unwrap();
        }
        let b = String::from_utf8(csv.finish().unwrap()).unwrap();
        assert_eq!(a, b, "lost: {lost}");
    }
}

#[test]
fn a_fold_of_a_series_is_the_fold_a_flight_makes_of_its_steps() {
    // 1, 2, 3, 4 at h = 0.5 from t = 0: the last step observed is not
    // integrated (left rectangles), the RMS is over the four observed.
    let short = Span {
        t0: 0.0,
        h: 0.5,
        steps: 3,
    };
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(Fold::Integral.of_series(&short, v), Some(3.0));
    assert_eq!(Fold::Rms.of_series(&short, v), Some((30.0f64 / 4.0).sqrt()));
    assert_eq!(Fold::Peak.of_series(&short, [1.0, -5.0, 3.0]), Some(5.0));
    assert!(Fold::Peak
        .of_series(&short, [1.0, f64::NAN, 3.0])
        .unwrap()
        .is_nan());
    assert_eq!(Fold::Final.of_series(&short, v), Some(4.0));
    assert_eq!(Fold::At(1.0).of_series(&short, v), Some(3.0));
    assert_eq!(Fold::At(5.0).of_series(&short, v), None);
    // A flight of the lag folds its steps as the series of its recorded
    // states does, to the bit.
    let m = Measures::<Sys>::new()
        .integral("x_int", |s| s.x[0])
        .rms("x_rms", |s| s.x[0]);
    let mut sys = Autonomous(Lag { k: 1.5 });
    let flown = vsc_core::campaign::fly_loop(&mut sys, &Rk4, SVector::zeros(), &span(), &m, 0);
    let mut xs = Vec::new();
    vsc_core::sim::simulate(
        &mut Autonomous(Lag { k: 1.5 }),
        &Rk4,
        SVector::zeros(),
        &span(),
        |s| {
            xs.push(s.x[0]);
            vsc_core::sim::Flow::Continue
        },
    );
    assert_eq!(
        flown.values,
        vec![
            Fold::Integral.of_series(&span(), xs.iter().copied()),
            Fold::Rms.of_series(&span(), xs.iter().copied())
        ]
    );
}
