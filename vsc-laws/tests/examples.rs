//! The "add your own" examples run (and assert) under `cargo test`.

#[path = "../examples/custom_manifold.rs"]
mod custom_manifold;
#[path = "../examples/custom_reaching_law.rs"]
mod custom_reaching_law;

#[test]
fn custom_manifold_example_runs() {
    custom_manifold::main();
}

#[test]
fn custom_reaching_law_example_runs() {
    custom_reaching_law::main();
}
