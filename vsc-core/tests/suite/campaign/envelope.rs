//! The envelope of a dispersed family of loops whose margins are known in
//! closed form: `L(s) = k / (s (tau s + 1))` with the gain `k` uniform on
//! `[K_LO, K_HI]`. Its gain crossover is `w_c^2 = (sqrt(1 + 4 k^2 tau^2) - 1)
//! / (2 tau^2)`, its phase margin `90 deg - atan(w_c tau)` and its delay
//! margin `pm / w_c`, each monotone in `k`: the `p`-th percentile of the
//! phase margin is the margin at the `(100 - p)`-th percentile of `k`, and
//! the sample's percentile lies within the sampling error of it.

use super::*;
use vsc_core::campaign::{percentile, rank_correlation, Envelope, Worse};
use vsc_core::margins::margins;
use vsc_core::nalgebra::{DMatrix, DVector};
use vsc_core::poly::StateSpace;

const TAU: f64 = 0.1;
const K_LO: f64 = 2.0;
const K_HI: f64 = 20.0;

/// `k / (s (tau s + 1))`: states (the output `y`, its rate).
fn lag(k: f64) -> StateSpace {
    StateSpace {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -1.0 / TAU]),
        b: DVector::from_vec(vec![0.0, k / TAU]),
        c: DVector::from_vec(vec![1.0, 0.0]),
        d: 0.0,
    }
}

/// The phase margin (deg) and delay margin (s) of `lag(k)`, in closed form.
fn exact(k: f64) -> (f64, f64) {
    let wc = ((1.0 + 4.0 * k * k * TAU * TAU).sqrt() - 1.0).sqrt() / (2.0f64.sqrt() * TAU);
    let pm = std::f64::consts::FRAC_PI_2 - (wc * TAU).atan();
    (pm.to_degrees(), pm / wc)
}

#[test]
fn the_percentiles_of_a_dispersed_gain_match_the_closed_form_within_the_sampling_error() {
    let runs = 4000;
    let plan = Plan {
        runs,
        seed: 3,
        threads: 2,
        ..Plan::default()
    };
    // Instant 0: the gain k; instant 1: the gain 2 k (a second instant, its
    // own distribution). Measures: the phase margin and the delay margin.
    let mut env = Envelope::new(
        &[("pm_deg", Worse::Lower), ("delay_ms", Worse::Lower)],
        &[0.0, 1.0],
    );
    let mut ks = Vec::with_capacity(runs);
    fly(
        &plan,
        |_, rng| {
            let k = rng.random_range(K_LO..K_HI);
            let at = |g: f64| {
                let m = margins(&lag(g)).unwrap();
                let s = m.summary();
                // The tool against the closed form, at each draw.
                let (pm, dm) = exact(g);
                assert!((s.pm_deg - pm).abs() < 1e-7, "{g}: {} vs {pm}", s.pm_deg);
                assert!((s.delay_margin - dm).abs() < 1e-9, "{g}");
                [s.pm_deg, s.delay_margin * 1e3]
            };
            Ok::<_, String>((k, at(k), at(2.0 * k)))
        },
        |i, (k, a, b)| {
            ks.push(k);
            env.push(i, 0, &a).unwrap();
            env.push(i, 1, &b).unwrap();
            Ok(())
        },
    )
    .unwrap();
    let levels = [0.0, 1.0, 5.0, 50.0, 95.0, 99.0, 100.0];
    let s = env.summary(&levels);
    let n = runs as f64;
    for (i, scale) in [(0usize, 1.0), (1, 2.0)] {
        assert_eq!(s.instants[i].runs, runs);
        for (m, d) in s.instants[i].measures.iter().enumerate() {
            assert_eq!((d.count, d.missing), (runs, 0));
            for (&p, &got) in levels.iter().zip(&d.percentiles) {
                // The margins fall as k grows: percentile p of a margin is
                // at percentile 1 - p of k, within the order statistic's
                // spread (4 sigma, and 10/n at the extremes).
                let q = 1.0 - p / 100.0;
                let e = 4.0 * (q * (1.0 - q) / n).sqrt() + 10.0 / n;
                let k_at = |q: f64| scale * (K_LO + q.clamp(0.0, 1.0) * (K_HI - K_LO));
                let value = |k: f64| if m == 0 { exact(k).0 } else { exact(k).1 * 1e3 };
                let (hi, lo) = (value(k_at(q - e)), value(k_at(q + e)));
                assert!(
                    lo <= got && got <= hi,
                    "instant {i}, measure {m}, p{p}: {got} outside [{lo}, {hi}]"
                );
            }
        }
    }
    // The worst phase margin is the run of the largest k, at the instant of
    // the doubled gain.
    let worst = s.worst[0].unwrap();
    let kmax = ks.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(worst.run, ks.iter().position(|&k| k == kmax).unwrap());
    assert_eq!(worst.t, 1.0);
    assert!((worst.value - exact(2.0 * kmax).0).abs() < 1e-7);
    // The gain drives the worst margin: a rank correlation of -1.
    let worst_pm: Vec<f64> = ks.iter().map(|&k| exact(2.0 * k).0).collect();
    assert_eq!(rank_correlation(&ks, &worst_pm), -1.0);
}

#[test]
fn percentiles_and_rank_correlations_are_numpys_and_scipys() {
    // numpy.percentile([1, 2, 3, 4], [0, 25, 50, 90, 100]) (linear).
    let v = [1.0, 2.0, 3.0, 4.0];
    let got: Vec<f64> = [0.0, 25.0, 50.0, 90.0, 100.0]
        .iter()
        .map(|&p| percentile(&v, p))
        .collect();
    assert_eq!(got, [1.0, 1.75, 2.5, 3.7, 4.0]);
    assert!(percentile(&[], 50.0).is_nan() && percentile(&v, 101.0).is_nan());
    assert_eq!(percentile(&[7.0], 33.0), 7.0);
    // scipy.stats.spearmanr([1, 2, 3, 4, 5], [5, 6, 7, 8, 7]): 0.8207826816681233 (ties).
    let r = rank_correlation(&[1.0, 2.0, 3.0, 4.0, 5.0], &[5.0, 6.0, 7.0, 8.0, 7.0]);
    assert!((r - 0.820_782_681_668_123_3).abs() < 1e-15, "{r}");
    // Pairs with a value that is not finite are left out; a constant side has none.
    let r = rank_correlation(&[1.0, f64::NAN, 2.0, 3.0], &[3.0, 1.0, 2.0, 1.0]);
    assert_eq!(r, -1.0);
    assert!(rank_correlation(&[1.0, 2.0], &[4.0, 4.0]).is_nan());
    // Missing values are counted, not ranked, and a row of the wrong width is refused.
    let mut e = Envelope::new(&[("m", Worse::Higher)], &[0.0]);
    e.push(0, 0, &[f64::INFINITY]).unwrap();
    e.push(1, 0, &[2.0]).unwrap();
    e.push(2, 0, &[5.0]).unwrap();
    assert!(e.push(3, 1, &[1.0]).is_err() && e.push(3, 0, &[1.0, 2.0]).is_err());
    let s = e.summary(&[50.0]);
    assert_eq!(
        (s.instants[0].measures[0].count, s.instants[0].measures[0].missing),
        (2, 1)
    );
    assert_eq!(s.instants[0].measures[0].percentiles, [3.5]);
    assert_eq!(s.worst[0].unwrap().run, 2);
}
