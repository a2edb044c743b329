//! How to add your own reaching law.
//!
//! A reaching law is one method, `rate(sigma) -> sigma'` (and `Clone`: the
//! controller keeps one copy per channel, each with its own state). Here:
//! the "hyperbolic" law `sigma' = -k sigma / (|sigma| + delta)`, continuous,
//! close to `-k sign(sigma)` far from the manifold and linear (`-k/delta`)
//! near it. It is composed with a conventional manifold on the catalogue
//! double integrator with a matched disturbance.
//!
//! Run: `cargo run -p vsc-laws --example custom_reaching_law`

use vsc_core::controller::SmcController;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::Regulation;
use vsc_core::nalgebra::{Matrix1, SVector};
use vsc_core::plant::RegularPlant;
use vsc_core::reaching::ReachingLaw;
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_laws::csm::RegularManifold;
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

/// `sigma' = -k sigma / (|sigma| + delta)`.
#[derive(Clone)]
struct Hyperbolic {
    k: f64,
    delta: f64,
}

impl ReachingLaw for Hyperbolic {
    fn rate(&self, sigma: f64) -> f64 {
        -self.k * sigma / (sigma.abs() + self.delta)
    }
}

pub fn main() {
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::pulse(Pulse::sine_from(0.2, 2.0, 0.0)),
    };
    // sigma = x1 + x2, regulating to the origin.
    let manifold = RegularManifold::new(Matrix1::new(1.0), Regulation);
    let law = Hyperbolic { k: 1.0, delta: 0.01 };
    let controller = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::new(plant), controller);
    let x0 = sys.state(SVector::<f64, 2>::new(0.0, 1.0));
    let mut reached = None;
    let span = Span::new(0.0, 5.0, 1e-3).expect("a valid span");
    let end = simulate(&mut sys, &Rk4, x0, &span, |step| {
        let sigma = step.x[0] + step.x[1];
        if reached.is_none() && sigma.abs() < 0.01 {
            reached = Some(step.t);
        }
        Flow::Continue
    });
    let t = reached.expect("the hyperbolic law reaches |sigma| < 0.01");
    // Far from the manifold the rate is about k - 0.2 = 0.8, so about 1.25 s.
    assert!(t < 1.5, "reached at {t}");
    println!(
        "|sigma| < 0.01 reached at t = {t:.3} s; x = [{:.4}, {:.4}] at 5 s",
        end.x[0], end.x[1]
    );
}

/// `cargo test` runs the example (`test = true` in Cargo.toml): its
/// assertions (the hyperbolic law reaches and holds its manifold) hold.
#[cfg(test)]
mod tests {
    #[test]
    fn the_example_runs_and_its_assertions_hold() {
        super::main();
    }
}
