//! Work items spread over a fixed number of threads: each item gives a few results, which
//! come back in item order whatever thread ran them.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Run `work` on every item over `jobs` threads and return the results in item order.
/// `work` gets the item and a `tick` to call after each result it makes; `progress(done)` is
/// called from the worker threads with the number of results made so far.
pub(crate) fn run_items<T, R, W>(items: &[T], jobs: usize, work: &W, progress: &(dyn Fn(usize) + Sync)) -> Vec<R>
where
    T: Sync,
    R: Send,
    W: Fn(&T, &dyn Fn()) -> Vec<R> + Sync,
{
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let out: Mutex<Vec<(usize, Vec<R>)>> = Mutex::new(Vec::with_capacity(items.len()));
    let jobs = jobs.max(1).min(items.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                let results = work(item, &tick);
                out.lock().unwrap_or_else(|p| p.into_inner()).push((i, results));
            });
        }
    });
    let mut out = out.into_inner().unwrap_or_else(|p| p.into_inner());
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().flat_map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_item_order_and_progress_counts_them() {
        let items: Vec<u32> = (0..50).collect();
        let max = AtomicUsize::new(0);
        let r = run_items(
            &items,
            4,
            &|&i, tick| {
                tick();
                tick();
                vec![i * 10, i * 10 + 1]
            },
            &|n| {
                max.fetch_max(n, Ordering::Relaxed);
            },
        );
        let want: Vec<u32> = (0..50).flat_map(|i| [i * 10, i * 10 + 1]).collect();
        assert_eq!(r, want);
        assert_eq!(max.load(Ordering::Relaxed), 100);
    }
}
