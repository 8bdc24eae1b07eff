//! Long computations without the GIL that still answer Ctrl-C and report progress.

use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use pyo3::prelude::*;

/// How often a running computation calls `progress` and checks for Ctrl-C.
const POLL: Duration = Duration::from_millis(100);

/// Call `progress(finished, total)` if given, then run Python's signal handlers (Ctrl-C).
pub fn poll(
    py: Python<'_>,
    progress: Option<&Py<PyAny>>,
    finished: usize,
    total: usize,
) -> PyResult<()> {
    if let Some(cb) = progress {
        cb.call1(py, (finished, total))?;
    }
    py.check_signals()
}

/// Run `work` on a worker thread without the GIL. Meanwhile this thread wakes every [`POLL`],
/// takes the GIL, calls `progress(finished(), total)` and checks for Ctrl-C. The first
/// exception there (KeyboardInterrupt, or the callback's own) calls `cancel` and is returned
/// once `work` has returned. Work that ends within one poll never takes the GIL.
pub fn run_polled<T: Send>(
    py: Python<'_>,
    progress: Option<&Py<PyAny>>,
    total: usize,
    finished: impl Fn() -> usize + Sync,
    cancel: impl Fn() + Sync,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let (out, interrupted) = py.detach(|| {
        let (done_tx, done_rx) = mpsc::channel();
        std::thread::scope(|scope| {
            scope.spawn(move || {
                // The receiver lives until this thread is joined.
                let _ = done_tx.send(work());
            });
            let mut interrupted = None;
            loop {
                match done_rx.recv_timeout(POLL) {
                    Ok(out) => break (Some(out), interrupted),
                    // The worker panicked; leaving the scope re-raises the panic.
                    Err(RecvTimeoutError::Disconnected) => break (None, interrupted),
                    Err(RecvTimeoutError::Timeout) if interrupted.is_none() => {
                        let polled = Python::attach(|py| poll(py, progress, finished(), total));
                        if let Err(e) = polled {
                            cancel();
                            interrupted = Some(e);
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                }
            }
        })
    });
    match interrupted {
        Some(e) => Err(e),
        None => Ok(out.expect("the worker thread returned")),
    }
}
