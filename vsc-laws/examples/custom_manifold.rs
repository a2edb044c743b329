//! How to add your own sliding manifold.
//!
//! A manifold gives `sigma`, its drift `sigma'(u = 0)` under the model and,
//! if it is dynamic, the derivative of its own states, which the integrator
//! advances with the plant. Here: an integral manifold
//! `sigma = x2 + lambda x1 + k z`, `z' = x1`, on the catalogue double
//! integrator with a constant unmatched disturbance `F1`. The integral state
//! removes the steady error `F1 / lambda` that the static manifold leaves.
//!
//! Run: `cargo run -p vsc-laws --example custom_manifold`

use nalgebra::SVector;
use vsc_core::controller::{RegularLoop, SmcController};
use vsc_core::manifold::SlidingManifold;
use vsc_core::plant::RegularModel;
use vsc_core::sim::{zoh_step, Rk4};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::{Disturbance, DoubleIntegrator};

/// `sigma = x2 + lambda x1 + k z`, `z' = x1`.
struct IntegralManifold {
    lambda: f64,
    k: f64,
}

impl SlidingManifold<1, 1> for IntegralManifold {
    fn state_dim(&self) -> usize {
        1
    }
    fn sigma(&self, _t: f64, x1: &SVector<f64, 1>, x2: &SVector<f64, 1>, z: &[f64]) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(x2[0] + self.lambda * x1[0] + self.k * z[0])
    }
    fn drift(
        &self,
        _t: f64,
        x1: &SVector<f64, 1>,
        x2: &SVector<f64, 1>,
        _z: &[f64],
        m: &RegularModel<1, 1>,
    ) -> SVector<f64, 1> {
        m.x2_drift(x1, x2) + m.x1_dot(x1, x2) * self.lambda + x1 * self.k
    }
    fn state_derivative(
        &self,
        _t: f64,
        x1: &SVector<f64, 1>,
        _x2: &SVector<f64, 1>,
        _z: &[f64],
        dz: &mut [f64],
    ) {
        dz[0] = x1[0];
    }
}

pub fn main() {
    let plant = DoubleIntegrator {
        f1: Disturbance::Step {
            value: 0.5,
            from: 0.0,
        },
        f2: Disturbance::None,
    };
    // On sigma = 0: x1'' + lambda x1' + k x1 = F1' = 0, so x1 -> 0.
    let manifold = IntegralManifold { lambda: 2.0, k: 1.0 };
    let law = Saturation { rho: 2.0, eps: 0.01 };
    let mut sys = RegularLoop::<_, _, _, 1, 1>::new::<3>(plant, SmcController::new(manifold, law))
        .expect("N = N1 + M + 1");
    let h = 1e-3;
    let mut x = SVector::<f64, 3>::new(0.3, 0.0, 0.0);
    for k in 0..40_000 {
        x = zoh_step(&mut sys, &Rk4, k as f64 * h, &x, h).0;
    }
    assert!(x[0].abs() < 1e-3, "integral manifold leaves {}", x[0]);
    println!(
        "after 40 s: x1 = {:.2e} (a static manifold with lambda = 2 leaves about 0.25)",
        x[0]
    );
}
