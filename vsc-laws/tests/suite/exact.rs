//! Exact frozen loops: `linearize_exact` flies the loop in dual numbers and
//! reads `A`, `B`, `K` off the partials. Against hand-derived matrices it is
//! exact to rounding, where the central differences of `linearize` carry
//! `u |f| / step` (affine loops) or the curvature (smooth nonlinear ones).

use approx::assert_relative_eq;
use nalgebra::{DMatrix, Matrix1, SVector};
use vsc_core::controller::SmcController;
use vsc_core::dual::Dual;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::frozen::{linearize, linearize_exact, LinearizeError};
use vsc_core::manifold::Regulation;
use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
use vsc_core::reaching::ReachingLaw;
use vsc_core::scalar::Real;
use vsc_core::sim::ClosedLoop;
use vsc_laws::csm::RegularManifold;
use vsc_laws::reaching::{Saturation, Smooth};
use vsc_laws::terminal::FastTerminalManifold;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::catalog::DoubleIntegrator;

const LAMBDA: f64 = 2.0;
const LAW: Saturation = Saturation { rho: 0.5, eps: 0.01 };

/// The largest entrywise `|a - b| / (1 + |b|)`.
fn gap(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / (1.0 + y.abs()))
        .fold(0.0, f64::max)
}

/// The CSM `u = -lambda x2 - (rho/eps) sigma` on the double integrator
/// behind a servo of lag `tau`, in the scalar `T`.
fn csm_loop<T: Real<Elem = f64>>(
    tau: f64,
) -> impl ClosedLoop<State = SVector<T, 3>, Control = SVector<T, 1>> + Clone {
    let c = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW.splat::<T>(),
    );
    FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), c)
        .with_actuator(FirstOrderActuator::new(tau, f64::INFINITY).unwrap().to_scalar())
}

#[test]
fn an_affine_loop_is_exact_where_the_differences_round() {
    let tau = 0.05;
    let k = LAW.rho / LAW.eps;
    let x0 = SVector::<f64, 3>::new(0.1, -0.2 + 1e-4, 0.05);
    let (f, _) = linearize_exact(&csm_loop::<Dual<4>>(tau), 0.0, 1e-3, &x0).unwrap();
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0 / tau]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0 / tau]);
    let kk = DMatrix::from_row_slice(1, 3, &[-k * LAMBDA, -(LAMBDA + k), 0.0]);
    // Exact: the same products of the same constants.
    assert_eq!(f.a, a);
    assert_eq!(f.b, b);
    assert!(gap(&f.k, &kk) <= 1e-15, "{} vs {kk}", f.k);
    assert_eq!(f.u0.len(), 1);
    // The base command is the f64 loop's, bit for bit.
    let d = linearize(&csm_loop::<f64>(tau), 0.0, 1e-3, &x0).unwrap();
    assert_eq!(f.u0[0].to_bits(), d.u0[0].to_bits());
    // The differences agree to their own error (about u |f| / step).
    for (exact, diff) in [(&f.a, &d.a), (&f.b, &d.b), (&f.k, &d.k)] {
        assert!(gap(diff, exact) <= 1e-9, "{diff} vs {exact}");
    }
}

#[test]
fn a_smooth_nonlinear_loop_gets_its_tangent_to_rounding() {
    // The fast terminal manifold off its origin (see tests/frozen.rs for the
    // derivation): central differences are within 1e-7 (the curvature
    // times the step); the duals are within rounding.
    let (alpha, beta, g) = (2.0, 1.0, 0.5);
    let m = FastTerminalManifold::new(alpha, beta, g, 1e-9).unwrap();
    let law = Smooth { rho: 0.5, eps: 0.01 };
    let controller = || SmcController::new(DoubleIntegrator::default(), m, law);
    let x1: f64 = 0.02;
    let x2 = -(alpha * x1 + beta * x1.powf(g)) + 1e-4;
    let x0 = SVector::<f64, 2>::new(x1, x2);
    let dual = FeedbackLoop::new(
        RegularPlant::<_, 1, 1, Dual<3>>::new(DoubleIntegrator::default()),
        controller().with_laws(|l: Smooth| Smooth {
            rho: Dual::constant(l.rho),
            eps: Dual::constant(l.eps),
        }),
    );
    let (f, at) = linearize_exact(&dual, 1.0, 1e-3, &x0).unwrap();
    let s = at.controller.last().unwrap().sigma[0].re;
    // rate = -rho tanh(sigma / eps): d rate / d sigma = -(rho / eps) (1 - tanh^2).
    let th = (s / law.eps).tanh();
    let dk = law.rho / law.eps * (1.0 - th * th);
    let slope = alpha + beta * g * x1.powf(g - 1.0);
    let want = DMatrix::from_row_slice(
        1,
        2,
        &[
            -beta * g * (g - 1.0) * x1.powf(g - 2.0) * x2 - dk * slope,
            -slope - dk,
        ],
    );
    let exact = gap(&f.k, &want);
    assert!(exact <= 1e-13, "exact within {exact:e}: {} vs {want}", f.k);
    let f64_loop = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), controller());
    let d = linearize(&f64_loop, 1.0, 1e-3, &x0).unwrap();
    let diff = gap(&d.k, &want);
    assert!(diff <= 1e-6, "differences within {diff:e}");
    println!("K: duals within {exact:e} of the tangent, central differences {diff:e}");
    // The smooth law's own rate, for the record of what was differentiated.
    assert_relative_eq!(law.rate(s), -law.rho * th, max_relative = 1e-15);
}

#[derive(Clone, Copy, Debug)]
struct Vanishing;

impl<T: Real> RegularForm<1, 1, T> for Vanishing {
    fn model(&self, t: f64) -> RegularModel<1, 1, T> {
        let mut m = RegularModel::zeros();
        m.a12 = Matrix1::new(T::one());
        m.b2 = Matrix1::new(T::from_f64(t));
        m
    }
}

#[test]
fn a_held_command_and_a_non_finite_state_are_refused() {
    let c = SmcController::new(
        Vanishing,
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW.splat::<Dual<3>>(),
    );
    let sys = FeedbackLoop::new(RegularPlant::<_, 1, 1, Dual<3>>::new(Vanishing), c);
    let x0 = SVector::<f64, 2>::new(0.0, 0.0);
    assert!(matches!(
        linearize_exact(&sys, 0.0, 1e-3, &x0),
        Err(LinearizeError::Held { .. })
    ));
    let (f, at) = linearize_exact(&sys, 2.0, 1e-3, &x0).unwrap();
    assert_eq!(f.b[(1, 0)], 2.0);
    assert_eq!(f.k[(0, 1)], -(LAMBDA + LAW.rho / LAW.eps) / 2.0);
    // The loop returned formed its command at the base state.
    assert!(at.controller.last().is_some());
    let bad = SVector::<f64, 2>::new(f64::NAN, 0.0);
    assert!(matches!(
        linearize_exact(&sys, 2.0, 1e-3, &bad),
        Err(LinearizeError::NotFinite { what: "state", .. })
    ));
}

#[test]
fn at_a_kink_the_duals_take_the_side_they_are_on() {
    // On the boundary layer's edge (sigma = eps exactly) the differences
    // refuse the base state; the duals give the matrix of the side the value
    // is on, here outside the layer (the law's gain zero): documented, and
    // the reason the study keeps |sigma| < eps / 2 at its base states.
    let tau = 0.05;
    let edge = SVector::<f64, 3>::new(0.0, LAW.eps, 0.0);
    assert!(matches!(
        linearize(&csm_loop::<f64>(tau), 0.0, 1e-3, &edge),
        Err(LinearizeError::NotAffine { .. } | LinearizeError::Jump { .. })
    ));
    let (f, _) = linearize_exact(&csm_loop::<Dual<4>>(tau), 0.0, 1e-3, &edge).unwrap();
    let inside = -(LAMBDA + LAW.rho / LAW.eps);
    assert!(f.k[(0, 1)] == -LAMBDA || f.k[(0, 1)] == inside, "{}", f.k);
}
