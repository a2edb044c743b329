//! Levant's differentiator held to its theorem (Levant 2003, Theorems 5-7):
//! exact on its class after a finite transient, accurate to
//! `eps^((n+1-i)/(n+1))` under noise bounded by `eps`.

use nalgebra::SVector;
use vsc_laws::differentiator::{DifferentiatorError, Levant};

/// Flies the differentiator with Euler at step `tau` (Levant's
/// discretisation) on the signal `f` plus noise `noise(k)`, from `z = 0`;
/// returns, for each estimate `i`, the largest error `|z_i - d_i(t)|` over
/// `[t_from, t_end]`, and the first time after which every error of `z_n`
/// stays below `settled`.
fn fly<const K: usize>(
    d: &Levant<K>,
    tau: f64,
    t_end: f64,
    t_from: f64,
    f: impl Fn(f64) -> [f64; K],
    noise: impl Fn(usize) -> f64,
    settled: f64,
) -> ([f64; K], f64) {
    let mut z = SVector::<f64, K>::zeros();
    let steps = (t_end / tau).round() as usize;
    let mut worst = [0.0f64; K];
    let mut last_bad = 0.0;
    for k in 0..=steps {
        let t = k as f64 * tau;
        let truth = f(t);
        for i in 0..K {
            let e = (z[i] - truth[i]).abs();
            if t >= t_from {
                worst[i] = worst[i].max(e);
            }
        }
        if (z[K - 1] - truth[K - 1]).abs() > settled {
            last_bad = t;
        }
        let rate = d.rates(&z, truth[0] + noise(k));
        z += rate * tau;
    }
    (worst, last_bad)
}

/// A bounded, deterministic noise in `[-eps, eps]` (xorshift).
fn noise(eps: f64, seed: u64) -> impl Fn(usize) -> f64 {
    move |k| {
        let mut x = seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        x ^= x >> 33;
        x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
        x ^= x >> 33;
        x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        x ^= x >> 33;
        eps * (2.0 * (x as f64 / u64::MAX as f64) - 1.0)
    }
}

/// `p(t) = sum c_j t^j` and its derivatives up to the fifth.
fn poly(c: &[f64]) -> impl Fn(f64) -> [f64; 6] + '_ {
    move |t| {
        let mut out = [0.0; 6];
        for (i, o) in out.iter_mut().enumerate() {
            // d^i/dt^i of c_j t^j = c_j j!/(j-i)! t^(j-i).
            *o = c
                .iter()
                .enumerate()
                .skip(i)
                .map(|(j, cj)| {
                    cj * ((j - i + 1)..=j).map(|m| m as f64).product::<f64>() * t.powi((j - i) as i32)
                })
                .sum();
        }
        out
    }
}

#[test]
fn exact_on_polynomials_of_its_order_after_a_finite_transient() {
    // f^(n+1) = 0 <= L: the class of every order-n differentiator, on which
    // the continuous differentiator is exact after a finite time (Theorem
    // 5). Euler at step tau leaves a lag of tau f^(i+1) / 2 on z_i and the
    // chattering l_0 L tau on z_n: so after the transient the error is at
    // most 20 tau (|f^(i+1)| + L), it falls with the step, and the last
    // estimate settles in finite time.
    let c = [0.5, -1.0, 0.8, -0.3];
    fn check<const K: usize>(c: &[f64], tau: f64, t_end: f64) {
        let (lipschitz, from) = (2.0, t_end / 2.0);
        let d = Levant::<K>::new(lipschitz).unwrap();
        let n = K - 1;
        let f = poly(&c[..K]);
        // The largest |f^(i)| over the window: for the lag (i + 1), and for
        // the rounding of the signal's own size.
        let largest = |i: usize| {
            (0..=400)
                .map(|k| f(from + k as f64 * 0.05)[i].abs())
                .fold(0.0, f64::max)
        };
        let run = |tau: f64| {
            let g = |t: f64| {
                let all = f(t);
                core::array::from_fn::<f64, K, _>(|i| all[i])
            };
            fly(&d, tau, t_end, from, g, |_| 0.0, 1e-2)
        };
        let (coarse, settled_at) = run(tau);
        let (fine, _) = run(tau / 4.0);
        for i in 0..K {
            let rounding = 1e-13 * largest(0).max(1.0);
            let bound = 20.0 * tau * (largest(i + 1) + lipschitz) + rounding;
            assert!(
                coarse[i] <= bound,
                "order {n}: |z{i} - f^({i})| = {:e} > {bound:e}",
                coarse[i]
            );
            // The lag alone falls 4x for a 4x smaller step; with the
            // chattering it carries, at least 2x (2.2x measured for the
            // worst estimate).
            let gain = 2.0;
            assert!(
                fine[i] <= coarse[i] / gain + rounding,
                "order {n}, z{i}: {:e} at tau = {tau:e}, {:e} at a quarter of it",
                coarse[i],
                fine[i]
            );
        }
        assert!(
            settled_at > 0.0 && settled_at < from,
            "order {n}: settled at {settled_at} s"
        );
        println!("order {n}: errors after the transient {coarse:?} (tau = {tau:e}), {fine:?} (tau / 4); z{n} settled by {settled_at:.2} s");
    }
    check::<2>(&c, 1e-4, 40.0);
    check::<3>(&c, 1e-4, 40.0);
    // Order 3 at a coarser step, over a shorter flight: the rounding of
    // f (|f| ~ 1e3 here, so ~1e-13) is noise, and the theorem's own
    // eps^(1/4) makes it an error floor of ~1e-3 on z3 that no smaller
    // step lowers (see the module docs and the test below).
    check::<4>(&c, 2e-3, 20.0);
}

/// The least-squares slope of `log y` against `log x`.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let (mx, my) = (
        lx.iter().sum::<f64>() / lx.len() as f64,
        ly.iter().sum::<f64>() / ly.len() as f64,
    );
    let num: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let den: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    num / den
}

#[test]
fn the_error_under_bounded_noise_scales_as_eps_to_the_theorems_power() {
    // f = sin t (every derivative bounded by L = 1), noise |eta| <= eps:
    // |z_i - f^(i)| ~ eps^((n+1-i)/(n+1)) (Theorem 6). The step is small
    // enough that the sampling term tau^(n+1-i) stays below the noise term.
    let eps = [1e-2, 1e-3, 1e-4, 1e-5];
    fn fit<const K: usize>(eps: &[f64]) {
        let n = K - 1;
        let d = Levant::<K>::new(1.0).unwrap();
        let sine = |t: f64| {
            let mut out = [0.0; K];
            for (i, o) in out.iter_mut().enumerate() {
                *o = (t + i as f64 * core::f64::consts::FRAC_PI_2).sin();
            }
            out
        };
        let errors: Vec<[f64; K]> = eps
            .iter()
            .map(|&e| fly(&d, 2e-5, 30.0, 15.0, sine, noise(e, 7), f64::INFINITY).0)
            .collect();
        for i in 0..K {
            let y: Vec<f64> = errors.iter().map(|w| w[i]).collect();
            let got = slope(eps, &y);
            let want = (n + 1 - i) as f64 / (n + 1) as f64;
            println!("order {n}, z{i}: fitted exponent {got:.3}, theorem {want:.3}, errors {y:?}");
            assert!(
                (got - want).abs() < 0.12,
                "order {n}, z{i}: exponent {got:.3}, theorem {want:.3}"
            );
        }
    }
    fit::<2>(&eps);
    fit::<3>(&eps);
    fit::<4>(&eps);
}

#[test]
fn bad_parameters_are_refused_by_name() {
    assert_eq!(
        Levant::<1>::new(1.0).unwrap_err(),
        DifferentiatorError::Order { states: 1 }
    );
    // Order 4 and up are refused until they pass these tests (see the module docs).
    assert!(Levant::<4>::new(1.0).is_ok());
    assert_eq!(
        Levant::<5>::new(1.0).unwrap_err(),
        DifferentiatorError::Order { states: 5 }
    );
    assert_eq!(
        Levant::<7>::new(1.0).unwrap_err(),
        DifferentiatorError::Order { states: 7 }
    );
    assert!(matches!(
        Levant::<2>::new(0.0),
        Err(DifferentiatorError::Lipschitz { value }) if value == 0.0
    ));
    assert!(matches!(
        Levant::<3>::with_gains(1.0, [1.1, f64::NAN, 2.0]),
        Err(DifferentiatorError::Gain { index: 1, .. })
    ));
    assert!(Levant::<2>::new(f64::INFINITY)
        .unwrap_err()
        .to_string()
        .contains("lipschitz"));
}

#[test]
fn in_f64_the_rounding_of_the_signal_is_noise_and_floors_the_last_estimate() {
    // Order 3 on the cubic of the exactness test, L = 2: z0 tracks f to its
    // rounding (~1e-16 |f|), and that rounding is a noise eps whose
    // eps^(1/4) sets the floor of z3 (Theorem 6 with mu_3 ~ 2.7, the
    // constant the noise test measures for L = 1, times L^(3/4)). So a
    // smaller step does not lower z3's error below it: what the exactness
    // test would have seen had it run order 3 at its step of 1e-4.
    let c = [0.5, -1.0, 0.8, -0.3];
    let lipschitz = 2.0;
    let d = Levant::<4>::new(lipschitz).unwrap();
    let f = poly(&c);
    let g = |t: f64| {
        let all = f(t);
        [all[0], all[1], all[2], all[3]]
    };
    let (t_end, from) = (20.0, 10.0);
    let peak = f(t_end)[0].abs().max(f(from)[0].abs());
    let floor = 2.7 * lipschitz.powf(0.75) * (f64::EPSILON / 2.0 * peak).powf(0.25);
    let (coarse, _) = fly(&d, 1e-4, t_end, from, g, |_| 0.0, f64::INFINITY);
    let (fine, _) = fly(&d, 2.5e-5, t_end, from, g, |_| 0.0, f64::INFINITY);
    println!(
        "z3: {:e} at tau = 1e-4, {:e} at 2.5e-5; rounding floor {floor:e}",
        coarse[3], fine[3]
    );
    // Away from the floor a 4x smaller step would cut it >= 2x (the
    // exactness test); at the floor it does not.
    assert!(
        fine[3] > coarse[3] / 2.0,
        "z3 fell with the step: {coarse:?} -> {fine:?}"
    );
    for e in [coarse[3], fine[3]] {
        assert!(
            e > floor / 4.0 && e < floor * 4.0,
            "z3 error {e:e}, floor {floor:e}"
        );
    }
    // z0 itself is exact to rounding.
    assert!(fine[0] < 1e-14 * peak, "z0: {:e}", fine[0]);
}
