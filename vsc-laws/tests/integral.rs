//! The integral sliding manifold held to its theorem (Utkin and Shi 1996):
//! `sigma(0) = 0`, so no reaching phase; under a matched disturbance
//! `|f2| <= D < rho` a boundary-layer law keeps `|sigma| <= eps D / rho` from
//! `t = 0`, and the state follows the nominal closed loop within a multiple
//! of that bound.

use nalgebra::{Matrix1, SVector, Vector1};
use vsc_core::controller::SmcController;
use vsc_core::feedback::{FeedbackLoop, LoopState};
use vsc_core::manifold::Regulation;
use vsc_core::plant::RegularPlant;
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
