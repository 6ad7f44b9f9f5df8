//! Parallel episodes: worker threads, each driving one sim/controller pair at a time, pull jobs from one queue;
//! the caller's thread receives every result as it arrives (to record it durably and report progress).
//!
//! With `pin_cores`, worker k and the sims it spawns are pinned to the k-th allowed CPU (round robin), so each pair
//! shares one core with futex waits: a co-located pair's wake-ups stay on one core, the fastest placement measured
//! (README, "Benchmarks: Bridge"). Results arrive in completion order;
//! callers that write reports sort them, so no result depends on the number of workers.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::sync::{mpsc, Mutex};

/// How many pairs run at once and where.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkerPool {
    /// Parallel sim/controller pairs (0 is taken as 1).
    pub workers: usize,
    /// Pin each worker (and the sims it spawns) to its own allowed CPU (default true).
    pub pin_cores: bool,
}

impl WorkerPool {
    /// `workers` pairs, pinned one per core.
    pub fn new(workers: usize) -> WorkerPool {
        WorkerPool {
            workers,
            pin_cores: true,
        }
    }

    /// Runs `work` on every job, handing each result to `on_result` on the calling thread. Stops early (jobs not
    /// yet started are dropped) when `on_result` breaks or Ctrl-C was pressed; jobs already running finish.
    pub fn run<J, R>(
        &self,
        jobs: VecDeque<J>,
        work: impl Fn(J) -> R + Sync,
        on_result: impl FnMut(R) -> ControlFlow<()>,
    ) where
        J: Send,
        R: Send,
    {
        self.run_with_state(jobs, || (), |(), job| work(job), on_result);
    }

    /// [`run`](Self::run) with a state per worker: `new_state` makes it on the worker's thread (after pinning), every
    /// job of that worker gets it, and it is dropped on that thread when the worker has no job left (a worker's
    /// kept sim, say).
    pub fn run_with_state<S, J, R>(
        &self,
        jobs: VecDeque<J>,
        new_state: impl Fn() -> S + Sync,
        work: impl Fn(&mut S, J) -> R + Sync,
        mut on_result: impl FnMut(R) -> ControlFlow<()>,
    ) where
        J: Send,
        R: Send,
    {
        let workers = self.workers.max(1).min(jobs.len().max(1));
        // Without an affinity list (unusual) the workers simply run unpinned.
        let cpus = if self.pin_cores {
            crate::bridge::affinity::allowed_cpus().unwrap_or_default()
        } else {
            Vec::new()
        };
        let queue = Mutex::new(jobs);
        std::thread::scope(|scope| {
            let (sender, receiver) = mpsc::channel::<R>();
            for worker in 0..workers {
                let sender = sender.clone();
                let (queue, work, new_state) = (&queue, &work, &new_state);
                let cpu = (!cpus.is_empty()).then(|| cpus[worker % cpus.len()]);
                scope.spawn(move || {
                    if let Some(cpu) = cpu {
                        // Best effort: an unpinned pair is slower, not wrong.
                        let _ = crate::bridge::affinity::pin_current_thread(cpu);
                    }
                    let mut state = new_state();
                    loop {
                        if crate::bridge::interrupt::requested() {
                            break;
                        }
                        let job = match queue.lock() {
                            Ok(mut queue) => queue.pop_front(),
                            Err(_) => None,
                        };
                        let Some(job) = job else { break };
                        if sender.send(work(&mut state, job)).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(sender);
            for result in receiver {
                if on_result(result).is_break() {
                    if let Ok(mut queue) = queue.lock() {
                        queue.clear();
                    }
                    break;
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_job_runs_once_whatever_the_worker_count() {
        for workers in [0, 1, 2, 5, 40] {
            let mut seen = Vec::new();
            WorkerPool {
                workers,
                pin_cores: false,
            }
            .run(
                (0..23u32).collect(),
                |j| j * j,
                |r| {
                    seen.push(r);
                    ControlFlow::Continue(())
                },
            );
            seen.sort_unstable();
            assert_eq!(seen, (0..23u32).map(|j| j * j).collect::<Vec<_>>());
        }
    }

    #[test]
    fn each_worker_keeps_its_own_state_across_its_jobs() {
        let made = std::sync::atomic::AtomicUsize::new(0);
        let mut seen: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        WorkerPool {
            workers: 3,
            pin_cores: false,
        }
        .run_with_state(
            (0..30u32).collect(),
            // (which state, jobs it has seen)
            || {
                (
                    made.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
                    0usize,
                )
            },
            |state: &mut (usize, usize), _job| {
                state.1 += 1;
                *state
            },
            |(id, count)| {
                seen.entry(id).or_default().push(count);
                ControlFlow::Continue(())
            },
        );
        assert!((1..=3).contains(&made.into_inner()));
        // Every state saw its own worker's jobs one after another, and the states together saw each job once.
        for counts in seen.values() {
            assert_eq!(*counts, (1..=counts.len()).collect::<Vec<_>>());
        }
        assert_eq!(seen.values().map(Vec::len).sum::<usize>(), 30);
    }

    #[test]
    fn a_break_drops_the_jobs_not_started() {
        let mut seen = 0;
        WorkerPool {
            workers: 1,
            pin_cores: false,
        }
        .run(
            (0..100u32).collect(),
            |j| j,
            |_| {
                seen += 1;
                if seen == 3 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        );
        assert_eq!(seen, 3);
    }
}
