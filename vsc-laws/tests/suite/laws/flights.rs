//! Flights of the framework's loop: the per-step path allocates nothing, every
//! vector copy flies the bits of the inlined loop, a stateless controller is
//! not sampled between its instants, a multi-input loop slides on every
//! channel, declared zeros fly the same bits.

use super::designers::model3;
use super::*;

#[test]
fn per_step_path_allocates_nothing() {
    let (mut dsm, x0) = super_twisting_dsm(DoubleIntegrator {
        f1: step(0.5),
        f2: Signal::zero(),
    });
    let span = Span::new(0.0, 5.0, H).unwrap();
    let before = allocations();
    let end = simulate(&mut dsm, &Rk4, x0, &span, |_| Flow::Continue);
    let after = allocations();
    assert_eq!(after - before, 0, "the DSM control step with redesign allocated");
    assert!(end.x.iter().all(|v| v.is_finite()));
    assert_eq!(end.observed, 5001);
}

/// A DSM with its on-line redesign and the super-twisting law on `plant`
/// (designed on the undisturbed double integrator), and its state at
/// `x = (0.3, 0)`.
fn super_twisting_dsm(
    plant: DoubleIntegrator,
) -> (
    impl ClosedLoop<State = SVector<f64, 3>, Control = V1>,
    SVector<f64, 3>,
) {
    tracking_dsm(plant, Regulation)
}

/// [`super_twisting_dsm`] tracking `reference`.
fn tracking_dsm<R: vsc_core::manifold::Reference<1, 1>>(
    plant: DoubleIntegrator,
    reference: R,
) -> (
    impl ClosedLoop<State = SVector<f64, 3>, Control = V1>,
    SVector<f64, 3>,
) {
    let manifold = DynamicManifold::new(
        Vector1::new(1.0),
        reference,
        dsm_designer(2.0),
        &DoubleIntegrator::default().model(0.0),
    )
    .unwrap();
    let dsm = FeedbackLoop::new(
        RegularPlant::new(plant),
        SmcController::new(
            DoubleIntegrator::default(),
            manifold,
            SuperTwisting::new(1.5, 1.1),
        ),
    );
    let x0 = dsm.state(SVector::<f64, 2>::new(0.3, 0.0));
    (dsm, x0)
}

/// [`super_twisting_dsm`] disturbed in both channels by windows of sines.
fn disturbed_dsm() -> (
    impl ClosedLoop<State = SVector<f64, 3>, Control = V1>,
    SVector<f64, 3>,
) {
    let sine = |a: f64, start: f64| {
        Signal::pulse(Pulse::Sine {
            amplitude: a,
            start,
            end: start + 2.5,
            period: 0.7,
        })
    };
    super_twisting_dsm(DoubleIntegrator {
        f1: sine(0.5, 0.5),
        f2: sine(-0.3, 1.0),
    })
}

/// The bits of every state and command of every step of `sys` from `x0`,
/// flown by [`simulate`] or by [`simulate_inlined`] (inlined into its
/// caller, so that a caller compiled for AVX2 flies the loop on AVX2).
#[inline(always)]
fn bits_of_each_step<const N: usize, L: ClosedLoop<State = SVector<f64, N>, Control = V1>>(
    sys: &mut L,
    x0: SVector<f64, N>,
    span: &Span,
    inlined: bool,
) -> Vec<u64> {
    let mut seen = Vec::with_capacity((N + 1) * (span.steps + 1));
    let observe = |st: &vsc_core::sim::Step<'_, L>| {
        seen.extend(st.x.iter().chain(st.u.iter()).map(|v| v.to_bits()));
        Flow::Continue
    };
    let end = if inlined {
        simulate_inlined(sys, &Rk4, x0, span, observe)
    } else {
        simulate(sys, &Rk4, x0, span, observe)
    };
    assert_eq!(end.observed, span.steps + 1);
    seen
}

/// [`bits_of_each_step`] of [`disturbed_dsm`] by `simulate_inlined`, the
/// loop compiled here for AVX2, as `simulate`'s own AVX2 copy is in release
/// builds.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn disturbed_dsm_bits_on_avx2(span: &Span) -> Vec<u64> {
    let (mut sys, x0) = disturbed_dsm();
    bits_of_each_step(&mut sys, x0, span, true)
}

#[test]
fn simulate_flies_the_bits_of_the_inlined_loop_on_every_copy() {
    // The same operations in the same order give the same bits on every
    // copy of the loop: every state and command of every step is compared
    // between the baseline loop, the loop compiled for AVX2 (here, in any
    // profile, on a CPU that has it) and `simulate` (in a release build on
    // an AVX2 CPU, its own AVX2 copy).
    let span = Span::new(0.0, 5.0, H).unwrap();
    let fly = |inlined: bool| {
        let (mut sys, x0) = disturbed_dsm();
        bits_of_each_step(&mut sys, x0, &span, inlined)
    };
    let (a, b) = (fly(false), fly(true));
    assert_eq!(a.len(), 4 * (span.steps + 1));
    assert!(
        a == b,
        "simulate ({:?}) and the inlined loop differ",
        simulate_unit()
    );
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        let c = unsafe { disturbed_dsm_bits_on_avx2(&span) };
        assert!(
            b == c,
            "the loop compiled for AVX2 differs from the baseline loop"
        );
    } else {
        eprintln!("no AVX2 on this CPU: the AVX2 copy is not compared");
    }
    // The loop did something: the disturbances moved the state.
    assert!(a.iter().any(|&v| f64::from_bits(v).abs() > 1e-3));
    if cfg!(debug_assertions) {
        assert_eq!(
            simulate_unit(),
            vsc_core::sim::VectorUnit::Baseline,
            "debug builds hold the baseline copy only"
        );
    }
}

/// A loop that samples every stage in full: `sample_between` left at its
/// default, whatever the inner loop does.
struct EveryStageSampled<L>(L);

impl<L: ClosedLoop> ClosedLoop for EveryStageSampled<L> {
    type State = L::State;
    type Control = L::Control;
    type Sample = L::Sample;
    type Preview = L::Preview;
    fn sample(&self, t: f64) -> L::Sample {
        self.0.sample(t)
    }
    fn preview(&self, t: f64) -> L::Preview {
        self.0.preview(t)
    }
    fn control(&mut self, t: f64, s: &L::Sample, p: &L::Preview, x: &L::State, h: f64) -> L::Control {
        self.0.control(t, s, p, x, h)
    }
    fn derivative(&self, s: &L::Sample, x: &L::State, u: &L::Control) -> L::State {
        self.0.derivative(s, x, u)
    }
}

#[test]
fn a_stateless_controller_is_not_sampled_between_control_instants_and_flies_the_same() {
    // The CSM has no states: `FeedbackLoop::sample_between` copies its
    // sample from the step's start instead of computing it at the RK4
    // midpoint. Against the same loop sampled in full at every stage, every
    // state and command of every step is the same, bit for bit; and the
    // DSM, whose compensator reads its sample between control instants,
    // too.
    let span = Span::new(0.0, 5.0, H).unwrap();
    let plant = DoubleIntegrator {
        f1: step(0.5),
        f2: Signal::pulse(Pulse::Sine {
            amplitude: 0.4,
            start: 0.5,
            end: 3.0,
            period: 0.7,
        }),
    };
    let x0 = SVector::<f64, 2>::new(0.3, 0.0);
    let csm = || csm_loop(plant, 2.0, Saturation { rho: 2.0, eps: 0.05 });
    let a = bits_of_each_step(&mut csm(), x0, &span, false);
    let b = bits_of_each_step(&mut EveryStageSampled(csm()), x0, &span, false);
    assert_eq!(a.len(), 3 * (span.steps + 1));
    assert!(a == b, "the CSM's copied midpoint samples changed its flight");
    // The DSM tracks r = 0.2 sin 2t, which its compensator reads at every
    // stage: copying its sample there would change the flight.
    let reference = |t: f64| vsc_core::manifold::Setpoint {
        x1: Vector1::new(0.2 * (2.0 * t).sin()),
        x1_dot: Vector1::new(0.4 * (2.0 * t).cos()),
        x2: Vector1::new(0.4 * (2.0 * t).cos()),
        x2_dot: Vector1::new(-0.8 * (2.0 * t).sin()),
    };
    let (mut dsm, z0) = tracking_dsm(plant, reference);
    let c = bits_of_each_step(&mut dsm, z0, &span, false);
    let (dsm, z0) = tracking_dsm(plant, reference);
    let d = bits_of_each_step(&mut EveryStageSampled(dsm), z0, &span, false);
    assert!(c == d, "the DSM's midpoint samples changed its flight");
    // Both loops moved.
    assert!(a.iter().chain(&c).any(|&v| f64::from_bits(v).abs() > 1e-3));
}

#[test]
fn multi_input_loop_slides_on_every_channel() {
    // Two coupled double integrators: x1' = x2, x2' = A21 x1 + B2 u, B2 not diagonal.
    let plant = ScheduledPlant::undisturbed(|_t: f64| {
        let mut m = RegularModel::<2, 2>::zeros();
        m.a12 = Matrix2::identity();
        m.a21 = Matrix2::new(0.0, 0.5, -0.5, 0.0);
        m.b2 = Matrix2::new(2.0, 0.5, 0.0, 1.0);
        m
    });
    let manifold = RegularManifold::new(Matrix2::identity() * 2.0, Regulation);
    let controller = SmcController::new(&plant, manifold, Saturation { rho: 1.0, eps: 0.01 });
    let mut sys = FeedbackLoop::new(RegularPlant::new(&plant), controller);
    let x = run(
        &mut sys,
        SVector::<f64, 4>::new(1.0, -0.5, 0.0, 0.3),
        10.0,
        |_, _, _| {},
    );
    // Sliding on sigma = 2 x1 + x2 = 0 makes x1 decay as e^{-2t}.
    assert!(Vector2::new(x[0], x[1]).norm() < 1e-6, "{x}");
    assert!(sys.controller.last().unwrap().sigma.norm() < 1e-6);
}

/// A pitch-plane-like design plant with a first-order servo: `x1 = (v, q,
/// theta)`, `x2 = delta`, with the zeros `vsc_plants::launch::PitchZeros`
/// declares.
fn servo_pitch_model() -> RegularModel<3, 1> {
    let mut m = model3(
        Matrix3::new(-0.5, 0.2, -0.1, 0.3, -0.4, 0.0, 0.0, 1.0, 0.0),
        Vector3::new(0.1, 2.0, 0.0),
    );
    m.a22 = Matrix1::new(-20.0);
    m.b2 = Matrix1::new(20.0);
    m
}

/// The bits of every step of a DSM on [`servo_pitch_model`] regulating the
/// attitude from an offset, with the manifold `m` (its output in any
/// representation).
fn servo_pitch_dsm_bits<M: SlidingManifold<3, 1, f64, State = SVector<f64, 2>>>(m: M) -> Vec<u64> {
    let model = servo_pitch_model();
    let mut dsm = FeedbackLoop::new(
        RegularPlant::new(model),
        SmcController::new(model, m, Saturation { rho: 40.0, eps: 0.05 }),
    );
    let x0 = dsm.state(SVector::<f64, 4>::new(0.0, 0.0, 0.1, 0.0));
    bits_of_each_step(&mut dsm, x0, &Span::new(0.0, 4.0, H).unwrap(), false)
}

#[test]
fn an_output_known_at_compile_time_and_declared_zeros_fly_the_same_bits() {
    use vsc_core::linalg::{Output, OutputRow, StateOutput};
    // StateOutput<K> is the unit row e_K of OutputRow, in every method.
    let v = Vector3::new(0.25, -1.5, 3.0);
    for (k, (row, dot)) in [
        (
            Output::<3, f64>::row(&StateOutput::<0>),
            Output::<3, f64>::dot(&StateOutput::<0>, &v),
        ),
        (
            Output::<3, f64>::row(&StateOutput::<1>),
            Output::<3, f64>::dot(&StateOutput::<1>, &v),
        ),
        (
            Output::<3, f64>::row(&StateOutput::<2>),
            Output::<3, f64>::dot(&StateOutput::<2>, &v),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let e = OutputRow::new(Vector3::from_fn(|i, _| if i == k { 1.0 } else { 0.0 }));
        assert_eq!(row, *e.row());
        assert_eq!(dot, e.dot(&v));
        assert_eq!(dot, v[k]);
    }
    // The same DSM (on-line redesign, equivalent control) with its output as
    // a run-time row, as a state known at compile time, and with the design
    // plant's zeros declared: every state and command of every step the same.
    let h = Vector3::new(0.0, 0.0, 1.0);
    let model = servo_pitch_model();
    let designer = || ClosedFormDesigner::itae(h, 2.0, f64::INFINITY).unwrap();
    let manifold = || DynamicManifold::new(h, Regulation, designer(), &model).unwrap();
    let base = servo_pitch_dsm_bits(manifold());
    let known = servo_pitch_dsm_bits(manifold().with_output(StateOutput::<2>).unwrap());
    let zeros = DynamicManifold::new(
        h,
        Regulation,
        designer().with_zeros::<vsc_plants::launch::PitchZeros>(),
        &model,
    )
    .unwrap()
    .with_output(StateOutput::<2>)
    .unwrap();
    let zeros = servo_pitch_dsm_bits(zeros);
    assert_eq!(base.len(), 7 * 4001, "6 states and a command a step");
    assert!(
        base == known,
        "StateOutput<2> flies other bits than OutputRow e_3"
    );
    assert!(base == zeros, "the declared zeros fly other bits");
    // The regulation works: the attitude is within a tenth of its 0.1 rad
    // offset after 4 s (ITAE-4 at 2 rad/s settles in about 3 s).
    let theta_end = f64::from_bits(base[base.len() - 7 + 2]);
    assert!(theta_end.abs() < 0.01, "theta(4 s) = {theta_end}");
    // Another row is refused: the design in force was made for e_3.
    assert_eq!(
        manifold().with_output(StateOutput::<1>).err(),
        Some(DesignError::OutputRow)
    );
}
