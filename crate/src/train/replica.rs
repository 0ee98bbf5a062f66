//! Data parallelism on one machine: a step's batch split into two shares, the second share's
//! forward, loss and backward run on a second thread with its own autodiff copy of the network,
//! and the two gradients summed before the optimizer step.
//!
//! What changes against one replica: the shares' BatchNorm layers normalise with the whole batch's
//! statistics, exchanged at every layer ([`crate::model::batch_norm`]), but each share's gradient
//! flows through its own statistics only (batch renormalisation's), and burn's `RunningState`
//! averages the two shares' running-statistics updates, which are the same. The loss is each
//! share's mean weighted by its share of the batch, so the summed gradient is that of the whole
//! batch's mean.

use super::error::TrainError;
use std::ops::Range;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::Scope;

/// The most replicas a run may use.
///
/// NOTE: two, one a core here: the BatchNorm statistics are exchanged between a pair
/// ([`crate::model::batch_norm::links`]). burn's `RunningState` averages the replicas'
/// running-statistics updates in the order of a hash map keyed by thread; the pair's updates are
/// the same numbers, so the order cannot change the run.
pub const MAX_REPLICAS: usize = 2;

/// The examples `0..batch` cut into `replicas` consecutive shares, as even as they can be (the
/// first ones one larger when they cannot).
pub(crate) fn shares(batch: usize, replicas: usize) -> Vec<Range<usize>> {
    let replicas = replicas.clamp(1, batch.max(1));
    let (size, extra) = (batch / replicas, batch % replicas);
    let mut start = 0;
    (0..replicas)
        .map(|r| {
            let end = start + size + usize::from(r < extra);
            let share = start..end;
            start = end;
            share
        })
        .collect()
}

/// A rayon pool of one thread for one replica: flex's parallel loops (its large matrix products)
/// then run on the replica's own thread instead of queueing behind the other replica's in the
/// global pool, and the pool's thread, which lives as long as the run, is the one burn's running
/// statistics are kept for.
pub(crate) fn pool() -> Result<rayon::ThreadPool, TrainError> {
    rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|_| TrainError::Replica)
}

/// A thread of a `scope` that runs `work` on each job it is sent, in order, and hands back the
/// results in the same order. It lives as long as the run: burn's running statistics are kept per
/// thread, so every step's second share must come from the same thread.
pub(crate) struct Replica<J, R> {
    jobs: Sender<J>,
    results: Receiver<R>,
}

impl<J: Send, R: Send> Replica<J, R> {
    /// Starts the thread.
    pub(crate) fn spawn<'scope>(
        scope: &'scope Scope<'scope, '_>,
        mut work: impl FnMut(J) -> R + Send + 'scope,
    ) -> Self
    where
        J: 'scope,
        R: 'scope,
    {
        let (jobs, inbox) = channel::<J>();
        let (outbox, results) = channel();
        scope.spawn(move || {
            for job in inbox {
                if outbox.send(work(job)).is_err() {
                    break;
                }
            }
        });
        Self { jobs, results }
    }

    /// Hands `job` to the thread.
    pub(crate) fn start(&self, job: J) -> Result<(), TrainError> {
        self.jobs.send(job).map_err(|_| TrainError::Replica)
    }

    /// Waits for the result of the oldest job started.
    pub(crate) fn finish(&self) -> Result<R, TrainError> {
        self.results.recv().map_err(|_| TrainError::Replica)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_batch_evenly_in_order() {
        assert_eq!(shares(8, 1), vec![0..8]);
        assert_eq!(shares(8, 2), vec![0..4, 4..8]);
        assert_eq!(shares(7, 2), vec![0..4, 4..7]);
        assert_eq!(shares(1, 2), vec![0..1]);
    }

    #[test]
    fn a_replica_answers_its_jobs_in_order_on_one_thread() {
        let ids = std::thread::scope(|scope| {
            let replica = Replica::spawn(scope, |k: usize| (k * 10, std::thread::current().id()));
            (0..5).map(|k| replica.start(k)).collect::<Result<Vec<_>, _>>().unwrap();
            let results: Vec<_> = (0..5).map(|_| replica.finish().unwrap()).collect();
            assert_eq!(results.iter().map(|r| r.0).collect::<Vec<_>>(), vec![0, 10, 20, 30, 40]);
            results.into_iter().map(|r| r.1).collect::<Vec<_>>()
        });
        assert!(ids.iter().all(|id| *id == ids[0]));
        assert_ne!(ids[0], std::thread::current().id());
    }
}
