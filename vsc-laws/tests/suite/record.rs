//! Recording what a controller computed beside the state: `record_with` and
//! the controller's reported parts (`sigma`, `u_eq`, `u_disc`), held to the
//! manifold's and the law's own equations on the double integrator.

use nalgebra::{Matrix1, SVector};
use vsc_core::controller::{ControlParts, ReportsParts, SmcController};
use vsc_core::design::Prototype;
use vsc_core::feedback::{DirectLoop, FeedbackLoop};
use vsc_core::manifold::Regulation;
use vsc_core::plant::RegularForm;
use vsc_core::plant::RegularPlant;
use vsc_core::scalar::{Lanes, Real};
use vsc_core::sim::{record, record_with, simulate, Flow, Rk4, Span};
use vsc_laws::csm::{ConventionalController, RegularManifold};
use vsc_laws::dsm::{DynamicController, DynamicManifold, PolePlacementDesigner};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

const LAMBDA: f64 = 1.5;
const LAW: Saturation = Saturation { rho: 2.0, eps: 0.05 };

#[test]
fn the_recorded_parts_are_the_manifold_and_the_law_of_the_recorded_state() {
    // A matched step disturbance, so that u_eq and u_disc both move.
    let plant = DoubleIntegrator {
        f1: Signal::zero(),
        f2: Signal::sum(&[Pulse::step_from(0.5, 1.0)]).unwrap(),
    };
    let ctl = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW,
    );
    let mut sys = FeedbackLoop::new(RegularPlant::new(plant), ctl);
    let x0 = sys.state(SVector::<f64, 2>::new(1.0, 0.0));
    let span = Span::new(0.0, 5.0, 1e-3).unwrap();
    let (_, rec) = record_with(
        &mut sys,
        &Rk4,
        x0,
        &span,
        7,
        ControlParts::<1>::channels(),
        |st, row| ControlParts::append(st.system.last_parts().as_ref(), row),
    );
    assert_eq!(rec.names(), ["t", "x0", "x1", "u0", "sigma0", "u_eq0", "u_disc0"]);
    assert_eq!(rec.len(), 5000 / 7 + 2);
    let (mut inside, mut outside) = (0, 0);
    for row in rec.rows() {
        let [_, x1, x2, u, sigma, u_eq, u_disc] = row.try_into().unwrap();
        // sigma = lambda x1 + x2; its rate at u = 0 is lambda x2 (G = 1).
        let s = LAMBDA * x1 + x2;
        assert!((sigma - s).abs() <= 1e-15 * (1.0 + s.abs()), "{sigma} vs {s}");
        assert!((u_eq + LAMBDA * x2).abs() <= 1e-15 * (1.0 + x2.abs()));
        let sat = -LAW.rho * (s / LAW.eps).clamp(-1.0, 1.0);
        assert!((u_disc - sat).abs() <= 1e-12 * LAW.rho, "{u_disc} vs {sat}");
        assert_eq!(u.to_bits(), (u_eq + u_disc).to_bits(), "u = u_eq + u_disc");
        if sigma.abs() < LAW.eps {
            inside += 1;
        } else {
            outside += 1;
        }
    }
    // Both sides of the layer were recorded: the reaching phase and the slide.
    assert!(inside > 100 && outside > 10, "{inside} inside, {outside} outside");
    // record is record_with without extra channels: the same rows, minus
    // the parts.
    let ctl = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW,
    );
    let mut sys = FeedbackLoop::new(RegularPlant::new(plant), ctl);
    let (_, plain) = record(&mut sys, &Rk4, x0, &span, 7);
    assert_eq!(plain.names(), ["t", "x0", "x1", "u0"]);
    for (a, b) in plain.rows().zip(rec.rows()) {
        assert_eq!(a, &b[..4]);
    }
}

#[test]
fn parts_in_lanes_are_named_and_written_lane_by_lane() {
    type L4 = Lanes<4>;
    assert_eq!(
        ControlParts::<1, L4>::channels()[..5],
        ["sigma0@0", "sigma0@1", "sigma0@2", "sigma0@3", "u_eq0@0"]
    );
    assert_eq!(
        ControlParts::<2>::channels(),
        ["sigma0", "sigma1", "u_eq0", "u_eq1", "u_disc0", "u_disc1"]
    );
    let lanes = |f: fn(f64) -> f64| SVector::<L4, 1>::new(L4::from_lanes(|l| f(l as f64)));
    let p = ControlParts::<1, L4> {
        sigma: lanes(|l| l),
        u_eq: lanes(|l| 10.0 + l),
        u_disc: lanes(|l| -l),
    };
    let mut row = vec![];
    ControlParts::append(Some(&p), &mut row);
    assert_eq!(
        row,
        [0.0, 1.0, 2.0, 3.0, 10.0, 11.0, 12.0, 13.0, -0.0, -1.0, -2.0, -3.0]
    );
    row.clear();
    ControlParts::<1, L4>::append(None, &mut row);
    assert!(row.len() == 12 && row.iter().all(|v| v.is_nan()));
}

/// A CSM loop, named by the aliases: no pass-through block or manifold type
/// spelled out.
fn csm_loop(
    plant: DoubleIntegrator,
) -> DirectLoop<
    RegularPlant<DoubleIntegrator, 1, 1>,
    ConventionalController<DoubleIntegrator, Saturation, 1, 1>,
> {
    let ctl = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(LAMBDA), Regulation),
        LAW,
    );
    FeedbackLoop::new(RegularPlant::new(plant), ctl)
}

/// A DSM loop (W of order 1 with an integrator, ITAE-2 at 2 rad/s).
fn dsm_loop(
    plant: DoubleIntegrator,
) -> DirectLoop<
    RegularPlant<DoubleIntegrator, 1, 1>,
    DynamicController<DoubleIntegrator, PolePlacementDesigner<1, 1>, Saturation, 1, 1>,
> {
    let h = SVector::<f64, 1>::new(1.0);
    let designer = PolePlacementDesigner::<1, 1>::builder(h)
        .integral_action()
        .prototype(Prototype::Itae(2), 2.0)
        .build()
        .unwrap();
    let model = DoubleIntegrator::default();
    let manifold =
        DynamicManifold::new(h, Regulation, designer, &RegularForm::<1, 1>::model(&model, 0.0)).unwrap();
    FeedbackLoop::new(RegularPlant::new(plant), SmcController::new(model, manifold, LAW))
}

#[test]
fn a_loop_is_named_by_its_aliases_and_flies() {
    // An unmatched constant f1: the CSM keeps an offset, the DSM's
    // integrator removes it (the study's claim, on the smallest plant).
    let plant = DoubleIntegrator {
        f1: Signal::sum(&[Pulse::step_from(0.2, 0.0)]).unwrap(),
        f2: Signal::zero(),
    };
    let span = Span::new(0.0, 20.0, 1e-3).unwrap();
    let mut csm = csm_loop(plant);
    let x0 = csm.state(SVector::<f64, 2>::new(1.0, 0.0));
    let end = simulate(&mut csm, &Rk4, x0, &span, |_| Flow::Continue);
    // At rest: x1' = x2 + f1 = 0 and sigma = lambda x1 + x2 = lambda f1 eps / rho.
    let sigma = LAMBDA * 0.2 * LAW.eps / LAW.rho;
    assert!(
        (end.x[0] - (sigma + 0.2) / LAMBDA).abs() < 1e-6,
        "CSM x1 = {}",
        end.x[0]
    );
    let mut dsm = dsm_loop(plant);
    let x0 = dsm.state(SVector::<f64, 2>::new(1.0, 0.0));
    let end = simulate(&mut dsm, &Rk4, x0, &span, |_| Flow::Continue);
    assert!(end.x[0].abs() < 1e-6, "DSM x1 = {}", end.x[0]);
}

/// The loop's own state splits into its blocks' parts with no check (its
/// type fixes the length); a slice splits only when it is long enough, and
/// gives the same parts.
#[test]
fn a_loop_state_splits_by_type_and_a_short_slice_is_refused() {
    let sys = dsm_loop(DoubleIntegrator::default());
    // [x1, x2, z]: the plant's two states, then the compensator's one.
    let x = SVector::<f64, 3>::new(0.25, -1.5, 7.0);
    let p = sys.split(&x);
    assert_eq!((p.plant[0], p.plant[1], p.controller[0]), (0.25, -1.5, 7.0));
    let from_slice = sys.try_parts(x.as_slice()).expect("a whole state");
    assert_eq!(from_slice, p);
    assert!(sys.try_parts(&x.as_slice()[..2]).is_none());
    assert!(sys.try_parts(&[]).is_none());
    // A longer row (a recording's, with more channels after the state) splits on its head.
    let row = [0.25, -1.5, 7.0, 99.0];
    assert_eq!(sys.try_parts(&row), Some(p));
}
