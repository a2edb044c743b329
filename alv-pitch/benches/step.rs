//! Benchmarks of the per-step control and of whole flights (release build).
//!
//! `cargo bench -p alv-pitch` runs them; `docs/performance.md` reports the figures.

use std::hint::black_box;

use alv_pitch::autopilot::{AttitudeDesigner, Autopilot, DsmDesigner, Sample};
use alv_pitch::study::Law;
use alv_pitch::{Scenario, Study};
use criterion::{criterion_group, criterion_main, Criterion};
use vsc_plants::launch::{Nominal, PitchProgram, Vehicle};

fn bench(c: &mut Criterion) {
    let study = Study::new(Scenario::default()).unwrap();
    let t = 40.0;
    let coeffs = study.nominal.coefficients(t);
    let cmd = study.nominal.command(t);
    let mut x = study.initial_state();
    x[2] = cmd.theta - 1e-3;
    x[4] = cmd.q;
    let h = study.scenario.integrator.dt;

    let mut csm = study.csm();
    c.bench_function("csm control step", |b| {
        b.iter(|| {
            csm.command(&Sample {
                t,
                x: black_box(&x),
                coeffs: black_box(&coeffs),
                cmd: &cmd,
                h,
            })
        })
    });
    let mut dsm = study.dsm().unwrap();
    c.bench_function("dsm control step with redesign", |b| {
        b.iter(|| {
            dsm.command(&Sample {
                t,
                x: black_box(&x),
                coeffs: black_box(&coeffs),
                cmd: &cmd,
                h,
            })
        })
    });
    let mut dsm_fixed = study.dsm().unwrap().without_redesign();
    c.bench_function("dsm control step without redesign", |b| {
        b.iter(|| {
            dsm_fixed.command(&Sample {
                t,
                x: black_box(&x),
                coeffs: black_box(&coeffs),
                cmd: &cmd,
                h,
            })
        })
    });
    let cf = AttitudeDesigner::new(study.scenario.dsm.wn).unwrap();
    c.bench_function("dsm redesign alone (closed form)", |b| {
        b.iter(|| cf.solve(black_box(&coeffs)).unwrap())
    });
    let mut designer = DsmDesigner::new(&study.scenario.dsm).unwrap();
    c.bench_function(
        "dsm redesign, general 5x5 solver with exact condition number",
        |b| b.iter(|| designer.design(t, black_box(&coeffs)).unwrap()),
    );

    let mut sys = study.closed_loop(study.dsm().unwrap());
    c.bench_function("dsm closed-loop step (control + RK4)", |b| {
        b.iter(|| alv_pitch::study::step(&mut sys, black_box(t), black_box(&x), h))
    });
    let mut sys_c = study.closed_loop(study.csm());
    c.bench_function("csm closed-loop step (control + RK4)", |b| {
        b.iter(|| alv_pitch::study::step(&mut sys_c, black_box(t), black_box(&x), h))
    });

    let mut g = c.benchmark_group("flight");
    g.sample_size(20);
    g.bench_function("dsm 100 s flight", |b| {
        b.iter(|| study.simulate(Law::Dsm, 0).unwrap().metrics)
    });
    g.bench_function("csm 100 s flight", |b| {
        b.iter(|| study.simulate(Law::Csm, 0).unwrap().metrics)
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
        b.iter(|| st_h.simulate(Law::Dsm, 0).unwrap().metrics)
    });
    let mut half_t = Scenario::default();
    half_t.program.horizon = 50.0;
    let st_t = Study::new(half_t).unwrap();
    g.bench_function("dsm 50 s flight", |b| {
        b.iter(|| st_t.simulate(Law::Dsm, 0).unwrap().metrics)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
