//! The terminal manifolds held to their theorems: on the manifold the state
//! reaches the origin in the analytic finite time (Man, Paplinski and Wu
//! 1994; Yu and Man 2002), where a linear manifold only decays; their drift
//! keeps the extension contract; and the plain terminal form's command is
//! unbounded where the state crosses `x1 = 0` off the manifold, where the
//! nonsingular form's (Feng, Yu and Man 2002) stays within its bound.

use nalgebra::{Matrix1, SVector};
use vsc_core::controller::SmcController;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::{Regulation, SlidingManifold};
use vsc_core::plant::RegularPlant;
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_core::testing::{check_manifold, ManifoldCheck};
use vsc_laws::csm::RegularManifold;
use vsc_laws::reaching::Saturation;
use vsc_laws::terminal::{
    FastTerminalManifold, NonsingularTerminalManifold, TerminalError, TerminalManifold,
};
use vsc_plants::catalog::DoubleIntegrator;

const LAW: Saturation = Saturation { rho: 50.0, eps: 1e-2 };
const H: f64 = 1e-5;

/// Flies a double integrator under `manifold` from `(x1, x2)` for `t_end`
/// s; returns the first time `|x1| < tol` (and stays so to the end), the
/// final `x1`, and the peak `|u|`.
fn fly<S>(manifold: S, x0: [f64; 2], t_end: f64, tol: f64) -> (Option<f64>, f64, f64)
where
    S: SlidingManifold<1, 1, f64, State = SVector<f64, 0>> + Clone,
{
    let c = SmcController::new(DoubleIntegrator::default(), manifold, LAW);
    let mut sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), c);
    let x = sys.state(SVector::<f64, 2>::new(x0[0], x0[1]));
    let mut settled: Option<f64> = None;
    let mut peak = 0.0f64;
    let out = simulate(&mut sys, &Rk4, x, &Span::new(0.0, t_end, H).unwrap(), |st| {
        peak = peak.max(st.u[0].abs());
        if st.x[0].abs() < tol {
            settled.get_or_insert(st.t);
        } else {
            settled = None;
        }
        Flow::Continue
    });
    (settled, out.x[0], peak)
}

/// A start on `sigma = 0` of the terminal law: `x2 = -beta |x1|^gamma sign x1`.
fn on_terminal(beta: f64, gamma: f64, x1: f64) -> [f64; 2] {
    [x1, -beta * x1.abs().powf(gamma) * x1.signum()]
}

#[test]
fn the_terminal_manifold_reaches_the_origin_in_its_analytic_time() {
    let (beta, gamma, x1) = (1.0, 0.5, 1.0);
    let m = TerminalManifold::new(beta, gamma, 1e-9).unwrap();
    let ts = m.settling_time(x1);
    assert!(
        (ts - 2.0).abs() < 1e-12,
        "|x1|^(1-g) / (beta (1-g)) = 2 s, got {ts}"
    );
    let (settled, _, _) = fly(m, on_terminal(beta, gamma, x1), 3.0, 1e-4);
    let t = settled.expect("the terminal manifold settles");
    println!("terminal: |x1| < 1e-4 from t = {t:.4} s, analytic t_s = {ts:.4} s");
    assert!(
        t <= ts * 1.02 && t >= ts * 0.95,
        "settled at {t} s, theorem {ts} s"
    );
    // A linear manifold of the same initial slope has only decayed by then.
    let lin = RegularManifold::new(Matrix1::new(beta), Regulation);
    let (never, x_end, _) = fly(lin, [x1, -beta * x1], ts, 1e-4);
    assert!(never.is_none() && x_end > 0.1, "x1 = e^-t = {x_end} at t_s");
}

#[test]
fn the_fast_terminal_manifold_beats_both_of_its_terms() {
    let (alpha, beta, gamma, x1) = (1.0, 1.0, 0.5, 1.0);
    let m = FastTerminalManifold::new(alpha, beta, gamma, 1e-9).unwrap();
    let ts = m.settling_time(x1);
    assert!((ts - 2.0 * 2f64.ln()).abs() < 1e-12, "2 ln 2 s, got {ts}");
    let start = [x1, -alpha * x1 - beta * x1.abs().powf(gamma)];
    let (settled, _, _) = fly(m, start, 3.0, 1e-4);
    let t = settled.expect("the fast terminal manifold settles");
    println!("fast terminal: |x1| < 1e-4 from t = {t:.4} s, analytic t_s = {ts:.4} s");
    assert!(
        t <= ts * 1.02 && t >= ts * 0.95,
        "settled at {t} s, theorem {ts} s"
    );
    // Faster than the plain terminal manifold of the same beta (2 s).
    assert!(
        ts < TerminalManifold::new(beta, gamma, 1e-9)
            .unwrap()
            .settling_time(x1)
    );
}

#[test]
fn the_terminal_drifts_keep_the_extension_contract() {
    let di = DoubleIntegrator::default();
    let check = ManifoldCheck {
        samples: 256,
        ..ManifoldCheck::default()
    };
    check_manifold(&TerminalManifold::new(2.0, 0.6, 1e-12).unwrap(), &di, &check).unwrap();
    check_manifold(
        &FastTerminalManifold::new(1.5, 2.0, 0.6, 1e-12).unwrap(),
        &di,
        &check,
    )
    .unwrap();
}

#[test]
fn the_plain_terminal_command_is_unbounded_where_x1_crosses_zero_off_the_manifold() {
    // From x1 = 0 with x2 = 1 the drift holds beta gamma |x1|^(gamma-1) x2:
    // the peak command grows as floor^(gamma - 1) as the floor falls
    // (10x for two decades at gamma = 0.5), where the fast terminal form
    // shares the term and a linear manifold asks a bounded command.
    let (beta, gamma) = (1.0, 0.5);
    let peaks: Vec<f64> = [1e-4, 1e-6, 1e-8]
        .iter()
        .map(|&floor| {
            fly(
                TerminalManifold::new(beta, gamma, floor).unwrap(),
                [0.0, 1.0],
                0.01,
                0.0,
            )
            .2
        })
        .collect();
    println!("peak |u| for floors 1e-4, 1e-6, 1e-8: {peaks:?}");
    for w in peaks.windows(2) {
        assert!(w[1] > 5.0 * w[0], "{peaks:?}");
    }
    let (_, _, linear) = fly(
        RegularManifold::new(Matrix1::new(beta), Regulation),
        [0.0, 1.0],
        0.01,
        0.0,
    );
    assert!(
        linear < 100.0 && peaks[2] > 50.0 * linear,
        "linear {linear}, terminal {peaks:?}"
    );
}

/// Flies the double integrator under the nonsingular terminal manifold
/// from `x0`; returns the first time `|sigma| < layer` (the reaching time),
/// `x1` then, the first time `|x1| < tol` for good, the peak `|u|` and the
/// peak `|x2|`.
fn fly_nonsingular(m: NonsingularTerminalManifold, x0: [f64; 2], t_end: f64, tol: f64) -> [f64; 5] {
    let c = SmcController::new(DoubleIntegrator::default(), m, LAW);
    let mut sys = FeedbackLoop::new(RegularPlant::new(DoubleIntegrator::default()), c);
    let x = sys.state(SVector::<f64, 2>::new(x0[0], x0[1]));
    let (mut reached, mut x1_reached, mut settled) = (f64::NAN, f64::NAN, f64::NAN);
    let (mut peak_u, mut peak_x2) = (0.0f64, 0.0f64);
    let z = SVector::<f64, 0>::zeros();
    simulate(&mut sys, &Rk4, x, &Span::new(0.0, t_end, H).unwrap(), |st| {
        peak_u = peak_u.max(st.u[0].abs());
        peak_x2 = peak_x2.max(st.x[1].abs());
        let sigma: SVector<f64, 1> = SlidingManifold::<1, 1>::sigma(
            &m,
            &(),
            &SVector::<f64, 1>::new(st.x[0]),
            &SVector::<f64, 1>::new(st.x[1]),
            &z,
        );
        if reached.is_nan() && sigma[0].abs() < LAW.eps {
            reached = st.t;
            x1_reached = st.x[0];
        }
        if st.x[0].abs() < tol {
            if settled.is_nan() {
                settled = st.t;
            }
        } else {
            settled = f64::NAN;
        }
        Flow::Continue
    });
    [reached, x1_reached, settled, peak_u, peak_x2]
}

#[test]
fn the_nonsingular_terminal_manifold_reaches_the_origin_in_its_analytic_time() {
    let (beta, gamma, x1) = (1.0, 5.0 / 3.0, 1.0);
    let m = NonsingularTerminalManifold::new(beta, gamma, 1e-9).unwrap();
    let ts = m.settling_time(x1);
    // |x1|^(1 - q/p) / (beta^(q/p) (1 - q/p)) = 1 / 0.4 = 2.5 s.
    assert!((ts - 2.5).abs() < 1e-12, "2.5 s, got {ts}");
    let [_, _, settled, _, _] = fly_nonsingular(m, m.on_manifold(x1), 3.5, 1e-4);
    println!("nonsingular terminal: |x1| < 1e-4 from t = {settled:.4} s, analytic t_s = {ts:.4} s");
    assert!(
        settled <= ts * 1.02 && settled >= ts * 0.95,
        "settled at {settled} s, theorem {ts} s"
    );
    // From rest off the manifold: a reaching phase, then the analytic time
    // from where it reached (within the layer's own slack).
    let [reached, x1r, settled, _, _] = fly_nonsingular(m, [1.0, 0.0], 6.0, 1e-4);
    let after = m.settling_time(x1r);
    println!(
        "from rest: reached at {reached:.4} s (x1 = {x1r:.4}), settled at {settled:.4} s, bound {:.4} s",
        reached + after
    );
    assert!(reached > 0.0 && reached < 1.0, "reached at {reached}");
    assert!(
        settled <= (reached + after) * 1.05,
        "settled at {settled} s, reached at {reached} s + t_s {after} s"
    );
}

#[test]
fn the_nonsingular_command_stays_bounded_where_the_plain_terminal_one_does_not() {
    // From x1 = 0, x2 = 1 (where the plain terminal command grows without
    // bound as its floor falls, the test above): the controller's command
    // is u = r(sigma) - d with |r| <= rho and |d| <= (beta/gamma) |x2|^(2-gamma),
    // whatever the floor (which a double integrator never reads).
    let (beta, gamma) = (1.0, 5.0 / 3.0);
    let mut peaks = Vec::new();
    for floor in [1e-4, 1e-6, 1e-8] {
        let m = NonsingularTerminalManifold::new(beta, gamma, floor).unwrap();
        for x0 in [[0.0, 1.0], [0.0, -2.0], [1e-3, 1.0], [-0.5, 0.5]] {
            let [_, _, _, peak_u, peak_x2] = fly_nonsingular(m, x0, 0.5, 0.0);
            let bound = LAW.rho + beta / gamma * peak_x2.powf(2.0 - gamma);
            assert!(
                peak_u <= bound * (1.0 + 1e-12),
                "from {x0:?}: |u| {peak_u} > {bound}"
            );
            if x0 == [0.0, 1.0] {
                peaks.push(peak_u);
            }
        }
    }
    println!("nonsingular peak |u| from (0, 1), floors 1e-4, 1e-6, 1e-8: {peaks:?}");
    assert!(peaks.iter().all(|p| *p == peaks[0]), "{peaks:?}");
    let terminal = fly(
        TerminalManifold::new(beta, 0.5, 1e-8).unwrap(),
        [0.0, 1.0],
        0.01,
        0.0,
    )
    .2;
    assert!(
        terminal > 20.0 * peaks[0],
        "terminal {terminal}, nonsingular {peaks:?}"
    );
}

#[test]
fn the_nonsingular_drift_keeps_the_extension_contract_through_its_rate_scale() {
    let check = ManifoldCheck {
        samples: 256,
        ..ManifoldCheck::default()
    };
    let m = NonsingularTerminalManifold::new(2.0, 1.4, 1e-12).unwrap();
    check_manifold(&m, &DoubleIntegrator::default(), &check).unwrap();
    // On a model with a11 != 0 too (the floored term is exact off |x2| < floor).
    let mut model = vsc_core::plant::RegularModel::<1, 1>::zeros();
    model.a11 = Matrix1::new(-0.7);
    model.a12 = Matrix1::new(1.3);
    model.a21 = Matrix1::new(0.4);
    model.a22 = Matrix1::new(-0.2);
    model.b2 = Matrix1::new(2.5);
    check_manifold(&m, &model, &check).unwrap();
}

#[test]
fn bad_parameters_are_refused_by_name() {
    for (e, field) in [
        (
            NonsingularTerminalManifold::new(1.0, 1.0, 1e-9).unwrap_err(),
            "gamma",
        ),
        (
            NonsingularTerminalManifold::new(1.0, 2.0, 1e-9).unwrap_err(),
            "gamma",
        ),
        (
            NonsingularTerminalManifold::new(-1.0, 1.5, 1e-9).unwrap_err(),
            "beta",
        ),
        (
            NonsingularTerminalManifold::new(1.0, 1.5, f64::NAN).unwrap_err(),
            "floor",
        ),
    ] {
        let TerminalError::Field { field: f, .. } = e;
        assert_eq!(f, field);
        assert!(e.to_string().starts_with(field));
    }
    for (e, field) in [
        (TerminalManifold::new(0.0, 0.5, 1e-9).unwrap_err(), "beta"),
        (TerminalManifold::new(1.0, 1.0, 1e-9).unwrap_err(), "gamma"),
        (TerminalManifold::new(1.0, 0.5, 0.0).unwrap_err(), "floor"),
        (
            FastTerminalManifold::new(f64::NAN, 1.0, 0.5, 1e-9).unwrap_err(),
            "alpha",
        ),
    ] {
        let TerminalError::Field { field: f, .. } = e;
        assert_eq!(f, field);
        assert!(e.to_string().starts_with(field));
    }
}
