//! The integration tests of alv-pitch, one binary: each module below is one
//! concept (a binary per file compiled and linked every shared generic again).

// Counts the allocations of the current thread (the framework's counting
// allocator), so that tests running in parallel do not see each other's;
// `dsm_invariants` checks that the per-step path allocates nothing. One binary,
// one global allocator.
#[global_allocator]
static GLOBAL: vsc_core::testing::CountingAllocator = vsc_core::testing::CountingAllocator;

mod dsm_invariants;
mod on_board;
mod shards;
mod snapshots;
