//! One flight of a law, for instruction-level profiling:
//! `valgrind --tool=callgrind target/release/examples/one_flight dsm`.
use alv_pitch::{Law, Scenario, Study};

fn main() {
    let law = match std::env::args().nth(1).as_deref() {
        Some("csm") => Law::Csm,
        _ => Law::Dsm,
    };
    let study = Study::new(Scenario::default()).expect("default scenario is valid");
    let mut flight = study.prepare(law, None).expect("design exists");
    let run = flight.fly(&study, 0);
    println!("{} {}", law.name(), run.metrics.max_abs_theta_e_deg);
}
