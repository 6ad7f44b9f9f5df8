//! A worker's sim, kept from one episode to the next.
//!
//! Starting a sim costs a process, the scene compile and the renderer (0.6–0.9 s, more than a flash episode takes).
//! A worker that finishes an episode cleanly keeps its sim here; the next episode of the same launch (robot, scene,
//! camera, no physical noise) resets it to a fresh sim's state ([`crate::session::Session::reset_episode`]) instead
//! of starting another. Anything that went wrong drops the sim with the walker, so the next episode and every retry
//! start on a new one. `tests/sim_reuse.rs` shows that episodes on a reused sim are bit-identical to fresh ones.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use crate::session::Session;

/// The sim a worker keeps between episodes.
#[derive(Debug)]
pub struct SimCache {
    enabled: bool,
    session: Option<Session>,
    /// Sims started, over every worker of the run.
    started: Arc<AtomicUsize>,
}

impl SimCache {
    /// A cache that keeps sims (`enabled`) or closes each one after its episode, counting starts in `started`.
    pub fn new(enabled: bool, started: Arc<AtomicUsize>) -> SimCache {
        SimCache {
            enabled,
            session: None,
            started,
        }
    }

    /// The kept sim, if any, for the next episode to reuse or close.
    pub fn take(&mut self) -> Option<Session> {
        self.session.take()
    }

    /// Counts a sim started for an episode (one that reused the kept sim counts none).
    pub fn count_start(&self) {
        self.started.fetch_add(1, Ordering::Relaxed);
    }

    /// Keeps `session` for the next episode, or closes it when reuse is off. A sim that does not shut down in
    /// order is the error; it has been killed by then.
    pub fn keep(&mut self, session: Session) -> Result<(), crate::session::SessionError> {
        if self.enabled {
            self.session = Some(session);
            Ok(())
        } else {
            session.close()
        }
    }
}

impl Drop for SimCache {
    fn drop(&mut self) {
        if let Some(session) = self.session.take() {
            // The episodes are recorded by now; a sim slow to quit is killed when its link drops.
            let _ = session.close();
        }
    }
}
