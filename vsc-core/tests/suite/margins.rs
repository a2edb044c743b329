//! Margins of loops with known answers, an independent polynomial
//! computation of the crossings, and faer's eigenvalues against nalgebra's.

use approx::assert_relative_eq;
use nalgebra::{Complex, DMatrix, DVector};
use proptest::prelude::*;
use vsc_core::eigen::{eigenvalues, roots};
use vsc_core::margins::{
    margins, polynomial_crossings, response, transfer_function, FrequencyResponse, Margins,
};
use vsc_core::poly::{Polynomial, StateSpace, TransferFunction};

fn ss(num: &[f64], den: &[f64]) -> StateSpace {
    TransferFunction::new(Polynomial::from_descending(num), Polynomial::from_descending(den))
        .unwrap()
        .controllable_canonical()
        .unwrap()
}

fn poly_roots(descending: &[f64]) -> Polynomial {
    Polynomial::from_descending(descending)
}

/// Real positive roots of a polynomial (faer's companion eigenvalues).
fn positive_real_roots(p: &Polynomial) -> Vec<f64> {
    let mut v: Vec<f64> = roots(p)
        .unwrap()
        .into_iter()
        .filter(|z| z.im.abs() <= 1e-7 * z.norm().max(1.0) && z.re > 0.0)
        .map(|z| z.re)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

fn check_against_polynomials(tf: &TransferFunction, m: &Margins) {
    let (wg, wp) = polynomial_crossings(tf, 1.0).unwrap();
    let (gc, pc) = m.frequencies();
    assert_eq!(gc.len(), wg.len(), "gain crossovers {gc:?} vs {wg:?}");
    assert_eq!(pc.len(), wp.len(), "phase crossovers {pc:?} vs {wp:?}");
    for (a, b) in gc.iter().zip(&wg).chain(pc.iter().zip(&wp)) {
        assert_relative_eq!(*a, *b, max_relative = 1e-6);
    }
    for g in &m.gain_crossovers {
        let l = tf.eval_complex(Complex::new(0.0, g.w));
        assert_relative_eq!(l.norm(), 1.0, max_relative = 1e-9);
        let pm = 180.0 + l.arg().to_degrees();
        let pm = if pm > 180.0 { pm - 360.0 } else { pm };
        assert_relative_eq!(g.phase_margin_deg, pm, epsilon = 1e-7);
    }
    for p in m.phase_crossovers.iter().filter(|p| p.w > 0.0) {
        let l = tf.eval_complex(Complex::new(0.0, p.w));
        assert_relative_eq!(p.gain_margin, 1.0 / l.norm(), max_relative = 1e-9);
    }
}

#[test]
fn k_over_s_s1_s2_has_gain_margin_6_over_k_at_sqrt_2() {
    for k in [0.5, 1.0, 2.0, 4.0] {
        let l = ss(&[k], &[1.0, 3.0, 2.0, 0.0]);
        let m = margins(&l).unwrap();
        let gm = m.gain_margin_high().unwrap();
        assert_relative_eq!(gm.gain_margin, 6.0 / k, max_relative = 1e-10);
        assert_relative_eq!(gm.w, 2f64.sqrt(), max_relative = 1e-10);
        assert!(m.gain_margin_low().is_none());
        // |L(jw)| = 1: w^2 (w^2 + 1)(w^2 + 4) = k^2, a cubic in w^2.
        let x = positive_real_roots(&poly_roots(&[1.0, 5.0, 4.0, -k * k]));
        assert_eq!(x.len(), 1);
        let w = x[0].sqrt();
        let pm = 90.0 - w.atan().to_degrees() - (w / 2.0).atan().to_degrees();
        let g = m.phase_margin().unwrap();
        assert_relative_eq!(g.w, w, max_relative = 1e-10);
        assert_relative_eq!(g.phase_margin_deg, pm, max_relative = 1e-9);
        let (_, dm) = m.delay_margin().unwrap();
        assert_relative_eq!(dm, pm.to_radians() / w, max_relative = 1e-9);
        // The table's numbers: the analytic values, no gain reduction.
        let sum = m.summary();
        assert_relative_eq!(sum.gm_high_db, 20.0 * (6.0 / k).log10(), max_relative = 1e-10);
        assert_relative_eq!(sum.w_gm_high, 2f64.sqrt(), max_relative = 1e-10);
        assert!(sum.gm_low_db == f64::NEG_INFINITY && sum.w_gm_low.is_nan());
        assert_relative_eq!(sum.pm_deg, pm, max_relative = 1e-9);
        assert_relative_eq!(sum.delay_margin, pm.to_radians() / w, max_relative = 1e-9);
        assert_relative_eq!(sum.w_delay_margin, w, max_relative = 1e-10);
        // The pole at the origin lies left of the contour: P = 0, stable.
        assert_eq!(m.open_loop_unstable, 0);
        assert_eq!((m.closed_loop_unstable, m.nyquist_ccw), (0, 0));
        assert!(m.is_stable());
    }
    // Beyond k = 6 two closed-loop poles cross: Nyquist sees them too.
    let m = margins(&ss(&[10.0], &[1.0, 3.0, 2.0, 0.0])).unwrap();
    assert_eq!(m.closed_loop_unstable, 2);
    assert_eq!(m.nyquist_closed_loop_unstable(), 2);
    assert!(m.gain_margin_low().unwrap().gain_margin_db() < 0.0);
    assert!(!m.is_stable());
}

#[test]
fn a_first_order_lag_has_infinite_gain_margin() {
    for k in [0.5, 3.0, 100.0] {
        let m = margins(&ss(&[k], &[1.0, 1.0])).unwrap();
        assert!(m.phase_crossovers.is_empty(), "{:?}", m.phase_crossovers);
        assert!(m.gain_margin_high().is_none() && m.gain_margin_low().is_none());
        let sum = m.summary();
        assert!(sum.gm_high_db == f64::INFINITY && sum.gm_low_db == f64::NEG_INFINITY);
        assert!(sum.w_gm_high.is_nan() && sum.w_gm_low.is_nan());
        if k <= 1.0 {
            // |L| < 1 everywhere: no gain crossover, no phase or delay margin.
            assert!(sum.pm_deg.is_nan() && sum.delay_margin.is_nan());
        }
        if k > 1.0 {
            let w = (k * k - 1.0).sqrt();
            let g = m.phase_margin().unwrap();
            assert_relative_eq!(g.w, w, max_relative = 1e-10);
            assert_relative_eq!(
                g.phase_margin_deg,
                180.0 - w.atan().to_degrees(),
                max_relative = 1e-10
            );
        } else {
            assert!(m.gain_crossovers.is_empty());
        }
        assert!(m.is_stable());
    }
}

#[test]
fn an_open_loop_unstable_loop_has_a_gain_reduction_margin() {
    // L = K / ((s - 1)(s + 5)(s + 10)): the closed loop
    // s^3 + 14 s^2 + 35 s + (K - 50) is stable for 50 < K < 540 (Routh),
    // so k_low = 50 / K (at w = 0) and k_high = 540 / K (at w = sqrt 35).
    let den = [1.0, 14.0, 35.0, -50.0];
    for k in [100.0, 150.0, 300.0] {
        let m = margins(&ss(&[k], &den)).unwrap();
        let lo = m.gain_margin_low().unwrap();
        assert_eq!(lo.w, 0.0);
        assert_relative_eq!(lo.gain_margin, 50.0 / k, max_relative = 1e-12);
        assert!(lo.gain_margin_db() < 0.0);
        let hi = m.gain_margin_high().unwrap();
        assert_relative_eq!(hi.gain_margin, 540.0 / k, max_relative = 1e-10);
        assert_relative_eq!(hi.w, 35f64.sqrt(), max_relative = 1e-10);
        assert_eq!(m.open_loop_unstable, 1);
        assert_eq!(
            m.nyquist_ccw, 1,
            "one counter-clockwise encirclement stabilises P = 1"
        );
        assert_eq!(m.closed_loop_unstable, 0);
        assert!(m.is_stable());
        let tf = TransferFunction::new(
            Polynomial::from_descending(&[k]),
            Polynomial::from_descending(&den),
        )
        .unwrap();
        check_against_polynomials(&tf, &m);
    }
    // Below K = 50 the loop gain is too low: one pole stays right.
    let m = margins(&ss(&[40.0], &den)).unwrap();
    assert_eq!((m.closed_loop_unstable, m.nyquist_closed_loop_unstable()), (1, 1));
}

#[test]
fn a_higher_order_loop_agrees_with_the_polynomial_crossings() {
    // Several crossings of each kind: a lightly damped resonance and lead.
    let den = &(&Polynomial::from_real_roots(&[0.0, -1.0, -10.0])
        * &Polynomial::from_descending(&[1.0, 0.4, 4.0]))
        * &Polynomial::from_real_roots(&[-30.0]);
    let mut most = 0;
    for k in [30.0, 800.0, 3000.0, 20000.0] {
        let num = Polynomial::from_real_roots(&[-0.5, -4.0]).scale(k);
        let tf = TransferFunction::new(num, den.clone()).unwrap();
        let m = margins(&tf.controllable_canonical().unwrap()).unwrap();
        most = most.max(m.gain_crossovers.len() + m.phase_crossovers.len());
        check_against_polynomials(&tf, &m);
        assert_eq!(
            m.closed_loop_unstable as i64,
            m.nyquist_closed_loop_unstable(),
            "{m:?}"
        );
    }
    assert!(most >= 2, "{most}");
    // A lightly damped resonance above the first crossover, peaking above
    // 1: three gain crossovers and one phase crossover.
    let den = &Polynomial::from_real_roots(&[0.0, -1.0]) * &Polynomial::from_descending(&[1.0, 0.4, 100.0]);
    let tf = TransferFunction::new(Polynomial::constant(800.0), den).unwrap();
    let m = margins(&tf.controllable_canonical().unwrap()).unwrap();
    assert_eq!(
        (m.gain_crossovers.len(), m.phase_crossovers.len()),
        (3, 1),
        "{m:?}"
    );
    check_against_polynomials(&tf, &m);
    assert_eq!(m.closed_loop_unstable as i64, m.nyquist_closed_loop_unstable());
}

#[test]
fn margins_do_not_depend_on_the_realisation() {
    let l = ss(&[2.0, 3.0], &[1.0, 4.0, 6.0, 4.0, 0.0]);
    let n = l.a.nrows();
    // A fixed, well-conditioned similarity transform.
    let t = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            2.0
        } else {
            0.3 * ((i + 2 * j) as f64).sin()
        }
    });
    let ti = t.clone().try_inverse().unwrap();
    let l2 = StateSpace {
        a: &ti * &l.a * &t,
        b: &ti * &l.b,
        c: (l.c.transpose() * &t).transpose(),
        d: 0.0,
    };
    let (m1, m2) = (margins(&l).unwrap(), margins(&l2).unwrap());
    assert_eq!(
        m1.gain_crossovers.len(),
        m2.gain_crossovers.len(),
        "{m1:?}\n{m2:?}"
    );
    for (a, b) in m1.gain_crossovers.iter().zip(&m2.gain_crossovers) {
        assert_relative_eq!(a.w, b.w, max_relative = 1e-9);
        assert_relative_eq!(a.phase_margin_deg, b.phase_margin_deg, max_relative = 1e-8);
    }
    assert_eq!(
        m1.phase_crossovers.len(),
        m2.phase_crossovers.len(),
        "{m1:?}\n{m2:?}"
    );
    assert_eq!(
        (m1.nyquist_ccw, m1.closed_loop_unstable),
        (m2.nyquist_ccw, m2.closed_loop_unstable)
    );
}

#[test]
fn bad_loops_are_errors() {
    let mut l = ss(&[1.0], &[1.0, 1.0]);
    l.d = -1.0;
    assert!(matches!(
        margins(&l),
        Err(vsc_core::margins::MarginError::AlgebraicLoop)
    ));
    let mut l = ss(&[1.0], &[1.0, 1.0]);
    l.a[(0, 0)] = f64::NAN;
    assert!(margins(&l).is_err());
    let l = StateSpace {
        a: DMatrix::zeros(2, 2),
        b: DVector::zeros(3),
        c: DVector::zeros(2),
        d: 0.0,
    };
    assert!(margins(&l).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// faer's eigenvalues agree with nalgebra's Schur form.
    #[test]
    fn faer_eigenvalues_agree_with_nalgebra_schur(n in 1usize..7, seed in proptest::collection::vec(-3.0f64..3.0, 36)) {
        let m = DMatrix::from_fn(n, n, |i, j| seed[i * 6 + j]);
        let mut f = eigenvalues(&m).unwrap();
        let mut s: Vec<Complex<f64>> = m.clone().complex_eigenvalues().iter().copied().collect();
        let key = |z: &Complex<f64>| (z.re, z.im);
        let sort = |v: &mut Vec<Complex<f64>>| v.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
        sort(&mut f);
        sort(&mut s);
        let scale = m.norm().max(1.0);
        for (a, b) in f.iter().zip(&s) {
            // Eigenvalues of a random matrix are well separated but for
            // rare near-multiple ones, whose error is sqrt(eps)-sized.
            prop_assert!((a - b).norm() <= 1e-6 * scale, "{a} vs {b} for {m}");
        }
    }
}

#[test]
fn the_transfer_function_of_a_realisation_is_recovered() {
    let tf = TransferFunction::new(
        Polynomial::from_descending(&[2.0, 3.0]),
        Polynomial::from_descending(&[1.0, 4.0, 6.0, 4.0, 0.0]),
    )
    .unwrap();
    let back = transfer_function(&tf.controllable_canonical().unwrap()).unwrap();
    for w in [0.1, 1.0, 7.0] {
        let s = Complex::new(0.0, w);
        assert!((back.eval_complex(s) - tf.eval_complex(s)).norm() <= 1e-10 * tf.eval_complex(s).norm());
    }
}

#[test]
fn the_eigenvector_condition_is_one_for_normal_matrices_and_grows_near_defective_ones() {
    use vsc_core::eigen::eigenvector_condition;
    // A rotation-like normal matrix and a symmetric one.
    let normal = DMatrix::from_row_slice(2, 2, &[0.0, -2.0, 2.0, 0.0]);
    assert!((eigenvector_condition(&normal).unwrap() - 1.0).abs() < 1e-9);
    let sym = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, -1.0]);
    assert!((eigenvector_condition(&sym).unwrap() - 1.0).abs() < 1e-9);
    // [[a, b], [0, c]]: unit eigenvectors (1, 0) and (b, c - a)/r; the
    // condition of that 2x2 matrix, by nalgebra's SVD (another path).
    for (a, b, c) in [(1.0f64, 1.0f64, 2.0f64), (1.0, 100.0, 1.01), (-3.0, 0.5, 4.0)] {
        let m = DMatrix::from_row_slice(2, 2, &[a, b, 0.0, c]);
        let r: f64 = (b * b + (c - a) * (c - a)).sqrt();
        let v = DMatrix::from_row_slice(2, 2, &[1.0, b / r, 0.0, (c - a) / r]);
        let sv = v.singular_values();
        let want = sv.max() / sv.min();
        let got = eigenvector_condition(&m).unwrap();
        assert_relative_eq!(got, want, max_relative = 1e-8);
    }
}

proptest! {
    /// The Hessenberg evaluation the margins use is the dense solve: random
    /// loops of 0 to 9 states (entries spanning three decades), at
    /// frequencies from 1e-3 to 1e3 on and off the axis.
    #[test]
    fn the_hessenberg_response_is_the_dense_solve(
        n in 0usize..10,
        seed in proptest::collection::vec(-1.0f64..1.0, 120),
        scale in proptest::collection::vec(-1.5f64..1.5, 10),
        w in -3.0f64..3.0,
        sigma in prop_oneof![Just(0.0), -1.0f64..1.0],
        d in -1.0f64..1.0,
    ) {
        let a = DMatrix::from_fn(n, n, |i, j| seed[i * 10 + j] * 10f64.powf(scale[i] - scale[j]));
        let b = DVector::from_fn(n, |i, _| seed[100 + i] * 10f64.powf(scale[i]));
        let c = DVector::from_fn(n, |i, _| seed[110 + i] * 10f64.powf(-scale[i]));
        let l = StateSpace { a, b, c, d };
        let s = Complex::new(sigma, 10f64.powf(w));
        let fast = FrequencyResponse::new(&l).unwrap().at(s);
        let dense = response(&l, s);
        // Both solves are backward stable, so each is within about
        // n u cond(sI - A) |c| |x| of L (x = (sI - A)^-1 b), Frobenius norms.
        let m = DMatrix::from_fn(n, n, |i, j| {
            (if i == j { s } else { Complex::new(0.0, 0.0) }) - Complex::new(l.a[(i, j)], 0.0)
        });
        let inv = m.clone().try_inverse();
        prop_assume!(n == 0 || inv.is_some());
        let bound = inv.map_or(0.0, |inv| {
            let x = &inv * l.b.map(|v| Complex::new(v, 0.0));
            10.0 * n as f64 * f64::EPSILON * m.norm() * inv.norm() * l.c.norm() * x.norm()
        }) + 4.0 * f64::EPSILON * (d.abs() + dense.norm());
        prop_assert!((fast - dense).norm() <= bound, "n = {n}: {fast} vs {dense}, bound {bound:e}");
    }
}

#[test]
fn the_hessenberg_response_is_infinite_at_a_pole_and_exact_for_one_state() {
    // L(s) = 2 / (s + 3): one state.
    let l = StateSpace {
        a: DMatrix::from_element(1, 1, -3.0),
        b: DVector::from_element(1, 2.0),
        c: DVector::from_element(1, 1.0),
        d: 0.5,
    };
    let f = FrequencyResponse::new(&l).unwrap();
    let s = Complex::new(0.0, 2.0);
    assert_eq!(f.at(s), Complex::new(2.0, 0.0) / (s + 3.0) + 0.5);
    assert!(f.at(Complex::new(-3.0, 0.0)).re.is_infinite());
    // No states: the feed-through alone.
    let d = StateSpace {
        a: DMatrix::zeros(0, 0),
        b: DVector::zeros(0),
        c: DVector::zeros(0),
        d: -0.25,
    };
    assert_eq!(
        FrequencyResponse::new(&d).unwrap().at(s),
        Complex::new(-0.25, 0.0)
    );
    // Matrices that do not fit, or a NaN, are errors, not panics.
    let bad = StateSpace {
        a: DMatrix::zeros(2, 3),
        b: DVector::zeros(2),
        c: DVector::zeros(2),
        d: 0.0,
    };
    assert!(matches!(
        FrequencyResponse::new(&bad),
        Err(vsc_core::margins::MarginError::Shape { rows: 2, cols: 3, .. })
    ));
    let long = StateSpace {
        b: DVector::zeros(2),
        ..l.clone()
    };
    assert!(matches!(
        FrequencyResponse::new(&long),
        Err(vsc_core::margins::MarginError::Shape { b: 2, .. })
    ));
    let nan = StateSpace {
        d: f64::NAN,
        ..l.clone()
    };
    assert!(matches!(
        FrequencyResponse::new(&nan),
        Err(vsc_core::margins::MarginError::NotFinite)
    ));
}

/// The work of `margins` is bounded whatever the loop: an entry past
/// `MAX_LOOP_ENTRY` is refused before any sweep, one within it is analysed,
/// and the answer of a loop scaled by a similarity (same `L`) is the same.
#[test]
fn absurd_scales_are_refused_and_large_ones_analysed() {
    use vsc_core::margins::{MarginError, MAX_LOOP_ENTRY};
    let base = ss(&[4.0], &[1.0, 3.0, 3.0, 1.0]);
    let want = margins(&base).unwrap();
    for k in [1e300, 1e101, f64::MAX] {
        let big = StateSpace {
            b: base.b.scale(k),
            ..base.clone()
        };
        match margins(&big) {
            Err(MarginError::Scale { largest, limit }) => {
                assert_eq!(limit, MAX_LOOP_ENTRY);
                assert!(largest >= k * 0.99, "{largest} for {k}");
            }
            other => panic!("b scaled by {k}: {other:?}"),
        }
    }
    // b scaled by 1e90 and c by 1e-90: the same L, entries within the bound.
    let balanced = StateSpace {
        b: base.b.scale(1e90),
        c: base.c.scale(1e-90),
        ..base.clone()
    };
    let got = margins(&balanced).unwrap();
    assert_eq!(got.gain_crossovers.len(), want.gain_crossovers.len());
    assert_eq!(got.phase_crossovers.len(), want.phase_crossovers.len());
    for (a, b) in got.phase_crossovers.iter().zip(&want.phase_crossovers) {
        assert_relative_eq!(a.w, b.w, max_relative = 1e-9);
        assert_relative_eq!(a.gain_margin, b.gain_margin, max_relative = 1e-9);
    }
    assert_eq!(got.nyquist_ccw, want.nyquist_ccw);
}
