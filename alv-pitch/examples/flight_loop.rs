//! Runs the default DSM and CSM flights repeatedly; a target for profilers
//! (`perf record`, `valgrind --tool=callgrind`).
//!
//! Run: `cargo run --release -p alv-pitch --example flight_loop -- 20`
use alv_pitch::{Law, Scenario, Study};

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let study = Study::new(Scenario::default()).expect("default scenario is valid");
    let mut acc = 0.0;
    for _ in 0..n {
        for law in [Law::Dsm, Law::Csm] {
            acc += study
                .simulate(law, 0)
                .expect("design exists")
                .metrics
                .max_abs_theta_e_deg;
        }
    }
    println!("{acc}");
}
