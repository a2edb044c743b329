//! The integration tests of vsc-laws, one binary: each module below is one
//! concept (a binary per file compiled and linked every shared generic again).

// Counts the allocations of the current thread (the framework's counting
// allocator), so that tests running in parallel do not see each other's;
// `laws` checks that the per-step path allocates nothing. One binary,
// one global allocator.
#[global_allocator]
static GLOBAL: vsc_core::testing::CountingAllocator = vsc_core::testing::CountingAllocator;

mod contract;
mod design;
mod differentiator;
mod discrete;
mod exact;
mod f32;
mod frozen;
mod integral;
mod lanes;
mod laws;
mod record;
mod terminal;
mod twisting;
