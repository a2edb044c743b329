//! Long calls that Ctrl-C stops, and whose Python callbacks run on the
//! calling thread.
//!
//! [`run`] flies the work on a thread of its own, inside a
//! [`Cancel`] scope and without the GIL, while the calling thread waits for
//! its messages (a progress tick, say) and checks for signals every
//! [`POLL`]. A signal's exception (`KeyboardInterrupt`) or the first error of
//! a callback cancels the work: every flight stops at its next check
//! ([`vsc_core::sim::cancel::CHECK_EVERY`] steps), the work's result is
//! dropped, and the exception is raised as soon as the work has stopped
//! (within about half a second in the tests' build, a few milliseconds in a
//! release build). No Python object crosses into the work.

use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;
use vsc_core::sim::cancel::Cancel;

/// How often the calling thread checks for signals while the work runs.
pub const POLL: Duration = Duration::from_millis(50);

/// Runs `work` (handed a sender of messages) on a scoped thread inside a
/// fresh cancel scope, and calls `on` with each message on the calling
/// thread, with the GIL. Returns the work's result, or the first error of
/// `on` or of a signal handler.
///
/// # Errors
/// The first `PyErr` of `on` or of `Python::check_signals`; the work is
/// cancelled and waited for, its result dropped.
///
/// # Panics
/// A panic of the work is resumed on the calling thread (PyO3 raises it as
/// `PanicException`).
pub fn run<R, M, W, F>(py: Python<'_>, work: W, mut on: F) -> PyResult<R>
where
    R: Send,
    M: Send,
    W: FnOnce(&mpsc::Sender<M>) -> R + Send,
    F: FnMut(Python<'_>, M) -> PyResult<()>,
{
    let cancel = Cancel::new();
    let (tx, rx) = mpsc::channel::<M>();
    // Behind a mutex so that a reference to it may leave the GIL.
    let rx = std::sync::Mutex::new(rx);
    std::thread::scope(|s| {
        let scoped = cancel.clone();
        let handle = s.spawn(move || scoped.scope(|| work(&tx)));
        let mut failure: Option<PyErr> = None;
        loop {
            let got = py.detach(|| {
                rx.lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .recv_timeout(POLL)
            });
            match got {
                Ok(m) if failure.is_none() => {
                    if let Err(e) = on(py, m) {
                        failure = Some(e);
                        cancel.cancel();
                    }
                }
                Ok(_) | Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            if failure.is_none() {
                if let Err(e) = py.check_signals() {
                    failure = Some(e);
                    cancel.cancel();
                }
            }
        }
        let result = py.detach(move || handle.join());
        let result = match result {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        match failure {
            Some(e) => Err(e),
            // A signal that arrived in the last poll interval.
            None => py.check_signals().map(|()| result),
        }
    })
}

/// [`run`] for work that sends no messages.
///
/// # Errors
/// As [`run`].
pub fn call<R: Send>(py: Python<'_>, work: impl FnOnce() -> R + Send) -> PyResult<R> {
    run(py, |_: &mpsc::Sender<()>| work(), |_, ()| Ok(()))
}
