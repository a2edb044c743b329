//! Test support (feature `std`): a global allocator that counts the
//! allocations of each thread, to check that a per-step path allocates
//! nothing, and the check of a manifold's contract ([`check_manifold`]:
//! its `drift` and `input_gain` against finite differences of its `sigma`).
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: vsc_core::testing::CountingAllocator = vsc_core::testing::CountingAllocator;
//!
//! let before = vsc_core::testing::allocations();
//! simulate(&mut sys, &Rk4, x0, &span, |_| Flow::Continue);
//! assert_eq!(vsc_core::testing::allocations() - before, 0);
//! ```
//!
//! Only the current thread's allocations are counted, so tests running in
//! parallel do not see each other's. One test binary has one global
//! allocator: declare it once per binary.

mod contract;

pub use contract::{check_manifold, Clause, ContractViolation, ManifoldCheck};

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting each thread's allocations.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

/// The allocations made by the current thread so far (through
/// [`CountingAllocator`], when it is the global allocator).
pub fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// SAFETY: every call is forwarded to the system allocator unchanged; the
// count is a thread-local cell, touched with `try_with` so that an
// allocation during thread teardown is not a panic.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` was allocated by `System` with layout `l` (above).
        unsafe { System.dealloc(p, l) }
    }
}
