//! Long computations without the GIL that still answer Ctrl-C and report progress.

use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use pyo3::prelude::*;

/// How often a running computation calls `progress` and checks for Ctrl-C.
const POLL: Duration = Duration::from_millis(100);

/// Call `progress(finished, total)` if given, then run Python's signal handlers (Ctrl-C).
fn poll(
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

/// Run `work` on a worker thread of rayon's global pool, without the GIL.
/// `progress(finished(), total)` is called (if given) before it starts, every [`POLL`] while
/// it runs and once it has returned; each call also checks for Ctrl-C. The first exception
/// there (KeyboardInterrupt, or the callback's own) calls `cancel` and is returned once
/// `work` has returned. Work that ends within one poll takes the GIL only for the calls
/// before and after.
pub fn run_polled<T: Send>(
    py: Python<'_>,
    progress: Option<Bound<'_, PyAny>>,
    total: usize,
    finished: impl Fn() -> usize + Sync,
    cancel: impl Fn() + Sync,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let progress = progress.map(Bound::unbind);
    let progress = progress.as_ref();
    poll(py, progress, finished(), total)?;
    let (out, interrupted) = py.detach(|| {
        let (done_tx, done_rx) = mpsc::channel();
        // On rayon's warm pool, not a fresh thread: spawning one cost ~55 µs per call here.
        rayon::in_place_scope(|scope| {
            scope.spawn(move |_| {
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
    if let Some(e) = interrupted {
        return Err(e);
    }
    poll(py, progress, finished(), total)?;
    Ok(out.expect("the worker thread returned"))
}
