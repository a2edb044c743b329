//! The workspace's criterion benchmarks (`cargo bench -p vsc-benches`): this
//! library is empty; the benchmarks are the `[[bench]]` targets beside it
//! (`step.rs`, `campaign.rs`, `design.rs`, `generic_loop.rs`), and
//! `docs/performance.md` reports their figures.
