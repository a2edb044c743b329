//! Cancelling a long flight from another thread, with no check per step.
//!
//! A front end that flies on behalf of an interactive user (a Python call
//! that Ctrl-C must stop within a fraction of a second) makes a [`Cancel`],
//! flies inside [`Cancel::scope`] on each thread that flies, and calls
//! [`Cancel::cancel`] from the thread that watches for the interrupt. The
//! driver ([`simulate`](super::simulate), [`simulate_inlined`](super::simulate_inlined))
//! reads the current thread's token every [`CHECK_EVERY`] steps, at the
//! compare that already ended the span (against a local bound now: about 3
//! instructions a step of register allocation, measured, and no check); a
//! cancelled flight stops there as if its observer had
//! stopped it ([`Outcome::stopped`](super::Outcome)), and the front end, which
//! knows it cancelled, drops its results.
//!
//! Without `std` there are no thread-locals: nothing is ever cancelled.

/// The driver reads the current thread's token every this many steps:
/// 8 192 steps of the launch-vehicle flight take about 3 ms in a release
/// build and about 0.1 s in the tests' profile, so that a cancel takes
/// effect well within half a second in either; the read itself (a
/// thread-local and an atomic load, about 20 instructions) costs under
/// 0.01 instruction a step.
pub const CHECK_EVERY: usize = 1 << 13;

#[cfg(feature = "std")]
mod imp {
    use std::cell::RefCell;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    std::thread_local! {
        static CURRENT: RefCell<Option<Cancel>> = const { RefCell::new(None) };
    }

    /// A flag that stops the flights flown inside its [`Cancel::scope`]s,
    /// on any thread, at their next check. Clones share the flag.
    #[derive(Clone, Debug, Default)]
    pub struct Cancel(Arc<AtomicBool>);

    impl Cancel {
        /// A token not cancelled.
        pub fn new() -> Self {
            Self::default()
        }

        /// Cancels every flight flown in a scope of this token (or of a
        /// clone of it), at its next check.
        pub fn cancel(&self) {
            self.0.store(true, Ordering::Release);
        }

        /// Whether [`Cancel::cancel`] was called.
        pub fn is_cancelled(&self) -> bool {
            self.0.load(Ordering::Acquire)
        }

        /// Runs `f` with this token as the current thread's (the previous
        /// one restored after it, also when `f` unwinds).
        pub fn scope<R>(&self, f: impl FnOnce() -> R) -> R {
            struct Restore(Option<Cancel>);
            impl Drop for Restore {
                fn drop(&mut self) {
                    let old = self.0.take();
                    CURRENT.with(|c| *c.borrow_mut() = old);
                }
            }
            let old = CURRENT.with(|c| c.borrow_mut().replace(self.clone()));
            let _restore = Restore(old);
            f()
        }

        /// The current thread's token (of the innermost [`Cancel::scope`]),
        /// if any: what an engine hands to its worker threads.
        pub fn current() -> Option<Cancel> {
            CURRENT.with(|c| c.borrow().clone())
        }
    }

    /// Whether the current thread's token is cancelled (`false` outside
    /// any scope).
    pub fn cancelled() -> bool {
        CURRENT.with(|c| c.borrow().as_ref().is_some_and(Cancel::is_cancelled))
    }
}

#[cfg(feature = "std")]
pub use imp::{cancelled, Cancel};

/// Whether the current thread's token is cancelled: never, without `std`.
#[cfg(not(feature = "std"))]
pub fn cancelled() -> bool {
    false
}
