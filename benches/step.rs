//! Benchmarks of the case study's per-step control and of whole flights,
//! all through the framework's closed loop (release build).
//!
//! `cargo bench -p vsc-benches --bench step` runs them; `docs/performance.md` reports the figures.

use std::hint::black_box;

use alv_pitch::analysis::{analyse_with, Jacobians};
use alv_pitch::study::{Autopilot, Flight};
use alv_pitch::{Scenario, Study};
use criterion::{criterion_group, criterion_main, Criterion};
use vsc_core::controller::{ControlInput, Controller};
use vsc_core::nalgebra::{SVector, Vector1, Vector3};
use vsc_core::plant::{RegularForm, ServoAugmented};
use vsc_core::sim::ClosedLoop;
use vsc_laws::dsm::{ClosedFormDesigner, CompensatorDesigner};
use vsc_plants::launch::{Nominal, PitchModel, PitchProgram, Vehicle};

fn input<'a, C: Controller>(
    t: f64,
    h: f64,
    sample: &'a C::Sample,
    preview: &'a C::Preview,
    y: &'a C::Measurement,
    applied: &'a C::Applied,
    z: &'a C::State,
) -> ControlInput<'a, C> {
    ControlInput {
        t,
        h,
        sample,
        preview,
        y,
        applied,
        z,
    }
}

fn bench(c: &mut Criterion) {
    let study = Study::new(Scenario::default()).unwrap();
    let t = 40.0;
    let cmd = study.nominal().command(t);
    let h = study.scenario().integrator.dt;
    // A state near the program at t = 40 s: (v_z, q_m, theta) and delta.
    let y = Vector3::new(0.5, cmd.q, cmd.theta - 1e-3);
    let delta = Vector1::new(0.01);

    let mut csm = study.csm();
    let (s, p) = (csm.sample(t), csm.preview(t));
    c.bench_function("csm control step", |b| {
        b.iter(|| {
            let z = SVector::<f64, 0>::zeros();
            csm.control(&input(t, h, &s, &p, black_box(&y), &delta, &z))
                .unwrap()
        })
    });
    let mut dsm = study.dsm().unwrap();
    let z = SVector::<f64, 2>::new(1e-3, -2e-3);
    let s = dsm.sample(t);
    c.bench_function("dsm control step with redesign (preview + control)", |b| {
        b.iter(|| {
            let p = dsm.preview(black_box(t));
            dsm.control(&input(t, h, &s, &p, black_box(&y), &delta, &z))
                .unwrap()
        })
    });
    let p = dsm.preview(t);
    c.bench_function("dsm control step, redesign previewed", |b| {
        b.iter(|| {
            dsm.control(&input(t, h, &s, &p, black_box(&y), &delta, &z))
                .unwrap()
        })
    });
    let model = ServoAugmented::new(
        PitchModel {
            flight: study.nominal(),
        },
        [0.1],
    )
    .unwrap();
    let m = model.model(t);
    let exact = ClosedFormDesigner::itae(Vector3::new(0.0, 0.0, 1.0), 5.0, 1e8).unwrap();
    c.bench_function("dsm redesign, closed form with exact condition number", |b| {
        b.iter(|| exact.design(t, black_box(&m)).unwrap())
    });
    let table = exact.tabulate(&model, 0.0, 100.0, 1.0).unwrap();
    let tabulated = exact.clone().with_conditioning(table);
    c.bench_function("dsm redesign, closed form with tabulated condition number", |b| {
        b.iter(|| tabulated.design(black_box(t), black_box(&m)).unwrap())
    });
    let estimated = exact.clone().with_conditioning(vsc_laws::dsm::EstimatedCondition);
    c.bench_function("dsm redesign, closed form with estimated condition number", |b| {
        b.iter(|| estimated.design(t, black_box(&m)).unwrap())
    });

    let Ok(Flight::Dsm(mut sys)) = study.prepare(Autopilot::Dsm, None) else {
        unreachable!("the default DSM flight")
    };
    let x = sys.state(Vector3::new(0.5, cmd.q, cmd.theta));
    let (s, p) = (sys.sample(t), sys.preview(t));
    c.bench_function("dsm closed-loop step (control + RK4), generic loop", |b| {
        b.iter(|| {
            vsc_core::sim::zoh_step(
                &mut sys,
                &vsc_core::sim::Rk4,
                black_box(t),
                &s,
                black_box(&x),
                t + h,
            )
            .0
        })
    });
    let _ = p;

    let mut g = c.benchmark_group("flight");
    g.sample_size(20);
    g.bench_function("dsm 100 s flight", |b| {
        b.iter(|| study.simulate(Autopilot::Dsm, 0).unwrap().metrics)
    });
    g.bench_function("csm 100 s flight", |b| {
        b.iter(|| study.simulate(Autopilot::Csm, 0).unwrap().metrics)
    });
    // The flight alone, its preparation (condition table) excluded.
    let prepared = study.prepare(Autopilot::Dsm, None).unwrap();
    g.bench_function("dsm 100 s flight, prepared", |b| {
        b.iter(|| prepared.clone().fly(&study, 0).metrics)
    });
    let prepared = study.prepare(Autopilot::Csm, None).unwrap();
    g.bench_function("csm 100 s flight, prepared", |b| {
        b.iter(|| prepared.clone().fly(&study, 0).metrics)
    });
    g.bench_function("nominal trajectory and schedule", |b| {
        b.iter(|| {
            Nominal::compute(
                black_box(&Vehicle::default()),
                black_box(&PitchProgram::default()),
            )
            .unwrap()
        })
    });
    // Scaling: the cost of a flight is linear in horizon / step.
    let mut half_h = Scenario::default();
    half_h.integrator.dt /= 2.0;
    let st_h = Study::new(half_h).unwrap();
    g.bench_function("dsm 100 s flight, h = 0.5 ms", |b| {
        b.iter(|| st_h.simulate(Autopilot::Dsm, 0).unwrap().metrics)
    });
    let mut half_t = Scenario::default();
    half_t.program.horizon = 50.0;
    let st_t = Study::new(half_t).unwrap();
    g.bench_function("dsm 50 s flight", |b| {
        b.iter(|| st_t.simulate(Autopilot::Dsm, 0).unwrap().metrics)
    });
    g.finish();

    // The frozen-time analysis of one instant (three linearisations: at t
    // and t +- 0.5 s for the rates; the margins, poles and eigenvector
    // condition), its matrices by central differences and by dual numbers.
    let mut g = c.benchmark_group("analysis");
    for (name, j) in [
        ("differences", Jacobians::Differences),
        ("exact", Jacobians::Exact),
    ] {
        for law in [Autopilot::Csm, Autopilot::Dsm] {
            g.bench_function(format!("{} at t = 40 s, {name}", law.name()), |b| {
                b.iter(|| analyse_with(&study, law, black_box(&[40.0]), j).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
