//! Integration tests of vsc-core: polynomial identities, prototypes, pole
//! placement and integrator convergence.

use approx::assert_relative_eq;
use nalgebra::{Complex, Matrix2, SMatrix, SVector, Vector2, Vector3};
use proptest::prelude::*;
use vsc_core::design::{DesignError, Feedback, PolePlacement, Prototype, SquareProblem};
use vsc_core::poly::{Polynomial, TransferFunction};
use vsc_core::sim::{Dynamics, Euler, FnDynamics, Integrator, Rk4};

fn poly_strategy(max_len: usize) -> impl Strategy<Value = Polynomial> {
    prop::collection::vec(-5.0..5.0f64, 1..max_len).prop_map(Polynomial::new)
}

fn close_poly(a: &Polynomial, b: &Polynomial, tol: f64) -> bool {
    let n = a.coeffs().len().max(b.coeffs().len());
    let scale = (0..n)
        .map(|k| a.coeff(k).abs().max(b.coeff(k).abs()))
        .fold(1.0, f64::max);
    (0..n).all(|k| (a.coeff(k) - b.coeff(k)).abs() <= tol * scale)
}

proptest! {
    #[test]
    fn ring_identities(a in poly_strategy(6), b in poly_strategy(6), c in poly_strategy(6), s in -2.0..2.0f64) {
        // Commutativity, distributivity, evaluation homomorphism.
        prop_assert!(close_poly(&(&a * &b), &(&b * &a), 1e-12));
        prop_assert!(close_poly(&(&a * &(&b + &c)), &(&(&a * &b) + &(&a * &c)), 1e-12));
        let lhs = (&a * &b).eval(s);
        let scale = 1.0 + a.eval(s).abs() * b.eval(s).abs();
        prop_assert!((lhs - a.eval(s) * b.eval(s)).abs() <= 1e-10 * scale);
        prop_assert!(close_poly(&(&(&a + &b) - &b), &a, 1e-12));
        // Product rule for the derivative.
        let d = (&a * &b).derivative();
        let pr = &(&a.derivative() * &b) + &(&a * &b.derivative());
        prop_assert!(close_poly(&d, &pr, 1e-12));
    }

    #[test]
    fn division_identity(a in poly_strategy(8), b in poly_strategy(4)) {
        prop_assume!(b.leading().abs() > 0.1);
        let (q, r) = a.div_rem(&b).unwrap();
        // Rounding in q b grows with |q| |b| (large when b's leading
        // coefficient is small), so the tolerance scales with that product.
        let abs = |p: &Polynomial| Polynomial::new(p.coeffs().iter().map(|c| c.abs()).collect::<Vec<_>>());
        let bound = (&abs(&q) * &abs(&b)).coeffs().iter().copied().fold(1.0, f64::max);
        let back = &(&q * &b) + &r;
        for k in 0..a.coeffs().len().max(back.coeffs().len()) {
            prop_assert!((back.coeff(k) - a.coeff(k)).abs() <= 1e-12 * bound, "coefficient {k}: {} vs {}", back.coeff(k), a.coeff(k));
        }
        prop_assert!(r.degree().is_none_or(|d| d < b.degree().unwrap()));
    }

    #[test]
    fn roots_of_products_are_the_union(r1 in prop::collection::vec(-3.0..3.0f64, 1..4), r2 in prop::collection::vec(-3.0..3.0f64, 1..4)) {
        // Keep roots separated so that the eigenvalue problem is well conditioned.
        let mut all: Vec<f64> = r1.iter().chain(r2.iter()).copied().collect();
        all.sort_by(|a, b| a.partial_cmp(b).unwrap());
        prop_assume!(all.windows(2).all(|w| w[1] - w[0] > 0.2));
        let p = &Polynomial::from_real_roots(&r1) * &Polynomial::from_real_roots(&r2);
        let found = p.roots().unwrap();
        prop_assert_eq!(found.len(), all.len());
        for (f, e) in found.iter().zip(all.iter()) {
            prop_assert!((f.re - e).abs() < 1e-7 && f.im.abs() < 1e-7, "{:?} vs {}", f, e);
        }
    }

    #[test]
    fn pole_placement_hits_the_target(
        zeros in prop::collection::vec(-4.0..-0.5f64, 0..3),
        poles in prop::collection::vec(-4.0..4.0f64, 3),
        gain in 0.5..5.0f64,
        wn in 0.5..5.0f64,
    ) {
        // Plant N/D with real zeros and poles kept apart (coprime), a
        // compensator with integral action (F = s), Q = s Q' with deg Q' = 2
        // and deg P = deg D + deg F - 1 = 3 (the square case): the target is
        // ITAE of order deg D + deg Q = 6.
        let mut all: Vec<f64> = zeros.iter().chain(poles.iter()).copied().chain([0.0]).collect();
        all.sort_by(|a, b| a.partial_cmp(b).unwrap());
        prop_assume!(all.windows(2).all(|w| w[1] - w[0] > 0.3));
        let num = Polynomial::from_real_roots(&zeros).scale(gain);
        let den = Polynomial::from_real_roots(&poles);
        let nq = 2; // Q = s (s^2 + q1 s + q0), deg 3
        let ncl = 3 + 1 + nq;
        let target = Prototype::Itae(ncl).polynomial(wn).unwrap();
        let pp = PolePlacement {
            num: num.clone(), den: den.clone(), fixed: Polynomial::new(vec![0.0, 1.0]),
            free_den_degree: nq, num_degree: 3, target: target.clone(), free_roots: 0,
            feedback: Feedback::Negative, scale: wn,
        };
        let sol = pp.solve().unwrap();
        // Recompute the closed loop independently of the solver's own output.
        let cl = &(&den * &sol.den) + &(&num * &sol.num);
        prop_assert!(close_poly(&cl, &target, 1e-9), "{:?} vs {:?}", cl, target);
        prop_assert_eq!(sol.den.coeff(0), 0.0);
    }
}

/// The ITAE criterion `J = int_0^T t |1 - y(t)| dt` of the unit-step
/// response of `y = a0 / T(s)` (`T` monic, ascending `coeffs`, `a0` its
/// constant term), by RK4 on its controllable canonical form.
fn itae_of(coeffs: &[f64], horizon: f64) -> f64 {
    let n = coeffs.len() - 1;
    let h = 2e-3;
    let mut x = vec![0.0; n];
    let mut j = 0.0;
    let f = |x: &[f64]| -> Vec<f64> {
        // x_k' = x_{k+1}, x_{n-1}' = 1 - sum a_k x_k; y = a0 x_0.
        let mut d: Vec<f64> = x[1..].to_vec();
        d.push(1.0 - (0..n).map(|k| coeffs[k] * x[k]).sum::<f64>());
        d
    };
    let steps = (horizon / h) as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let e = (1.0 - coeffs[0] * x[0]).abs();
        j += h * t * e;
        let k1 = f(&x);
        let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        let k2 = f(&x2);
        let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        let k3 = f(&x3);
        let x4: Vec<f64> = (0..n).map(|i| x[i] + h * k3[i]).collect();
        let k4 = f(&x4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    j
}

/// The ITAE prototypes are what their name says, checked against the
/// criterion itself rather than a copy of the table: for orders 2 to 4 (the
/// study designs with ITAE-4), moving any one free coefficient by 5 % either
/// way lowers the criterion of the step response by at most 2 % (each is
/// within 2 % of a minimum along every axis), and moving it by 30 % raises
/// it by at least 15 %. A mistyped coefficient fails one of the two.
/// Measured: orders 3 and 4 are minima to 0.2 %; Graham and Lathrop's
/// order 2 (`s^2 + 1.4 s + 1`, damping 0.7) is 1.7 % above the minimum of
/// the criterion along its axis, at damping 0.75.
#[test]
fn itae_prototypes_minimise_the_itae_of_their_step_response() {
    for n in 2..=4 {
        let base = Prototype::Itae(n).normalised().unwrap(); // descending, monic
        let asc: Vec<f64> = base.iter().rev().copied().collect();
        let horizon = 12.0 + 4.0 * n as f64;
        let j0 = itae_of(&asc, horizon);
        let j_at = |k: usize, f: f64| {
            let mut c = asc.clone();
            c[k] *= f;
            itae_of(&c, horizon)
        };
        for k in 1..n {
            for f in [0.95, 1.05] {
                let j = j_at(k, f);
                assert!(
                    j0 <= 1.02 * j,
                    "ITAE-{n}: s^{k} times {f} gives J = {j}, {j0} at the table"
                );
            }
            for f in [0.7, 1.3] {
                let j = j_at(k, f);
                assert!(
                    j >= 1.15 * j0,
                    "ITAE-{n}: s^{k} times {f} gives J = {j}, {j0} at the table"
                );
            }
        }
        // With wn = 2 the coefficient of s^(n-k) scales as 2^k.
        let p = Prototype::Itae(n).polynomial(2.0).unwrap();
        for (k, c) in base.iter().enumerate() {
            assert_relative_eq!(p.coeff(n - k), c * 2f64.powi(k as i32), max_relative = 1e-14);
        }
    }
}

#[test]
fn butterworth_and_binomial() {
    let b2 = Prototype::Butterworth(2).polynomial(3.0).unwrap();
    assert_relative_eq!(b2.coeff(1), 2f64.sqrt() * 3.0, max_relative = 1e-12);
    assert_relative_eq!(b2.coeff(0), 9.0, max_relative = 1e-12);
    for r in Prototype::Butterworth(5)
        .polynomial(2.0)
        .unwrap()
        .roots()
        .unwrap()
    {
        assert_relative_eq!(r.norm(), 2.0, max_relative = 1e-9);
        assert!(r.re < 0.0);
    }
    let bin = Prototype::Binomial(3).polynomial(2.0).unwrap();
    assert_eq!(bin.coeffs(), &[8.0, 12.0, 6.0, 1.0]);
}

#[test]
fn sylvester_singular_cases_are_typed_errors() {
    // N and F share the root 0: s/(s^2 + 1) with integral action cannot
    // place the closed-loop root at the origin away.
    let pp = PolePlacement {
        num: Polynomial::new(vec![0.0, 1.0]),
        den: Polynomial::new(vec![1.0, 0.0, 1.0]),
        fixed: Polynomial::new(vec![0.0, 1.0]),
        free_den_degree: 1,
        num_degree: 2,
        target: Prototype::Itae(4).polynomial(1.0).unwrap(),
        free_roots: 0,
        feedback: Feedback::Negative,
        scale: 1.0,
    };
    assert!(
        matches!(pp.solve(), Err(DesignError::Singular { .. })),
        "{:?}",
        pp.solve()
    );
    // N and D share a root: (s+1)/((s+1)(s+2)).
    let pp2 = PolePlacement {
        num: Polynomial::from_real_roots(&[-1.0]),
        den: Polynomial::from_real_roots(&[-1.0, -2.0]),
        fixed: Polynomial::constant(1.0),
        free_den_degree: 1,
        num_degree: 1,
        target: Prototype::Itae(3).polynomial(1.0).unwrap(),
        free_roots: 0,
        feedback: Feedback::Negative,
        scale: 1.0,
    };
    assert!(matches!(pp2.solve(), Err(DesignError::Singular { .. })));
    // Degrees that do not add up.
    let mut pp3 = pp2.clone();
    pp3.num = Polynomial::constant(1.0);
    pp3.den = Polynomial::from_real_roots(&[-1.0, -2.0]);
    pp3.target = Prototype::Itae(4).polynomial(1.0).unwrap();
    assert!(matches!(pp3.solve(), Err(DesignError::Degrees { .. })));
}

#[test]
fn free_roots_and_least_squares() {
    // 1/(s (s + 1)): with Q = s + q0 and P = p0 the closed loop is of
    // order 3 with two unknowns; assign ITAE-2 and leave one root free.
    let pp = PolePlacement {
        num: Polynomial::constant(1.0),
        den: Polynomial::from_real_roots(&[0.0, -1.0]),
        fixed: Polynomial::constant(1.0),
        free_den_degree: 1,
        num_degree: 0,
        target: Prototype::Itae(2).polynomial(2.0).unwrap(),
        free_roots: 1,
        feedback: Feedback::Negative,
        scale: 2.0,
    };
    let sol = pp.solve().unwrap();
    let t = Prototype::Itae(2).polynomial(2.0).unwrap();
    let expect = &t * &sol.free;
    assert!(close_poly(&sol.closed_loop, &expect, 1e-10));
    assert!(sol.residual < 1e-12);
    // Over-determined: assign all three roots with only P = p0 and Q fixed
    // to s + 1 (no free denominator): 3 equations, 1 unknown.
    let ls = PolePlacement {
        fixed: Polynomial::new(vec![1.0, 1.0]),
        free_den_degree: 0,
        target: Prototype::Itae(3).polynomial(1.0).unwrap(),
        free_roots: 0,
        scale: 1.0,
        ..pp
    };
    let sol = ls.solve().unwrap();
    assert!(
        sol.residual > 1e-3,
        "an over-determined fit leaves a residual: {}",
        sol.residual
    );
}

#[test]
fn fixed_and_general_solvers_agree() {
    let num = [0.3, 2.5];
    let den = [0.4, -1.2, 0.8, 1.0];
    let target = Prototype::Itae(4).polynomial(3.0).unwrap();
    // The typed square problem of the same sizes: N1 = 3, NQ = 2, F = s.
    let (n3, d3) = (
        Vector3::new(num[0], num[1], 0.0),
        Vector3::new(den[0], den[1], den[2]),
    );
    let t4: [f64; 4] = target.coeffs()[..4].try_into().unwrap();
    let prob = SquareProblem::<3, 2, 1> {
        num: &n3,
        den: &d3,
        fixed: &[0.0],
        target: &t4,
        feedback: Feedback::Positive,
        scale: 3.0,
    };
    let (x, cond) = prob.solve::<5>(1e12).unwrap();
    let general = PolePlacement {
        num: Polynomial::new(num.to_vec()),
        den: Polynomial::new(den.to_vec()),
        fixed: Polynomial::new(vec![0.0, 1.0]),
        free_den_degree: 1,
        num_degree: 2,
        target: target.clone(),
        free_roots: 1,
        feedback: Feedback::Positive,
        scale: 3.0,
    }
    .solve()
    .unwrap();
    assert_relative_eq!(x[0], general.den.coeff(1), max_relative = 1e-10);
    for k in 0..3 {
        assert_relative_eq!(
            x[1 + k],
            general.num.coeff(k),
            max_relative = 1e-10,
            epsilon = 1e-12
        );
    }
    assert_relative_eq!(x[4], general.free.coeff(0), max_relative = 1e-10);
    assert_relative_eq!(cond, general.cond, max_relative = 1e-8);
    // Both solvers assemble `Problem`'s Sylvester system, so their agreement
    // would pass an assembly error: hold the typed solution to the
    // equation itself, multiplied out by the polynomial layer,
    // `D F Q' - N P = T R` (positive feedback), with `Q' = s + x0`,
    // `P = x1 + x2 s + x3 s^2`, `R = s + x4`, `F = s`.
    let p = |c: &[f64]| Polynomial::new(c.to_vec());
    let lhs = &(&(&p(&den) * &p(&[0.0, 1.0])) * &p(&[x[0], 1.0])) - &(&p(&num) * &p(&[x[1], x[2], x[3]]));
    let rhs = &target * &p(&[x[4], 1.0]);
    assert_eq!(lhs.coeffs().len(), rhs.coeffs().len());
    for (c, want) in lhs.coeffs().iter().zip(rhs.coeffs()) {
        assert_relative_eq!(*c, *want, max_relative = 1e-10, epsilon = 1e-9);
    }
    assert_eq!(rhs.coeffs()[5], 1.0, "monic");
}

#[test]
fn controllable_canonical_realisation_matches_the_transfer_function() {
    let tf = TransferFunction::new(
        Polynomial::from_descending(&[2.0, 3.0, 1.0]),
        Polynomial::from_descending(&[1.0, 0.5, 0.0]),
    )
    .unwrap();
    let ss = tf.controllable_canonical().unwrap();
    for w in [0.1, 1.0, 7.0] {
        let s = Complex::new(0.2, w);
        let a = tf.eval_complex(s);
        let b = ss.eval_complex(s).unwrap();
        assert_relative_eq!(a.re, b.re, max_relative = 1e-12);
        assert_relative_eq!(a.im, b.im, max_relative = 1e-12);
    }
    assert!(TransferFunction::new(
        Polynomial::from_descending(&[1.0, 0.0, 0.0]),
        Polynomial::from_descending(&[1.0, 1.0])
    )
    .unwrap()
    .controllable_canonical()
    .is_err());
    assert_eq!(tf.zeros().unwrap().len(), 2);
    assert_eq!(tf.poles().unwrap().len(), 2);
}

/// Exact solution of x' = A x by the matrix exponential of the damped
/// oscillator A = [[0, 1], [-w^2, -2 z w]] (closed form).
fn exact(t: f64, x0: Vector2<f64>) -> Vector2<f64> {
    let (w, z) = (2.0f64, 0.3f64);
    let wd = w * (1.0 - z * z).sqrt();
    let e = (-z * w * t).exp();
    let (s, c) = (wd * t).sin_cos();
    let a = Matrix2::new(c + z * w / wd * s, s / wd, -w * w / wd * s, c - z * w / wd * s) * e;
    a * x0
}

fn integrate<I: Integrator>(integ: I, h: f64) -> f64 {
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -4.0, -1.2);
    let f = FnDynamics(|_t: f64, x: &SVector<f64, 2>| a * x);
    let x0 = Vector2::new(1.0, 0.5);
    let n = (2.0 / h).round() as usize;
    let mut x = x0;
    let mut s = f.sample(0.0);
    for k in 0..n {
        let (x1, s1) = integ.step(&f, k as f64 * h, &s, &x, (k + 1) as f64 * h);
        x = x1;
        s = s1;
    }
    (x - exact(2.0, x0)).norm()
}

#[test]
fn rk4_is_fourth_order_and_euler_first_order() {
    let r4 = integrate(Rk4, 0.02) / integrate(Rk4, 0.01);
    assert!((r4 - 16.0).abs() < 1.0, "RK4 error ratio {r4}");
    let r1 = integrate(Euler, 0.002) / integrate(Euler, 0.001);
    assert!((r1 - 2.0).abs() < 0.1, "Euler error ratio {r1}");
}

/// Counts its samples: the integrators take one per distinct stage time.
struct Counted<'a> {
    samples: &'a std::cell::Cell<usize>,
}

impl Dynamics for Counted<'_> {
    type State = SVector<f64, 1>;
    type Sample = f64;
    fn sample(&self, t: f64) -> f64 {
        self.samples.set(self.samples.get() + 1);
        t
    }
    fn derivative(&self, t: &f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
        x * t.cos()
    }
}

#[test]
fn rk4_samples_twice_a_step_and_hands_on_the_end_sample() {
    let n = std::cell::Cell::new(0);
    let f = Counted { samples: &n };
    let mut s = f.sample(0.0);
    let mut x = SVector::<f64, 1>::new(1.0);
    let h = 0.01;
    for k in 0..300 {
        let (x1, s1) = Rk4.step(&f, k as f64 * h, &s, &x, (k + 1) as f64 * h);
        assert_eq!(s1, (k + 1) as f64 * h, "the end sample is the next start");
        x = x1;
        s = s1;
    }
    assert_eq!(n.get(), 1 + 2 * 300);
    // x' = x cos t: x = exp(sin t).
    assert!((x[0] - 3f64.sin().exp()).abs() < 1e-9, "{}", x[0]);
}

#[test]
fn spans_are_grids_and_bad_ones_are_typed_errors() {
    use vsc_core::sim::{Span, SpanError};
    let s = Span::new(0.0, 100.0, 1e-3).unwrap();
    assert_eq!(s.steps, 100_000);
    // t_k from k, never accumulated: within one ulp of the decimal time,
    // where 12 345 additions of h would have drifted by a hundred ulps.
    let exact = 12.345;
    assert!(
        (s.time(12_345) - exact).abs() <= exact * f64::EPSILON,
        "{}",
        s.time(12_345)
    );
    let summed = (0..12_345).fold(0.0, |t, _| t + 1e-3);
    assert!((summed - exact).abs() > 10.0 * exact * f64::EPSILON, "{summed}");
    assert_eq!(s.t_end(), 100.0);
    let s = Span::new(2.0, 3.0, 0.25).unwrap();
    assert_eq!((s.steps, s.time(4)), (4, 3.0));
    assert!(matches!(Span::new(0.0, 1.0, 0.0), Err(SpanError::Step { .. })));
    assert!(matches!(
        Span::new(0.0, 1.0, f64::NAN),
        Err(SpanError::Step { .. })
    ));
    assert!(matches!(
        Span::new(1.0, 0.0, 0.1),
        Err(SpanError::Interval { .. })
    ));
    assert!(matches!(
        Span::new(0.0, f64::INFINITY, 0.1),
        Err(SpanError::Interval { .. })
    ));
    assert!(matches!(
        Span::new(0.0, 1e6, 1e-9),
        Err(SpanError::TooLong { .. })
    ));
}

#[test]
fn uniform_series_clamps_and_interpolates() {
    use vsc_core::table::UniformSeries;
    let s = UniformSeries::new(1.0, 0.5, vec![0.0, 1.0, 4.0]).unwrap();
    for (t, v) in [
        (0.0, 0.0),
        (1.0, 0.0),
        (1.25, 0.5),
        (1.5, 1.0),
        (1.75, 2.5),
        (2.0, 4.0),
        (9.0, 4.0),
    ] {
        assert_eq!(s.eval(t), v, "t = {t}");
    }
    let (i, f) = s.locate(2.0);
    assert_eq!((i, f), (1, 1.0));
    assert_eq!(s.locate(f64::NAN).0, 0);
    assert!(UniformSeries::new(0.0, 0.1, vec![1.0]).is_err());
    assert!(UniformSeries::new(0.0, -0.1, vec![1.0, 2.0]).is_err());
}

proptest! {
    /// For any length, start, step and time (NaN, infinities and far outside
    /// the grid among them) the interval `locate` gives is in range with its
    /// fraction in `[0, 1]`, and `eval` is bit for bit that interval's step.
    #[test]
    fn uniform_series_locates_in_range_at_any_time(
        samples in proptest::collection::vec(-1e3f64..1e3, 2..40),
        t0 in -1e3f64..1e3,
        dt in 1e-3f64..10.0,
        t in prop_oneof![
            -1e6f64..1e6,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MAX),
            Just(-0.0),
        ],
    ) {
        use vsc_core::table::{Lerp, UniformSeries};
        let n = samples.len();
        let s = UniformSeries::new(t0, dt, samples).unwrap();
        let (i, f) = s.locate(t);
        prop_assert!(i + 1 < n, "i = {i} of {n} samples at t = {t}");
        prop_assert!((0.0..=1.0).contains(&f), "f = {f}");
        let (a, d) = s.interval(i);
        prop_assert_eq!(s.eval(t).to_bits(), a.step(d, f).to_bits());
    }
}

#[test]
fn a_snapshot_of_a_missing_column_names_it() {
    use vsc_core::sim::{MissingChannel, Recorder, SnapshotText};
    let mut r = Recorder::new(["t", "x0"], 1);
    r.push(&[0.0, 1.0]);
    let text = SnapshotText {
        digits: 3,
        floor: 1e-12,
        every: 1,
        columns: &["t", "q", "x0"],
    };
    let e = text.render(&r).unwrap_err();
    assert_eq!(e, MissingChannel { name: "q" });
    assert_eq!(e.to_string(), "no channel \"q\" in the trace");
    let ok = SnapshotText {
        columns: &["x0", "t"],
        ..text
    };
    assert_eq!(ok.render(&r).unwrap(), "x0 t\n1.00e0 0\n");
}

#[test]
fn a_schedule_of_regular_models_interpolates_every_block_entry_by_entry() {
    use vsc_core::plant::RegularModel;
    use vsc_core::table::UniformSeries;
    // Two models whose every entry differs, so that a block left out of
    // the blend (or blended with a wrong fraction) shows.
    let model = |k: f64| {
        let mut m = RegularModel::<2, 1>::zeros();
        m.a11 = Matrix2::new(1.0, 2.0, 3.0, 4.0) * k;
        m.a12 = SMatrix::<f64, 2, 1>::new(5.0, 6.0) * k;
        m.a21 = SMatrix::<f64, 1, 2>::new(7.0, 8.0) * k;
        m.a22[(0, 0)] = 9.0 * k;
        m.b2[(0, 0)] = 10.0 * k;
        m.c1 = Vector2::new(11.0, 12.0) * k;
        m.c2[0] = 13.0 * k;
        m
    };
    let (a, b) = (model(1.0), model(-3.0));
    let s = UniformSeries::new(2.0, 0.5, vec![a, b]).unwrap();
    assert_eq!(s.eval(2.0), a);
    assert_eq!(s.eval(2.5), b);
    assert_eq!(s.eval(-1.0), a, "held before the grid");
    assert_eq!(s.eval(7.0), b, "held after the grid");
    // A quarter of the way: every entry is 1 + 0.25 (-3 - 1) = 0 times its
    // base value, exactly; at 0.75, -2 times.
    assert_eq!(s.eval(2.125), model(0.0));
    assert_eq!(s.eval(2.375), model(-2.0));
}

#[test]
fn three_state_transfer_function_agrees_with_faddeev_leverrier() {
    use vsc_core::linalg::{siso_transfer, siso_transfer3, OutputRow};
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    for _ in 0..200 {
        let a = SMatrix::<f64, 3, 3>::from_fn(|_, _| rnd());
        let b = SVector::<f64, 3>::from_fn(|_, _| rnd());
        let c = SVector::<f64, 3>::from_fn(|_, _| rnd());
        let (n, d) = siso_transfer3(&a, &b, &c);
        let (nf, df) = siso_transfer(&a, &b, &c);
        for k in 0..3 {
            assert!((n[k] - nf[k]).abs() < 1e-12 * (1.0 + nf[k].abs()), "n{k}");
            assert!((d[k] - df[k]).abs() < 1e-12 * (1.0 + df[k].abs()), "d{k}");
        }
        // A unit row takes the fast path and gives the same transfer function.
        for k in 0..3 {
            let e = SVector::<f64, 3>::from_fn(|i, _| if i == k { 1.0 } else { 0.0 });
            assert_eq!(OutputRow::new(e).unit(), Some(k));
            let (nu, du) = siso_transfer3(&a, &b, &e);
            let (ng, dg) = siso_transfer(&a, &b, &e);
            for j in 0..3 {
                assert!((nu[j] - ng[j]).abs() < 1e-12 * (1.0 + ng[j].abs()));
                assert!((du[j] - dg[j]).abs() < 1e-12 * (1.0 + dg[j].abs()));
            }
        }
    }
    assert_eq!(OutputRow::new(SVector::<f64, 3>::new(0.0, 2.0, 0.0)).unit(), None);
}

/// Zero patterns of three-state models, declared to `siso_transfer3_zeros`.
mod zeros {
    use vsc_core::linalg::Zeros3;
    /// The launch vehicle's pitch plane (`vsc_plants::launch::PitchZeros`).
    pub struct Pitch;
    impl Zeros3 for Pitch {
        const A: [[bool; 3]; 3] = [[false, false, false], [false, false, true], [true, false, true]];
        const B: [bool; 3] = [false, false, true];
    }
    /// Controllable canonical form: `A = [0 1 0; 0 0 1; * * *]`, `b = e3`.
    pub struct Companion;
    impl Zeros3 for Companion {
        const A: [[bool; 3]; 3] = [[true, false, true], [true, true, false], [false, false, false]];
        const B: [bool; 3] = [true, true, false];
    }
    /// Upper triangular `A`, full `b`.
    pub struct Upper;
    impl Zeros3 for Upper {
        const A: [[bool; 3]; 3] = [[false, false, false], [true, false, false], [true, true, false]];
        const B: [bool; 3] = [false; 3];
    }
    /// Everything zero.
    pub struct All;
    impl Zeros3 for All {
        const A: [[bool; 3]; 3] = [[true; 3]; 3];
        const B: [bool; 3] = [true; 3];
    }
}

/// `siso_transfer3_zeros::<Z>` against the dense expansion: on models with
/// `Z`'s zeros the same values (`==`, so only a zero's sign may differ),
/// within 1e-12 of Faddeev-LeVerrier; on models that break `Z` (one declared
/// entry not zero) the dense bits exactly.
fn zeros_agree_with_the_dense_expansion<Z: vsc_core::linalg::Zeros3>(name: &str, seed: u64) {
    use vsc_core::linalg::{siso_transfer, siso_transfer3_row, siso_transfer3_zeros, OutputRow};
    let mut seed = seed;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    let declared: Vec<(usize, usize)> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .filter(|&(i, j)| Z::A[i][j])
        .collect();
    let rows = [
        SVector::<f64, 3>::new(1.0, 0.0, 0.0),
        SVector::<f64, 3>::new(0.0, 1.0, 0.0),
        SVector::<f64, 3>::new(0.0, 0.0, 1.0),
        SVector::<f64, 3>::new(0.5, -1.5, 2.0),
    ];
    let mut broken = 0;
    for case in 0..300 {
        let mut a = SMatrix::<f64, 3, 3>::from_fn(|i, j| if Z::A[i][j] { 0.0 } else { rnd() });
        let mut b = SVector::<f64, 3>::from_fn(|i, _| if Z::B[i] { 0.0 } else { rnd() });
        // Every third model breaks the pattern in one declared entry.
        let has_zeros = !declared.is_empty() || Z::B.contains(&true);
        let breaks = case % 3 == 2 && has_zeros;
        if breaks {
            let pick = case / 3;
            let nb = Z::B.iter().filter(|&&z| z).count();
            let k = pick % (declared.len() + nb);
            if k < declared.len() {
                a[declared[k]] = rnd();
            } else {
                let i = (0..3).filter(|&i| Z::B[i]).nth(k - declared.len()).unwrap();
                b[i] = rnd();
            }
            broken += 1;
        }
        for h in &rows {
            let out = OutputRow::new(*h);
            let (n, d) = siso_transfer3_zeros::<Z, f64>(&a, &b, &out);
            let (nd, dd) = siso_transfer3_row(&a, &b, &out);
            let (nf, df) = siso_transfer(&a, &b, h);
            for k in 0..3 {
                if breaks {
                    assert_eq!(
                        n[k].to_bits(),
                        nd[k].to_bits(),
                        "{name} case {case} n{k}: broken pattern"
                    );
                    assert_eq!(
                        d[k].to_bits(),
                        dd[k].to_bits(),
                        "{name} case {case} d{k}: broken pattern"
                    );
                } else {
                    assert_eq!(n[k], nd[k], "{name} case {case} n{k}");
                    assert_eq!(d[k], dd[k], "{name} case {case} d{k}");
                }
                assert!((n[k] - nf[k]).abs() < 1e-12 * (1.0 + nf[k].abs()), "{name} n{k}");
                assert!((d[k] - df[k]).abs() < 1e-12 * (1.0 + df[k].abs()), "{name} d{k}");
            }
        }
    }
    assert!(
        broken > 0 || declared.is_empty(),
        "{name}: no model broke the pattern"
    );
}

#[test]
fn declared_zeros_give_the_dense_transfer_function() {
    use vsc_core::linalg::{siso_transfer3_row, siso_transfer3_zeros, Dense, OutputRow};
    zeros_agree_with_the_dense_expansion::<zeros::Pitch>("pitch", 11);
    zeros_agree_with_the_dense_expansion::<zeros::Companion>("companion", 12);
    zeros_agree_with_the_dense_expansion::<zeros::Upper>("upper", 13);
    zeros_agree_with_the_dense_expansion::<zeros::All>("all", 14);
    zeros_agree_with_the_dense_expansion::<Dense>("dense", 15);
    // The controllable canonical form has the textbook transfer function
    // 1 / (s^3 + a2 s^2 + a1 s + a0) from b = e3 to x1 (and s, s^2 to x2, x3).
    let (a0, a1, a2) = (6.0, 11.0, 6.0);
    let a = SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -a0, -a1, -a2);
    let b = SVector::<f64, 3>::new(0.0, 0.0, 1.0);
    for (k, num) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        .iter()
        .enumerate()
    {
        let e = SVector::<f64, 3>::from_fn(|i, _| if i == k { 1.0 } else { 0.0 });
        let (n, d) = siso_transfer3_zeros::<zeros::Companion, f64>(&a, &b, &OutputRow::new(e));
        assert_eq!(&n, num, "x{}", k + 1);
        assert_eq!(d, [a0, a1, a2]);
    }
    // Left out means left out: an infinite partner of a declared zero makes
    // the dense expansion NaN, the declared one finite.
    let mut a = SMatrix::<f64, 3, 3>::new(-0.5, 0.2, 0.1, 0.3, -0.4, 0.0, 0.0, 1.0, 0.0);
    let b = SVector::<f64, 3>::new(0.1, 2.0, 0.0);
    let row = OutputRow::new(SVector::<f64, 3>::new(0.0, 0.0, 1.0));
    let (n, _) = siso_transfer3_zeros::<zeros::Pitch, f64>(&a, &b, &row);
    assert_eq!(n[1], 2.0, "n1 = b[1]");
    assert_eq!(n[0], 0.3 * 0.1 - (-0.5) * 2.0, "n0 = m10 b0 - m00 b1");
    a[(0, 2)] = f64::INFINITY;
    let (_, d_dense) = siso_transfer3_row(&a, &b, &row);
    let (_, d_zeros) = siso_transfer3_zeros::<zeros::Pitch, f64>(&a, &b, &row);
    assert!(d_dense[1].is_nan(), "dense: inf * 0 in d1");
    assert_eq!(d_zeros[1], -0.5 * -0.4 - 0.2 * 0.3);
}

#[test]
fn servo_augmented_form_has_the_actuator_in_its_matched_part() {
    use vsc_core::plant::{LinearModel, LinearPlant, RegularForm, ServoAugmented};
    #[derive(Debug)]
    struct P;
    impl LinearPlant<2, 1> for P {
        fn linear(&self, t: f64) -> LinearModel<2, 1> {
            LinearModel {
                a: Matrix2::new(0.0, 1.0, -t, -0.5),
                b: SVector::<f64, 2>::new(0.0, 3.0),
                c: SVector::<f64, 2>::new(0.1, 0.0),
            }
        }
    }
    let m = ServoAugmented::new(P, [0.25]).unwrap().model(2.0);
    assert_eq!(m.a11, Matrix2::new(0.0, 1.0, -2.0, -0.5));
    assert_eq!(m.a12, SVector::<f64, 2>::new(0.0, 3.0));
    assert_eq!((m.a22[0], m.b2[0]), (-4.0, 4.0));
    assert_eq!(m.a21, SMatrix::<f64, 1, 2>::zeros());
    assert_eq!(m.c1, SVector::<f64, 2>::new(0.1, 0.0));
    let e = ServoAugmented::new(P, [0.0]).unwrap_err();
    assert_eq!((e.channel, e.tau), (0, 0.0));
    assert!(e.to_string().contains("tau[0] = 0"));
}

#[test]
fn a_recording_takes_your_channel_names_and_writes_csv_that_reads_back_exactly() {
    use vsc_core::sim::{ChannelCount, Recorder};
    let mut r = Recorder::new(["t", "x0", "u0"], 2);
    r.push(&[0.0, 0.1, -0.0]);
    r.push(&[0.5, 1.0 / 3.0, f64::INFINITY]);
    assert_eq!(
        r.clone().renamed(["t_s", "x1_m"]).unwrap_err(),
        ChannelCount {
            given: 2,
            channels: 3
        }
    );
    let r = r.renamed(["t_s", "x1_m", "u_N"]).unwrap();
    assert_eq!(r.channel("x1_m").unwrap(), vec![0.1, 1.0 / 3.0]);
    let csv = r.to_csv();
    assert_eq!(csv.lines().next(), Some("t_s,x1_m,u_N"));
    assert_eq!(csv.lines().nth(1), Some("0.0,0.1,0.0"), "no negative zero");
    // Every value reads back to the same bits.
    let back: Vec<f64> = csv
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|f| f.parse().unwrap())
        .collect();
    assert_eq!(back, [0.5, 1.0 / 3.0, f64::INFINITY]);
}

#[test]
fn channels_are_dropped_from_every_row_in_order() {
    use vsc_core::sim::Recorder;
    let mut r = Recorder::new(["t", "x0", "x1", "x2", "u0"], 3);
    for k in 0..3 {
        let k = k as f64;
        r.push(&[k, 10.0 + k, 20.0 + k, 30.0 + k, 40.0 + k]);
    }
    let mut all = r.clone();
    all.retain_channels(|_, _| true);
    assert_eq!(all, r, "keeping every channel changes nothing");
    // By index and by name, as a block's idle states are dropped.
    r.retain_channels(|j, name| j != 1 && name != "x2");
    assert_eq!(r.names(), ["t", "x1", "u0"]);
    assert_eq!(r.len(), 3);
    assert_eq!(r.row(0), [0.0, 20.0, 40.0]);
    assert_eq!(r.row(2), [2.0, 22.0, 42.0]);
    assert_eq!(r.channel("u0").unwrap(), vec![40.0, 41.0, 42.0]);
    let mut none = r.clone();
    none.retain_channels(|_, _| false);
    assert!(none.names().is_empty() && none.is_empty());
}

/// A dispatch cap is one of its names, exactly; unset or empty is no cap;
/// anything else is an error naming the variable and the names.
#[test]
fn a_dispatch_cap_is_read_exactly_or_refused() {
    use vsc_core::sim::VectorUnit;
    // A variable of this test's own: the process environment is shared.
    let var = "VSC_CORE_TEST_DISPATCH_CAP";
    std::env::remove_var(var);
    assert_eq!(VectorUnit::cap_from_env(var), Ok(VectorUnit::Avx512));
    for (v, unit) in [
        ("", VectorUnit::Avx512),
        ("baseline", VectorUnit::Baseline),
        ("avx2", VectorUnit::Avx2),
        ("avx512", VectorUnit::Avx512),
    ] {
        std::env::set_var(var, v);
        assert_eq!(VectorUnit::cap_from_env(var), Ok(unit), "{v:?}");
        if !v.is_empty() {
            assert_eq!(unit.name(), v);
        }
    }
    for v in ["AVX2", "Baseline", " avx2", "avx", "avx512f"] {
        std::env::set_var(var, v);
        let e = VectorUnit::cap_from_env(var).unwrap_err();
        assert_eq!((e.var, e.value.as_str()), (var, v));
        let text = e.to_string();
        assert!(
            text.contains(var) && text.contains("baseline, avx2, avx512"),
            "{text}"
        );
    }
    std::env::remove_var(var);
}

/// The code a flight runs on is named in reports as the target feature
/// (`avx512f`, not the cap's `avx512`), or `scalar`; the scalar flight's
/// copy is never AVX-512 and the lanes' agree with the vector unit.
#[test]
fn the_code_a_flight_runs_on_is_named_by_its_target_feature() {
    use vsc_core::sim::{lanes_unit, simulate_unit, vector_unit, FlightCode, VectorUnit, VECTOR_CLONES};
    let names: Vec<String> = [
        FlightCode::Vector(VectorUnit::Baseline),
        FlightCode::Vector(VectorUnit::Avx2),
        FlightCode::Vector(VectorUnit::Avx512),
        FlightCode::Scalar,
    ]
    .iter()
    .map(|c| c.to_string())
    .collect();
    assert_eq!(names, ["baseline", "avx2", "avx512f", "scalar"]);
    assert!(simulate_unit() <= VectorUnit::Avx2);
    assert_eq!(
        simulate_unit() == VectorUnit::Avx2,
        vector_unit() >= VectorUnit::Avx2
    );
    match lanes_unit() {
        FlightCode::Scalar => assert!(VECTOR_CLONES && vector_unit() == VectorUnit::Baseline),
        FlightCode::Vector(u) => assert_eq!(u, vector_unit()),
    }
}

/// A set of poles is real only in conjugate pairs: each complex pole
/// without its conjugate is refused by name, a paired set (any order, real
/// poles among them) gives the product of its factors.
#[test]
fn poles_must_come_in_conjugate_pairs() {
    use vsc_core::design::real_polynomial;
    let c = |re: f64, im: f64| Complex::new(re, im);
    let p = real_polynomial(&[c(-1.0, 2.0), c(-3.0, 0.0), c(-1.0, -2.0)]).unwrap();
    // (s + 3)(s^2 + 2 s + 5) = s^3 + 5 s^2 + 11 s + 15
    assert_eq!(p.coeffs(), &[15.0, 11.0, 5.0, 1.0]);
    for bad in [
        vec![c(-1.0, 2.0), c(-2.0, 0.0)],
        vec![c(-1.0, 2.0), c(-1.0, 2.0)],
        vec![c(-1.0, 2.0), c(-1.0, -2.0), c(-5.0, 1.0), c(-5.0, 1.0)],
        vec![c(-1.0, 2.0), c(-1.0 + 1e-3, -2.0)],
    ] {
        match real_polynomial(&bad) {
            Err(DesignError::Unpaired { im, .. }) => assert!(im != 0.0),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    // Rounding of a computed pair is a pair.
    let z = c(-0.7, 1.3);
    let w = c(-0.7 * (1.0 + 1e-14), -1.3);
    assert!(real_polynomial(&[z, w]).is_ok());
}
