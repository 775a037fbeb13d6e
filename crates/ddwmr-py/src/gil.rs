//! Long work without the GIL: the one place the binding leaves Python for a run, so that other
//! Python threads keep going meanwhile, and Ctrl-C still stops it.
//!
//! [`detached_slices`] cuts the work into slices of about [`SLICE`] and re-takes the GIL
//! between them just long enough to run Python's signal handlers: a `KeyboardInterrupt` (or any
//! exception a handler raises) ends the work at a slice boundary, i.e. between two whole units
//! (ticks), and is returned to the caller with everything before it done.

use std::time::{Duration, Instant};

use pyo3::prelude::*;

/// Work between two checks for signals: far longer than re-taking the GIL (a microsecond or
/// so), short enough that Ctrl-C acts at once.
pub(crate) const SLICE: Duration = Duration::from_millis(20);

/// Runs short `work` (well under [`SLICE`]) with the GIL released and returns its result.
pub(crate) fn detached<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: Send + FnOnce() -> T,
{
    Ok(py.detach(work))
}

/// Runs `total` units of work with the GIL released, `work(n)` doing the next `n` (≥ 1) of
/// them, in slices of about [`SLICE`] (the slice length adapts to the measured speed); between
/// slices it checks for signals. Returns how many units were done: `total`, or, when a signal
/// handler raised, the error together with the count done before it.
pub(crate) fn detached_slices<F>(py: Python<'_>, total: u64, mut work: F) -> Result<u64, (PyErr, u64)>
where
    F: Send + FnMut(u64),
{
    let mut done = 0;
    let mut slice: u64 = 1 << 10; // a first guess; resized after each slice
    while done < total {
        let n = slice.min(total - done);
        let elapsed = py.detach(|| {
            let started = Instant::now();
            work(n);
            started.elapsed()
        });
        done += n;
        if done < total {
            py.check_signals().map_err(|e| (e, done))?;
        }
        slice = next_slice(n, elapsed);
    }
    Ok(done)
}

/// The next slice's length after `n` units took `elapsed`: aimed at [`SLICE`], growing at most
/// fourfold per slice (a slow start, e.g. page faults, does not make one slice long).
fn next_slice(n: u64, elapsed: Duration) -> u64 {
    let aim = SLICE.as_nanos();
    let took = elapsed.as_nanos().max(1);
    let scaled = u128::from(n) * aim / took;
    scaled.clamp(1, u128::from(n).saturating_mul(4)).min(u128::from(u64::MAX)) as u64
}
