//! Frozen-time linearisation of framework loops with known linear laws:
//! the closed-loop matrix inside the boundary layer, the broken loop's sign,
//! and the refusals (a kink within the step, a held command).

use approx::assert_relative_eq;
use nalgebra::{DMatrix, Matrix1, SVector};
use vsc_core::controller::SmcController;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::frozen::{linearize, FrozenTime, LinearizeError};
use vsc_core::manifold::Regulation;
use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_laws::csm::RegularManifold;
use vsc_laws::reaching::Saturation;
use vsc_plants::actuator::FirstOrderActuator;
use vsc_plants::catalog::DoubleIntegrator;

const LAMBDA: f64 = 2.0;
const LAW: Saturation = Saturation { rho: 0.5, eps: 0.01 };

fn csm() -> SmcController<
    DoubleIntegrator,
    vsc_core::controller::Split,
    RegularManifold<Regulation, 1, 1>,
    Saturation,
    1,
    1,
> {
    SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW,
    )
}

fn assert_matrix(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) {
    assert_eq!(a.shape(), b.shape());
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b.iter()) {
        worst = worst.max((x - y).abs() / (1.0 + y.abs()));
        assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{a} vs {b}");
    }
    println!("central differences within {worst:e} of the exact matrix (tolerance {tol:e})");
}

#[test]
fn a_csm_on_a_double_integrator_has_the_hand_derived_frozen_loop() {
    // u = -lambda x2 - (rho/eps) sigma, sigma = lambda x1 + x2, inside the layer.
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), csm());
    let k = LAW.rho / LAW.eps;
    let x0 = SVector::<f64, 2>::new(0.3, -0.6 + 1e-4);
    let f = linearize(&sys, 1.0, 1e-3, &x0).unwrap();
    assert_matrix(&f.a, &DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]), 1e-9);
    assert_matrix(&f.b, &DMatrix::from_row_slice(2, 1, &[0.0, 1.0]), 1e-9);
    assert_matrix(
        &f.k,
        &DMatrix::from_row_slice(1, 2, &[-k * LAMBDA, -(LAMBDA + k)]),
        1e-9,
    );
    // Poles -lambda (the sliding mode) and -rho/eps (the layer).
    let cl = f.closed();
    assert_relative_eq!(cl.trace(), -(LAMBDA + k), max_relative = 1e-9);
    assert_relative_eq!(cl.determinant(), LAMBDA * k, max_relative = 1e-9);
    // The broken loop has the negative-feedback sign: A - B C = A + B K.
    let l = f.loop_at_input(0).unwrap();
    assert_matrix(&(&l.a - &l.b * l.c.transpose()), &cl, 1e-12);
    assert!(f.loop_at_input(1).is_none());
}

#[test]
fn an_actuator_adds_its_lag_and_the_controller_reads_through_it() {
    let tau = 0.05;
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), csm())
        .with_actuator(FirstOrderActuator::new(tau, f64::INFINITY).unwrap());
    let k = LAW.rho / LAW.eps;
    let x0 = SVector::<f64, 3>::new(0.1, -0.2, 0.05);
    let f = linearize(&sys, 0.0, 1e-3, &x0).unwrap();
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0 / tau]);
    assert_matrix(&f.a, &a, 1e-9);
    assert_matrix(&f.b, &DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0 / tau]), 1e-9);
    assert_matrix(
        &f.k,
        &DMatrix::from_row_slice(1, 3, &[-k * LAMBDA, -(LAMBDA + k), 0.0]),
        1e-9,
    );
}

#[test]
fn the_frozen_matrix_predicts_the_loop_inside_the_boundary_layer() {
    let tau = 0.05;
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), csm())
        .with_actuator(FirstOrderActuator::new(tau, f64::INFINITY).unwrap());
    let x0 = SVector::<f64, 3>::new(0.1, -0.2, 0.0);
    let f = linearize(&sys, 0.0, 1e-3, &x0).unwrap();
    let cl = f.closed();
    // The difference of two flights is the linear response (the loop is
    // affine in its layer); the flights use a fine step so that the hold
    // adds little.
    let dx = SVector::<f64, 3>::new(1e-5, -1e-5, 2e-5);
    let h = 1e-5;
    let span = Span::new(0.0, 0.2, h).unwrap();
    let fly = |x: SVector<f64, 3>| {
        let mut s = FrozenTime {
            inner: sys.clone(),
            t: 0.0,
        };
        simulate(&mut s, &Rk4, x, &span, |_| Flow::Continue).x
    };
    let diff = fly(x0 + dx) - fly(x0);
    let lin = (cl * 0.2).exp() * nalgebra::DVector::from_column_slice(dx.as_slice());
    for i in 0..3 {
        assert!((diff[i] - lin[i]).abs() <= 2e-3 * dx.amax(), "{diff} vs {lin}");
    }
}

#[test]
fn a_kink_within_the_step_is_refused_not_linearised() {
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), csm());
    // sigma = lambda x1 + x2 exactly on the edge of the layer.
    let x0 = SVector::<f64, 2>::new(0.0, LAW.eps);
    match linearize(&sys, 0.0, 1e-3, &x0) {
        Err(LinearizeError::NotAffine {
            what: "k", wrt: "x", ..
        }) => {}
        other => panic!("{other:?}"),
    }
    let msg = linearize(&sys, 0.0, 1e-3, &x0).unwrap_err().to_string();
    assert!(msg.contains("not linear") && msg.contains("t = 0.0 s"), "{msg}");
    let bad = SVector::<f64, 2>::new(f64::NAN, 0.0);
    assert!(matches!(
        linearize(&sys, 0.0, 1e-3, &bad),
        Err(LinearizeError::NotFinite { what: "state", .. })
    ));
}

/// `x1' = x2`, `x2' = g(t) u` with `g(0) = 0`: no control law at t = 0.
#[test]
fn a_relay_on_its_switching_surface_is_refused_not_given_a_huge_gain() {
    // sign(0) = 0 is the mean of the two sides: the forward and backward
    // halves of the jump are equal, and only the half step tells it.
    let relay = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        vsc_laws::reaching::Sign { rho: 1.0 },
    );
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), relay);
    let on = SVector::<f64, 2>::new(0.0, 0.0);
    match linearize(&sys, 0.0, 1e-3, &on) {
        Err(LinearizeError::Jump {
            what: "k",
            wrt: "x",
            at_step,
            at_half_step,
            ..
        }) => assert!(
            (at_half_step / at_step - 2.0).abs() < 1e-6,
            "{at_step} {at_half_step}"
        ),
        other => panic!("{other:?}"),
    }
    let msg = linearize(&sys, 0.0, 1e-3, &on).unwrap_err().to_string();
    assert!(msg.contains("jump sits at the base state"), "{msg}");
    // Off the surface the relay is a constant: the control is affine, only
    // the equivalent control's -lambda x2 has a gain.
    let off = SVector::<f64, 2>::new(0.1, 0.0);
    let f = linearize(&sys, 0.0, 1e-3, &off).unwrap();
    assert_matrix(&f.k, &DMatrix::from_row_slice(1, 2, &[0.0, -LAMBDA]), 1e-9);
}

#[test]
fn a_layer_thinner_than_the_step_is_resolved_by_halving_it() {
    // eps = 1e-8: a step of 1e-6 in x1 moves sigma by 2e-6, out of the layer
    // on both sides alike, and the quotient would be clipped to rho / step.
    let thin = Saturation { rho: 0.5, eps: 1e-8 };
    let c = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        thin,
    );
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), c);
    let f = linearize(&sys, 0.0, 1e-3, &SVector::<f64, 2>::new(0.0, 0.0)).unwrap();
    let k = thin.rho / thin.eps;
    assert_matrix(
        &f.k,
        &DMatrix::from_row_slice(1, 2, &[-k * LAMBDA, -(LAMBDA + k)]),
        1e-6,
    );
}

#[derive(Clone, Copy, Debug)]
struct Vanishing;

impl RegularForm<1, 1> for Vanishing {
    fn model(&self, t: f64) -> RegularModel<1, 1> {
        let mut m = RegularModel::zeros();
        m.a12 = Matrix1::new(1.0);
        m.b2 = Matrix1::new(t);
        m
    }
}

#[test]
fn a_held_command_is_refused() {
    let c = SmcController::new(
        Vanishing,
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW,
    );
    let sys = FeedbackLoop::new(RegularPlant::new(Vanishing), c);
    let x0 = SVector::<f64, 2>::new(0.0, 0.0);
    assert!(matches!(
        linearize(&sys, 0.0, 1e-3, &x0),
        Err(LinearizeError::Held { .. })
    ));
    let f = linearize(&sys, 2.0, 1e-3, &x0).unwrap();
    assert_relative_eq!(f.b[(1, 0)], 2.0, max_relative = 1e-9);
    // G = 2: the control halves, the loop is the same.
    assert_relative_eq!(
        f.k[(0, 1)],
        -(LAMBDA + LAW.rho / LAW.eps) / 2.0,
        max_relative = 1e-9
    );
    // The loop returned is the one linearised: it formed its command at the
    // base state (sigma = lambda x1 + x2 there); the one it was cloned from
    // formed none.
    let xb = SVector::<f64, 2>::new(1e-3, 0.0);
    let (_, at) = vsc_core::frozen::linearize_loop(&sys, 2.0, 1e-3, &xb).unwrap();
    let sigma = at.controller.last().unwrap().sigma[0];
    assert_relative_eq!(sigma, LAMBDA * 1e-3, max_relative = 1e-12);
    assert!(sys.controller.last().is_none());
}

#[test]
fn a_smooth_nonlinear_loop_linearises_to_its_tangent() {
    // The fast terminal manifold off its origin, inside the layer: the loop
    // is smooth but not affine (|x1|^gamma), so the halves of each
    // difference differ by the curvature. u = -drift - (rho/eps) sigma with
    // sigma = x2 + alpha x1 + beta |x1|^g sign x1, drift = (alpha + beta g |x1|^(g-1)) x2:
    //   du/dx1 = -beta g (g-1) |x1|^(g-2) sign(x1) x2 - (rho/eps)(alpha + beta g |x1|^(g-1)),
    //   du/dx2 = -(alpha + beta g |x1|^(g-1)) - rho/eps.
    use vsc_laws::terminal::FastTerminalManifold;
    let (alpha, beta, g) = (2.0, 1.0, 0.5);
    let m = FastTerminalManifold::new(alpha, beta, g, 1e-9).unwrap();
    let sys = FeedbackLoop::new(
        RegularPlant::new(DoubleIntegrator::default()),
        SmcController::new(DoubleIntegrator::default(), m, LAW),
    );
    let x1: f64 = 0.02;
    let x2 = -(alpha * x1 + beta * x1.powf(g)) + 1e-4;
    let f = linearize(&sys, 1.0, 1e-3, &SVector::<f64, 2>::new(x1, x2)).unwrap();
    let k = LAW.rho / LAW.eps;
    let slope = alpha + beta * g * x1.powf(g - 1.0);
    let want = DMatrix::from_row_slice(
        1,
        2,
        &[
            -beta * g * (g - 1.0) * x1.powf(g - 2.0) * x2 - k * slope,
            -slope - k,
        ],
    );
    assert_matrix(&f.k, &want, 1e-7);
    // A kink is still told from a curvature: the same loop with its base
    // state on the layer's edge is refused.
    let edge = -(alpha * x1 + beta * x1.powf(g)) + LAW.eps;
    assert!(matches!(
        linearize(&sys, 1.0, 1e-3, &SVector::<f64, 2>::new(x1, edge)),
        Err(LinearizeError::NotAffine { .. } | LinearizeError::Jump { .. })
    ));
}

mod run_time_blocks {
    //! The framework's `Option` blocks (`vsc_core::blocks`): one loop type
    //! for a servo and a gyro given or not, which flies and freezes as the
    //! loop built with the blocks or without them, bit for bit.
    use super::*;
    use vsc_core::sim::record;
    use vsc_plants::sensor::{ChannelSensor, SecondOrderSensor};

    type Gyro = ChannelSensor<SecondOrderSensor, 2, 1>;

    fn servo() -> FirstOrderActuator {
        // A rate limit the flight meets, so that the servo's nonlinear
        // branch is flown too.
        FirstOrderActuator::new(0.05, 2.0).unwrap()
    }

    fn gyro() -> Gyro {
        ChannelSensor::new(SecondOrderSensor::new(60.0, 0.7).unwrap())
    }

    fn plant() -> RegularPlant<DoubleIntegrator, 1, 1> {
        RegularPlant::new(DoubleIntegrator::default())
    }

    /// The loop of `servo` and `gyro` as options (state `[x1, x2, servo,
    /// gyro, gyro_rate]`).
    fn optional(
        s: Option<FirstOrderActuator>,
        g: Option<Gyro>,
    ) -> impl vsc_core::sim::ClosedLoop<State = SVector<f64, 5>, Control = SVector<f64, 1>> + Clone {
        FeedbackLoop::new(plant(), csm()).with_actuator(s).with_sensor(g)
    }

    const X0: [f64; 2] = [0.4, -0.1];

    /// The optional loop's trace with its idle states dropped, and its
    /// frozen loop at t = 0 without them.
    fn optional_results(s: Option<FirstOrderActuator>, g: Option<Gyro>) -> (Vec<Vec<f64>>, Vec<String>) {
        let mut sys = FeedbackLoop::new(plant(), csm()).with_actuator(s).with_sensor(g);
        let idle = sys.idle_states();
        // The stacked state [x1, x2, servo, gyro, gyro_rate].
        let expected: Vec<usize> = [(s.is_none(), 2..3), (g.is_none(), 3..5)]
            .into_iter()
            .filter_map(|(idle, r)| idle.then_some(r))
            .flatten()
            .collect();
        assert_eq!(idle, expected);
        let x0 = SVector::<f64, 5>::new(X0[0], X0[1], 0.0, 0.0, 0.0);
        let (_, mut r) = record(&mut sys, &Rk4, x0, &Span::new(0.0, 3.0, 1e-3).unwrap(), 7);
        r.retain_channels(|j, _| j == 0 || !idle.contains(&(j - 1)));
        (r.rows().map(<[f64]>::to_vec).collect(), r.names().to_vec())
    }

    fn typed_results<L>(mut sys: L, x0: L::State) -> Vec<Vec<f64>>
    where
        L: vsc_core::sim::ClosedLoop,
        L::State: vsc_core::state::StateVector<Scalar = f64>,
        L::Control: vsc_core::state::StateVector<Scalar = f64>,
    {
        let (_, r) = record(&mut sys, &Rk4, x0, &Span::new(0.0, 3.0, 1e-3).unwrap(), 7);
        r.rows().map(<[f64]>::to_vec).collect()
    }

    #[test]
    fn each_choice_flies_bit_for_bit_as_the_loop_of_its_own_type() {
        let base = FeedbackLoop::new(plant(), csm());
        let x = SVector::<f64, 2>::from_row_slice(&X0);
        type Case = (Option<FirstOrderActuator>, Option<Gyro>, Vec<Vec<f64>>, usize);
        let cases: [Case; 4] = [
            (None, None, typed_results(base.clone(), x), 2),
            (
                Some(servo()),
                None,
                typed_results(
                    base.clone().with_actuator(servo()),
                    SVector::<f64, 3>::new(X0[0], X0[1], 0.0),
                ),
                3,
            ),
            (
                None,
                Some(gyro()),
                typed_results(
                    base.clone().with_sensor(gyro()),
                    SVector::<f64, 4>::new(X0[0], X0[1], 0.0, 0.0),
                ),
                4,
            ),
            (
                Some(servo()),
                Some(gyro()),
                typed_results(
                    base.clone().with_actuator(servo()).with_sensor(gyro()),
                    SVector::<f64, 5>::new(X0[0], X0[1], 0.0, 0.0, 0.0),
                ),
                5,
            ),
        ];
        for (s, g, typed, states) in cases {
            let what = format!("servo {}, gyro {}", s.is_some(), g.is_some());
            let (rows, names) = optional_results(s, g);
            // t, the loop's states, the command.
            assert_eq!(names.len(), 1 + states + 1, "{what}: {names:?}");
            assert_eq!(rows.len(), typed.len(), "{what}");
            assert!(rows.len() > 400, "{what}: a flight of 3 s, every 7th step");
            for (k, (a, b)) in rows.iter().zip(&typed).enumerate() {
                let (a, b): (Vec<u64>, Vec<u64>) = (
                    a.iter().map(|v| v.to_bits()).collect(),
                    b.iter().map(|v| v.to_bits()).collect(),
                );
                assert_eq!(a, b, "{what}: row {k}");
            }
            // The flight moved (so that the equality says something).
            assert!((rows[rows.len() - 1][1] - X0[0]).abs() > 0.1, "{what}");
        }
    }

    #[test]
    fn idle_states_are_dropped_exactly_from_the_frozen_loop_and_live_ones_refused() {
        let x0 = SVector::<f64, 5>::new(0.1, -0.2 + 1e-4, 0.0, 0.0, 0.0);
        let idle = FeedbackLoop::new(plant(), csm())
            .with_actuator(None::<FirstOrderActuator>)
            .with_sensor(None::<Gyro>)
            .idle_states();
        assert_eq!(idle, [2, 3, 4]);
        let f = linearize(&optional(None, None), 0.5, 1e-3, &x0).unwrap();
        let dropped = f.without_states(&idle).unwrap();
        let typed = linearize(
            &FeedbackLoop::new(plant(), csm()),
            0.5,
            1e-3,
            &x0.fixed_rows::<2>(0).into_owned(),
        )
        .unwrap();
        assert_eq!(dropped, typed, "the same matrices, to the bit");
        // With the servo given, its state is live: refused, the rest kept.
        let x0 = SVector::<f64, 5>::new(0.1, -0.2 + 1e-4, 0.01, 0.0, 0.0);
        let f = linearize(&optional(Some(servo()), None), 0.5, 1e-3, &x0).unwrap();
        assert!(matches!(
            f.without_states(&[2]),
            Err(LinearizeError::Coupled { state: 2, .. })
        ));
        assert!(matches!(
            f.without_states(&[5]),
            Err(LinearizeError::Coupled { state: 5, .. })
        ));
        let kept = f.without_states(&[3, 4]).unwrap();
        assert_eq!(kept.states(), 3);
        let typed = linearize(
            &FeedbackLoop::new(plant(), csm()).with_actuator(servo()),
            0.5,
            1e-3,
            &x0.fixed_rows::<3>(0).into_owned(),
        )
        .unwrap();
        assert_eq!(kept, typed);
    }
}

#[test]
fn a_base_state_outside_the_layer_is_refused_with_its_sigma_and_inside_is_linearize() {
    use vsc_core::frozen::linearize_in_layer;
    let sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), csm());
    // Inside (sigma = 1e-4): the same loop as linearize, bit for bit.
    let inside = SVector::<f64, 2>::new(0.3, -0.6 + 1e-4);
    let a = linearize(&sys, 1.0, 1e-3, &inside).unwrap();
    let b = linearize_in_layer(&sys, 1.0, 1e-3, &inside).unwrap();
    assert_eq!((a.a, a.b, a.k), (b.a, b.b, b.k));
    // Outside (sigma = 0.6 = 60 eps): linearize gives the open loop (the
    // law's rate is constant there: no feedback of sigma), which
    // linearize_in_layer refuses, naming sigma and eps.
    let outside = SVector::<f64, 2>::new(0.3, 0.0);
    let open = linearize(&sys, 1.0, 1e-3, &outside).unwrap();
    assert_matrix(&open.k, &DMatrix::from_row_slice(1, 2, &[0.0, -LAMBDA]), 1e-9);
    match linearize_in_layer(&sys, 1.0, 1e-3, &outside) {
        Err(LinearizeError::OutsideLayer {
            t,
            channel,
            sigma,
            eps,
        }) => {
            assert_eq!((t, channel, eps), (1.0, 0, LAW.eps));
            assert!((sigma - 0.6).abs() < 1e-12, "{sigma}");
        }
        other => panic!("{other:?}"),
    }
    let msg = linearize_in_layer(&sys, 1.0, 1e-3, &outside)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("sigma[0] = 0.6") && msg.contains("eps = 0.01"),
        "{msg}"
    );
    // A law without a layer (the relay) is not checked: its linearisation
    // fails or holds as linearize's does.
    assert_eq!(
        vsc_core::reaching::ReachingLaw::<f64>::layer_width(&vsc_laws::reaching::Sign { rho: 1.0 }),
        None
    );
    assert_eq!(
        vsc_core::reaching::ReachingLaw::<f64>::layer_width(&LAW),
        Some(LAW.eps)
    );
}
