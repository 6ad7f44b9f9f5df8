//! The built-in policies by name, and the factory that makes a fresh one per episode.

use serde::{Deserialize, Serialize};

use super::{ForwardPolicy, OracleConfig, OraclePolicy, Policy, RandomPolicy};
use crate::nav::GridPlanner;

/// Built-in policies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolicyKind {
    /// Shortest-path follower re-planned from the measured pose.
    Oracle,
    /// Uniform FORWARD/LEFT/RIGHT with a small STOP probability.
    Random,
    /// FORWARD until the action cap.
    Forward,
    /// A VLN model server over HTTP (`policy::remote`): built from the campaign's servers, never from a sweep
    /// file.
    #[serde(skip_deserializing)]
    Remote,
    /// A trained LatentPilot model in-process (`policy::latentpilot`): built from the campaign's policy factory
    /// (`--model FILE`), never from a sweep file.
    #[serde(skip_deserializing)]
    Latentpilot,
}

/// The random baseline's STOP probability per decision.
const RANDOM_STOP_PROBABILITY: f64 = 0.02;

impl PolicyKind {
    /// Name in reports and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            PolicyKind::Oracle => "oracle",
            PolicyKind::Random => "random",
            PolicyKind::Forward => "forward",
            PolicyKind::Remote => "remote",
            PolicyKind::Latentpilot => "latentpilot",
        }
    }

    /// A fresh policy of this kind: the oracle on `planner` with `oracle` (see [`OracleConfig::for_exec`]); the random policy on `seed`, taking the episode's own
    /// stream of it at reset, so an episode's actions do not depend on which episodes ran before it (resumed, in
    /// parallel, or in another sweep cell). `None` for [`PolicyKind::Remote`], which needs a server
    /// ([`super::remote::RemotePolicy::new`]), and [`PolicyKind::Latentpilot`], which needs a model (a
    /// [`super::PolicyFactory`]).
    pub fn build(
        self,
        planner: &GridPlanner,
        seed: u64,
        oracle: OracleConfig,
    ) -> Option<Box<dyn Policy>> {
        match self {
            PolicyKind::Oracle => Some(Box::new(OraclePolicy::new(planner.clone(), oracle))),
            PolicyKind::Random => Some(Box::new(RandomPolicy::new(seed, RANDOM_STOP_PROBABILITY))),
            PolicyKind::Forward => Some(Box::new(ForwardPolicy)),
            PolicyKind::Remote | PolicyKind::Latentpilot => None,
        }
    }
}
