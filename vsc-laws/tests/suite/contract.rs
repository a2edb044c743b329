//! Every manifold of vsc-laws keeps its extension contract: its `drift` and
//! `input_gain` agree with finite differences of its own `sigma` along the
//! design model ([`vsc_core::testing::check_manifold`]); and the check
//! catches a manifold that does not.

use nalgebra::{Matrix1, Matrix3, SMatrix, Vector1, Vector3};
use vsc_core::design::Prototype;
use vsc_core::manifold::{Regulation, Setpoint, SlidingManifold};
use vsc_core::plant::{RegularForm, RegularModel};
use vsc_core::testing::{check_manifold, Clause, ManifoldCheck};
use vsc_laws::csm::RegularManifold;
use vsc_laws::dsm::{ClosedFormDesigner, DynamicManifold, PolePlacementDesigner};
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::ltv::ScheduledPlant;

/// A tracking reference of the double integrator: `x1d = sin t`.
fn sine(t: f64) -> Setpoint<1, 1> {
    Setpoint {
        x1: Vector1::new(t.sin()),
        x1_dot: Vector1::new(t.cos()),
        x2: Vector1::new(t.cos()),
        x2_dot: Vector1::new(-t.sin()),
    }
}

/// A time-varying three-state plant of relative degree two from `h = e3`
/// (the launch vehicle's structure), with affine terms.
fn pitch_like() -> impl RegularForm<3, 1> {
    ScheduledPlant::undisturbed(|t: f64| {
        let mut m = RegularModel::<3, 1>::zeros();
        m.a11 = Matrix3::new(
            -0.02,
            300.0 + 2.0 * t,
            -9.0,
            0.002 + 1e-4 * t,
            -0.05,
            0.0,
            0.0,
            1.0,
            0.0,
        );
        m.a12 = Vector3::new(15.0, 2.0 + 0.1 * t, 0.0);
        m.a21 = SMatrix::<f64, 1, 3>::new(0.0, 0.0, 0.0);
        m.a22 = Matrix1::new(-10.0);
        m.b2 = Matrix1::new(10.0);
        m.c1 = Vector3::new(9.0, 0.0, 0.0);
        m
    })
}

fn check() -> ManifoldCheck {
    ManifoldCheck {
        times: (0.0, 10.0),
        ..ManifoldCheck::default()
    }
}

#[test]
fn the_conventional_manifolds_keep_their_contract() {
    let di = DoubleIntegrator::default();
    check_manifold(
        &RegularManifold::new(Matrix1::new(2.0), Regulation),
        &di,
        &check(),
    )
    .unwrap();
    check_manifold(&RegularManifold::new(Matrix1::new(3.0), sine), &di, &check()).unwrap();
    // Two states and an input gain that is not one (B2 = 10).
    let plant = pitch_like();
    let s1 = SMatrix::<f64, 1, 3>::new(0.001, 1.0, 2.0);
    check_manifold(&RegularManifold::new(s1, Regulation), &plant, &check()).unwrap();
}

#[test]
fn the_dynamic_manifolds_keep_their_contract() {
    let di = DoubleIntegrator::default();
    let target = Prototype::Itae(2).polynomial(2.0).unwrap();
    let designer: PolePlacementDesigner<1, 1> =
        PolePlacementDesigner::new(Vector1::new(1.0), [0.0], target.coeffs(), 2.0, 1e8).unwrap();
    let dsm = DynamicManifold::new(Vector1::new(1.0), sine, designer, &di.model(0.0)).unwrap();
    check_manifold(&dsm, &di, &check()).unwrap();
    // The launch vehicle's form: a three-state design plant, W of order two
    // with an integrator, designed in closed form.
    let plant = pitch_like();
    let closed = ClosedFormDesigner::itae(Vector3::new(0.0, 0.0, 1.0), 5.0, f64::INFINITY).unwrap();
    let dsm =
        DynamicManifold::new(Vector3::new(0.0, 0.0, 1.0), Regulation, closed, &plant.model(0.0)).unwrap();
    check_manifold(
        &dsm,
        &plant,
        &ManifoldCheck {
            scale: 0.1,
            ..check()
        },
    )
    .unwrap();
}

/// A manifold that delegates to `inner`, with one clause of its contract
/// broken on purpose.
#[derive(Clone)]
struct Broken<S> {
    inner: S,
    how: How,
}

#[derive(Clone, Copy, PartialEq)]
enum How {
    /// The drift's `x1` term with its sign flipped (`+ 2 k x1'` for `- ...`).
    FlippedTerm,
    /// The drift short by 0.1 % (a forgotten small term).
    SmallDrift,
    /// The default input gain `B2` where sigma weighs x2 by 2.
    DefaultGain,
}

impl<S: SlidingManifold<1, 1>> SlidingManifold<1, 1> for Broken<S> {
    type State = S::State;
    type Sample = S::Sample;
    type Preview = S::Preview;
    fn sample(&self, t: f64) -> S::Sample {
        self.inner.sample(t)
    }
    fn preview(&self, t: f64, m: &RegularModel<1, 1>) -> S::Preview {
        self.inner.preview(t, m)
    }
    fn sigma(&self, s: &S::Sample, x1: &Vector1<f64>, x2: &Vector1<f64>, z: &S::State) -> Vector1<f64> {
        let k = if self.how == How::DefaultGain { 2.0 } else { 1.0 };
        self.inner.sigma(s, x1, x2, z) * k
    }
    fn drift(
        &self,
        s: &S::Sample,
        x1: &Vector1<f64>,
        x2: &Vector1<f64>,
        z: &S::State,
        m: &RegularModel<1, 1>,
    ) -> Vector1<f64> {
        let d = self.inner.drift(s, x1, x2, z, m);
        match self.how {
            // sigma = 2 x1 + x2: its x1 term contributes 2 x1' = 2 x2.
            How::FlippedTerm => d - m.x1_dot(x1, x2) * 4.0,
            How::SmallDrift => d * 0.999,
            How::DefaultGain => d * 2.0,
        }
    }
}

#[test]
fn the_check_catches_a_flipped_sign_a_small_error_and_a_wrong_default_gain() {
    let di = DoubleIntegrator::default();
    let inner = RegularManifold::new(Matrix1::new(2.0), Regulation);
    for (how, clause) in [
        (How::FlippedTerm, Clause::Drift { row: 0 }),
        (How::SmallDrift, Clause::Drift { row: 0 }),
        (How::DefaultGain, Clause::InputGain { row: 0, column: 0 }),
    ] {
        let e = check_manifold(
            &Broken {
                inner: inner.clone(),
                how,
            },
            &di,
            &check(),
        )
        .unwrap_err();
        assert_eq!(e.clause, clause);
        assert!((e.claimed - e.measured).abs() > 100.0 * e.error_bound, "{e}");
        // The message names the clause, both values and the point.
        let text = e.to_string();
        assert!(text.contains("at t = ") && text.contains("x1 = "), "{text}");
    }
}
