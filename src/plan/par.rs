//! Deterministic data parallelism for the planner's independent evaluations (layers of the
//! solution space, layer pairs of the graph, candidate fits, trajectory samples, GA
//! fitness, plan file sections): the index range is cut into contiguous chunks, one per
//! thread ([`map_chunks`]), or handed out an item at a time to whichever thread is free
//! ([`map_dynamic`], for items of very different cost); each item is computed by the same
//! pure function whatever thread takes it, and results come back in index order, so the
//! output is bit-identical for any thread count. Scoped threads (`std::thread::scope`):
//! nothing outlives the call, nothing is shared mutably.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The planner's default thread count: the machine's parallelism, at most [`MAX_THREADS`].
/// Asked once per process: `available_parallelism` reads the cgroup's CPU quota files
/// each time, and `orbitrig plan` asks at every parallel stage of the plan file.
pub fn default_threads() -> usize {
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *THREADS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()).min(MAX_THREADS))
}

/// More threads than this only add spawn cost at the planner's problem sizes.
pub const MAX_THREADS: usize = 8;

/// `n` items cut into at most `threads` contiguous chunks of at least `min_chunk` items.
pub fn chunks(n: usize, threads: usize, min_chunk: usize) -> Vec<Range<usize>> {
    let parts = threads.max(1).min(n.div_ceil(min_chunk.max(1))).max(1);
    (0..parts).map(|p| (n * p / parts)..(n * (p + 1) / parts)).collect()
}

/// Runs `f` on each chunk of `0..n` (see [`chunks`]), the first on the calling thread, and
/// returns the chunk results in order.
pub fn map_chunks<R: Send>(
    n: usize,
    threads: usize,
    min_chunk: usize,
    f: impl Fn(Range<usize>) -> R + Sync,
) -> Vec<R> {
    let parts = chunks(n, threads, min_chunk);
    if parts.len() <= 1 {
        return parts.into_iter().map(f).collect();
    }
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = parts[1..].iter().map(|r| s.spawn(move || f(r.clone()))).collect();
        let mut out = Vec::with_capacity(parts.len());
        out.push(f(parts[0].clone()));
        // A panic in a worker is a bug in `f`: pass it on unchanged.
        out.extend(handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))));
        out
    })
}

/// `f(i)` for every `i` in `0..n`, in order, computed on up to `threads` threads.
pub fn map_indexed<R: Send>(n: usize, threads: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    map_chunks(n, threads, 1, |r| r.map(&f).collect::<Vec<_>>()).into_iter().flatten().collect()
}

/// `f(i)` for every `i` in `0..n`, in order, on up to `threads` threads that each take
/// the next unclaimed index when they are free: a few expensive items early in the range
/// do not hold up a whole chunk (order the items biggest first for the best balance).
pub fn map_dynamic<R: Send>(n: usize, threads: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    let workers = threads.max(1).min(n);
    if workers <= 1 {
        return (0..n).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let claim = || {
        let mut done = Vec::new();
        loop {
            // Only the claim is shared; the counter orders nothing else.
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                return done;
            }
            done.push((i, f(i)));
        }
    };
    let mut all = std::thread::scope(|s| {
        let handles: Vec<_> = (1..workers).map(|_| s.spawn(claim)).collect();
        let mut all = claim();
        for h in handles {
            all.extend(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        }
        all
    });
    all.sort_unstable_by_key(|(i, _)| *i);
    all.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_the_range_in_order_for_any_thread_count() {
        for n in [0, 1, 2, 7, 100] {
            for threads in 0..6 {
                let c = chunks(n, threads, 3);
                assert_eq!(c.first().map(|r| r.start), Some(0));
                assert_eq!(c.last().map(|r| r.end), Some(n));
                assert!(c.windows(2).all(|w| w[0].end == w[1].start));
                assert!(c.len() <= threads.max(1));
            }
        }
    }

    #[test]
    fn map_indexed_is_the_same_for_any_thread_count() {
        let f = |i: usize| (i as f64).sqrt().sin();
        let one = map_indexed(1000, 1, f);
        for threads in 2..5 {
            assert_eq!(map_indexed(1000, threads, f), one);
            assert_eq!(map_dynamic(1000, threads, f), one);
        }
        assert_eq!(map_dynamic(0, 3, f), Vec::<f64>::new());
    }
}
