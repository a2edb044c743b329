//! Nothing: the build script exists so that the host's `syn` gets the test
//! build's features (see Cargo.toml), and `maturin develop` after
//! `cargo test --workspace` builds no proc-macro again.
fn main() {}
