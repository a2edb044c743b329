//! Nothing: the build script exists so that the host's `syn` gets the
//! workspace's features (see Cargo.toml).
fn main() {}
