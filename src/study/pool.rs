//! Independent runs on `jobs` workers, each with its own rayon pool of
//! max(1, threads / jobs) threads (results do not depend on the thread count, so neither do
//! the studies). Work items are claimed in order; the first error stops every worker.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::error::Result;

/// Runs `work(i)` for every i in `0..n`; `done(finished, n, &result)` after each. Returns the
/// results in index order, or the first error.
pub fn run_all<T: Send>(
    n: usize,
    jobs: usize,
    threads: usize,
    work: &(dyn Fn(usize) -> Result<T> + Sync),
    done: &(dyn Fn(usize, usize, &T) + Sync),
) -> Result<Vec<T>> {
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    let first_error = Mutex::new(None);
    let jobs = jobs.max(1);
    std::thread::scope(|s| {
        for _ in 0..jobs.min(n.max(1)) {
            s.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads((threads / jobs).max(1))
                    .build();
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= n || first_error.lock().map_or(true, |g| g.is_some()) {
                        return;
                    }
                    let r = match &pool {
                        Ok(p) => p.install(|| work(i)),
                        Err(e) => Err(crate::error::Error::Io(std::io::Error::other(
                            e.to_string(),
                        ))),
                    };
                    match r {
                        Ok(v) => {
                            done(finished.fetch_add(1, Ordering::SeqCst) + 1, n, &v);
                            if let Ok(mut g) = results.lock() {
                                g[i] = Some(v);
                            }
                        }
                        Err(e) => {
                            if let Ok(mut g) = first_error.lock() {
                                g.get_or_insert(e);
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    Ok(results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect())
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_come_back_in_order_and_errors_stop_the_rest() {
        let r = super::run_all(50, 3, 2, &|i| Ok(i * i), &|_, _, _| {}).unwrap();
        assert_eq!(r, (0..50).map(|i| i * i).collect::<Vec<_>>());
        let e = super::run_all(
            50,
            2,
            2,
            &|i| {
                if i == 7 {
                    Err(crate::error::Error::Io(std::io::Error::other("seven")))
                } else {
                    Ok(i)
                }
            },
            &|_, _, _| {},
        );
        assert!(e.unwrap_err().to_string().contains("seven"));
    }
}
