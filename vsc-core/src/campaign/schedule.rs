//! The campaign's scheduler ([`in_order`]).

/// The campaign's scheduler: flies `groups` groups on `pool` (`fly(g)`
/// gives the result of group `g`, whose first run is `first(g)`, increasing
/// in `g`) and hands each result to `write` in group order, on the calling
/// thread, while the workers fly on. A group is started only when its first
/// run is fewer than `window` runs (at least 1) past the first run not yet
/// written, so
/// at most `window` runs' results (plus the groups in flight) are held
/// whatever the number of groups, and no worker waits for another's group
/// or for a write (a window, not a barrier).
///
/// # Errors
/// The first error in group order, `fly`'s or `write`'s: the groups before
/// it are written, the groups being flown finish, no other starts.
///
/// # Panics
/// A panic of `fly` is resumed on the calling thread once every worker has
/// stopped (none starts another group).
pub fn in_order<R: Send, E: Send>(
    pool: &rayon::ThreadPool,
    groups: usize,
    first: impl Fn(usize) -> usize + Sync,
    window: usize,
    fly: impl Fn(usize) -> Result<R, E> + Sync,
    mut write: impl FnMut(R) -> Result<(), E>,
) -> Result<(), E> {
    use std::collections::BTreeMap;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::{mpsc, Condvar, Mutex, MutexGuard};

    /// The first run not yet written, its change signalled, and the flag
    /// that stops the workers.
    struct Gate {
        written: Mutex<usize>,
        moved: Condvar,
        stop: AtomicBool,
    }
    impl Gate {
        fn lock(&self) -> MutexGuard<'_, usize> {
            self.written.lock().unwrap_or_else(|e| e.into_inner())
        }
        fn stop(&self) {
            self.stop.store(true, Ordering::Release);
            let _w = self.lock();
            self.moved.notify_all();
        }
        fn stopped(&self) -> bool {
            self.stop.load(Ordering::Acquire)
        }
    }
    /// Stops the workers if its worker unwinds (so that none waits for a
    /// group that will never be written).
    struct StopOnPanic<'a>(&'a Gate);
    impl Drop for StopOnPanic<'_> {
        fn drop(&mut self) {
            if std::thread::panicking() {
                self.0.stop();
            }
        }
    }

    if groups == 0 {
        return Ok(());
    }
    let gate = Gate {
        written: Mutex::new(first(0)),
        moved: Condvar::new(),
        stop: AtomicBool::new(false),
    };
    let next = AtomicUsize::new(0);
    // The first unwritten group can always start, so nothing waits for ever.
    let window = window.max(1);
    let may_start = |g: usize| {
        let mut w = gate.lock();
        while first(g) >= w.saturating_add(window) && !gate.stopped() {
            w = gate.moved.wait(w).unwrap_or_else(|e| e.into_inner());
        }
        !gate.stopped()
    };
    let (tx, rx) = mpsc::channel::<(usize, Result<R, E>)>();
    pool.in_place_scope(|scope| {
        for _ in 0..pool.current_num_threads() {
            let tx = tx.clone();
            let (next, fly, may_start, gate) = (&next, &fly, &may_start, &gate);
            scope.spawn(move |_| {
                let _guard = StopOnPanic(gate);
                loop {
                    let g = next.fetch_add(1, Ordering::Relaxed);
                    if g >= groups || !may_start(g) || tx.send((g, fly(g))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut pending = BTreeMap::new();
        let mut due = 0;
        let mut result = Ok(());
        'receive: for (g, r) in rx.iter() {
            pending.insert(g, r);
            while let Some(r) = pending.remove(&due) {
                if let Err(e) = r.and_then(&mut write) {
                    result = Err(e);
                    break 'receive;
                }
                due += 1;
                let mut w = gate.lock();
                *w = if due < groups { first(due) } else { usize::MAX };
                gate.moved.notify_all();
            }
        }
        gate.stop();
        result
    })
}
