//! Benchmarks of the allocation-free design path: the 5 x 5 Sylvester solve
//! of the ALV attitude design, and the state-space to transfer-function step.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector3};
use vsc_core::design::{Feedback, Prototype, SquareProblem};
use vsc_core::linalg::{siso_transfer, siso_transfer3, siso_transfer3_row, OutputRow};

fn bench(c: &mut Criterion) {
    // The ALV-1 pitch plant theta/delta at t = 40 s (alv-pitch design --at 40).
    let (zv, zq, zt, zd, mvz, mq, md) = (-0.0245, 313.65, -9.202, 21.656, 0.0022668, -0.027408, 3.6310);
    let a = Matrix3::new(zv, zq, zt, mvz, mq, 0.0, 0.0, 1.0, 0.0);
    let b = Vector3::new(zd, md, 0.0);
    let h = Vector3::new(0.0, 0.0, 1.0);
    let (n, d) = siso_transfer(&a, &b, &h);
    let target = Prototype::Itae(4).polynomial(5.0).unwrap();
    let t: [f64; 4] = target.coeffs()[..4].try_into().unwrap();
    c.bench_function("siso_transfer 3x3 (Faddeev-LeVerrier)", |bch| {
        bch.iter(|| siso_transfer(black_box(&a), black_box(&b), black_box(&h)))
    });
    c.bench_function("siso_transfer3 (cofactors, general row)", |bch| {
        bch.iter(|| siso_transfer3(black_box(&a), black_box(&b), black_box(&h)))
    });
    let row = OutputRow::new(h);
    c.bench_function("siso_transfer3_row (cofactors, unit row)", |bch| {
        bch.iter(|| siso_transfer3_row(black_box(&a), black_box(&b), black_box(&row)))
    });
    c.bench_function("pole placement 5x5 solve (with condition number)", |bch| {
        bch.iter(|| {
            let prob = SquareProblem::<3, 2, 1> {
                num: black_box(&n),
                den: black_box(&d),
                fixed: &[0.0],
                target: &t,
                feedback: Feedback::Positive,
                scale: 5.0,
            };
            prob.solve::<5>(1e8).unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
