//! The integration tests of xtask, one binary: the committed reproduction
//! outputs (`reproduction`) and the library crates' packages (`packages`).

mod packages;
mod reproduction;
