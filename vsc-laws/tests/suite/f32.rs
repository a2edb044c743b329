//! Controllers entirely in `f32`, as a flight computer would run them: the
//! catalogue double integrator under a conventional manifold, and a dynamic
//! manifold whose compensator is redesigned on line (closed form, estimated
//! conditioning) in `f32`. Each flight is the same code as its `f64` twin,
//! and the two agree to a bound derived from `f32`'s unit roundoff.
//!
//! The bound: each operation of the `f32` flight rounds with a relative
//! error of at most `u = 2^-24`. The loops here contract (both are
//! exponentially stable inside the boundary layer, and the states are
//! integrated by RK4 with a step far below the fastest time constant), so
//! the rounding of each step decays instead of accumulating without bound:
//! the deviation from the `f64` flight stays within `K u |x|max`, with `K`
//! the number of operations a step feeds back times the loop's gain from
//! an input error to the state. Measured: 8 for the double integrator, 170
//! for the DSM; `K = 500` is taken (3e-5 relative), while a wrong design or
//! a sign error would move the flights apart by order one.

use nalgebra::{Matrix1, Matrix3, SVector, Vector3};
use vsc_core::controller::{SmcController, Split};
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::{Regulation, Setpoint};
use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
use vsc_core::scalar::{Element, Real};
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_laws::csm::RegularManifold;
use vsc_laws::dsm::{ClosedFormDesigner, DynamicManifold, EstimatedCondition};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::DoubleIntegrator;

/// `f32`'s unit roundoff.
const U32: f64 = f32::EPSILON as f64 / 2.0;
/// The bound's constant (see the module docs).
const K: f64 = 500.0;

/// `v` in `T` (`Element` is also a nalgebra `RealField`, whose
/// `FromPrimitive::from_f64` would be ambiguous).
fn c<T: Real>(v: f64) -> T {
    <T as Real>::from_f64(v)
}

/// The CSM on the double integrator from `x0 = (1, 0)`, in `T`: the
/// trajectory of `x1` every 100 steps and the final state.
fn double_integrator<T: Element>() -> (Vec<f64>, [f64; 2]) {
    let law = Saturation {
        rho: c::<T>(2.0),
        eps: c::<T>(0.05),
    };
    let manifold = RegularManifold::new(Matrix1::new(c::<T>(1.5)), Regulation);
    let c = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::<_, 1, 1, T>::new(DoubleIntegrator::default()), c);
    let x0 = sys.state(SVector::<T, 2>::new(T::one(), T::zero()));
    let span = Span::new(0.0, 10.0, 1e-3).unwrap();
    let mut traj = Vec::new();
    let end = simulate(&mut sys, &Rk4, x0, &span, |st| {
        if st.k % 100 == 0 {
            traj.push(st.x[0].to_f64());
        }
        Flow::Continue
    });
    (traj, [end.x[0].to_f64(), end.x[1].to_f64()])
}

#[test]
fn a_csm_on_the_double_integrator_flies_in_f32() {
    let (t32, e32) = double_integrator::<f32>();
    let (t64, e64) = double_integrator::<f64>();
    // The f64 flight converges: sigma = 1.5 x1 + x2 -> 0, then x1 ~ e^(-1.5 t).
    assert!(e64[0].abs() < 1e-4 && e64[1].abs() < 2e-4, "f64 end {e64:?}");
    let bound = K * U32 * 1.0; // |x|max = |x0| = 1
    let worst = t32
        .iter()
        .zip(&t64)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("f32 CSM: x1 within {worst:e} of f64 (bound {bound:e})");
    assert!(
        worst <= bound,
        "f32 x1 moves {worst:e} from f64 (bound {bound:e})"
    );
    assert!((e32[0] - e64[0]).abs() <= bound && (e32[1] - e64[1]).abs() <= bound);
    // Not the same flight by accident: f32 did round.
    assert!(worst > 0.0);
}

/// A servo-augmented pitch plane of time-varying coefficients in `T`:
/// `x1 = (w, q, theta)`, `x2 = delta` (servo `tau`), `u = delta_c`, with
/// a constant unmatched disturbance `d` on `q'` in the truth.
#[derive(Clone, Copy, Debug)]
struct Pitch {
    d: f64,
}

const TAU: f64 = 0.05;

impl<T: Real> RegularForm<3, 1, T> for Pitch {
    fn model(&self, t: f64) -> RegularModel<3, 1, T> {
        let c = T::from_f64;
        // An unstable airframe whose moment gain grows with time.
        let m_w = 0.8 * (1.0 + 0.2 * (0.1 * t).sin());
        let m_d = 2.0 * (1.0 + 0.05 * t);
        RegularModel {
            a11: Matrix3::new(
                c(-0.5),
                c(1.0),
                c(0.0),
                c(m_w),
                c(-0.3),
                c(0.0),
                c(0.0),
                c(1.0),
                c(0.0),
            ),
            a12: Vector3::new(c(0.0), c(m_d), c(0.0)),
            a21: SVector::<T, 3>::zeros().transpose(),
            a22: Matrix1::new(c(-1.0 / TAU)),
            b2: Matrix1::new(c(1.0 / TAU)),
            c1: SVector::zeros(),
            c2: SVector::zeros(),
        }
    }
    fn disturbance(&self, _t: f64) -> (SVector<T, 3>, SVector<T, 1>) {
        (
            Vector3::new(T::zero(), c::<T>(self.d), T::zero()),
            SVector::zeros(),
        )
    }
}

/// The DSM tracking `theta = 0.1` rad against the disturbance, designed on
/// line in `T` at every step: theta every 100 steps, the final error and
/// the number of redesigns and holds.
fn dsm<T: Element>() -> (Vec<f64>, f64, u64, u64) {
    let h = Vector3::new(0.0, 0.0, 1.0);
    let designer = ClosedFormDesigner::itae(h, 2.0, 1e6)
        .unwrap()
        .with_conditioning(EstimatedCondition)
        .cast::<T>();
    let target = |_t: f64| Setpoint::<3, 1, T> {
        x1: Vector3::new(T::zero(), T::zero(), c::<T>(0.1)),
        ..Setpoint::zero()
    };
    let model = Pitch { d: 0.0 };
    let manifold = DynamicManifold::new(h.map(c::<T>), target, designer, &model.model(0.0)).unwrap();
    let law = Saturation {
        rho: c::<T>(0.3 / TAU),
        eps: c::<T>(0.01),
    };
    let c: SmcController<_, Split, _, _, 3, 1, T> = SmcController::new(model, manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::<_, 3, 1, T>::new(Pitch { d: 0.2 }), c);
    let x0 = sys.state(SVector::<T, 4>::zeros());
    let span = Span::new(0.0, 20.0, 1e-3).unwrap();
    let mut traj = Vec::new();
    let end = simulate(&mut sys, &Rk4, x0, &span, |st| {
        if st.k % 100 == 0 {
            traj.push(st.x[2].to_f64());
        }
        Flow::Continue
    });
    let d = &sys.controller.manifold.design;
    (traj, 0.1 - end.x[2].to_f64(), d.attempts, d.held_steps)
}

#[test]
fn a_dsm_redesigned_on_line_in_f32_tracks_against_an_unmatched_disturbance() {
    let (t32, e32, attempts, held) = dsm::<f32>();
    let (t64, e64, _, held64) = dsm::<f64>();
    // The integrator of W takes out the constant unmatched disturbance (what
    // is left, 1e-4 of the step, is the plant's drift under a frozen design).
    assert!(e64.abs() < 1e-3 * 0.1, "f64 final error {e64:e}");
    let peak = t64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let bound = K * U32 * peak;
    let worst = t32
        .iter()
        .zip(&t64)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("f32 DSM: theta within {worst:e} rad of f64 (bound {bound:e}); final errors {e32:e}, {e64:e}");
    assert!(
        worst <= bound,
        "f32 theta moves {worst:e} rad from f64 (bound {bound:e})"
    );
    assert!(e32.abs() <= e64.abs() + bound, "f32 final error {e32:e}");
    // Every step redesigned, in f32, and none held.
    assert_eq!(
        attempts, 20_001,
        "a redesign at each of the 20 001 control instants"
    );
    assert_eq!((held, held64), (0, 0));
    assert!(worst > 0.0, "the f32 flight rounded");
}
