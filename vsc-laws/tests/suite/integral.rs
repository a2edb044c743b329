//! The integral sliding manifold held to its theorem (Utkin and Shi 1996):
//! `sigma(0) = 0`, so no reaching phase; under a matched disturbance
//! `|f2| <= D < rho` a boundary-layer law keeps `|sigma| <= eps D / rho` from
//! `t = 0`, and the state follows the nominal closed loop within a multiple
//! of that bound. The manifold is generic over the scalar: in `f32` the
//! same flight keeps the same bound (to `f32`'s roundoff), and in lanes each
//! lane is its own `f64` manifold bit for bit.

use nalgebra::{Matrix1, SVector, Vector1};
use vsc_core::controller::SmcController;
use vsc_core::feedback::{FeedbackLoop, LoopState};
use vsc_core::manifold::{Regulation, SlidingManifold};
use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
use vsc_core::scalar::{Element, Lanes, Real};
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_core::testing::{check_manifold, ManifoldCheck};
use vsc_laws::csm::RegularManifold;
use vsc_laws::integral::IntegralManifold;
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

const LAW: Saturation = Saturation { rho: 2.0, eps: 0.01 };
/// The bound of the matched disturbance 0.3 + 0.5 sin 3t.
const D: f64 = 0.8;
const X0: [f64; 2] = [1.0, 0.5];

fn matched() -> DoubleIntegrator {
    DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::sum(&[Pulse::step_from(0.3, 0.0), Pulse::sine_from(0.5, 3.0, 0.0)]).unwrap(),
    }
}

/// The nominal loop x' = (A - B K) x with K = (4, 4): a double pole at -2,
/// from (1, 0.5): x1 = (1 + 2.5 t) e^-2t, x2 = (0.5 - 5 t) e^-2t.
fn nominal(t: f64) -> [f64; 2] {
    let e = (-2.0 * t).exp();
    [(1.0 + 2.5 * t) * e, (0.5 - 5.0 * t) * e]
}

#[test]
fn sigma_stays_in_its_bound_from_t_zero_and_the_nominal_response_is_kept() {
    let manifold = IntegralManifold::new(Vector1::new(4.0), 4.0, DoubleIntegrator::default());
    let z0 = manifold.initial_state(X0[1]);
    let c = SmcController::new(DoubleIntegrator::default(), manifold, LAW);
    let mut sys = FeedbackLoop::new(RegularPlant::new(matched()), c);
    let x0 = sys.stack(&LoopState {
        plant: SVector::<f64, 2>::new(X0[0], X0[1]),
        actuator: SVector::<f64, 0>::zeros(),
        sensor: SVector::<f64, 0>::zeros(),
        controller: z0,
    });
    let (mut sigma, mut deviation) = (0.0f64, 0.0f64);
    simulate(&mut sys, &Rk4, x0, &Span::new(0.0, 10.0, 1e-4).unwrap(), |st| {
        let p = sys_parts(st.x.as_slice());
        sigma = sigma.max((p.1 - p.2).abs());
        let n = nominal(st.t);
        deviation = deviation.max((p.0 - n[0]).abs().max((p.1 - n[1]).abs()));
        Flow::Continue
    });
    let bound = LAW.eps * D / LAW.rho;
    println!(
        "max |sigma| = {sigma:.3e} (bound eps D / rho = {bound:.3e}), max |x - x_nominal| = {deviation:.3e}"
    );
    assert!(sigma <= bound * 1.001, "|sigma| = {sigma:e} > {bound:e}");
    assert!(deviation <= 3.0 * bound, "{deviation:e}");
    // A conventional manifold from the same state first has to reach:
    // sigma(0) = 4 x1 + x2 = 4.5, and the same law takes over 2 s.
    let csm = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(4.0), Regulation),
        LAW,
    );
    let mut sys = FeedbackLoop::new(RegularPlant::new(matched()), csm);
    let x0 = sys.state(SVector::<f64, 2>::new(X0[0], X0[1]));
    let mut reaching = 0.0;
    simulate(&mut sys, &Rk4, x0, &Span::new(0.0, 10.0, 1e-4).unwrap(), |st| {
        if (4.0 * st.x[0] + st.x[1]).abs() > LAW.eps {
            reaching = st.t;
        }
        Flow::Continue
    });
    assert!(
        reaching > 2.0,
        "the conventional manifold reached at {reaching} s"
    );
}

/// (x1, x2, z) of the loop state `[x1, x2, z]` (no actuator or sensor states).
fn sys_parts(x: &[f64]) -> (f64, f64, f64) {
    (x[0], x[1], x[2])
}

#[test]
fn a_start_off_the_manifold_breaks_the_bound() {
    // z(0) = 0 instead of x2(0): sigma(0) = 0.5, a reaching phase again.
    let manifold = IntegralManifold::new(Vector1::new(4.0), 4.0, DoubleIntegrator::default());
    let c = SmcController::new(DoubleIntegrator::default(), manifold, LAW);
    let mut sys = FeedbackLoop::new(RegularPlant::new(matched()), c);
    let x0 = sys.state(SVector::<f64, 2>::new(X0[0], X0[1]));
    let mut sigma = 0.0f64;
    simulate(&mut sys, &Rk4, x0, &Span::new(0.0, 1.0, 1e-4).unwrap(), |st| {
        sigma = sigma.max((st.x[1] - st.x[2]).abs());
        Flow::Continue
    });
    assert!(sigma > 10.0 * LAW.eps * D / LAW.rho, "{sigma}");
}

#[test]
fn the_integral_drift_keeps_the_extension_contract() {
    let m = IntegralManifold::new(Vector1::new(4.0), 4.0, DoubleIntegrator::default());
    check_manifold(&m, &DoubleIntegrator::default(), &ManifoldCheck::default()).unwrap();
}

/// The flight of the first test in the scalar `T`: (max |sigma|, max
/// |x - x_nominal|), each over the 10 s.
fn flight<T: Element>() -> (f64, f64) {
    let c = |v: f64| <T as Real>::from_f64(v);
    let manifold = IntegralManifold::new(SVector::<T, 1>::new(c(4.0)), c(4.0), DoubleIntegrator::default());
    let z0 = manifold.initial_state(c(X0[1]));
    let law = Saturation {
        rho: c(LAW.rho),
        eps: c(LAW.eps),
    };
    let ctl = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::<_, 1, 1, T>::new(matched()), ctl);
    let x0 = sys.stack(&LoopState {
        plant: SVector::<T, 2>::new(c(X0[0]), c(X0[1])),
        actuator: SVector::<T, 0>::zeros(),
        sensor: SVector::<T, 0>::zeros(),
        controller: z0,
    });
    let (mut sigma, mut deviation) = (0.0f64, 0.0f64);
    simulate(&mut sys, &Rk4, x0, &Span::new(0.0, 10.0, 1e-4).unwrap(), |st| {
        let (x1, x2, z) = (st.x[0].to_f64(), st.x[1].to_f64(), st.x[2].to_f64());
        sigma = sigma.max((x2 - z).abs());
        let n = nominal(st.t);
        deviation = deviation.max((x1 - n[0]).abs().max((x2 - n[1]).abs()));
        Flow::Continue
    });
    (sigma, deviation)
}

#[test]
fn in_f32_the_same_flight_keeps_the_same_bound() {
    let (s32, d32) = flight::<f32>();
    let (s64, d64) = flight::<f64>();
    let bound = LAW.eps * D / LAW.rho;
    // f32 stores x2 and z (|.| <= 1) to 6e-8 each: sigma = x2 - z carries
    // that rounding on top of the f64 flight's, and the nominal deviation
    // moves by the same order. 500 roundings is the f32 tests' constant.
    let slack = 500.0 * f64::from(f32::EPSILON) / 2.0;
    println!("f32: max |sigma| {s32:.6e} (f64 {s64:.6e}), deviation {d32:.6e} (f64 {d64:.6e})");
    assert!(s32 <= bound * 1.001 + slack, "{s32:e}");
    assert!((s32 - s64).abs() <= slack && (d32 - d64).abs() <= slack);
    assert!(d32 <= 3.0 * bound);
}

#[test]
fn in_lanes_each_lane_is_its_own_f64_manifold() {
    let m = IntegralManifold::new(Vector1::new(4.0), 4.0, DoubleIntegrator::default());
    let mut model: RegularModel<1, 1> = RegularForm::<1, 1>::model(&DoubleIntegrator::default(), 0.0);
    // A general model, so that every block of z' and of the drift counts.
    model.a11[(0, 0)] = -0.3;
    model.a21[(0, 0)] = 1.7;
    model.a22[(0, 0)] = -0.9;
    model.b2[(0, 0)] = 2.5;
    model.c2[0] = 0.25;
    let x1 = [0.7, -1.3, 1e-9, 3.0];
    let x2 = [-0.2, 0.4, 5.5, -2.0];
    let z = [0.1, -0.6, 2.0, 0.0];
    let lanes = |v: [f64; 4]| SVector::<Lanes<4>, 1>::new(Lanes(v));
    let (lx1, lx2, lz) = (lanes(x1), lanes(x2), lanes(z));
    let sigma = SlidingManifold::<1, 1, Lanes<4>>::sigma(&m, &model, &lx1, &lx2, &lz);
    let drift = SlidingManifold::<1, 1, Lanes<4>>::drift(&m, &model, &lx1, &lx2, &lz, &model);
    let rate = SlidingManifold::<1, 1, Lanes<4>>::state_derivative(&m, &model, &lx1, &lx2, &lz);
    for l in 0..4 {
        let (a, b, c) = (Vector1::new(x1[l]), Vector1::new(x2[l]), Vector1::new(z[l]));
        let want = (
            SlidingManifold::<1, 1>::sigma(&m, &model, &a, &b, &c)[0],
            SlidingManifold::<1, 1>::drift(&m, &model, &a, &b, &c, &model)[0],
            SlidingManifold::<1, 1>::state_derivative(&m, &model, &a, &b, &c)[0],
        );
        assert_eq!(sigma[0].0[l].to_bits(), want.0.to_bits(), "sigma lane {l}");
        assert_eq!(drift[0].0[l].to_bits(), want.1.to_bits(), "drift lane {l}");
        assert_eq!(rate[0].0[l].to_bits(), want.2.to_bits(), "z' lane {l}");
        // And the f64 values are the module's equations.
        let u0 = -(4.0 * x1[l] + 4.0 * x2[l]);
        let zdot = 1.7 * x1[l] - 0.9 * x2[l] + 0.25 + 2.5 * u0;
        assert!((want.2 - zdot).abs() <= 1e-12 * (1.0 + zdot.abs()), "z' lane {l}");
        assert!((want.1 - (1.7 * x1[l] - 0.9 * x2[l] + 0.25 - zdot)).abs() <= 1e-12 * (1.0 + zdot.abs()));
    }
}
