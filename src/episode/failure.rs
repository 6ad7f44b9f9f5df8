//! Why an episode could not run or could not finish: a [`FailureKind`] that decides what happens next (retry or
//! not, how it is counted) and the text that tells a user what went wrong.
//!
//! Kinds are decided from typed errors where they arise, never by matching an error's wording.

use std::fmt;

use serde::{Deserialize, Serialize};

/// What kind of failure ended an episode as `error`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The episode's scene was not found, or its navigation grid could not be built.
    Scene,
    /// The episode cannot be run in its scene: the start is inside an obstacle, or the goal is unreachable.
    Refused,
    /// The sim process did not start (Python or its packages missing, a bad scene or model, no offscreen GL).
    SimStart,
    /// The sim process died mid-episode (killed by a signal, crashed, exited).
    SimDied,
    /// The sim process stopped answering mid-episode and was killed.
    SimHung,
    /// The simulation diverged: NaN or infinite values in the state.
    SimDiverged,
    /// The policy failed (a remote server's fault, a model error, no action).
    Policy,
    /// The robot, its gait or its executor could not be configured or driven.
    Walker,
    /// The episode's MCAP log could not be written or finished.
    Log,
    /// The metrics refused the episode's trace.
    Metrics,
    /// The run's output could not be written: a full, over-quota or read-only file system. Never recorded: the run
    /// stops at it, keeping what it recorded before, so a resumed run does the episode again.
    Storage,
}

impl FailureKind {
    /// Every kind, in report order.
    pub const ALL: [FailureKind; 11] = [
        FailureKind::Scene,
        FailureKind::Refused,
        FailureKind::SimStart,
        FailureKind::SimDied,
        FailureKind::SimHung,
        FailureKind::SimDiverged,
        FailureKind::Policy,
        FailureKind::Walker,
        FailureKind::Log,
        FailureKind::Metrics,
        FailureKind::Storage,
    ];

    /// The serialized name (`"sim_died"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            FailureKind::Scene => "scene",
            FailureKind::Refused => "refused",
            FailureKind::SimStart => "sim_start",
            FailureKind::SimDied => "sim_died",
            FailureKind::SimHung => "sim_hung",
            FailureKind::SimDiverged => "sim_diverged",
            FailureKind::Policy => "policy",
            FailureKind::Walker => "walker",
            FailureKind::Log => "log",
            FailureKind::Metrics => "metrics",
            FailureKind::Storage => "storage",
        }
    }

    /// Whether a fresh sim may fix it: a sim that died or hung is retried once; everything else would fail again
    /// the same way (the inputs are deterministic).
    pub fn is_retryable(self) -> bool {
        matches!(self, FailureKind::SimDied | FailureKind::SimHung)
    }
}

impl fmt::Display for FailureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A failed episode: its kind and what happened.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EpisodeFailure {
    /// What kind of failure.
    pub kind: FailureKind,
    /// What happened, for a user: the file, field or process and how to fix it where known.
    pub message: String,
}

impl EpisodeFailure {
    /// A failure of `kind` with `message`.
    pub fn new(kind: FailureKind, message: impl Into<String>) -> EpisodeFailure {
        EpisodeFailure {
            kind,
            message: message.into(),
        }
    }
}

impl fmt::Display for EpisodeFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.kind, self.message)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_serde() {
        for kind in FailureKind::ALL {
            let json = serde_json::to_value(kind).unwrap();
            assert_eq!(json, kind.as_str());
            assert_eq!(serde_json::from_value::<FailureKind>(json).unwrap(), kind);
        }
    }

    #[test]
    fn only_a_dead_or_hung_sim_is_retried() {
        let retried: Vec<_> = FailureKind::ALL
            .into_iter()
            .filter(|k| k.is_retryable())
            .collect();
        assert_eq!(retried, [FailureKind::SimDied, FailureKind::SimHung]);
    }

    #[test]
    fn display_leads_with_the_kind() {
        let failure = EpisodeFailure::new(FailureKind::Refused, "start inside an obstacle");
        assert_eq!(failure.to_string(), "refused: start inside an obstacle");
    }
}
