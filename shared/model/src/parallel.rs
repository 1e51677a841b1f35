//! A map over a slice on scoped crossbeam threads, results in the slice's order.

use std::sync::atomic::{AtomicUsize, Ordering};

/// `f` over `items` on up to `threads` scoped threads (0: one per core). Each thread takes the
/// next item not yet taken, so unequal items balance; the results come back in the items'
/// order, whatever the number of threads. A panic in `f` is passed on to the caller.
pub fn map<T: Sync, R: Send>(items: &[T], threads: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    }
    .min(items.len())
    .max(1);
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let (f, next) = (&f, &AtomicUsize::new(0));
    let mut done: Vec<(usize, R)> = crossbeam::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(move |_| {
                    let mut out = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(k) else { break out };
                        out.push((k, f(item)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
    .unwrap_or_else(|e| std::panic::resume_unwind(e));
    done.sort_unstable_by_key(|&(k, _)| k);
    done.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_keep_the_order_of_the_items_for_any_thread_count() {
        let items: Vec<u64> = (0..101).collect();
        let want: Vec<u64> = items.iter().map(|v| v * v).collect();
        for threads in [0, 1, 2, 3, 8, 200] {
            assert_eq!(map(&items, threads, |v| v * v), want, "{threads} threads");
        }
        assert!(map(&[] as &[u64], 4, |v| *v).is_empty());
    }
}
