//! Integration tests of vsc-core: polynomial identities, prototypes, pole
//! placement and integrator convergence.

use approx::assert_relative_eq;
use nalgebra::{Complex, Matrix2, SMatrix, SVector, Vector2, Vector3};
use proptest::prelude::*;
use vsc_core::design::{DesignError, Feedback, PolePlacement, Prototype, SquareProblem};
use vsc_core::poly::{Polynomial, TransferFunction};
use vsc_core::sim::{Dynamics, Euler, FnDynamics, Integrator, Rk4};

mod linalg;
mod records;
mod sim;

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
