//! Work split over threads, deterministically: every result is a function of its input alone
//! and is put back in the order of the inputs, whichever thread computed it and when.
//!
//! - [`chunked`]: contiguous chunks, one per thread, keeping the order of the results, so that
//!   warm-started chains (trim sweeps) stay chains within a chunk; the chunking depends only on
//!   the item count and the thread count.
//! - [`map`]: independent items handed out one at a time to whichever thread is free (items of
//!   uneven cost balance over the threads).
//! - [`chains_then_jobs`]: a pool whose threads first take the chains (each run whole, in
//!   order, by one thread), which may add independent jobs that any free thread takes: a trim
//!   sweep's chains and the linearisations of the trims they produce.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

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
    let f = &f;
    std::thread::scope(|scope| {
        let handles: Vec<_> = chunks(items, threads)
            .map(|c| scope.spawn(move || f(c)))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    })
}

/// `f(0) … f(count − 1)` on `threads` threads, each taking the next index when free; the
/// results in the order of the indices.
pub fn map<R: Send>(count: usize, threads: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    let slots: Vec<Mutex<Option<R>>> = (0..count).map(|_| Mutex::new(None)).collect();
    chains_then_jobs(
        threads,
        Vec::<()>::new(),
        (0..count).collect(),
        |(), _| {},
        |k| {
            let r = f(k);
            *slots[k].lock().unwrap_or_else(PoisonError::into_inner) = Some(r);
        },
    );
    slots
        .into_iter()
        .map(|s| {
            s.into_inner()
                .unwrap_or_else(PoisonError::into_inner)
                .expect("every index was computed")
        })
        .collect()
}

/// Where a chain of [`chains_then_jobs`] adds jobs.
pub struct Jobs<'a, J> {
    push: &'a (dyn Fn(J) + Sync),
}

impl<J> Jobs<'_, J> {
    /// Queues a job for the next free thread (jobs are taken in the order queued).
    pub fn push(&self, job: J) {
        (self.push)(job);
    }
}

/// The shared queue of [`chains_then_jobs`].
struct Pool<C, J> {
    queue: Mutex<Queue<C, J>>,
    /// Signalled when a job is queued or a chain ends.
    ready: Condvar,
}

struct Queue<C, J> {
    chains: VecDeque<C>,
    jobs: VecDeque<J>,
    /// Chains being run (which may still queue jobs).
    running: usize,
}

impl<C, J> Pool<C, J> {
    fn lock(&self) -> MutexGuard<'_, Queue<C, J>> {
        // Nothing panics while holding the lock; a poisoned queue is still consistent.
        self.queue.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Marks a chain ended when dropped, also when the chain panics (so no thread waits for it).
struct Running<'a, C, J>(&'a Pool<C, J>);

impl<C, J> Drop for Running<'_, C, J> {
    fn drop(&mut self) {
        self.0.lock().running -= 1;
        self.0.ready.notify_all();
    }
}

/// What a free thread takes next.
enum Task<C, J> {
    Chain(C),
    Job(J),
}

/// Runs `chains` and `jobs` on `threads` threads. A free thread takes the next chain while
/// any is left and runs it whole (`chain`, which may queue jobs through [`Jobs::push`]), then
/// the next job (`job`); threads end when no chain is left or running and no job is queued.
pub fn chains_then_jobs<C: Send, J: Send>(
    threads: usize,
    chains: Vec<C>,
    jobs: Vec<J>,
    chain: impl Fn(C, &Jobs<J>) + Sync,
    job: impl Fn(J) + Sync,
) {
    let pool = Pool {
        queue: Mutex::new(Queue {
            chains: chains.into(),
            jobs: jobs.into(),
            running: 0,
        }),
        ready: Condvar::new(),
    };
    let next = || {
        let mut q = pool.lock();
        loop {
            if let Some(c) = q.chains.pop_front() {
                q.running += 1;
                return Some(Task::Chain(c));
            }
            if let Some(j) = q.jobs.pop_front() {
                return Some(Task::Job(j));
            }
            if q.running == 0 {
                return None;
            }
            q = pool.ready.wait(q).unwrap_or_else(PoisonError::into_inner);
        }
    };
    let push = |j: J| {
        pool.lock().jobs.push_back(j);
        pool.ready.notify_one();
    };
    let handle = Jobs { push: &push };
    let worker = || {
        while let Some(task) = next() {
            match task {
                Task::Chain(c) => {
                    let _running = Running(&pool);
                    chain(c, &handle);
                }
                Task::Job(j) => job(j),
            }
        }
    };
    std::thread::scope(|scope| {
        for _ in 1..threads.max(1) {
            scope.spawn(worker);
        }
        worker();
    });
}

#[cfg(test)]
mod tests {
    use super::*;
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
    fn every_chain_runs_in_order_and_every_job_it_queues_runs_once() {
        for threads in [1, 2, 5] {
            let chains: Vec<Vec<usize>> = chunks(&(0..20).collect::<Vec<_>>(), 3)
                .map(|c| c.to_vec())
                .collect();
            let done: Vec<AtomicUsize> = (0..20).map(|_| AtomicUsize::new(0)).collect();
            let order = Mutex::new(Vec::new());
            chains_then_jobs(
                threads,
                chains.clone(),
                vec![100, 101],
                |c, jobs| {
                    let mut last = None;
                    for i in c {
                        assert!(last.is_none_or(|l| l < i), "a chain runs in order");
                        last = Some(i);
                        jobs.push(i);
                    }
                    order.lock().unwrap().push(last);
                },
                |j| {
                    if j < 20 {
                        done[j].fetch_add(1, Ordering::Relaxed);
                    }
                },
            );
            assert!(done.iter().all(|d| d.load(Ordering::Relaxed) == 1));
            assert_eq!(order.lock().unwrap().len(), chains.len());
        }
    }
}
