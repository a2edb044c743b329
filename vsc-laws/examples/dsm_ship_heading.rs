//! A dynamic sliding manifold on a plant of your own: a ship's heading
//! autopilot, end to end.
//!
//! The plant is the first-order Nomoto model of a ship's yaw with a rudder
//! servo, the same structure as the paper's launch vehicle (a linear plant
//! behind a rate-limited actuator, an unmatched disturbance, time-varying
//! coefficients), on another vehicle:
//!
//! ```text
//!     psi' = r
//!     r'   = (-r + K(t) delta) / T(t) + w(t)          w: yaw disturbance (a current), rad/s^2
//!     delta' = clamp((delta_c - delta) / tau_r, +-r_max),  |delta| <= 35 deg
//! ```
//!
//! The ship speeds up from 5 to 8 m/s, so `K = K0 U/U0` and `T = T0 U0/U`
//! change along the run and `W(s)` is redesigned at every step. The design
//! model is the servo-augmented regular form (`x1 = (psi, r)`, `x2 = delta`,
//! `u = delta_c`, [`ServoAugmented`]); the manifold is `sigma = delta + W(s) e`
//! with `e = psi_d - psi` and `W = (a1 s^2 + a2 s + a3)/(s (s + b2))`, whose
//! four closed-loop poles are placed on ITAE-4 by the general Sylvester
//! designer. The integrator of `W` rejects the constant unmatched `w`.
//!
//! Run: `cargo run -p vsc-laws --example dsm_ship_heading`

use vsc_core::controller::{Augmented, SmcController};
use vsc_core::design::Prototype;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::Setpoint;
use vsc_core::nalgebra::{Matrix2, SVector, Vector1, Vector2};
use vsc_core::plant::{LinearModel, LinearPlant, Plant, ServoAugmented};
use vsc_core::sim::{record, Rk4, Span};
use vsc_laws::dsm::{DynamicManifold, PolePlacementDesigner};
use vsc_laws::reaching::Saturation;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::signal::{Pulse, Signal};

/// The Nomoto yaw model of a ship accelerating from 5 to 8 m/s over 200 s.
#[derive(Clone, Copy)]
struct Ship {
    /// Yaw disturbance, rad/s^2 (zero in the autopilot's model).
    w: Signal,
}

impl Ship {
    /// `(K, T)` at time `t`: gain 1/s, time constant s.
    fn nomoto(t: f64) -> (f64, f64) {
        let u = 5.0 + 3.0 * (t / 200.0).clamp(0.0, 1.0);
        (0.08 * u / 5.0, 20.0 * 5.0 / u)
    }
}

/// What the autopilot designs on: the same model without the disturbance.
impl LinearPlant<2, 1> for Ship {
    fn linear(&self, t: f64) -> LinearModel<2, 1> {
        let (k, tc) = Ship::nomoto(t);
        LinearModel {
            a: Matrix2::new(0.0, 1.0, 0.0, -1.0 / tc),
            b: Vector2::new(0.0, k / tc),
            c: Vector2::zeros(),
        }
    }
}

/// The truth: state `(psi, r)`, input the rudder angle.
impl Plant for Ship {
    type State = SVector<f64, 2>;
    type Input = SVector<f64, 1>;
    type Sample = (f64, f64, f64);
    fn sample(&self, t: f64) -> (f64, f64, f64) {
        let (k, tc) = Ship::nomoto(t);
        (k, tc, self.w.at(t))
    }
    fn derivative(
        &self,
        &(k, tc, w): &(f64, f64, f64),
        x: &SVector<f64, 2>,
        u: &SVector<f64, 1>,
    ) -> SVector<f64, 2> {
        Vector2::new(x[1], (-x[1] + k * u[0]) / tc + w)
    }
}

/// A 20 deg heading change, smooth over 40 s from t = 10 s.
fn heading(t: f64) -> Setpoint<2, 1> {
    let (a, t0, d) = (20f64.to_radians(), 10.0, 40.0);
    let u = ((t - t0) / d).clamp(0.0, 1.0);
    let inside = t > t0 && t < t0 + d;
    let (p, v, acc) = (
        a * (3.0 * u * u - 2.0 * u * u * u),
        if inside {
            a * (6.0 * u - 6.0 * u * u) / d
        } else {
            0.0
        },
        if inside {
            a * (6.0 - 12.0 * u) / (d * d)
        } else {
            0.0
        },
    );
    Setpoint {
        x1: Vector2::new(p, v),
        x1_dot: Vector2::new(v, acc),
        x2: Vector1::zeros(),
        x2_dot: Vector1::zeros(),
    }
}

pub fn main() {
    let (tau_r, wn) = (1.5, 0.2);
    // A current from t = 120 s: a constant yaw acceleration.
    let ship = Ship {
        w: Signal::pulse(Pulse::step_from(4e-4, 120.0)),
    };
    let model = ServoAugmented::new(Ship { w: Signal::zero() }, [tau_r]).expect("tau_r > 0");
    // A second-order W (the compensator's order is the one size to choose):
    // Q = s (s + b2), the fixed factor s is the integrator; all four poles placed.
    let designer = PolePlacementDesigner::<2, 2>::builder(Vector2::new(1.0, 0.0))
        .integral_action()
        .prototype(Prototype::Itae(4), wn)
        .max_cond(1e8)
        .build()
        .expect("deg T = N1 + NQ");
    let manifold = DynamicManifold::new(
        Vector2::new(1.0, 0.0),
        heading,
        designer,
        &vsc_core::plant::RegularForm::model(&model, 0.0),
    )
    .expect("the first design exists");
    // rho = 0.02 rad of rudder, through G^{-1} = tau_r.
    let law = Saturation {
        rho: 0.02 / tau_r,
        eps: 1e-3,
    };
    let controller = SmcController::new(model, manifold, law).with_coordinates(Augmented);
    let rudder = FirstOrderActuator::new(tau_r, 5f64.to_radians())
        .and_then(|a| a.with_position_limit(35f64.to_radians()))
        .expect("a valid rudder");
    let mut sys = FeedbackLoop::new(ship, controller).with_actuator(rudder);
    // State [psi, r, delta, z1, z2].
    let x0 = sys.state(SVector::<f64, 2>::zeros());
    let span = Span::new(0.0, 400.0, 0.05).expect("a valid span");
    let (end, trace) = record(&mut sys, &Rk4, x0, &span, 20);
    let target = heading(end.t).x1[0];
    let error = target - end.x[0];
    let peak_rudder = trace
        .channel("x2")
        .expect("the rudder channel")
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    // The current does disturb the heading before the integrator takes it out.
    let (ts, psi) = (trace.channel("t").expect("t"), trace.channel("x0").expect("psi"));
    let after_current = ts
        .iter()
        .zip(&psi)
        .filter(|(t, _)| **t >= 120.0)
        .fold(0.0f64, |m, (t, p)| m.max((heading(*t).x1[0] - p).abs()));
    let redesigns = sys.controller.manifold.design.attempts;
    assert!(
        error.abs() < 1e-4,
        "the integrator of W removes the current's error: {error:e} rad"
    );
    assert!(
        after_current > 1e3 * error.abs(),
        "the current moved the heading by {after_current:e} rad"
    );
    assert!(peak_rudder < 35f64.to_radians(), "rudder within its limit");
    assert_eq!(sys.controller.manifold.design.held_steps, 0);
    println!(
        "heading error: {:.3} deg at most after the current starts, {:.1e} deg after {:.0} s; peak rudder {:.1} deg; {redesigns} on-line designs",
        after_current.to_degrees(),
        error.to_degrees(),
        end.t,
        peak_rudder.to_degrees()
    );
}

/// `cargo test` runs the example (`test = true` in Cargo.toml): its
/// assertions (the ship's DSM autopilot holds its heading) hold.
#[cfg(test)]
mod tests {
    #[test]
    fn the_example_runs_and_its_assertions_hold() {
        super::main();
    }
}
