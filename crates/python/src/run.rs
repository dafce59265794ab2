//! Running library work from Python: the GIL released, on a rayon pool of the requested size,
//! and interruptible. The work runs on a scoped thread while the calling thread waits without
//! the GIL, taking it back every [`POLL`] only to run Python's signal handlers; a
//! KeyboardInterrupt sets the cancel flag, which the work checks between stages (files, steps),
//! and is raised once the work has stopped.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the waiting thread checks for signals (Ctrl-C latency).
const POLL: Duration = Duration::from_millis(50);

/// Set when the caller was interrupted; work checks it between stages.
pub struct Cancel(AtomicBool);

impl Cancel {
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Runs `work` without the GIL on a pool of `threads` rayon threads (`None`: the global pool,
/// one thread per core), returning its result; raises KeyboardInterrupt if Ctrl-C came while
/// it ran (after `work` returned at its next stage boundary).
pub fn detached<T, F>(py: Python<'_>, threads: Option<usize>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&Cancel) -> T + Send,
{
    let pool = pool(threads)?;
    let cancel = Cancel(AtomicBool::new(false));
    let done = AtomicBool::new(false);
    let (out, interrupt) = py.detach(|| {
        let caller = std::thread::current();
        std::thread::scope(|s| {
            let (cancel, done) = (&cancel, &done);
            let handle = s.spawn(move || {
                let out = match &pool {
                    Some(p) => p.install(|| work(cancel)),
                    None => work(cancel),
                };
                // Set before the wake-up, so the waiting thread never parks again after it.
                done.store(true, Ordering::Release);
                caller.unpark();
                out
            });
            let mut interrupt = None;
            while !done.load(Ordering::Acquire) {
                std::thread::park_timeout(POLL);
                if interrupt.is_none() && !done.load(Ordering::Acquire) {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        cancel.0.store(true, Ordering::Relaxed);
                        interrupt = Some(e);
                    }
                }
            }
            (handle.join(), interrupt)
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    out.map_err(|_| PyRuntimeError::new_err("curvbake: internal error (a worker panicked)"))
}

/// [`detached`] for work of one stage (a single library call, nothing to stop between):
/// signals are checked before it starts and it runs on the calling thread, so no thread is
/// started or woken for it (the calling overhead of `curvature()`).
pub fn detached_stage<T, F>(py: Python<'_>, threads: Option<usize>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    py.check_signals()?;
    let pool = pool(threads)?;
    Ok(py.detach(|| match &pool {
        Some(p) => p.install(work),
        None => work(),
    }))
}

/// A rayon pool of `threads` threads (`None`: use the global pool).
fn pool(threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        Some(0) => Err(PyValueError::new_err("threads must be >= 1 (or None)")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(Some)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} threads: {e}"))),
        None => Ok(None),
    }
}
