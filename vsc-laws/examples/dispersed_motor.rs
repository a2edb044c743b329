//! A dispersion campaign on a plant of your own: a DC motor's position
//! loop with an unmatched load torque, flown under a conventional (CSM) and
//! a dynamic (DSM) sliding manifold, 10 000 dispersed motors each, on the
//! framework's campaign engine (`vsc_core::campaign`).
//!
//! ```text
//!     theta' = omega
//!     omega' = (K_t i - b omega - T_L(t)) / J          T_L: load torque, N m (unmatched)
//!     i'     = clamp((i_c - i) / tau_e, +-di_max),  |i| <= i_max   the current loop, A
//! ```
//!
//! The autopilot's model is the nominal motor behind its current loop, in
//! the servo-augmented regular form (`x1 = (theta, omega)`, `x2 = i`,
//! `u = i_c`). The load enters `omega'`, not the channel of `u`: it is
//! unmatched, as the launch vehicle's disturbances are. The CSM
//! `sigma = S1 (x1 - x1d) + (x2 - x2d)` places the sliding dynamics on
//! `(s + lambda)^2` and leaves the steady error `T_L / (K_t s_theta)`; the
//! DSM `sigma = i + W(s) e`, `W` with an integrator redesigned by pole
//! placement at every step, removes it.
//!
//! Each run draws its inertia `J` (+-20 %), torque gain `K_t` (+-10 %) and
//! load (0 to 0.1 N m, from t = 1.5 s) from its own stream; the controllers
//! are designed on the nominal motor. Each run yields its final (3 s) and
//! peak tracking errors, the error at 2 s, and its peak current.
//!
//! Run: `cargo run --release -p vsc-laws --example dispersed_motor -- [RUNS] [THREADS]`

use vsc_core::campaign::rand::Rng;
use vsc_core::campaign::{fly_loops, ChaCha8Rng, Channels, Fold, Measure, Plan, Report, RunRecord};
use vsc_core::controller::{Augmented, SmcController};
use vsc_core::design::Prototype;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::Setpoint;
use vsc_core::nalgebra::{Matrix1x2, Matrix2, SVector, Vector1, Vector2};
use vsc_core::plant::{LinearModel, LinearPlant, Plant, ServoAugmented};
use vsc_core::sim::{ClosedLoop, Rk4, Span, Step};
use vsc_laws::csm::RegularManifold;
use vsc_laws::dsm::{DynamicManifold, PolePlacementDesigner};
use vsc_laws::reaching::Saturation;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::signal::{Pulse, Signal};

/// The nominal motor: inertia kg m^2, viscous friction N m s, torque gain
/// N m/A, current-loop time constant s.
const J0: f64 = 0.01;
const B: f64 = 0.001;
const KT0: f64 = 0.05;
const TAU_E: f64 = 0.005;

/// The sliding dynamics' bandwidth, rad/s.
const WN: f64 = 20.0;

/// When the load comes on, s; the span, s.
const LOAD_AT: f64 = 1.5;
const SPAN: f64 = 3.0;

/// A motor: its inertia, torque gain and load torque.
#[derive(Clone, Copy, Debug)]
pub struct Motor {
    /// Inertia, kg m^2.
    pub j: f64,
    /// Torque gain, N m/A.
    pub kt: f64,
    /// Load torque, N m (zero in the autopilot's model).
    pub load: Signal,
}

impl Motor {
    /// The nominal motor, unloaded.
    pub fn nominal() -> Self {
        Motor {
            j: J0,
            kt: KT0,
            load: Signal::zero(),
        }
    }
}

/// What the controllers design on.
impl LinearPlant<2, 1> for Motor {
    fn linear(&self, _t: f64) -> LinearModel<2, 1> {
        LinearModel {
            a: Matrix2::new(0.0, 1.0, 0.0, -B / self.j),
            b: Vector2::new(0.0, self.kt / self.j),
            c: Vector2::zeros(),
        }
    }
}

/// The truth: state `(theta, omega)`, input the current.
impl Plant for Motor {
    type State = SVector<f64, 2>;
    type Input = SVector<f64, 1>;
    type Sample = f64;
    fn sample(&self, t: f64) -> f64 {
        self.load.at(t)
    }
    fn derivative(&self, load: &f64, x: &SVector<f64, 2>, u: &SVector<f64, 1>) -> SVector<f64, 2> {
        Vector2::new(x[1], (self.kt * u[0] - B * x[1] - load) / self.j)
    }
}

/// A 1 rad move, smooth over 1 s from t = 0.05 s.
pub fn reference(t: f64) -> Setpoint<2, 1> {
    let (a, t0, d) = (1.0, 0.05, 1.0);
    let u = ((t - t0) / d).clamp(0.0, 1.0);
    let inside = t > t0 && t < t0 + d;
    let v = if inside {
        a * (6.0 * u - 6.0 * u * u) / d
    } else {
        0.0
    };
    let acc = if inside {
        a * (6.0 - 12.0 * u) / (d * d)
    } else {
        0.0
    };
    Setpoint {
        x1: Vector2::new(a * (3.0 * u * u - 2.0 * u * u * u), v),
        x1_dot: Vector2::new(v, acc),
        x2: Vector1::zeros(),
        x2_dot: Vector1::zeros(),
    }
}

/// The nominal motor behind its current loop: the design model.
fn model() -> ServoAugmented<Motor, 1> {
    ServoAugmented::new(Motor::nominal(), [TAU_E]).expect("tau_e > 0")
}

/// The current loop: 5 ms, 2000 A/s, 5 A.
fn current_loop() -> FirstOrderActuator {
    FirstOrderActuator::new(TAU_E, 2000.0)
        .and_then(|a| a.with_position_limit(5.0))
        .expect("a valid current loop")
}

/// The reaching law, `sigma' = -rho sat(sigma / eps)`: 200 A/s (the load
/// pushes `sigma` at up to 100 A/s, through `S1`), and a layer of 0.5 A,
/// 400/s inside it, a fifth of what the 0.5 ms step resolves (a thinner
/// layer would chatter on the step, not slide).
fn law() -> Saturation {
    Saturation { rho: 200.0, eps: 0.5 }
}

/// The CSM's gains `S1 = (s_theta, s_omega)`, A/rad and A s/rad: they
/// place the sliding dynamics on `(s + WN)^2` for the nominal motor.
pub fn csm_gains() -> (f64, f64) {
    (WN * WN * J0 / KT0, (2.0 * WN - B / J0) * J0 / KT0)
}

/// The CSM's steady error `theta - theta_d` (rad) under a constant load
/// `load` (N m) on a motor of torque gain `kt`, once settled: the current
/// `i = load / kt` is held by `sigma = s_theta e + i = 0` up to the
/// boundary layer's offset `sigma = -eps s_omega (K_t0 / J0) i / rho`
/// (the reaching term balancing the equivalent control of the nominal
/// model), so `e = -(i / s_theta) (1 + eps s_omega K_t0 / (J0 rho))`.
/// The unmatched load leaves it; the DSM's integrator does not.
pub fn csm_steady_error(kt: f64, load: f64) -> f64 {
    let (s_theta, s_omega) = csm_gains();
    let l = law();
    -(load / kt / s_theta) * (1.0 + l.eps * s_omega * KT0 / (J0 * l.rho))
}

/// The CSM: `S1` places `(s + WN)^2` on the nominal motor.
pub fn csm() -> impl WithTruth<State: core::ops::Index<usize, Output = f64>> + Sync {
    let (s_theta, s_omega) = csm_gains();
    let manifold = RegularManifold::new(Matrix1x2::new(s_theta, s_omega), reference);
    let c = SmcController::new(model(), manifold, law()).with_coordinates(Augmented);
    FeedbackLoop::new(Motor::nominal(), c).with_actuator(current_loop())
}

/// The DSM: `W = (a1 s^2 + a2 s + a3) / (s (s + b2))`, all four poles on
/// ITAE-4 at `WN`, redesigned on line.
pub fn dsm() -> impl WithTruth<State: core::ops::Index<usize, Output = f64>> + Sync {
    let designer = PolePlacementDesigner::<2, 2>::builder(Vector2::new(1.0, 0.0))
        .integral_action()
        .prototype(Prototype::Itae(4), WN)
        .max_cond(1e8)
        .build()
        .expect("deg T = N1 + NQ");
    let m = model();
    let manifold = DynamicManifold::new(
        Vector2::new(1.0, 0.0),
        reference,
        designer,
        &vsc_core::plant::RegularForm::model(&m, 0.0),
    )
    .expect("the first design exists");
    let c = SmcController::new(m, manifold, law()).with_coordinates(Augmented);
    FeedbackLoop::new(Motor::nominal(), c).with_actuator(current_loop())
}

/// Run `i`'s motor, from its stream.
pub fn draw(rng: &mut ChaCha8Rng) -> Motor {
    let j = J0 * (1.0 + rng.random_range(-0.2..0.2));
    let kt = KT0 * (1.0 + rng.random_range(-0.1..0.1));
    let load = rng.random_range(0.0..0.1);
    Motor {
        j,
        kt,
        load: Signal::pulse(Pulse::step_from(load, LOAD_AT)),
    }
}

/// The columns of every run: `[e_end, e_peak, e_at_2s, i_peak]` (rad, rad,
/// rad, A), the error `theta_d - theta`; a run is lost when its error
/// passes 1 rad or is not finite. One typed closure a step ([`Channels`]),
/// compiled into the flight's loop.
fn measures<L: ClosedLoop<State: core::ops::Index<usize, Output = f64>>>() -> impl Measure<L> {
    let error = |s: &Step<'_, L>| reference(s.t).x1[0] - s.x[0];
    Channels::new(
        ["e_end", "e_peak", "e_at_2s", "i_peak"],
        [Fold::Final, Fold::Peak, Fold::At(2.0), Fold::Peak],
        move |s: &Step<'_, L>| {
            let e = error(s);
            [e, e, e, s.x[2]]
        },
    )
    .lost_when(move |s: &Step<'_, L>| !s.x[0].is_finite() || error(s).abs() > 1.0)
}

/// A loop type whose truth is swapped for a drawn motor.
pub trait WithTruth: ClosedLoop + Clone {
    /// This loop flying `m`.
    fn with_truth(&self, m: Motor) -> Self;
}

impl<A: vsc_core::blocks::Actuator, S, C> WithTruth for FeedbackLoop<Motor, A, S, C>
where
    FeedbackLoop<Motor, A, S, C>: ClosedLoop + Clone,
{
    fn with_truth(&self, m: Motor) -> Self {
        let mut l = self.clone();
        l.plant = m;
        l
    }
}

/// Flies `runs` dispersed motors under the loop `nominal` on `threads`
/// threads (0: one per core): the records, in run order.
pub fn campaign<L: WithTruth<State: core::ops::Index<usize, Output = f64>> + Sync>(
    nominal: &L,
    runs: usize,
    threads: usize,
) -> (Vec<RunRecord>, Report) {
    let span = Span::new(0.0, SPAN, 0.0005).expect("a valid span");
    let plan = Plan {
        runs,
        seed: 2026,
        threads,
        ..Plan::default()
    };
    let mut records = Vec::with_capacity(runs);
    let report = fly_loops(
        &plan,
        &span,
        &Rk4,
        &measures::<L>(),
        |_, rng| Ok::<_, String>((nominal.with_truth(draw(rng)), at_rest::<L>())),
        |r| {
            records.push(r.clone());
            Ok(())
        },
    )
    .expect("every motor flies");
    (records, report)
}

/// The loop's state at rest (every state zero).
fn at_rest<L: ClosedLoop>() -> L::State {
    <L::State as vsc_core::state::StateVector>::zeros()
}

/// The `p`-th percentile (0 to 100) of `v`, nearest rank.
pub fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[k]
}

/// Column `c` of the records, as magnitudes.
pub fn column(r: &[RunRecord], c: usize) -> Vec<f64> {
    r.iter().filter_map(|r| r.values[c]).map(f64::abs).collect()
}

pub fn main() {
    let mut args = std::env::args().skip(1);
    let runs = args
        .next()
        .map_or(10_000, |a| a.parse().expect("RUNS: a whole number"));
    let threads = args
        .next()
        .map_or(0, |a| a.parse().expect("THREADS: a whole number"));
    print(runs, threads);
}

/// Flies both campaigns and prints their percentiles.
pub fn print(runs: usize, threads: usize) {
    println!("{runs} dispersed motors (J +-20 %, K_t +-10 %, load 0 to 0.1 N m from 1.5 s), a 1 rad move:");
    println!(
        "{:>7} {:>14} {:>14} {:>14} {:>12} {:>6}",
        "", "|e| at 3 s", "|e| at 2 s", "peak |e|", "peak |i|", "lost"
    );
    for (name, (r, rep)) in [
        ("CSM", campaign(&csm(), runs, threads)),
        ("DSM", campaign(&dsm(), runs, threads)),
    ] {
        let lost = r.iter().filter(|r| r.lost_at.is_some()).count();
        for p in [1.0, 50.0, 99.0] {
            println!(
                "{name} p{p:<3} {:>14.3e} {:>14.3e} {:>14.3e} {:>12.3} {lost:>6}",
                percentile(&mut column(&r, 0), p),
                percentile(&mut column(&r, 2), p),
                percentile(&mut column(&r, 1), p),
                percentile(&mut column(&r, 3), p),
            );
        }
        println!(
            "      ({} runs on {} threads in {:.2} s)",
            rep.runs,
            rep.threads,
            rep.elapsed.as_secs_f64()
        );
    }
}

/// `cargo test` runs these (`test = true` in Cargo.toml): each run of a
/// campaign against its closed form, and the printout.
#[cfg(test)]
mod tests {
    #[test]
    fn a_dispersion_campaign_on_a_user_plant_meets_each_runs_closed_form() {
        use super::{campaign, csm, csm_steady_error, draw, dsm};
        use vsc_core::campaign::run_rng;
        let runs = 240;
        let (c, report) = campaign(&csm(), runs, 2);
        assert_eq!((report.runs, c.len()), (runs, runs));
        // Every CSM run settles on the steady error its own drawn load and
        // torque gain leave (1.5 s after the load, at poles of 20 rad/s).
        let mut worst = 0.0f64;
        for r in &c {
            let m = draw(&mut run_rng(2026, r.run as u64));
            let load = m.load.at(10.0);
            let e_end = -r.values[0].unwrap();
            let exact = csm_steady_error(m.kt, load);
            assert!((e_end - exact).abs() < 1e-7, "run {}: {e_end} vs {exact}", r.run);
            assert_eq!(r.lost_at, None);
            worst = worst.max(exact.abs());
        }
        assert!(worst > 0.02, "the largest loads leave {worst} rad");
        // The DSM's integrator removes every one of them.
        let (d, _) = campaign(&dsm(), runs, 2);
        for (r, rc) in d.iter().zip(&c) {
            let e = r.values[0].unwrap().abs();
            assert!(e < 1e-4, "run {}: {e}", r.run);
            let ec = rc.values[0].unwrap().abs();
            assert!(e < 0.01 * ec.max(1e-3), "run {}: DSM {e} vs CSM {ec}", r.run);
            assert_eq!(r.lost_at, None);
        }
        // One thread flies the same numbers.
        assert_eq!(campaign(&dsm(), 40, 1).0, d[..40].to_vec());
    }

    #[test]
    fn the_dispersed_motor_example_prints_its_percentiles() {
        super::print(60, 2);
    }
}
