//! Integration tests of vsc-laws on catalogue plants, flown through the
//! framework's closed loop.
//!
//! The per-step path is checked for allocations with a counting global
//! allocator (one per test binary, so this file holds every test that needs
//! it).

use approx::assert_relative_eq;
use nalgebra::{Complex, Matrix1, Matrix2, Matrix3, SMatrix, SVector, Vector1, Vector2, Vector3};
use proptest::prelude::*;
use vsc_core::blocks::PassThrough;
use vsc_core::controller::{SmcController, Split};
use vsc_core::design::{DesignError, Prototype};
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::{Regulation, SlidingManifold};
use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
use vsc_core::reaching::ReachingLaw;
use vsc_core::sim::{simulate, simulate_inlined, simulate_unit, ClosedLoop, Flow, Rk4, Span};
use vsc_laws::csm::{polynomial_gains, ErrorManifold, RegularManifold};
use vsc_laws::dsm::{
    ClosedFormDesigner, Compensator, CompensatorDesigner, Design, DynamicManifold, EstimatedCondition,
    ExactCondition, OnlineDesign, PolePlacementDesigner,
};
use vsc_laws::reaching::{
    ConstantProportional, Exponential, PowerRate, ReachingBound, Saturation, Sign, Smooth, SuperTwisting,
};
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::ltv::ScheduledPlant;
use vsc_plants::signal::{Pulse, Signal};

use vsc_core::testing::allocations;

const H: f64 = 1e-3;

type V1 = SVector<f64, 1>;
type Truth = RegularPlant<DoubleIntegrator, 1, 1>;
type Loop<C> = FeedbackLoop<Truth, PassThrough<V1>, PassThrough<SVector<f64, 2>>, C>;
type Csm<L> = SmcController<DoubleIntegrator, Split, RegularManifold<Regulation, 1, 1>, L, 1, 1>;

/// `sigma = lambda x1 + x2` on the double integrator `plant` (the controller
/// designs on the undisturbed one).
fn csm_loop<L: ReachingLaw + Clone>(plant: DoubleIntegrator, lambda: f64, law: L) -> Loop<Csm<L>> {
    let manifold = RegularManifold::new(Matrix1::new(lambda), Regulation);
    FeedbackLoop::new(
        RegularPlant::new(plant),
        SmcController::new(DoubleIntegrator::default(), manifold, law),
    )
}

/// Flies `sys` from `x0` for `t_end` s at step `H`, showing each step.
fn run<L: ClosedLoop>(
    sys: &mut L,
    x0: L::State,
    t_end: f64,
    mut each: impl FnMut(f64, &L::State, &L::Control),
) -> L::State {
    let span = Span::new(0.0, t_end, H).unwrap();
    simulate(sys, &Rk4, x0, &span, |st| {
        each(st.t, st.x, st.u);
        Flow::Continue
    })
    .x
}

fn dsm_designer(wn: f64) -> PolePlacementDesigner<1, 1> {
    let target = Prototype::Itae(2).polynomial(wn).unwrap();
    PolePlacementDesigner::new(Vector1::new(1.0), [0.0], target.coeffs(), wn, 1e8).unwrap()
}

fn step(value: f64) -> Signal {
    Signal::pulse(Pulse::step_from(value, 0.0))
}

#[test]
fn csm_leaves_the_hand_derived_error_and_dsm_removes_it() {
    // x1' = x2 + F1, x2' = u with F1 = 0.5 (unmatched) from t = 0.
    let f1 = 0.5;
    let plant = DoubleIntegrator {
        f1: step(f1),
        f2: Signal::zero(),
    };
    let (lambda, rho, eps) = (2.0, 2.0, 0.01);
    // rho must exceed lambda F1 = 1 for the layer to be reached.
    // CSM sigma = lambda x1 + x2 with the equivalent control from the model
    // (which does not know F1): sigma' = lambda F1 - rho sigma/eps in the
    // layer, so sigma -> lambda F1 eps / rho and, on it, x1 -> (F1 + sigma)/lambda.
    let mut csm = csm_loop(plant, lambda, Saturation { rho, eps });
    let x = run(&mut csm, SVector::<f64, 2>::new(0.3, 0.0), 30.0, |_, _, _| {});
    let expect = f1 / lambda * (1.0 + lambda * eps / rho);
    assert_relative_eq!(x[0], expect, max_relative = 1e-6);
    // DSM with W = P/s placed at ITAE-2 (wn = 2): integral action.
    let manifold = DynamicManifold::new(
        Vector1::new(1.0),
        Regulation,
        dsm_designer(2.0),
        &DoubleIntegrator::default().model(0.0),
    )
    .unwrap();
    let mut dsm = FeedbackLoop::new(
        RegularPlant::new(plant),
        SmcController::new(DoubleIntegrator::default(), manifold, Saturation { rho, eps }),
    );
    // The loop state [x1, x2, z] has its size from the blocks' types.
    let x0 = dsm.state(SVector::<f64, 2>::new(0.3, 0.0));
    let x = run(&mut dsm, x0, 30.0, |_, _, _| {});
    // On the manifold the error obeys e'' + 1.4 wn e' + wn^2 e = 0 (F1 is
    // integrated away): after 30 s, e^{-0.7 wn t} ~ 6e-19, so the residue is
    // the integrator's and rounding's, far below 1e-6.
    assert!(x[0].abs() < 1e-6, "DSM steady error {}", x[0]);
    assert!(expect > 0.2, "the CSM error is not small: {expect}");
    assert_eq!(dsm.controller.manifold.design.held_steps, 0);
    // The placed compensator: P = -(1.4 wn s + wn^2), Q = s.
    let w = dsm.controller.manifold.design.current.w;
    assert_relative_eq!(w.d, -2.8, max_relative = 1e-12);
    assert_relative_eq!(w.c[0], -4.0, max_relative = 1e-12);
    assert_eq!(w.den[0], 0.0);
}

#[test]
fn a_zero_order_hold_flight_equals_the_hand_computed_recursion() {
    // Double integrator, sigma = lambda x1 + x2, inside the boundary layer
    // throughout: u = -lambda x2 - (rho/eps) sigma, held over each step.
    // Under a held u the exact step is x1 += h x2 + h^2 u / 2, x2 += h u,
    // which RK4 integrates exactly (polynomials of degree 2), so the flight
    // must equal this recursion to rounding; and for h -> 0 it tends to the
    // continuous solution sigma = sigma0 e^{-k t}, k = rho/eps.
    let (lambda, rho, eps) = (1.5, 0.5, 1.0);
    let law = Saturation { rho, eps };
    let mut sys = csm_loop(DoubleIntegrator::default(), lambda, law);
    let x0 = SVector::<f64, 2>::new(0.2, -0.1);
    let mut hand = x0;
    let mut worst = 0.0f64;
    let end = run(&mut sys, x0, 5.0, |_, x, u| {
        worst = worst.max((x - hand).amax());
        let uh = -lambda * hand[1] - rho / eps * (lambda * hand[0] + hand[1]);
        assert!((u[0] - uh).abs() < 1e-12, "control {} vs hand {uh}", u[0]);
        hand = SVector::<f64, 2>::new(hand[0] + H * hand[1] + 0.5 * H * H * uh, hand[1] + H * uh);
    });
    assert!(worst < 1e-14, "flight departs from the recursion by {worst:e}");
    // The continuous solution at 5 s, to O(h).
    let k = rho / eps;
    let s0 = lambda * x0[0] + x0[1];
    let t = 5.0;
    let x1 = x0[0] * (-lambda * t).exp() + s0 * ((-k * t).exp() - (-lambda * t).exp()) / (lambda - k);
    assert!((end[0] - x1).abs() < 10.0 * H * x0.amax(), "{} vs {x1}", end[0]);
}

fn reaching_case<L: ReachingLaw + ReachingBound + Copy>(name: &str, law: L, matched: f64) {
    // sigma = x1 + x2 on the double integrator with a matched disturbance of
    // amplitude `matched` (it perturbs sigma' by at most `matched`).
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::pulse(Pulse::sine_from(matched, 2.0, 0.0)),
    };
    let mut sys = csm_loop(plant, 1.0, law);
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let sigma0 = 1.0;
    let bound = law
        .reaching_time(sigma0, matched)
        .unwrap_or_else(|| panic!("{name}: no bound"));
    let layer = law.boundary_layer();
    let mut reached = None;
    let mut prev_v = f64::INFINITY;
    run(&mut sys, x0, bound * 1.5 + 1.0, |t, x, _| {
        let s = x[0] + x[1];
        let v = 0.5 * s * s;
        if reached.is_none() {
            // Outside the layer, V decreases at every step.
            assert!(v < prev_v || t == 0.0, "{name}: V rose at t = {t}");
            if s.abs() <= layer + 2.0 * H {
                reached = Some(t);
            }
        }
        prev_v = v;
    });
    let t_reach = reached.unwrap_or_else(|| panic!("{name}: never reached the layer"));
    assert!(
        t_reach <= bound + 2.0 * H,
        "{name}: reached at {t_reach} > bound {bound}"
    );
}

#[test]
fn each_reaching_law_reaches_within_its_bound() {
    let d = 0.2;
    reaching_case("sign", Sign { rho: 1.0 }, d);
    reaching_case("sat", Saturation { rho: 1.0, eps: 0.05 }, d);
    reaching_case("smooth", Smooth { rho: 1.0, eps: 0.05 }, d);
    reaching_case("const+prop", ConstantProportional { rho: 0.5, k: 2.0 }, d);
    reaching_case(
        "exponential",
        Exponential {
            k: 1.0,
            d0: 0.2,
            a: 5.0,
            p: 1.0,
        },
        d,
    );
    reaching_case("power rate", PowerRate { k: 2.0, alpha: 0.5 }, 0.0);
}

fn total_variation(u: &[f64]) -> f64 {
    u.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
}

#[test]
fn super_twisting_is_continuous_and_converges() {
    // Matched perturbation 0.5 sin(2 t): its rate is bounded by L = 1.
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::pulse(Pulse::sine_from(0.5, 2.0, 0.0)),
    };
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let mut us_st = Vec::new();
    let mut sig = Vec::new();
    let mut st = csm_loop(plant, 1.0, SuperTwisting::new(1.5, 1.1));
    run(&mut st, x0, 10.0, |_, x, u| {
        us_st.push(u[0]);
        sig.push(x[0] + x[1]);
    });
    let mut us_sign = Vec::new();
    let mut sg = csm_loop(plant, 1.0, Sign { rho: 1.0 });
    run(&mut sg, x0, 10.0, |_, _, u| us_sign.push(u[0]));
    let tail = sig.len() / 2;
    let smax = sig[tail..].iter().map(|s| s.abs()).fold(0.0, f64::max);
    assert!(smax < 1e-3, "super-twisting sigma not driven to zero: {smax}");
    // sigma' -> 0 too (finite differences over the second half).
    let sd = sig[tail..]
        .windows(2)
        .map(|w| ((w[1] - w[0]) / H).abs())
        .fold(0.0, f64::max);
    assert!(sd < 2e-2, "sigma' not driven to zero: {sd}");
    let (tv_st, tv_sign) = (total_variation(&us_st[tail..]), total_variation(&us_sign[tail..]));
    assert!(
        tv_st * 100.0 < tv_sign,
        "TV super-twisting {tv_st} vs sign {tv_sign}"
    );
}

/// Two decoupled double integrators `x1_i' = x2_i`, `x2_i' = u_i + F2_i`.
fn decoupled(f2: [Signal; 2]) -> impl RegularForm<2, 2> + Copy {
    #[derive(Clone, Copy)]
    struct Two([Signal; 2]);
    impl RegularForm<2, 2> for Two {
        fn model(&self, _t: f64) -> RegularModel<2, 2> {
            let mut m = RegularModel::zeros();
            m.a12 = Matrix2::identity();
            m
        }
        fn disturbance(&self, t: f64) -> (SVector<f64, 2>, SVector<f64, 2>) {
            (Vector2::zeros(), Vector2::new(self.0[0].at(t), self.0[1].at(t)))
        }
    }
    Two(f2)
}

#[test]
fn super_twisting_keeps_a_state_per_channel() {
    // Two decoupled channels under one controller must fly exactly as each
    // channel alone: the reaching law's integral state v is per channel.
    let f2 = [
        Signal::pulse(Pulse::sine_from(0.5, 2.0, 0.0)),
        Signal::pulse(Pulse::sine_from(-0.3, 3.0, 0.0)),
    ];
    let law = SuperTwisting::new(1.5, 1.1);
    let manifold = RegularManifold::new(Matrix2::identity(), Regulation);
    let both = SmcController::new(decoupled([Signal::zero(); 2]), manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::new(decoupled(f2)), both);
    let x0 = SVector::<f64, 4>::new(0.0, 0.5, 1.0, -0.4);
    let mut joint = Vec::new();
    run(&mut sys, x0, 3.0, |_, x, _| joint.push(*x));
    for (i, f) in f2.iter().enumerate() {
        let mut one = csm_loop(
            DoubleIntegrator {
                f1: Signal::zero(),
                f2: *f,
            },
            1.0,
            law,
        );
        let mut k = 0;
        run(
            &mut one,
            SVector::<f64, 2>::new(x0[i], x0[2 + i]),
            3.0,
            |_, x, _| {
                let j = joint[k];
                assert!(
                    (x[0] - j[i]).abs() < 1e-12 && (x[1] - j[2 + i]).abs() < 1e-12,
                    "channel {i} at step {k}: alone {x:?}, jointly [{}, {}]",
                    j[i],
                    j[2 + i]
                );
                k += 1;
            },
        );
    }
    let v = [sys.controller.laws()[0].v, sys.controller.laws()[1].v];
    assert!(v[0] != v[1], "the channels' integral states are distinct: {v:?}");
}

/// `sigma = x1 + x2` whose input gain vanishes for `1 <= t < 2`.
struct Fading;

impl SlidingManifold<1, 1> for Fading {
    type State = SVector<f64, 0>;
    type Sample = f64;
    type Preview = ();
    fn sample(&self, t: f64) -> f64 {
        t
    }
    fn preview(&self, _t: f64, _m: &RegularModel<1, 1>) {}
    fn sigma(&self, _t: &f64, x1: &V1, x2: &V1, _z: &SVector<f64, 0>) -> V1 {
        x1 + x2
    }
    fn drift(&self, _t: &f64, x1: &V1, x2: &V1, _z: &SVector<f64, 0>, m: &RegularModel<1, 1>) -> V1 {
        m.x1_dot(x1, x2) + m.x2_drift(x1, x2)
    }
    fn input_gain(&self, t: f64, m: &RegularModel<1, 1>) -> Matrix1<f64> {
        if (1.0..2.0).contains(&t) {
            Matrix1::zeros()
        } else {
            m.b2
        }
    }
}

#[test]
fn a_singular_input_gain_holds_the_last_command_and_is_counted() {
    let c = SmcController::new(
        DoubleIntegrator::default(),
        Fading,
        Saturation { rho: 1.0, eps: 0.1 },
    );
    let mut sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), c);
    let mut before = None;
    let mut held = Vec::new();
    run(&mut sys, SVector::<f64, 2>::new(1.0, 0.0), 3.0, |t, _, u| {
        if t < 1.0 - 0.5 * H {
            before = Some(u[0]);
        } else if t < 2.0 - 0.5 * H {
            held.push(u[0]);
        }
    });
    let before = before.unwrap();
    assert!(before != 0.0);
    assert_eq!(held.len(), 1000);
    assert!(
        held.iter().all(|&u| u == before),
        "the command is held, not zeroed"
    );
    assert_eq!(sys.held_commands(), 1000);
}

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
fn model3(a: Matrix3<f64>, b: Vector3<f64>) -> RegularModel<3, 1> {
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

#[test]
fn per_step_path_allocates_nothing() {
    let (mut dsm, x0) = super_twisting_dsm(DoubleIntegrator {
        f1: step(0.5),
        f2: Signal::zero(),
    });
    let span = Span::new(0.0, 5.0, H).unwrap();
    let before = allocations();
    let end = simulate(&mut dsm, &Rk4, x0, &span, |_| Flow::Continue);
    let after = allocations();
    assert_eq!(after - before, 0, "the DSM control step with redesign allocated");
    assert!(end.x.iter().all(|v| v.is_finite()));
    assert_eq!(end.observed, 5001);
}

/// A DSM with its on-line redesign and the super-twisting law on `plant`
/// (designed on the undisturbed double integrator), and its state at
/// `x = (0.3, 0)`.
fn super_twisting_dsm(
    plant: DoubleIntegrator,
) -> (
    impl ClosedLoop<State = SVector<f64, 3>, Control = V1>,
    SVector<f64, 3>,
) {
    tracking_dsm(plant, Regulation)
}

/// [`super_twisting_dsm`] tracking `reference`.
fn tracking_dsm<R: vsc_core::manifold::Reference<1, 1>>(
    plant: DoubleIntegrator,
    reference: R,
) -> (
    impl ClosedLoop<State = SVector<f64, 3>, Control = V1>,
    SVector<f64, 3>,
) {
    let manifold = DynamicManifold::new(
        Vector1::new(1.0),
        reference,
        dsm_designer(2.0),
        &DoubleIntegrator::default().model(0.0),
    )
    .unwrap();
    let dsm = FeedbackLoop::new(
        RegularPlant::new(plant),
        SmcController::new(
            DoubleIntegrator::default(),
            manifold,
            SuperTwisting::new(1.5, 1.1),
        ),
    );
    let x0 = dsm.state(SVector::<f64, 2>::new(0.3, 0.0));
    (dsm, x0)
}

/// [`super_twisting_dsm`] disturbed in both channels by windows of sines.
fn disturbed_dsm() -> (
    impl ClosedLoop<State = SVector<f64, 3>, Control = V1>,
    SVector<f64, 3>,
) {
    let sine = |a: f64, start: f64| {
        Signal::pulse(Pulse::Sine {
            amplitude: a,
            start,
            end: start + 2.5,
            period: 0.7,
        })
    };
    super_twisting_dsm(DoubleIntegrator {
        f1: sine(0.5, 0.5),
        f2: sine(-0.3, 1.0),
    })
}

/// The bits of every state and command of every step of `sys` from `x0`,
/// flown by [`simulate`] or by [`simulate_inlined`] (inlined into its
/// caller, so that a caller compiled for AVX2 flies the loop on AVX2).
#[inline(always)]
fn bits_of_each_step<const N: usize, L: ClosedLoop<State = SVector<f64, N>, Control = V1>>(
    sys: &mut L,
    x0: SVector<f64, N>,
    span: &Span,
    inlined: bool,
) -> Vec<u64> {
    let mut seen = Vec::with_capacity((N + 1) * (span.steps + 1));
    let observe = |st: &vsc_core::sim::Step<'_, L>| {
        seen.extend(st.x.iter().chain(st.u.iter()).map(|v| v.to_bits()));
        Flow::Continue
    };
    let end = if inlined {
        simulate_inlined(sys, &Rk4, x0, span, observe)
    } else {
        simulate(sys, &Rk4, x0, span, observe)
    };
    assert_eq!(end.observed, span.steps + 1);
    seen
}

/// [`bits_of_each_step`] of [`disturbed_dsm`] by `simulate_inlined`, the
/// loop compiled here for AVX2, as `simulate`'s own AVX2 copy is in release
/// builds.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn disturbed_dsm_bits_on_avx2(span: &Span) -> Vec<u64> {
    let (mut sys, x0) = disturbed_dsm();
    bits_of_each_step(&mut sys, x0, span, true)
}

#[test]
fn simulate_flies_the_bits_of_the_inlined_loop_on_every_copy() {
    // The same operations in the same order give the same bits on every
    // copy of the loop: every state and command of every step is compared
    // between the baseline loop, the loop compiled for AVX2 (here, in any
    // profile, on a CPU that has it) and `simulate` (in a release build on
    // an AVX2 CPU, its own AVX2 copy).
    let span = Span::new(0.0, 5.0, H).unwrap();
    let fly = |inlined: bool| {
        let (mut sys, x0) = disturbed_dsm();
        bits_of_each_step(&mut sys, x0, &span, inlined)
    };
    let (a, b) = (fly(false), fly(true));
    assert_eq!(a.len(), 4 * (span.steps + 1));
    assert!(
        a == b,
        "simulate ({:?}) and the inlined loop differ",
        simulate_unit()
    );
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        let c = unsafe { disturbed_dsm_bits_on_avx2(&span) };
        assert!(
            b == c,
            "the loop compiled for AVX2 differs from the baseline loop"
        );
    } else {
        eprintln!("no AVX2 on this CPU: the AVX2 copy is not compared");
    }
    // The loop did something: the disturbances moved the state.
    assert!(a.iter().any(|&v| f64::from_bits(v).abs() > 1e-3));
    if cfg!(debug_assertions) {
        assert_eq!(
            simulate_unit(),
            vsc_core::sim::VectorUnit::Baseline,
            "debug builds hold the baseline copy only"
        );
    }
}

/// A loop that samples every stage in full: `sample_between` left at its
/// default, whatever the inner loop does.
struct EveryStageSampled<L>(L);

impl<L: ClosedLoop> ClosedLoop for EveryStageSampled<L> {
    type State = L::State;
    type Control = L::Control;
    type Sample = L::Sample;
    type Preview = L::Preview;
    fn sample(&self, t: f64) -> L::Sample {
        self.0.sample(t)
    }
    fn preview(&self, t: f64) -> L::Preview {
        self.0.preview(t)
    }
    fn control(&mut self, t: f64, s: &L::Sample, p: &L::Preview, x: &L::State, h: f64) -> L::Control {
        self.0.control(t, s, p, x, h)
    }
    fn derivative(&self, s: &L::Sample, x: &L::State, u: &L::Control) -> L::State {
        self.0.derivative(s, x, u)
    }
}

#[test]
fn a_stateless_controller_is_not_sampled_between_control_instants_and_flies_the_same() {
    // The CSM has no states: `FeedbackLoop::sample_between` copies its
    // sample from the step's start instead of computing it at the RK4
    // midpoint. Against the same loop sampled in full at every stage, every
    // state and command of every step is the same, bit for bit; and the
    // DSM, whose compensator reads its sample between control instants,
    // too.
    let span = Span::new(0.0, 5.0, H).unwrap();
    let plant = DoubleIntegrator {
        f1: step(0.5),
        f2: Signal::pulse(Pulse::Sine {
            amplitude: 0.4,
            start: 0.5,
            end: 3.0,
            period: 0.7,
        }),
    };
    let x0 = SVector::<f64, 2>::new(0.3, 0.0);
    let csm = || csm_loop(plant, 2.0, Saturation { rho: 2.0, eps: 0.05 });
    let a = bits_of_each_step(&mut csm(), x0, &span, false);
    let b = bits_of_each_step(&mut EveryStageSampled(csm()), x0, &span, false);
    assert_eq!(a.len(), 3 * (span.steps + 1));
    assert!(a == b, "the CSM's copied midpoint samples changed its flight");
    // The DSM tracks r = 0.2 sin 2t, which its compensator reads at every
    // stage: copying its sample there would change the flight.
    let reference = |t: f64| vsc_core::manifold::Setpoint {
        x1: Vector1::new(0.2 * (2.0 * t).sin()),
        x1_dot: Vector1::new(0.4 * (2.0 * t).cos()),
        x2: Vector1::new(0.4 * (2.0 * t).cos()),
        x2_dot: Vector1::new(-0.8 * (2.0 * t).sin()),
    };
    let (mut dsm, z0) = tracking_dsm(plant, reference);
    let c = bits_of_each_step(&mut dsm, z0, &span, false);
    let (dsm, z0) = tracking_dsm(plant, reference);
    let d = bits_of_each_step(&mut EveryStageSampled(dsm), z0, &span, false);
    assert!(c == d, "the DSM's midpoint samples changed its flight");
    // Both loops moved.
    assert!(a.iter().chain(&c).any(|&v| f64::from_bits(v).abs() > 1e-3));
}

#[test]
fn multi_input_loop_slides_on_every_channel() {
    // Two coupled double integrators: x1' = x2, x2' = A21 x1 + B2 u, B2 not diagonal.
    let plant = ScheduledPlant::undisturbed(|_t: f64| {
        let mut m = RegularModel::<2, 2>::zeros();
        m.a12 = Matrix2::identity();
        m.a21 = Matrix2::new(0.0, 0.5, -0.5, 0.0);
        m.b2 = Matrix2::new(2.0, 0.5, 0.0, 1.0);
        m
    });
    let manifold = RegularManifold::new(Matrix2::identity() * 2.0, Regulation);
    let controller = SmcController::new(&plant, manifold, Saturation { rho: 1.0, eps: 0.01 });
    let mut sys = FeedbackLoop::new(RegularPlant::new(&plant), controller);
    let x = run(
        &mut sys,
        SVector::<f64, 4>::new(1.0, -0.5, 0.0, 0.3),
        10.0,
        |_, _, _| {},
    );
    // Sliding on sigma = 2 x1 + x2 = 0 makes x1 decay as e^{-2t}.
    assert!(Vector2::new(x[0], x[1]).norm() < 1e-6, "{x}");
    assert!(sys.controller.last().unwrap().sigma.norm() < 1e-6);
}

/// A pitch-plane-like design plant with a first-order servo: `x1 = (v, q,
/// theta)`, `x2 = delta`, with the zeros `vsc_plants::launch::PitchZeros`
/// declares.
fn servo_pitch_model() -> RegularModel<3, 1> {
    let mut m = model3(
        Matrix3::new(-0.5, 0.2, -0.1, 0.3, -0.4, 0.0, 0.0, 1.0, 0.0),
        Vector3::new(0.1, 2.0, 0.0),
    );
    m.a22 = Matrix1::new(-20.0);
    m.b2 = Matrix1::new(20.0);
    m
}

/// The bits of every step of a DSM on [`servo_pitch_model`] regulating the
/// attitude from an offset, with the manifold `m` (its output in any
/// representation).
fn servo_pitch_dsm_bits<M: SlidingManifold<3, 1, f64, State = SVector<f64, 2>>>(m: M) -> Vec<u64> {
    let model = servo_pitch_model();
    let mut dsm = FeedbackLoop::new(
        RegularPlant::new(model),
        SmcController::new(model, m, Saturation { rho: 40.0, eps: 0.05 }),
    );
    let x0 = dsm.state(SVector::<f64, 4>::new(0.0, 0.0, 0.1, 0.0));
    bits_of_each_step(&mut dsm, x0, &Span::new(0.0, 4.0, H).unwrap(), false)
}

#[test]
fn an_output_known_at_compile_time_and_declared_zeros_fly_the_same_bits() {
    use vsc_core::linalg::{Output, OutputRow, StateOutput};
    // StateOutput<K> is the unit row e_K of OutputRow, in every method.
    let v = Vector3::new(0.25, -1.5, 3.0);
    for (k, (row, dot)) in [
        (
            Output::<3, f64>::row(&StateOutput::<0>),
            Output::<3, f64>::dot(&StateOutput::<0>, &v),
        ),
        (
            Output::<3, f64>::row(&StateOutput::<1>),
            Output::<3, f64>::dot(&StateOutput::<1>, &v),
        ),
        (
            Output::<3, f64>::row(&StateOutput::<2>),
            Output::<3, f64>::dot(&StateOutput::<2>, &v),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let e = OutputRow::new(Vector3::from_fn(|i, _| if i == k { 1.0 } else { 0.0 }));
        assert_eq!(row, *e.row());
        assert_eq!(dot, e.dot(&v));
        assert_eq!(dot, v[k]);
    }
    // The same DSM (on-line redesign, equivalent control) with its output as
    // a run-time row, as a state known at compile time, and with the design
    // plant's zeros declared: every state and command of every step the same.
    let h = Vector3::new(0.0, 0.0, 1.0);
    let model = servo_pitch_model();
    let designer = || ClosedFormDesigner::itae(h, 2.0, f64::INFINITY).unwrap();
    let manifold = || DynamicManifold::new(h, Regulation, designer(), &model).unwrap();
    let base = servo_pitch_dsm_bits(manifold());
    let known = servo_pitch_dsm_bits(manifold().with_output(StateOutput::<2>).unwrap());
    let zeros = DynamicManifold::new(
        h,
        Regulation,
        designer().with_zeros::<vsc_plants::launch::PitchZeros>(),
        &model,
    )
    .unwrap()
    .with_output(StateOutput::<2>)
    .unwrap();
    let zeros = servo_pitch_dsm_bits(zeros);
    assert_eq!(base.len(), 7 * 4001, "6 states and a command a step");
    assert!(
        base == known,
        "StateOutput<2> flies other bits than OutputRow e_3"
    );
    assert!(base == zeros, "the declared zeros fly other bits");
    // The regulation works: the attitude is within a tenth of its 0.1 rad
    // offset after 4 s (ITAE-4 at 2 rad/s settles in about 3 s).
    let theta_end = f64::from_bits(base[base.len() - 7 + 2]);
    assert!(theta_end.abs() < 0.01, "theta(4 s) = {theta_end}");
    // Another row is refused: the design in force was made for e_3.
    assert_eq!(
        manifold().with_output(StateOutput::<1>).err(),
        Some(DesignError::OutputRow)
    );
}
