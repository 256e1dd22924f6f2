//! Work split over threads, deterministically: every result is a function of its input alone
//! and is put back in the order of the inputs, whichever thread computed it and when.
//!
//! - [`chunked`]: contiguous chunks, one per thread, keeping the order of the results, so that
//!   warm-started chains (trim sweeps) stay chains within a chunk; the chunking depends only on
//!   the item count and the thread count.
//! - [`map`]: independent items handed out one at a time to whichever thread is free (items of
//!   uneven cost balance over the threads).
//! - [`chains_then_jobs`]: chains (each run whole, in order, by one thread) which may add
//!   independent jobs that any free thread takes, and jobs which may add further jobs: a trim
//!   sweep's chains and the two stages of revolutions of the linearisations of the trims they
//!   produce.
//!
//! All three run on a rayon pool of the given number of threads (work stealing hands the next
//! chunk, item or job to whichever thread is free).

use rayon::prelude::*;

/// The number of threads worth running: the machine's available parallelism (1 if unknown).
pub fn available_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// The contiguous chunks of `items` that [`chunked`] gives to `threads` threads.
pub fn chunks<T>(items: &[T], threads: usize) -> std::slice::Chunks<'_, T> {
    let threads = threads.clamp(1, items.len().max(1));
    items.chunks(items.len().div_ceil(threads).max(1))
}

/// Applies `f` to `threads` contiguous chunks of `items` in parallel and concatenates the
/// results in order.
pub fn chunked<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&[T]) -> Vec<R> + Sync,
) -> Vec<R> {
    let chunks: Vec<&[T]> = chunks(items, threads).collect();
    let parts: Vec<Vec<R>> = pool(threads).install(|| chunks.into_par_iter().map(&f).collect());
    parts.into_iter().flatten().collect()
}

/// A rayon pool of `threads` threads (at least one).
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .expect("a thread pool starts")
}

/// `f(0) … f(count − 1)` on `threads` threads, each taking the next index when free; the
/// results in the order of the indices.
pub fn map<R: Send>(count: usize, threads: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    pool(threads).install(|| (0..count).into_par_iter().map(&f).collect())
}

/// The job function of [`chains_then_jobs`].
type Job<'scope, J> = dyn Fn(J, &Jobs<'_, 'scope, J>) + Sync + 'scope;

/// Where a chain or a job of [`chains_then_jobs`] adds jobs.
pub struct Jobs<'a, 'scope, J> {
    scope: &'a rayon::Scope<'scope>,
    job: &'scope Job<'scope, J>,
}

impl<'scope, J: Send + 'scope> Jobs<'_, 'scope, J> {
    /// Queues a job for the next free thread.
    pub fn push(&self, j: J) {
        let job = self.job;
        self.scope.spawn(move |scope| job(j, &Jobs { scope, job }));
    }
}

/// Runs `chains` on `threads` threads: each chain whole on one thread (`chain`, which may
/// queue jobs through [`Jobs::push`]), each job queued (`job`, which may queue more) on
/// whichever thread is free; returns when every chain and every job has run.
pub fn chains_then_jobs<C: Send, J: Send>(
    threads: usize,
    chains: Vec<C>,
    chain: impl Fn(C, &Jobs<J>) + Sync,
    job: impl Fn(J, &Jobs<J>) + Sync,
) {
    let chain = &chain;
    let job: &Job<'_, J> = &job;
    pool(threads).scope(|scope| {
        for c in chains {
            scope.spawn(move |scope| chain(c, &Jobs { scope, job }));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};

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

    #[test]
    fn map_keeps_the_order_of_the_indices() {
        for threads in [1, 2, 3, 8] {
            let out = map(23, threads, |k| k * k);
            assert_eq!(out, (0..23).map(|k| k * k).collect::<Vec<_>>());
        }
        assert!(map(0, 2, |k| k).is_empty());
    }

    #[test]
    fn every_chain_runs_in_order_and_every_job_queued_runs_once() {
        for threads in [1, 2, 5] {
            let chains: Vec<Vec<usize>> = chunks(&(0..20).collect::<Vec<_>>(), 3)
                .map(|c| c.to_vec())
                .collect();
            let done: Vec<AtomicUsize> = (0..20).map(|_| AtomicUsize::new(0)).collect();
            let order = Mutex::new(Vec::new());
            chains_then_jobs(
                threads,
                chains.clone(),
                |c, jobs| {
                    let mut last = None;
                    for i in c {
                        assert!(last.is_none_or(|l| l < i), "a chain runs in order");
                        last = Some(i);
                        jobs.push(i);
                    }
                    order.lock().unwrap().push(last);
                },
                |j: usize, jobs| {
                    done[j % 20].fetch_add(1, Ordering::Relaxed);
                    // Every job queues one more, which queues none.
                    if j < 20 {
                        jobs.push(j + 20);
                    }
                },
            );
            assert!(done.iter().all(|d| d.load(Ordering::Relaxed) == 2));
            assert_eq!(order.lock().unwrap().len(), chains.len());
        }
    }
}
