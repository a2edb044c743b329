//! The "add your own" examples run (and assert) under `cargo test`.

#[path = "../examples/custom_manifold.rs"]
mod custom_manifold;
#[path = "../examples/custom_reaching_law.rs"]
mod custom_reaching_law;
// Its `main` reads the command line; the tests call `print` and `campaign`.
#[allow(dead_code)]
#[path = "../examples/dispersed_motor.rs"]
mod dispersed_motor;
#[path = "../examples/dsm_ship_heading.rs"]
mod dsm_ship_heading;

#[test]
fn custom_manifold_example_runs() {
    custom_manifold::main();
}

#[test]
fn custom_reaching_law_example_runs() {
    custom_reaching_law::main();
}

#[test]
fn dsm_on_a_user_plant_example_runs() {
    dsm_ship_heading::main();
}

#[test]
fn a_dispersion_campaign_on_a_user_plant_meets_each_runs_closed_form() {
    use dispersed_motor::{campaign, csm, csm_steady_error, draw, dsm};
    use vsc_core::campaign::run_rng;
    let runs = 240;
    let (c, report) = campaign(&csm(), runs, 2);
    assert_eq!((report.runs, c.len()), (runs, runs));
    // Every CSM run settles on the steady error its own drawn load and
    // torque gain leave (1.5 s after the load, at poles of 20 rad/s).
    let mut worst = 0.0f64;
    for r in &c {
        let m = draw(&mut run_rng(2026, r.run as u64));
        let load = m.load.at(10.0);
        let e_end = -r.values[0].unwrap();
        let exact = csm_steady_error(m.kt, load);
        assert!((e_end - exact).abs() < 1e-7, "run {}: {e_end} vs {exact}", r.run);
        assert_eq!(r.lost_at, None);
        worst = worst.max(exact.abs());
    }
    assert!(worst > 0.02, "the largest loads leave {worst} rad");
    // The DSM's integrator removes every one of them.
    let (d, _) = campaign(&dsm(), runs, 2);
    for (r, rc) in d.iter().zip(&c) {
        let e = r.values[0].unwrap().abs();
        assert!(e < 1e-4, "run {}: {e}", r.run);
        let ec = rc.values[0].unwrap().abs();
        assert!(e < 0.01 * ec.max(1e-3), "run {}: DSM {e} vs CSM {ec}", r.run);
        assert_eq!(r.lost_at, None);
    }
    // One thread flies the same numbers.
    assert_eq!(campaign(&dsm(), 40, 1).0, d[..40].to_vec());
}

#[test]
fn the_dispersed_motor_example_prints_its_percentiles() {
    dispersed_motor::print(60, 2);
}
