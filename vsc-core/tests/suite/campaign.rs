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

mod engine;
mod envelope;
mod lanes;
mod shards;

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
