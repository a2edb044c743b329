//! Dual numbers: every rule against the analytic derivative, and the chain
//! rule of a composite against its central difference at random points.

use proptest::prelude::*;
use vsc_core::dual::Dual;
use vsc_core::scalar::Real;

type D = Dual<2>;

/// `x` seeded as partial 0 and `y` as partial 1.
fn xy(x: f64, y: f64) -> (D, D) {
    (Dual::seed(x, 0), Dual::seed(y, 1))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn each_rule_is_the_analytic_derivative() {
    let (x, y) = xy(0.7, -1.3);
    let (a, b) = (0.7f64, -1.3f64);
    let cases: [(&str, D, [f64; 2]); 12] = [
        ("x + y", x + y, [1.0, 1.0]),
        ("x - y", x - y, [1.0, -1.0]),
        ("x y", x * y, [b, a]),
        ("x / y", x / y, [1.0 / b, -a / (b * b)]),
        ("-x", -x, [-1.0, 0.0]),
        ("|y|", y.abs(), [0.0, -1.0]),
        ("sqrt x", x.sqrt(), [0.5 / a.sqrt(), 0.0]),
        ("sin x", x.sin(), [a.cos(), 0.0]),
        ("cos y", y.cos(), [0.0, -b.sin()]),
        ("tanh y", y.tanh(), [0.0, 1.0 - b.tanh().powi(2)]),
        ("exp x", x.exp(), [a.exp(), 0.0]),
        ("x^y", x.powf(y), [b * a.powf(b - 1.0), a.ln() * a.powf(b)]),
    ];
    for (name, d, want) in cases {
        for (k, (got, want)) in d.eps.iter().zip(want).enumerate() {
            assert!(close(*got, want, 1e-15), "{name}: d/d{k} {got} vs {want}");
        }
    }
    // Assignments are the operators.
    let mut z = x;
    z *= y;
    z += x;
    z -= y;
    z /= x;
    assert_eq!(z, (x * y + x - y) / x);
    // A constant exponent of a negative base: finite partials.
    let n = Dual::<1>::seed(-2.0, 0).powf(Dual::constant(3.0));
    assert_eq!((n.re, n.eps[0]), (-8.0, 12.0));
}

#[test]
fn comparisons_and_selections_look_at_the_value_and_keep_the_partials() {
    let (x, y) = xy(1.0, 2.0);
    assert!(x.lt(y) && x.le(y) && !x.gt(y) && y.ge(x));
    // The larger of the two, a whole dual.
    assert_eq!(D::select(x.lt(y), y, x), y);
    let c = x.clamp_to(D::from_f64(-0.5), D::from_f64(0.5));
    assert_eq!(c, D::constant(0.5));
    assert!(x.is_finite());
    let bad = Dual::<2> {
        re: 1.0,
        eps: [f64::NAN, 0.0],
    };
    assert!(!bad.is_finite());
    // One lane: the value; constants carry no partials.
    assert_eq!(x.lane(3), 1.0);
    assert_eq!(D::splat(4.0).eps, [0.0; 2]);
    assert_eq!(D::from_lanes(|i| i as f64 + 2.0), D::constant(2.0));
}

fn f(x: D, y: D) -> D {
    // Every rule once, in one composite.
    let u = (x * y).sin() + (x / (D::from_f64(2.0) + y * y)).tanh();
    let one = D::from_f64(1.0);
    u * (x * D::from_f64(0.3)).exp() - (y * y + one).sqrt() + (x * x + one).powf(y)
}

fn f64_f(x: f64, y: f64) -> f64 {
    f(Dual::constant(x), Dual::constant(y)).re
}

proptest! {
    #[test]
    fn the_chain_rule_agrees_with_central_differences(x in -2.0f64..2.0, y in -2.0f64..2.0) {
        let d = f(Dual::seed(x, 0), Dual::seed(y, 1));
        prop_assert_eq!(d.re.to_bits(), f64_f(x, y).to_bits());
        let h = 1e-5;
        let dx = (f64_f(x + h, y) - f64_f(x - h, y)) / (2.0 * h);
        let dy = (f64_f(x, y + h) - f64_f(x, y - h)) / (2.0 * h);
        // Truncation h^2 f''' / 6 and rounding u |f| / h: about 1e-9 here.
        prop_assert!(close(d.eps[0], dx, 1e-7), "d/dx {} vs {}", d.eps[0], dx);
        prop_assert!(close(d.eps[1], dy, 1e-7), "d/dy {} vs {}", d.eps[1], dy);
    }
}
