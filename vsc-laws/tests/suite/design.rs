//! The designer's contract: the closed loop a design places, the one order
//! of the unknowns, the square system checked at construction, and the
//! search for a good design (`CompensatorDesigner::first_good`).

use nalgebra::{Matrix3, Vector2, Vector3};
use vsc_core::design::{DesignError, Feedback, Prototype, SquareProblem};
use vsc_core::linalg::siso_transfer;
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::poly::Polynomial;
use vsc_laws::dsm::{ClosedFormDesigner, CompensatorDesigner, Design, FixedDesign, PolePlacementDesigner};

/// The launch vehicle's structure at lift-off-like values: h = e3,
/// b = (Zd, Md, 0), theta' = q.
fn model(mvz: f64) -> RegularModel<3, 1> {
    let mut m = RegularModel::<3, 1>::zeros();
    m.a11 = Matrix3::new(-0.01, 300.0, -9.0, mvz, -0.05, 0.0, 0.0, 1.0, 0.0);
    m.a12 = Vector3::new(15.0, 2.0, 0.0);
    m
}

fn h() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, 1.0)
}

/// The plant `N / D` of `m` as polynomials (D monic).
fn plant(m: &RegularModel<3, 1>) -> (Polynomial, Polynomial) {
    let (n, d) = siso_transfer(&m.a11, &m.a12.column(0).into_owned(), &h());
    let mut den = d.as_slice().to_vec();
    den.push(1.0);
    (Polynomial::new(n.as_slice().to_vec()), Polynomial::new(den))
}

#[test]
fn the_closed_loop_of_a_design_is_the_target_times_the_free_factor() {
    for (wn, mvz) in [(2.0, 0.002), (5.0, 0.004), (12.0, 0.0)] {
        let m = model(mvz);
        let t4 = Prototype::Itae(4).polynomial(wn).unwrap();
        let closed = ClosedFormDesigner::itae(h(), wn, f64::INFINITY).unwrap();
        let general: PolePlacementDesigner<3, 2> =
            PolePlacementDesigner::new(h(), [0.0], t4.coeffs(), wn, f64::INFINITY).unwrap();
        let (num, den) = plant(&m);
        for d in [closed.design(0.0, &m).unwrap(), general.design(0.0, &m).unwrap()] {
            // D Q - N P = T4 (s + p), coefficient by coefficient.
            let want = &t4 * &Polynomial::new(vec![d.free[0], 1.0]);
            let got = d.w.closed_loop(&num, &den);
            assert_eq!(got.coeffs().len(), want.coeffs().len());
            for (k, (g, w)) in got.coeffs().iter().zip(want.coeffs()).enumerate() {
                assert!(
                    (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                    "wn {wn}: s^{k}: {g} vs {w}"
                );
            }
        }
    }
}

#[test]
fn the_closed_form_unknowns_come_in_the_order_of_the_sylvester_system() {
    let m = model(0.003);
    let wn = 4.0;
    let closed = ClosedFormDesigner::itae(h(), wn, f64::INFINITY).unwrap();
    let sol = closed.solve(&closed.plant(&m).unwrap()).unwrap();
    // The general problem of the same design: its unknowns are the lower
    // coefficients of Q / s, then P ascending, then the free root.
    let (num, den) = plant(&m);
    let t4 = Prototype::Itae(4).polynomial(wn).unwrap();
    let c = |p: &Polynomial, k: usize| p.coeffs().get(k).copied().unwrap_or(0.0);
    let (n3, d3) = (
        Vector3::new(c(&num, 0), c(&num, 1), c(&num, 2)),
        Vector3::new(c(&den, 0), c(&den, 1), c(&den, 2)),
    );
    let t: [f64; 4] = t4.coeffs()[..4].try_into().unwrap();
    let problem = SquareProblem::<3, 2, 1> {
        num: &n3,
        den: &d3,
        fixed: &[0.0],
        target: &t,
        feedback: Feedback::Positive,
        scale: wn,
    };
    let (x, _) = problem.solve::<5>(f64::INFINITY).unwrap();
    for k in 0..5 {
        assert!(
            (sol[k] - x[k]).abs() <= 1e-8 * x[k].abs().max(1.0),
            "unknown {k}: closed form {} vs Sylvester {}",
            sol[k],
            x[k]
        );
    }
    // And the design names them: W's indices [a1, a2, a3, b2] and p.
    let d: Design<2> = closed.design(0.0, &m).unwrap();
    let [a1, a2, a3, b2] = d.w.indices();
    let named = [b2, a3, a2, a1, d.free[0]];
    for k in 0..5 {
        assert!((named[k] - sol[k]).abs() <= 1e-12 * sol[k].abs().max(1.0));
    }
}

#[test]
fn the_sizes_are_the_types_and_a_target_of_another_order_is_refused() {
    // The free roots and the target's order follow from N1, NQ and deg F
    // (R = N1 + DF - NQ - 1, deg T = 2 NQ + 1 - DF); sizes that do not
    // square the system do not compile (the compile_fail doctests of
    // PolePlacementDesigner and vsc_core::design::square).
    assert_eq!(PolePlacementDesigner::<3, 2>::FREE_ROOTS, 1);
    assert_eq!(PolePlacementDesigner::<3, 2>::TARGET_ORDER, 4);
    assert_eq!(PolePlacementDesigner::<3, 3>::FREE_ROOTS, 0);
    assert_eq!(PolePlacementDesigner::<3, 3>::TARGET_ORDER, 6);
    assert_eq!(PolePlacementDesigner::<3, 2, 0>::FREE_ROOTS, 0);
    assert_eq!(PolePlacementDesigner::<3, 2, 0>::TARGET_ORDER, 5);
    assert_eq!(PolePlacementDesigner::<2, 2, 2>::FREE_ROOTS, 1);
    // N1 = 3, NQ = 3 with an integrator needs a sixth-order target: a fifth
    // is refused, naming both orders.
    let t5 = Prototype::Itae(5).polynomial(3.0).unwrap();
    let e = PolePlacementDesigner::<3, 3>::new(h(), [0.0], t5.coeffs(), 3.0, 1e8).unwrap_err();
    assert_eq!(e, DesignError::TargetOrder { order: 5, needed: 6 });
    assert!(
        e.to_string().contains("order 5") && e.to_string().contains("order 6"),
        "{e}"
    );
    // Without the integrator (DF = 0) a second-order plant takes NQ = 1 and
    // a third-order target (NQ = 2 with DF = 0 leaves R < 0: no compile); a
    // fourth-order target is refused, an empty one too.
    let t4 = Prototype::Itae(4).polynomial(3.0).unwrap();
    let e =
        PolePlacementDesigner::<2, 1, 0>::new(Vector2::new(1.0, 0.0), [], t4.coeffs(), 3.0, 1e8).unwrap_err();
    assert_eq!(e, DesignError::TargetOrder { order: 4, needed: 3 });
    let e = PolePlacementDesigner::<2, 1, 0>::new(Vector2::new(1.0, 0.0), [], &[], 3.0, 1e8).unwrap_err();
    assert_eq!(e, DesignError::TargetOrder { order: 0, needed: 3 });
    // The square ones build, and place their poles: the closed loop of the
    // plain NQ = 1 design on the double integrator is the target.
    let t3 = Prototype::Itae(3).polynomial(3.0).unwrap();
    let plain =
        PolePlacementDesigner::<2, 1, 0>::new(Vector2::new(1.0, 0.0), [], t3.coeffs(), 3.0, 1e8).unwrap();
    // A chain of integrators, x1 = (y, y'), x2 = y'': G = y/x2 = 1/s^2.
    let mut di = RegularModel::<2, 1>::zeros();
    di.a11 = nalgebra::Matrix2::new(0.0, 1.0, 0.0, 0.0);
    di.a12 = nalgebra::Matrix2x1::new(0.0, 1.0);
    let d = plain.design(0.0, &di).unwrap();
    let cl =
        d.w.closed_loop(&Polynomial::new(vec![1.0]), &Polynomial::new(vec![0.0, 0.0, 1.0]));
    let cl: Vec<f64> = (0..4).map(|k| cl.coeff(k)).collect();
    for k in 0..4 {
        assert!(
            (cl[k] - t3.coeff(k)).abs() <= 1e-9 * t3.coeff(k).abs().max(1.0),
            "{k}: {cl:?} vs {t3:?}"
        );
    }
}

#[test]
fn the_first_good_design_is_found_and_a_failed_search_says_why() {
    // A schedule whose design is singular before t = 2.25 s.
    let plant = vsc_plants::ltv::ScheduledPlant::undisturbed(|t: f64| {
        let mut m = model(0.002);
        // No input gain to speak of before 2.25 s: the design system's
        // plant columns vanish and it is refused as singular.
        let g = if t < 2.25 { 1e-12 } else { 1.0 };
        m.a12 *= g;
        m
    });
    let closed = ClosedFormDesigner::itae(h(), 3.0, 1e6).unwrap();
    let (t, d) = closed
        .first_good(&plant, (0..10).map(|k| k as f64 * 0.5))
        .unwrap();
    assert_eq!(t, 2.5, "the first instant with a good design");
    assert_eq!(d, closed.design(2.5, &plant.model(2.5)).unwrap());
    // Searching back from 4 s gives 4 s itself; from 2 s down, none: the
    // error is the one at the first instant tried (2 s).
    let (t, _) = closed.first_good(&plant, [4.0, 3.5]).unwrap();
    assert_eq!(t, 4.0);
    let e = closed.first_good(&plant, [2.0, 1.0, 0.0]).unwrap_err();
    assert_eq!(e, closed.design(2.0, &plant.model(2.0)).unwrap_err());
    // No instant, no designer: named, not a "degrees" sentinel.
    assert_eq!(closed.first_good(&plant, []).unwrap_err(), DesignError::NoInstant);
    let fixed: Result<(f64, Design<2>), _> =
        CompensatorDesigner::<3, 2>::first_good(&FixedDesign, &plant, [0.0]);
    assert_eq!(fixed.unwrap_err(), DesignError::NoDesigner);
}

#[test]
fn a_bad_grid_of_a_condition_table_names_its_numbers() {
    let closed = ClosedFormDesigner::itae(h(), 3.0, 1e6).unwrap();
    let plant = vsc_plants::ltv::ScheduledPlant::undisturbed(|_t: f64| model(0.002));
    let e = closed.tabulate(&plant, 1.0, 0.5, 0.1).unwrap_err();
    assert_eq!(
        e,
        DesignError::BadGrid {
            t0: 1.0,
            t1: 0.5,
            dt: 0.1
        }
    );
}

#[test]
fn the_builder_names_the_parameters_and_makes_the_positional_designer() {
    let wn = 3.0;
    let t4 = Prototype::Itae(4).polynomial(wn).unwrap();
    let positional: PolePlacementDesigner<3, 2> =
        PolePlacementDesigner::new(h(), [0.0], t4.coeffs(), wn, 1e6).unwrap();
    let named = PolePlacementDesigner::<3, 2>::builder(h())
        .integral_action()
        .prototype(Prototype::Itae(4), wn)
        .max_cond(1e6)
        .build()
        .unwrap();
    assert_eq!(named, positional);
    let given = PolePlacementDesigner::<3, 2>::builder(h())
        .fixed_factor([0.0])
        .target(t4.coeffs(), wn)
        .max_cond(1e6)
        .build()
        .unwrap();
    assert_eq!(given, positional);
    // The defaults: F = s^DF (here DF = 0: F = 1, no free roots), max_cond 1e8.
    let t5 = Prototype::Butterworth(5).polynomial(wn).unwrap();
    let plain = PolePlacementDesigner::<3, 2, 0>::builder(h())
        .prototype(Prototype::Butterworth(5), wn)
        .build()
        .unwrap();
    assert_eq!(
        plain,
        PolePlacementDesigner::new(h(), [], t5.coeffs(), wn, 1e8).unwrap()
    );
    // And the design is the same design.
    let m = model(0.002);
    assert_eq!(
        named.design(0.0, &m).unwrap(),
        positional.design(0.0, &m).unwrap()
    );
}

#[test]
fn the_builder_refuses_what_new_refuses_and_a_missing_target() {
    let b = || PolePlacementDesigner::<3, 2>::builder(h()).integral_action();
    assert!(matches!(b().build(), Err(DesignError::Degrees { reason }) if reason.contains("no target")));
    // N1 = 3, NQ = 2, F = s: one free root and an ITAE-4 target; ITAE-5 is
    // refused, naming the order it needs.
    assert_eq!(
        b().prototype(Prototype::Itae(5), 2.0).build().unwrap_err(),
        DesignError::TargetOrder { order: 5, needed: 4 }
    );
    assert!(matches!(
        b().prototype(Prototype::Itae(4), f64::NAN).build(),
        Err(DesignError::BadFrequency { .. })
    ));
    assert!(matches!(
        b().target(&[1.0; 30], 2.0).build(),
        Err(DesignError::TargetOrder { order: 29, needed: 4 })
    ));
    assert!(matches!(
        b().target(&[1.0, 2.0, 3.0, 4.0, 1.0], 0.0).build(),
        Err(DesignError::BadFrequency { .. })
    ));
    assert!(b().target(&[1.0, 2.0, 3.0, 4.0, 1.0], 2.0).build().is_ok());
}
