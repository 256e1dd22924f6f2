//! Splits work over threads in contiguous chunks, keeping the order of the results, so that
//! warm-started chains (trim sweeps) stay chains within a chunk. Deterministic: the chunking
//! depends only on the item count and the thread count.

/// The number of threads worth running: the machine's available parallelism (1 if unknown).
pub fn available_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Applies `f` to `threads` contiguous chunks of `items` in parallel and concatenates the
/// results in order.
pub fn chunked<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&[T]) -> Vec<R> + Sync,
) -> Vec<R> {
    let threads = threads.clamp(1, items.len().max(1));
    let chunk = items.len().div_ceil(threads).max(1);
    let f = &f;
    std::thread::scope(|scope| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|c| scope.spawn(move || f(c)))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_order_and_covers_every_item() {
        let items: Vec<usize> = (0..17).collect();
        for threads in [1, 2, 3, 8, 40] {
            let out = chunked(&items, threads, |c| c.iter().map(|x| x * 10).collect());
            assert_eq!(
                out,
                items.iter().map(|x| x * 10).collect::<Vec<_>>(),
                "{threads} threads"
            );
        }
        assert!(chunked(&[] as &[usize], 2, |c| c.to_vec()).is_empty());
    }
}
