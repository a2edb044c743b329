//! How to add your own sliding manifold.
//!
//! A manifold gives `sigma`, its drift `sigma'(u = 0)` under the design
//! model and, if it is dynamic, the derivative of its own states, which the
//! integrator advances with the plant. Here: an integral manifold
//! `sigma = x2 + lambda x1 + k z`, `z' = x1`, on the catalogue double
//! integrator with a constant unmatched disturbance `F1`. The integral state
//! removes the steady error `F1 / lambda` that the static manifold leaves.
//!
//! Run: `cargo run -p vsc-laws --example custom_manifold`

use vsc_core::controller::SmcController;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::SlidingManifold;
use vsc_core::nalgebra::SVector;
use vsc_core::plant::{RegularModel, RegularPlant};
use vsc_core::sim::{record, Rk4, Span};
use vsc_core::testing::{check_manifold, ManifoldCheck};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

/// `sigma = x2 + lambda x1 + k z`, `z' = x1` (one compensator state; no
/// reference, no on-line update).
#[derive(Clone, Copy)]
struct IntegralManifold {
    lambda: f64,
    k: f64,
}

type V1 = SVector<f64, 1>;

impl SlidingManifold<1, 1> for IntegralManifold {
    type State = V1;
    type Sample = ();
    type Preview = ();

    fn sample(&self, _t: f64) {}

    fn preview(&self, _t: f64, _model: &RegularModel<1, 1>) {}

    fn sigma(&self, _: &(), x1: &V1, x2: &V1, z: &V1) -> V1 {
        V1::new(x2[0] + self.lambda * x1[0] + self.k * z[0])
    }

    fn drift(&self, _: &(), x1: &V1, x2: &V1, _z: &V1, m: &RegularModel<1, 1>) -> V1 {
        m.x2_drift(x1, x2) + m.x1_dot(x1, x2) * self.lambda + x1 * self.k
    }

    fn state_derivative(&self, _: &(), x1: &V1, _x2: &V1, _z: &V1) -> V1 {
        *x1
    }
}

pub fn main() {
    // First, the contract: the hand-derived drift and input gain agree with
    // finite differences of sigma along the design model.
    let manifold = IntegralManifold { lambda: 2.0, k: 1.0 };
    check_manifold(&manifold, &DoubleIntegrator::default(), &ManifoldCheck::default())
        .expect("the drift of sigma = x2 + lambda x1 + k z is lambda x1' + x2' + k x1");
    let plant = DoubleIntegrator {
        f1: Signal::pulse(Pulse::step_from(0.5, 0.0)),
        f2: Signal::zero(),
    };
    // On sigma = 0: x1'' + lambda x1' + k x1 = F1' = 0, so x1 -> 0.
    let law = Saturation { rho: 2.0, eps: 0.01 };
    // The controller designs on the undisturbed model; the truth has F1.
    let controller = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::new(plant), controller);
    // The loop state is [x1, x2, z]: its size comes from the blocks' types.
    let x0 = sys.state(SVector::<f64, 2>::new(0.3, 0.0));
    let span = Span::new(0.0, 40.0, 1e-3).expect("a valid span");
    let (end, trace) = record(&mut sys, &Rk4, x0, &span, 1000);
    assert!(end.x[0].abs() < 1e-3, "integral manifold leaves {}", end.x[0]);
    assert_eq!(trace.len(), 41);
    println!(
        "after 40 s: x1 = {:.2e} (a static manifold with lambda = 2 leaves about 0.25)",
        end.x[0]
    );
}

/// `cargo test` runs the example (`test = true` in Cargo.toml): its
/// assertions (the integral manifold removes the steady error the static one leaves) hold.
#[cfg(test)]
mod tests {
    #[test]
    fn the_example_runs_and_its_assertions_hold() {
        super::main();
    }
}
