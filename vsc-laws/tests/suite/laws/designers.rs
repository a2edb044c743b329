//! The designers on catalogue plants: the polynomial gains, the compensator
//! against its transfer function, the on-line design's holds, the closed-form
//! designer against the general Sylvester solver, the tabulated conditioning.

use super::*;

#[test]
fn polynomial_gains_are_binomial() {
    assert_eq!(polynomial_gains::<4>(2.0), [8.0, 12.0, 6.0, 1.0]);
    let m = ErrorManifold::<2>::from_lambda(3.0);
    assert_eq!(m.sigma(&[1.0, 2.0]), 5.0);
}

/// `C (sI - A)^{-1} B + D` of the realisation, its matrices read off the
/// per-step functions (which are linear in `z` and `e`).
fn realised<const NQ: usize>(w: &Compensator<NQ>, s: Complex<f64>) -> Complex<f64> {
    let z0 = SVector::<f64, NQ>::zeros();
    let unit = |j: usize| SVector::<f64, NQ>::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
    let a = SMatrix::<f64, NQ, NQ>::from_fn(|i, j| w.state_derivative(&unit(j), 0.0)[i]);
    let b = w.state_derivative(&z0, 1.0);
    let c = SVector::<f64, NQ>::from_fn(|j, _| w.output(&unit(j), 0.0));
    let d = w.output(&z0, 1.0);
    let m = nalgebra::DMatrix::<Complex<f64>>::from_fn(NQ, NQ, |i, j| {
        let id = if i == j { s } else { Complex::new(0.0, 0.0) };
        id - Complex::new(a[(i, j)], 0.0)
    });
    let rhs = nalgebra::DVector::<Complex<f64>>::from_fn(NQ, |i, _| Complex::new(b[i], 0.0));
    let x = m.lu().solve(&rhs).expect("s is not a pole");
    (0..NQ).map(|i| x[i] * c[i]).sum::<Complex<f64>>() + d
}

#[test]
fn compensator_realises_its_transfer_function_at_every_frequency() {
    // W = (2 s^2 + 3 s + 5)/(s^2 + 4 s): d = 2, c = [5, 3 - 8].
    let w = Compensator::<2>::from_polynomials(&[5.0, 3.0, 2.0], &[0.0, 4.0, 1.0]).unwrap();
    assert_eq!((w.d, w.c, w.den), (2.0, [5.0, -5.0], [0.0, 4.0]));
    // A third-order one with a full numerator.
    let w3 = Compensator::<3>::from_polynomials(&[1.0, -2.0, 0.5, 3.0], &[6.0, 11.0, 6.0, 1.0]).unwrap();
    for omega in [0.01, 0.3, 1.0, 2.0, 7.5, 40.0, 1e3] {
        let s = Complex::new(0.0, omega);
        // Independent: the polynomials evaluated directly.
        let direct = (Complex::new(5.0, 0.0) + s * 3.0 + s * s * 2.0) / (s * 4.0 + s * s);
        let r = realised(&w, s);
        assert!(
            (r - direct).norm() <= 1e-12 * direct.norm(),
            "w = {omega}: {r} vs {direct}"
        );
        assert!((w.transfer(s) - direct).norm() <= 1e-12 * direct.norm());
        let direct3 = (Complex::new(1.0, 0.0) - s * 2.0 + s * s * 0.5 + s * s * s * 3.0)
            / (Complex::new(6.0, 0.0) + s * 11.0 + s * s * 6.0 + s * s * s);
        let r3 = realised(&w3, s);
        assert!(
            (r3 - direct3).norm() <= 1e-12 * direct3.norm(),
            "w = {omega}: {r3} vs {direct3}"
        );
    }
    // The paper's indices round-trip.
    let idx = [1.5, -2.0, 0.25, 3.0];
    let back = Compensator::<2>::from_indices(idx).indices();
    for (a, b) in idx.iter().zip(back) {
        assert_relative_eq!(*a, b, max_relative = 1e-15);
    }
    assert!(Compensator::<2>::from_polynomials(&[f64::NAN], &[0.0, 4.0, 1.0]).is_none());
}

#[test]
fn online_design_holds_and_counts() {
    let d0 = Design {
        w: Compensator::<1> {
            den: [0.0],
            c: [1.0],
            d: 1.0,
        },
        free: [0.0; 4],
        cond: 1.0,
    };
    let mut od = OnlineDesign::new(d0);
    assert!(od.offer(Err(DesignError::Singular { cond: f64::INFINITY })));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let d = Design {
            w: Compensator::<1> {
                den: [bad],
                c: [1.0],
                d: 1.0,
            },
            ..d0
        };
        assert!(od.offer(Ok(d)));
    }
    assert_eq!((od.held_steps, od.attempts), (4, 4));
    assert_eq!(od.current, d0);
    let good = Design { cond: 2.0, ..d0 };
    assert!(!od.offer(Ok(good)));
    assert_eq!(od.current, good);
}

/// A frozen 3-state model `x1' = A x1 + b x2` with output `h`.
pub(super) fn model3(a: Matrix3<f64>, b: Vector3<f64>) -> RegularModel<3, 1> {
    let mut m = RegularModel::<3, 1>::zeros();
    m.a11 = a;
    m.a12 = b;
    m
}

fn general_designer(h: Vector3<f64>, wn: f64) -> PolePlacementDesigner<3, 2> {
    let t4 = Prototype::Itae(4).polynomial(wn).unwrap();
    PolePlacementDesigner::new(h, [0.0], t4.coeffs(), wn, f64::INFINITY).unwrap()
}

fn check_closed_form_equals_general(a: Matrix3<f64>, b: Vector3<f64>, h: Vector3<f64>, wn: f64) {
    let m = model3(a, b);
    let closed = ClosedFormDesigner::itae(h, wn, f64::INFINITY).unwrap();
    let general = general_designer(h, wn);
    if let Err(DesignError::Inaccurate { ratio, limit }) = closed.design(0.0, &m) {
        // A plant of small high-frequency gain: the closed form refuses it
        // (its ratio past the limit), and the general designer is the one.
        let plant = closed.plant(&m).unwrap();
        assert!(
            !closed.closed_form_is_accurate(&plant) && ratio > limit,
            "{ratio} {limit}"
        );
        return;
    }
    let (Ok(c), Ok(g)) = (closed.design(0.0, &m), general.design(0.0, &m)) else {
        // Both must refuse together (a singular system).
        assert_eq!(closed.design(0.0, &m).is_ok(), general.design(0.0, &m).is_ok());
        return;
    };
    let (ci, gi) = (c.w.indices(), g.w.indices());
    for k in 0..4 {
        assert!(
            (ci[k] - gi[k]).abs() <= 1e-7 * gi[k].abs().max(1.0),
            "index {k}: closed form {} vs Sylvester {}",
            ci[k],
            gi[k]
        );
    }
    assert!((c.free[0] - g.free[0]).abs() <= 1e-7 * g.free[0].abs().max(1.0));
    assert!(
        (c.cond - g.cond).abs() <= 1e-6 * g.cond,
        "cond {} vs {}",
        c.cond,
        g.cond
    );
    // The cheap estimate is a lower bound of the exact condition number.
    let est = closed
        .clone()
        .with_conditioning(EstimatedCondition)
        .design(0.0, &m)
        .unwrap();
    assert!(
        est.cond <= c.cond * (1.0 + 1e-9),
        "estimate {} > exact {}",
        est.cond,
        c.cond
    );
    assert!(est.cond >= 1.0);
}

#[test]
fn a_plant_of_small_high_frequency_gain_is_refused_by_the_closed_form_and_designed_by_the_general_one() {
    // A case proptest found: n1 = h^T A b = -1.87e-4 against n0 = -0.96,
    // so n0 / (n1 wn) = 1e4 at wn = 0.5. The closed form's
    // back-substitution through n1 gave a3 = -0.2890625 where the
    // Sylvester solve (normalised condition number 163) gives -0.28886.
    let a = [
        -1.396144071259166,
        0.8672057972655012,
        -0.3802107776730366,
        1.4154247818657713,
        2.5166226199573374,
        -2.232848090755495,
        1.4510509717931959,
        -1.4715693591887684,
        1.5567660006825366,
    ];
    let b = Vector3::new(-0.05759769154832944, -0.6385529501267482, -1.3055315160340262);
    let h0 = Vector3::new(-0.6958202741830843, 0.3550933538078843, 0.681846892165241);
    let h = h0 - b * (h0.dot(&b) / b.dot(&b));
    let m = model3(Matrix3::from_row_slice(&a), b);
    let closed = ClosedFormDesigner::itae(h, 0.5, f64::INFINITY).unwrap();
    let plant = closed.plant(&m).unwrap();
    assert!(!closed.closed_form_is_accurate(&plant), "{plant:?}");
    match closed.design(0.0, &m) {
        Err(e @ DesignError::Inaccurate { ratio, limit }) => {
            assert!(
                (ratio - 1.03e4).abs() < 100.0 && limit == 100.0,
                "{ratio} {limit}"
            );
            assert!(e.to_string().contains("pole-placement designer"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // What the closed form would give is off in the fourth digit.
    let raw = closed.solve(&plant).unwrap();
    let g = general_designer(h, 0.5).design(0.0, &m).unwrap();
    let gi = g.w.indices();
    assert!((raw[1] - gi[2]).abs() > 1e-4, "a3: {raw:?} {gi:?}");
    // The general design meets the design equation D (s^2 + b2 s) -
    // N (a1 s^2 + a2 s + a3) = T4 (s + p), multiplied out here.
    let [a1, a2, a3, b2] = gi;
    let p = g.free[0];
    let ([n0, n1], [d0, d1, d2]) = (plant.num, plant.den);
    let t = Prototype::Itae(4).polynomial(0.5).unwrap();
    let t = t.coeffs();
    let lhs = [
        0.0 - n0 * a3,
        d0 * b2 - n0 * a2 - n1 * a3,
        d0 + d1 * b2 - n0 * a1 - n1 * a2,
        d1 + d2 * b2 - n1 * a1,
        d2 + b2,
    ];
    let rhs = [
        t[0] * p,
        t[0] + t[1] * p,
        t[1] + t[2] * p,
        t[2] + t[3] * p,
        t[3] + p,
    ];
    for k in 0..5 {
        assert!(
            (lhs[k] - rhs[k]).abs() <= 1e-9 * (1.0 + rhs[k].abs()),
            "s^{k}: {} vs {}",
            lhs[k],
            rhs[k]
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn closed_form_designer_equals_the_general_sylvester_solver(
        a in prop::array::uniform9(-3.0..3.0f64),
        b in prop::array::uniform3(-2.0..2.0f64),
        hr in prop::array::uniform3(-1.0..1.0f64),
        wn in 0.5..20.0f64,
    ) {
        let b = Vector3::from(b);
        prop_assume!(b.norm() > 0.3);
        // h orthogonal to b: relative degree two.
        let h0 = Vector3::from(hr);
        let h = h0 - b * (h0.dot(&b) / b.dot(&b));
        prop_assume!(h.norm() > 0.3);
        check_closed_form_equals_general(Matrix3::from_row_slice(&a), b, h, wn);
    }
}

#[test]
fn closed_form_designer_on_unit_output_rows_and_structured_plants() {
    // The launch vehicle's structure: h = e3, b = (Zd, Md, 0), theta' = q.
    for (zv, zq, zt, mvz, mq, zd, md) in [
        (-0.01, 300.0, -9.0, 0.002, -0.05, 15.0, 2.0),
        (0.0, 0.0, -9.8, 0.0, -0.3, 16.0, 1.2),
        (-0.03, 900.0, -6.0, 0.004, -0.1, 20.0, 4.0),
    ] {
        let a = Matrix3::new(zv, zq, zt, mvz, mq, 0.0, 0.0, 1.0, 0.0);
        for wn in [1.0, 5.0, 20.0] {
            check_closed_form_equals_general(a, Vector3::new(zd, md, 0.0), Vector3::new(0.0, 0.0, 1.0), wn);
        }
    }
    // Relative degree one does not fit the closed form.
    let m = model3(Matrix3::identity(), Vector3::new(1.0, 0.0, 0.0));
    let closed = ClosedFormDesigner::itae(Vector3::new(1.0, 0.0, 0.0), 2.0, 1e8).unwrap();
    assert!(matches!(closed.design(0.0, &m), Err(DesignError::Degrees { .. })));
}

#[test]
fn tabulated_conditioning_is_exact_on_its_grid() {
    // A slowly varying plant: the table holds the exact value at its points.
    let plant = ScheduledPlant::undisturbed(|t: f64| {
        model3(
            Matrix3::new(
                -0.02,
                300.0 + t,
                -9.0,
                0.002 + 1e-4 * t,
                -0.05,
                0.0,
                0.0,
                1.0,
                0.0,
            ),
            Vector3::new(15.0, 2.0 + 0.01 * t, 0.0),
        )
    });
    let exact = ClosedFormDesigner::itae(Vector3::new(0.0, 0.0, 1.0), 5.0, 1e8).unwrap();
    let table = exact.tabulate(&plant, 0.0, 10.0, 0.5).unwrap();
    let tabulated = exact.clone().with_conditioning(table);
    for k in 0..=20 {
        let t = 0.5 * k as f64;
        let m = plant.model(t);
        let (e, c) = (exact.design(t, &m).unwrap(), tabulated.design(t, &m).unwrap());
        assert_relative_eq!(e.cond, c.cond, max_relative = 1e-12);
        assert_eq!(e.w, c.w);
        // Between the points the interpolated value stays near the exact one.
        let tm = t + 0.25;
        let (em, cm) = (
            exact.design(tm, &plant.model(tm)).unwrap(),
            tabulated.design(tm, &plant.model(tm)).unwrap(),
        );
        assert!(
            (em.cond - cm.cond).abs() < 0.05 * em.cond,
            "t = {tm}: {} vs {}",
            em.cond,
            cm.cond
        );
    }
    let _ = ExactCondition;
}
