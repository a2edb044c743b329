//! The framework path with a catalogue plant: a 10 s flight (10 000 steps of
//! 1 ms) of the double integrator under a conventional and under a dynamic
//! sliding manifold, through `FeedbackLoop` + `SmcController` + `simulate`,
//! so that a regression of the generic loop shows here, not only in the
//! launch-vehicle study.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix1, SVector, Vector1};
use vsc_core::controller::SmcController;
use vsc_core::design::Prototype;
use vsc_core::feedback::FeedbackLoop;
use vsc_core::manifold::Regulation;
use vsc_core::plant::{RegularForm, RegularPlant};
use vsc_core::sim::{simulate, Flow, Rk4, Span};
use vsc_laws::csm::RegularManifold;
use vsc_laws::dsm::{DynamicManifold, PolePlacementDesigner};
use vsc_laws::reaching::Saturation;
use vsc_plants::catalog::DoubleIntegrator;
use vsc_plants::signal::{Pulse, Signal};

fn bench(c: &mut Criterion) {
    let plant = DoubleIntegrator {
        f1: Signal::pulse(Pulse::step_from(0.5, 1.0)),
        f2: Signal::pulse(Pulse::sine_from(0.2, 2.0, 0.0)),
    };
    let span = Span::new(0.0, 10.0, 1e-3).unwrap();
    let law = Saturation { rho: 2.0, eps: 0.01 };

    let csm = SmcController::new(
        DoubleIntegrator::default(),
        RegularManifold::new(Matrix1::new(2.0), Regulation),
        law,
    );
    let sys = FeedbackLoop::new(RegularPlant::new(plant), csm);
    let x0 = sys.state(SVector::<f64, 2>::new(0.3, 0.0));
    c.bench_function("double integrator, CSM, 10 000 steps", |b| {
        b.iter(|| {
            let mut s = sys.clone();
            simulate(&mut s, &Rk4, black_box(x0), &span, |_| Flow::Continue).x
        })
    });

    let t2 = Prototype::Itae(2).polynomial(2.0).unwrap();
    let designer: PolePlacementDesigner<1, 1> =
        PolePlacementDesigner::new(Vector1::new(1.0), [0.0], t2.coeffs(), 2.0, 1e8).unwrap();
    let manifold = DynamicManifold::new(
        Vector1::new(1.0),
        Regulation,
        designer,
        &DoubleIntegrator::default().model(0.0),
    )
    .unwrap();
    let dsm = SmcController::new(DoubleIntegrator::default(), manifold, law);
    let sys = FeedbackLoop::new(RegularPlant::new(plant), dsm);
    let x0 = sys.state(SVector::<f64, 2>::new(0.3, 0.0));
    c.bench_function(
        "double integrator, DSM with Sylvester redesign every step, 10 000 steps",
        |b| {
            b.iter(|| {
                let mut s = sys.clone();
                simulate(&mut s, &Rk4, black_box(x0), &span, |_| Flow::Continue).x
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
