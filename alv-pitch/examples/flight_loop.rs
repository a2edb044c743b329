//! Runs the default DSM and CSM flights repeatedly and prints the best
//! flight time of each; a target for profilers (`perf record`,
//! `valgrind --tool=callgrind`).
//!
//! Run: `cargo run --release -p alv-pitch --example flight_loop -- 20`
use alv_pitch::{Law, Scenario, Study};

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let study = Study::new(Scenario::default()).expect("default scenario is valid");
    for law in [Law::Dsm, Law::Csm] {
        let mut best = f64::INFINITY;
        let mut acc = 0.0;
        for _ in 0..n {
            let mut flight = study.prepare(law, None).expect("design exists");
            let run = flight.fly(&study, 0);
            best = best.min(run.flight_time.as_secs_f64());
            acc += run.metrics.max_abs_theta_e_deg;
        }
        println!(
            "{}: best of {n} flights {:.2} ms (check {acc:.6})",
            law.name(),
            best * 1e3
        );
    }
}
