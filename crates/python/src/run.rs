//! Running library work from Python: the GIL released, on a rayon pool of the requested size,
//! and interruptible. The work runs on a scoped thread while the calling thread waits without
//! the GIL, taking it back every [`POLL`] only to run Python's signal handlers; a
//! KeyboardInterrupt sets the cancel flag, which the work checks between stages (files, steps),
//! and is raised once the work has stopped.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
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

/// The message work returns when it stopped at a stage boundary because of [`Cancel`].
pub const INTERRUPTED: &str = "interrupted";

/// Runs `work` without the GIL on a pool of `threads` rayon threads (`None`: the global pool,
/// one thread per core), returning its result; raises KeyboardInterrupt if Ctrl-C came while
/// it ran (after `work` returned at its next stage boundary).
pub fn detached<T, F>(py: Python<'_>, threads: Option<usize>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&Cancel) -> T + Send,
{
    let pool = match threads {
        Some(0) => return Err(PyValueError::new_err("threads must be >= 1 (or None)")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} threads: {e}")))?,
        ),
        None => None,
    };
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

/// KeyboardInterrupt, for work that noticed [`Cancel`] itself.
pub fn interrupted() -> PyErr {
    PyKeyboardInterrupt::new_err(INTERRUPTED)
}
