//! Long calls without the GIL: the work runs on a worker thread while the
//! calling thread polls for signals; Ctrl-C sets the core's cancel flag,
//! waits for the worker to stop and re-raises `KeyboardInterrupt`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

use crate::errors::{core_error, panic_error, ArslrmError};

/// How often the calling thread checks for signals during a long call.
const SIGNAL_POLL: Duration = Duration::from_millis(50);
/// Stack of the worker thread of a long call.
const WORKER_STACK: usize = 16 << 20;

/// Runs `work` on a worker thread without the GIL, with a cancel flag the
/// core polls; the calling thread checks for signals every [`SIGNAL_POLL`].
/// On an exception from a signal handler (Ctrl-C: `KeyboardInterrupt`) it
/// sets the flag, waits for the worker to stop and returns that exception.
/// A panic of the worker is `ArslrmError`, a core error its exception.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<T, arslrm::Error> + Send,
) -> PyResult<T> {
    interruptible_until(py, None, work)
}

/// [`interruptible`], also cancelled when `stop.is_set()` becomes true (a
/// `threading.Event`: how a thread other than the main one, which gets no
/// signals, is stopped), checked every [`SIGNAL_POLL`].
pub(crate) fn interruptible_until<T: Send>(
    py: Python<'_>,
    stop: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&AtomicBool) -> Result<T, arslrm::Error> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let cancel = &cancel;
    let (joined, interrupted) = std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel::<()>();
        let handle = std::thread::Builder::new()
            .name("arslrm-worker".into())
            .stack_size(WORKER_STACK)
            .spawn_scoped(s, move || {
                let r = catch_unwind(AssertUnwindSafe(|| work(cancel)));
                let _ = tx.send(());
                r
            })
            .map_err(|e| ArslrmError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut rx = rx;
        let mut interrupted: Option<PyErr> = None;
        loop {
            let (r, back) = py.allow_threads(move || {
                let r = rx.recv_timeout(SIGNAL_POLL);
                (r, rx)
            });
            rx = back;
            match r {
                Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if interrupted.is_none() {
                        if let Err(e) = py.check_signals() {
                            cancel.store(true, Ordering::SeqCst);
                            interrupted = Some(e);
                        }
                    }
                    if let Some(stop) = stop {
                        // An error of is_set() counts as a stop.
                        let set = stop
                            .call_method0("is_set")
                            .and_then(|v| v.is_truthy())
                            .unwrap_or(true);
                        if set {
                            cancel.store(true, Ordering::SeqCst);
                        }
                    }
                }
            }
        }
        let joined = py.allow_threads(|| handle.join());
        Ok::<_, PyErr>((joined, interrupted))
    })?;
    if let Some(e) = interrupted {
        return Err(e);
    }
    match joined {
        Ok(Ok(Ok(v))) => Ok(v),
        Ok(Ok(Err(e))) => Err(core_error(py, &e)),
        Ok(Err(p)) | Err(p) => Err(panic_error(p.as_ref())),
    }
}
