//! The DSM autopilot's own invariants, independent of the snapshots: the
//! integral action of `W` after the `f12` step, the sliding variable kept in
//! its boundary layer, the reaching time against the law's bound, and a
//! flight of the real path that allocates nothing.
//!
//! (One test binary, one counting allocator.)

use alv_pitch::scenario::Disturbances;
use alv_pitch::study::{fly, Autopilot, Flight};
use alv_pitch::{Scenario, Study};
use vsc_core::nalgebra::SVector;
use vsc_core::sim::Recorder;
use vsc_laws::reaching::{ReachingBound, Saturation};

use vsc_core::testing::allocations;

/// `(t, theta_e, sigma)` of a recorded run, `theta_e` in deg.
fn series(tr: &Recorder) -> Vec<(f64, f64, f64)> {
    let (it, ie, is) = (
        tr.index("t_s").unwrap(),
        tr.index("theta_e_rad").unwrap(),
        tr.index("sigma_rad").unwrap(),
    );
    tr.rows().map(|r| (r[it], r[ie].to_degrees(), r[is])).collect()
}

fn max_abs(s: &[(f64, f64, f64)], from: f64, to: f64, pick: impl Fn(&(f64, f64, f64)) -> f64) -> f64 {
    s.iter()
        .filter(|r| r.0 >= from && r.0 < to)
        .map(|r| pick(r).abs())
        .fold(0.0, f64::max)
}

#[test]
fn after_the_f12_step_the_integral_action_takes_the_error_back() {
    // f12 alone: a step of 0.05 rad/s^2 from 30 s to 60 s.
    let s = Scenario {
        disturbances: Disturbances {
            f11_step: 0.0,
            f11_gust: 0.0,
            f12_sine: 0.0,
            ..Disturbances::default()
        },
        ..Scenario::default()
    };
    let run = Study::new(s).unwrap().simulate(Autopilot::Dsm, 10).unwrap();
    assert!(run.metrics.completed);
    let e = series(run.trace.as_ref().unwrap());
    let te = |r: &(f64, f64, f64)| r.1;
    // Without disturbance the error is the tracking residue of the program.
    let baseline = max_abs(&e, 10.0, 30.0, te);
    let peak = max_abs(&e, 30.0, 32.0, te);
    let after = max_abs(&e, 35.0, 60.0, te);
    assert!(
        peak > 10.0 * baseline,
        "the step disturbs: peak {peak} vs baseline {baseline}"
    );
    // A static manifold would hold an offset (or ramp); the integrator of W
    // brings the error back to the undisturbed residue within 5 s.
    assert!(
        after < 2.0 * baseline,
        "after the step {after} deg, baseline {baseline} deg"
    );
    // And the step's own transient is bounded by the ITAE-4 loop: about
    // f12 / wn^2 rad (the disturbance over the loop's stiffness).
    let f12 = 0.05;
    let wn = Scenario::default().dsm.wn;
    assert!(peak < 2.0 * (f12 / (wn * wn)).to_degrees(), "peak {peak} deg");
}

#[test]
fn after_reaching_sigma_stays_in_its_boundary_layer() {
    let st = Study::new(Scenario::default()).unwrap();
    let run = st.simulate(Autopilot::Dsm, 1).unwrap();
    let e = series(run.trace.as_ref().unwrap());
    let eps = st.scenario().dsm.eps;
    let sigma = |r: &(f64, f64, f64)| r.2;
    // The flight starts on the manifold (theta = theta_c, at rest): it never
    // leaves the layer, steps of the disturbances included.
    assert!(max_abs(&e, 0.0, 100.1, sigma) <= eps, "sigma left the layer");
    // Away from the disturbance switches (1 s after each), it stays deep inside.
    let switches = st.scenario().disturbances.switch_times();
    let near = |t: f64| switches.iter().any(|&s| t >= s && t < s + 1.0);
    let quiet = e
        .iter()
        .filter(|r| !near(r.0))
        .map(|r| r.2.abs())
        .fold(0.0, f64::max);
    assert!(
        quiet <= 0.01 * eps,
        "sigma {quiet} away from the disturbance steps"
    );
    assert_eq!(run.metrics.sigma_sign_changes, 0);
}

#[test]
fn an_off_nominal_start_reaches_the_layer_within_the_laws_bound() {
    // With rho / tau_s below the servo's rate limit the switching term is not
    // rate limited, and the reaching law sigma' = -(rho/tau_s) sat(sigma/eps)
    // acts up to a small mismatch (the gyro's lag in e').
    let mut s = Scenario::default();
    s.dsm.rho = 0.03;
    let st = Study::new(s).unwrap();
    let tau = st.scenario().servo.tau;
    assert!(st.scenario().dsm.rho / tau < st.scenario().servo.rate_limit_deg_s.to_radians());
    let mut flight = st.prepare(Autopilot::Dsm, None).unwrap();
    let Flight::Dsm(l) = &flight else { unreachable!() };
    // sigma(0) = a1 e(0) with z = 0, delta = 0: the feed-through of W.
    let a1 = l.controller.manifold.design.current.w.d;
    let eps = st.scenario().dsm.eps;
    let e0 = 20.0 * eps / a1.abs();
    let theta0 = st.scenario().program.theta0_deg.to_radians() - e0;
    let run = flight.fly_from(&st, 1, SVector::<f64, 3>::new(0.0, 0.0, theta0));
    let e = series(run.trace.as_ref().unwrap());
    let sigma0 = e[0].2.abs();
    assert!((sigma0 - 20.0 * eps).abs() < 1e-9, "sigma(0) = {sigma0}");
    let t_reach = e.iter().find(|r| r.2.abs() <= eps).map(|r| r.0).unwrap();
    let law = Saturation {
        rho: st.scenario().dsm.rho / tau,
        eps,
    };
    // A perturbation of sigma' of up to 10 % of the law's rate.
    let bound = law.reaching_time(sigma0, 0.1 * law.rho).unwrap();
    assert!(t_reach > 0.0, "it starts outside the layer");
    assert!(t_reach <= bound, "reached at {t_reach} s, bound {bound} s");
    // Reaching faster than the unperturbed law would be a modelling error.
    let ideal = law.reaching_time(sigma0, 0.0).unwrap();
    assert!(t_reach >= 0.9 * ideal, "reached at {t_reach} s, ideal {ideal} s");
    assert!(run.metrics.completed);
}

#[test]
fn the_case_study_flight_allocates_nothing_per_step() {
    // The real path: the same loop, observer and metrics as `alv-pitch
    // simulate`, prepared first (the condition table allocates), then flown.
    let st = Study::new(Scenario::default()).unwrap();
    for law in [Autopilot::Dsm, Autopilot::Csm] {
        let mut flight = st.prepare(law, None).unwrap();
        let span = st.span();
        let plant0 = SVector::<f64, 3>::new(0.0, 0.0, st.scenario().program.theta0_deg.to_radians());
        let before = allocations();
        let m = match &mut flight {
            Flight::Dsm(l) => fly(l, &span, plant0, law, &st.scenario().loss, 0, None),
            Flight::Csm(l) => fly(l, &span, plant0, law, &st.scenario().loss, 0, None),
            Flight::RateDsm(_) => unreachable!(),
        };
        assert_eq!(allocations() - before, 0, "{law:?} allocated during the flight");
        assert_eq!(m.steps, 100_001);
    }
}
