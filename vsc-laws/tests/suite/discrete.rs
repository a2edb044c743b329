//! Gao's discrete reaching law held to its theorem (Gao, Wang and Homaifa
//! 1995): on the sampled manifold the constant plus proportional law steps
//! `s(k+1) = (1 - qT) s(k) - eps T sign(s(k))` exactly; the state
//! approaches monotonically, crosses, then crosses at every step within
//! the band `eps T` (`eps T + 2 W` under a disturbance); and a continuous
//! law sampled at `T` keeps its layer only while its in-layer gain `q` has
//! `q T < 2`.

use nalgebra::{Matrix1, SVector};
use vsc_core::controller::SmcController;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::Regulation;
use vsc_core::plant::{RegularForm, RegularModel, RegularPlant};
use vsc_core::reaching::ReachingLaw;
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_core::testing::{check_manifold, ManifoldCheck};
use vsc_laws::csm::RegularManifold;
use vsc_laws::discrete::{discretise, gao_band, SampledError, SampledManifold};
use vsc_laws::reaching::{ConstantProportional, Saturation};
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

const S1: f64 = 2.0;
const T: f64 = 1e-3;

/// `s(k)` at every control instant of a flight of the double integrator
/// (`x2' = u + f2`) under `sigma = x2 + S1 x1` from `(1, 0)`.
fn fly<S, L>(manifold: S, law: L, f2: Signal, t_end: f64) -> Vec<f64>
where
    S: vsc_core::manifold::SlidingManifold<1, 1, State = SVector<f64, 0>>,
    L: ReachingLaw + Clone,
{
    let c = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2,
    };
    let mut sys = FeedbackLoop::new(RegularPlant::new(plant), c);
    let x = sys.state(SVector::<f64, 2>::new(1.0, 0.0));
    let mut out = Vec::new();
    simulate(&mut sys, &Rk4, x, &Span::new(0.0, t_end, T).unwrap(), |st| {
        out.push(st.x[1] + S1 * st.x[0]);
        Flow::Continue
    });
    out
}

fn sampled() -> SampledManifold<1, 1> {
    SampledManifold::new(Matrix1::new(S1), T, &DoubleIntegrator::default().model(0.0)).unwrap()
}

/// The index of the first step at which `s` changes sign.
fn first_crossing(s: &[f64]) -> usize {
    s.windows(2).position(|w| w[0] * w[1] <= 0.0).expect("crosses") + 1
}

#[test]
fn on_the_sampled_manifold_the_law_steps_as_gaos_recursion() {
    let (q, eps) = (20.0, 5.0);
    let s = fly(
        sampled(),
        ConstantProportional { rho: eps, k: q },
        Signal::zero(),
        1.0,
    );
    // The double integrator's RK4 step is its exact flow (A^2 = 0), so the
    // recursion holds to rounding at every step.
    for (k, w) in s.windows(2).enumerate() {
        let want = (1.0 - q * T) * w[0] - eps * T * w[0].signum();
        assert!(
            (w[1] - want).abs() < 1e-12,
            "step {k}: s = {:e}, Gao {want:e}",
            w[1]
        );
    }
    // (i) monotone approach, (ii) a crossing in finite steps, (iii) a
    // crossing at every later step, within eps T, tending to the 2-cycle
    // eps T / (2 - qT).
    let k0 = first_crossing(&s);
    assert!(
        s[..k0].windows(2).all(|w| w[1].abs() < w[0].abs()),
        "not monotone"
    );
    let band = gao_band(eps, T, 0.0);
    for k in k0..s.len() - 1 {
        assert!(s[k] * s[k + 1] < 0.0, "step {k} did not cross");
        assert!(
            s[k].abs() <= band * (1.0 + 1e-9),
            "step {k}: |s| = {:e} > eps T",
            s[k].abs()
        );
    }
    let cycle = eps * T / (2.0 - q * T);
    let last = s[s.len() - 1].abs();
    println!("crossed at step {k0}; band eps T = {band:e}; 2-cycle {cycle:e}, last |s| {last:e}");
    // (it approaches the cycle as (1 - qT)^k: 1e-8 after 900 steps)
    assert!((last - cycle).abs() < 1e-6 * cycle, "{last:e} vs {cycle:e}");
}

#[test]
fn under_a_disturbance_the_band_is_eps_t_plus_twice_its_share() {
    // f2 = 0.4 + 0.6 sin 5t, |f2| <= D = 1: its share of a step of s is
    // w = int f2 (1 + S1 (T - t)) dt, |w| <= W = D T (1 + S1 T / 2).
    let (q, eps, d) = (20.0, 2.0, 1.0);
    let w = d * T * (1.0 + S1 * T / 2.0);
    let f2 = Signal::sum(&[Pulse::step_from(0.4, 0.0), Pulse::sine_from(0.6, 5.0, 0.0)]).unwrap();
    // The switching step raised to eps T + W: rho = eps + W / T.
    let s = fly(
        sampled(),
        ConstantProportional {
            rho: eps + w / T,
            k: q,
        },
        f2,
        3.0,
    );
    let k0 = first_crossing(&s);
    let band = gao_band(eps, T, w);
    let worst = s[k0..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("|s| <= {worst:e} after step {k0}; the band eps T + 2 W = {band:e}");
    assert!(worst <= band, "{worst:e} > {band:e}");
    // Not a loose bound: the disturbance's worst steps use most of it.
    assert!(worst >= 0.6 * band, "{worst:e} << {band:e}");
    // Without the raise the band is not held.
    let s = fly(
        sampled(),
        ConstantProportional { rho: eps, k: q },
        Signal::sum(&[Pulse::step_from(0.4, 0.0), Pulse::sine_from(0.6, 5.0, 0.0)]).unwrap(),
        3.0,
    );
    let k0 = first_crossing(&s);
    let unraised = s[k0..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(unraised > gao_band(eps, T, 0.0) * 1.25, "{unraised:e}");
}

#[test]
fn a_continuous_layer_sampled_at_t_holds_only_while_its_gain_has_qt_below_two() {
    // The saturation law on the continuous manifold: inside the layer
    // s(k+1) = (1 - T rho / eps) s(k) (the drift's O(T) aside), Gao's
    // recursion with q = rho / eps and no switching step. It settles
    // monotonically for qT < 1, alternating for 1 < qT < 2, and for qT > 2
    // leaves the layer for the relay's 2-cycles of swing rho T. (Inside a stable
    // layer s does not reach 0 exactly: the continuous drift is off the
    // sampled one by O(T), a residue of order T |x|, 1e-8 here.)
    let rho = 3.0;
    let mut finals = Vec::new();
    for qt in [0.5, 1.5, 3.0] {
        let eps = rho * T / qt;
        let law = Saturation { rho, eps };
        let s = fly(
            RegularManifold::new(Matrix1::new(S1), Regulation),
            law,
            Signal::zero(),
            4.0,
        );
        let tail = &s[s.len() - 200..];
        let amp = tail.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let swing =
            tail.iter().fold(f64::MIN, |m, v| m.max(*v)) - tail.iter().fold(f64::MAX, |m, v| m.min(*v));
        // The first 10 steps inside the layer: the decay (1 - qT)^k.
        let entry = s.iter().position(|v| v.abs() < eps).expect("enters the layer");
        let alternating = s[entry..entry + 10].windows(2).all(|w| w[0] * w[1] < 0.0);
        println!("qT = {qt}: eps = {eps:e}, final |s| <= {amp:e}, swing {swing:e}, alternating in the layer {alternating}");
        finals.push((qt, eps, amp, swing, alternating));
    }
    let (_, eps0, a0, _, alt0) = finals[0];
    assert!(a0 < 1e-4 * eps0 && !alt0, "{:?}", finals[0]);
    let (_, eps1, a1, _, alt1) = finals[1];
    assert!(a1 < 1e-4 * eps1 && alt1, "{:?}", finals[1]);
    // The relay's 2-cycles s+ = s- + rho T (any pair saturated on both
    // sides): a swing of rho T, far outside the layer.
    let (_, eps2, a2, swing2, _) = finals[2];
    assert!(
        a2 > eps2 && (swing2 - rho * T).abs() < 0.02 * rho * T,
        "{:?}",
        finals[2]
    );
}

#[test]
fn the_quotients_are_the_exact_discretisation_and_tend_to_the_continuous_drift() {
    // A plant with A not nilpotent: x1' = -0.7 x1 + 1.3 x2 + 0.2,
    // x2' = 0.4 x1 - 0.2 x2 + 2.5 u - 0.1. Phi and Gamma by an independent
    // route (RK4 of the augmented system over T in 1000 substeps, exact to
    // 1e-15 here) against the row series.
    let mut m = RegularModel::<1, 1>::zeros();
    m.a11 = Matrix1::new(-0.7);
    m.a12 = Matrix1::new(1.3);
    m.a21 = Matrix1::new(0.4);
    m.a22 = Matrix1::new(-0.2);
    m.b2 = Matrix1::new(2.5);
    m.c1 = SVector::<f64, 1>::new(0.2);
    m.c2 = SVector::<f64, 1>::new(-0.1);
    let period = 0.05;
    let d = discretise(&Matrix1::new(S1), &m, period);
    let flow = |x0: [f64; 2], u: f64, c: bool| {
        let f = |x: [f64; 2]| {
            let k = if c { 1.0 } else { 0.0 };
            [
                -0.7 * x[0] + 1.3 * x[1] + 0.2 * k,
                0.4 * x[0] - 0.2 * x[1] + 2.5 * u - 0.1 * k,
            ]
        };
        let mut x = x0;
        let h = period / 1000.0;
        for _ in 0..1000 {
            let k1 = f(x);
            let k2 = f([x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]]);
            let k3 = f([x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]]);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        S1 * x[0] + x[1]
    };
    let sig = |x: [f64; 2]| S1 * x[0] + x[1];
    let p1 = (flow([1.0, 0.0], 0.0, false) - sig([1.0, 0.0])) / period;
    let p2 = (flow([0.0, 1.0], 0.0, false) - sig([0.0, 1.0])) / period;
    let gain = flow([0.0, 0.0], 1.0, false) / period;
    let offset = flow([0.0, 0.0], 0.0, true) / period;
    for (name, got, want) in [
        ("p1", d.p1[0], p1),
        ("p2", d.p2[0], p2),
        ("gain", d.gain[0], gain),
        ("offset", d.offset[0], offset),
    ] {
        assert!(
            (got - want).abs() < 1e-13 * want.abs().max(1.0),
            "{name}: {got:e} vs {want:e}"
        );
    }
    // As T -> 0 the quotients tend to the continuous drift: the extension
    // contract holds to a tolerance of order |A| T.
    for (period, tolerance) in [(1e-3, 3e-3), (1e-5, 3e-5)] {
        let manifold = SampledManifold::new(Matrix1::new(S1), period, &m).unwrap();
        let check = ManifoldCheck {
            tolerance,
            ..ManifoldCheck::default()
        };
        check_manifold(&manifold, &m, &check).unwrap();
        let tight = ManifoldCheck {
            tolerance: tolerance / 100.0,
            ..ManifoldCheck::default()
        };
        assert!(
            check_manifold(&manifold, &m, &tight).is_err(),
            "T = {period}: O(T) off, not exact"
        );
    }
}

#[test]
fn a_bad_period_is_refused_by_name() {
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let e = SampledManifold::<1, 1>::new(Matrix1::new(S1), bad, &DoubleIntegrator::default().model(0.0))
            .unwrap_err();
        assert!(matches!(e, SampledError::Period { .. }));
        assert!(e.to_string().starts_with("period = "), "{e}");
    }
}
