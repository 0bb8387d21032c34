//! Per-call thread pools. Every parallel entry point runs in a rayon pool of its own, sized by
//! the caller, never in rayon's global pool: the global pool is fixed once per process (so a
//! `--jobs` given after the first parallel call would be ignored), and it does not survive a
//! `fork` (a forked child that used it would wait forever on threads it does not have).

use crate::error::{KdsError, Result};

/// The thread count used when the caller gives none: `RAYON_NUM_THREADS` when set to a positive
/// integer (so a process pool or a Dask worker above us can bound us), else every core.
pub fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The most threads one call may ask for; far above any machine, low enough that a typo
/// (`threads=10**9`) is refused instead of exhausting the process.
pub const MAX_THREADS: usize = 1024;

/// Check a requested thread count (None: [`default_threads`]).
pub fn thread_count(threads: Option<usize>) -> Result<usize> {
    match threads {
        None => Ok(default_threads()),
        Some(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        Some(n) => Err(KdsError::invalid_input(
            "threads",
            format!("must be an integer in [1, {MAX_THREADS}], got {n}"),
        )),
    }
}

/// Run `work` inside a fresh rayon pool of `threads` threads (None: [`default_threads`]); every
/// `par_iter` inside uses that pool. The pool's threads end when the call returns, and work
/// under the caller's interrupt token ([`crate::interrupt`]).
pub fn in_pool<R: Send>(threads: Option<usize>, work: impl FnOnce() -> R + Send) -> Result<R> {
    let n = thread_count(threads)?;
    let token = crate::interrupt::current();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("kds-{i}"))
        .start_handler(move |_| crate::interrupt::adopt(token.clone()))
        .build()
        .map_err(|e| {
            KdsError::invalid_input("threads", format!("cannot start {n} threads: {e}"))
        })?;
    Ok(pool.install(work))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn work_runs_on_exactly_the_requested_threads() {
        for n in [1usize, 2, 3] {
            let seen = in_pool(Some(n), || {
                (0..64)
                    .into_par_iter()
                    .map(|_| rayon::current_num_threads())
                    .max()
                    .unwrap_or(0)
            })
            .expect("pool");
            assert_eq!(seen, n);
        }
    }

    #[test]
    fn zero_or_absurd_thread_counts_are_refused() {
        assert!(in_pool(Some(0), || ()).is_err());
        assert!(in_pool(Some(MAX_THREADS + 1), || ()).is_err());
    }
}
