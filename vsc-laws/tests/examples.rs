//! The "add your own" examples run (and assert) under `cargo test`.

#[path = "../examples/custom_manifold.rs"]
mod custom_manifold;
#[path = "../examples/custom_reaching_law.rs"]
mod custom_reaching_law;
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
