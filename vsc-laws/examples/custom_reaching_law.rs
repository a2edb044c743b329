//! How to add your own reaching law.
//!
//! A reaching law is one method, `rate(sigma) -> sigma'`. Here: the
//! "hyperbolic" law `sigma' = -k sigma / (|sigma| + delta)`, continuous,
//! close to `-k sign(sigma)` far from the manifold and linear (`-k/delta`)
//! near it. It is composed with a conventional manifold on the catalogue
//! double integrator with a matched disturbance.
//!
//! Run: `cargo run -p vsc-laws --example custom_reaching_law`

use nalgebra::{Matrix1, SVector};
use vsc_core::controller::{RegularLoop, SmcController};
use vsc_core::reaching::ReachingLaw;
use vsc_core::sim::{zoh_step, Rk4};
use vsc_laws::csm::{Reference, RegularManifold};
use vsc_plants::catalog::{Disturbance, DoubleIntegrator};

/// `sigma' = -k sigma / (|sigma| + delta)`.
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
        f1: Disturbance::None,
        f2: Disturbance::Sine {
            amplitude: 0.2,
            omega: 2.0,
        },
    };
    let manifold = RegularManifold {
        s1: Matrix1::new(1.0),
        reference: |_t: f64| Reference::<1, 1>::zero(),
    };
    let law = Hyperbolic { k: 1.0, delta: 0.01 };
    let mut sys =
        RegularLoop::<_, _, _, 1, 1>::new::<2>(plant, SmcController::new(manifold, law)).expect("N = N1 + M");
    let h = 1e-3;
    let mut x = SVector::<f64, 2>::new(0.0, 1.0);
    let mut reached = None;
    for k in 0..5_000 {
        let t = k as f64 * h;
        let sigma = x[0] + x[1];
        if reached.is_none() && sigma.abs() < 0.01 {
            reached = Some(t);
        }
        x = zoh_step(&mut sys, &Rk4, t, &x, h).0;
    }
    let t = reached.expect("the hyperbolic law reaches |sigma| < 0.01");
    // Far from the manifold the rate is about k - 0.2 = 0.8, so about 1.25 s.
    assert!(t < 1.5, "reached at {t}");
    println!(
        "|sigma| < 0.01 reached at t = {t:.3} s; x = [{:.4}, {:.4}] at 5 s",
        x[0], x[1]
    );
}
