//! Integration tests of vsc-laws on catalogue plants, flown through the
//! framework's closed loop: the laws and their errors here, the designers
//! (`designers`) and the framework's flights (`flights`, where the per-step
//! path is checked for allocations by the binary's counting allocator).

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

mod designers;
mod flights;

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
