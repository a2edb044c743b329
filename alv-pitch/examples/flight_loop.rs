//! Flies the default flights repeatedly and prints the best flight time of
//! each; a target for profilers (`perf record`, and with one flight of one
//! law, `valgrind --tool=callgrind`).
//!
//! Run: `cargo run --release -p alv-pitch --example flight_loop -- 20 [dsm|csm]`
use alv_pitch::{Autopilot, Scenario, Study};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(3);
    let laws = match args.next().as_deref() {
        Some("dsm") => vec![Autopilot::Dsm],
        Some("csm") => vec![Autopilot::Csm],
        _ => vec![Autopilot::Dsm, Autopilot::Csm],
    };
    let study = Study::new(Scenario::default()).expect("default scenario is valid");
    for law in laws {
        let mut best = f64::INFINITY;
        let mut check = 0.0;
        let mut first = None;
        for _ in 0..n {
            let mut flight = study.prepare(law, None).expect("design exists");
            let run = flight.fly(&study, 0);
            best = best.min(run.flight_time.as_secs_f64());
            check += run.metrics.max_abs_theta_e_deg;
            // Every repetition is the same flight, to the bit.
            let m = first.get_or_insert_with(|| run.metrics.clone());
            assert_eq!(*m, run.metrics, "{}: a repeated flight differs", law.name());
        }
        if let Some(m) = &first {
            assert!(m.completed, "{}: the default flight completes", law.name());
        }
        println!(
            "{}: best of {n} flights {:.2} ms (check {check:.6})",
            law.name(),
            best * 1e3
        );
    }
}
