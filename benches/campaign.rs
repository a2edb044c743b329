//! A 200-run Monte Carlo campaign through the engine of `alv-pitch
//! monte-carlo` (`campaign::fly_runs_in_lanes`: draws, truth flights, autopilot
//! flights, rows formatted), its files and summary left out, in 1 (scalar),
//! 4 and 8 lanes back to back. `docs/campaigns.md`
//! reports the figures; the CLI's flights/s line measures the same phase.
//!
//! `cargo bench -p vsc-benches --bench campaign`

use std::hint::black_box;

use alv_pitch::campaign::{self, Campaign, LaneCount};
use alv_pitch::Autopilot::{Csm, Dsm};
use alv_pitch::{Scenario, Study};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let study = Study::new(Scenario::default()).unwrap();
    let mut g = c.benchmark_group("campaign of 200 runs");
    g.sample_size(10);
    for (name, laws, threads, lanes) in [
        ("dsm, 2 threads, scalar", vec![Dsm], 2, LaneCount::One),
        ("dsm, 2 threads, 4 lanes", vec![Dsm], 2, LaneCount::Four),
        ("dsm, 2 threads, 8 lanes", vec![Dsm], 2, LaneCount::Eight),
        ("dsm, 1 thread, scalar", vec![Dsm], 1, LaneCount::One),
        ("dsm, 1 thread, best lanes", vec![Dsm], 1, LaneCount::Best),
        ("both laws, 2 threads, scalar", vec![Csm, Dsm], 2, LaneCount::One),
        (
            "both laws, 2 threads, best lanes",
            vec![Csm, Dsm],
            2,
            LaneCount::Best,
        ),
    ] {
        let c = Campaign {
            laws,
            runs: 200,
            seed: 1,
            shard: campaign::Shard::WHOLE,
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut bytes = 0;
                campaign::fly_runs_in_lanes(&study, &c, threads, lanes, &|| {}, |(r, t)| {
                    bytes += r.len() + t.len();
                    Ok(())
                })
                .unwrap();
                black_box(bytes)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
