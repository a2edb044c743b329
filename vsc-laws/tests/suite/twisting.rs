//! The twisting law held to its theorem (Levant 1993): from rest, the
//! extrema of `|sigma|` contract by `q = (r1 - r2) / (r1 + r2)` per half
//! turn and the origin is reached at the analytic time; under a matched
//! perturbation with a bounded rate it still converges; and sampled at `h`
//! it keeps `|sigma| = O(h^2)`, where a first-order law keeps `O(h)`.

use nalgebra::{Matrix1, SVector};
use vsc_core::controller::SmcController;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::Regulation;
use vsc_core::plant::RegularPlant;
use vsc_core::reaching::ReachingLaw;
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_laws::csm::RegularManifold;
use vsc_laws::reaching::{ReachingBound, Saturation, Sign, Twisting};
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

/// `sigma = x2 + C x1` on the double integrator.
const C: f64 = 1.0;

/// Flies the double integrator (`x2' = u + f2`) under `sigma = x2 + x1` and
/// `law` from `(x1, x2)` at control period `h`; returns `(t, sigma)` at
/// every step.
fn fly<L: ReachingLaw + Clone>(
    law: L,
    plant: DoubleIntegrator,
    x0: [f64; 2],
    t_end: f64,
    h: f64,
) -> Vec<(f64, f64)> {
    let manifold = RegularManifold::new(Matrix1::new(C), Regulation);
    let c = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let mut sys = FeedbackLoop::new(RegularPlant::new(plant), c);
    let x = sys.state(SVector::<f64, 2>::new(x0[0], x0[1]));
    let mut out = Vec::new();
    simulate(&mut sys, &Rk4, x, &Span::new(0.0, t_end, h).unwrap(), |st| {
        out.push((st.t, st.x[1] + C * st.x[0]));
        Flow::Continue
    });
    out
}

/// The extrema of `|sigma|` between its successive zero crossings.
fn extrema(trace: &[(f64, f64)]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut peak = 0.0f64;
    for w in trace.windows(2) {
        peak = peak.max(w[0].1.abs());
        if w[0].1 * w[1].1 < 0.0 {
            out.push(peak);
            peak = 0.0;
        }
    }
    out
}

#[test]
fn from_rest_the_extrema_contract_by_q_and_the_origin_is_reached_at_the_analytic_time() {
    let law = Twisting::new(3.0, 1.0);
    let q = law.contraction();
    assert!((q - 0.5).abs() < 1e-15);
    // sigma(0) = 1 with sigma' = v = 0: from rest.
    let trace = fly(law, DoubleIntegrator::default(), [1.0, 0.0], 12.0, 1e-4);
    let peaks = extrema(&trace);
    println!("extrema of |sigma|: {:?}", &peaks[..6]);
    for (i, w) in peaks.windows(2).take(6).enumerate() {
        let ratio = w[1] / w[0];
        assert!((ratio - q).abs() < 0.01, "half turn {i}: ratio {ratio}, q = {q}");
    }
    let t_conv = law.convergence_time(1.0).unwrap();
    assert_eq!(law.reaching_time(1.0, 0.0), Some(t_conv));
    // The time after which |sigma| < delta for good: between t_conv less
    // the tail from an extremum of delta, and t_conv.
    let delta = 1e-4;
    let settled = trace
        .iter()
        .rev()
        .find(|(_, s)| s.abs() >= delta)
        .map(|(t, _)| *t)
        .unwrap();
    let tail = law.convergence_time(delta).unwrap();
    println!("|sigma| < {delta} from {settled:.4} s; analytic origin at {t_conv:.4} s (tail from delta {tail:.4} s)");
    assert!(
        settled <= t_conv * 1.01 && settled >= t_conv - tail - 0.01,
        "settled at {settled} s, theorem {t_conv} s"
    );
}

#[test]
fn it_converges_under_a_matched_perturbation_whose_rate_is_below_r2() {
    // f2 = 0.3 + 0.5 sin 2t: sigma' = v + f2, |f2'| <= 1 = C < r2 < r1 - r2.
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::sum(&[Pulse::step_from(0.3, 0.0), Pulse::sine_from(0.5, 2.0, 0.0)]).unwrap(),
    };
    let trace = fly(Twisting::new(4.0, 1.5), plant, [1.0, 0.0], 10.0, 1e-4);
    let late = trace
        .iter()
        .filter(|(t, _)| *t > 6.0)
        .map(|(_, s)| s.abs())
        .fold(0.0, f64::max);
    // Converged to its sampling band, mu h^2 with mu ~ 110 (the next test
    // measures mu over four steps): 1.1e-6 at h = 1e-4.
    println!("max |sigma| after 6 s under the perturbation: {late:e}");
    assert!(late < 200.0 * 1e-8, "{late:e}");
    // Without the r2 term (r2 = 0, the sign law on v') it only oscillates.
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::zero(),
    };
    let trace = fly(Twisting::new(4.0, 0.0), plant, [1.0, 0.0], 10.0, 1e-4);
    let peaks = extrema(&trace);
    assert!(
        peaks.len() > 4 && peaks.iter().all(|p| (p - 1.0).abs() < 0.01),
        "{peaks:?}"
    );
}

/// The least-squares slope of `log y` against `log x`.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let num: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    num / lx.iter().map(|a| (a - mx).powi(2)).sum::<f64>()
}

#[test]
fn sampled_at_h_it_keeps_sigma_of_order_h_squared_where_the_sign_law_keeps_order_h() {
    let plant = || DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::sum(&[Pulse::step_from(0.3, 0.0), Pulse::sine_from(0.5, 2.0, 0.0)]).unwrap(),
    };
    let steps = [4e-3, 2e-3, 1e-3, 5e-4];
    let band = |trace: Vec<(f64, f64)>| {
        trace
            .iter()
            .filter(|(t, _)| *t > 8.0)
            .map(|(_, s)| s.abs())
            .fold(0.0, f64::max)
    };
    let twisting: Vec<f64> = steps
        .iter()
        .map(|&h| band(fly(Twisting::new(4.0, 1.5), plant(), [1.0, 0.0], 10.0, h)))
        .collect();
    let sign: Vec<f64> = steps
        .iter()
        .map(|&h| band(fly(Sign { rho: 4.0 }, plant(), [1.0, 0.0], 10.0, h)))
        .collect();
    let (pt, ps) = (slope(&steps, &twisting), slope(&steps, &sign));
    println!("steady |sigma| for h = {steps:?}: twisting {twisting:?} (order {pt:.2}), sign {sign:?} (order {ps:.2})");
    assert!((pt - 2.0).abs() < 0.25, "twisting: order {pt:.2}");
    assert!((ps - 1.0).abs() < 0.25, "sign: order {ps:.2}");
    // And the boundary layer buys a bounded command at a cost the
    // twisting law does not pay: |sigma| ~ eps D / rho, not h^2.
    let layer = band(fly(
        Saturation { rho: 4.0, eps: 1e-2 },
        plant(),
        [1.0, 0.0],
        10.0,
        5e-4,
    ));
    assert!(
        layer > 50.0 * twisting[3],
        "layer {layer:e}, twisting {:e}",
        twisting[3]
    );
}
