//! Policies built from something loaded once per run (a trained model's weights, a data collector's sink): the
//! run holds one factory, and every episode gets a fresh policy from it.

use super::{Policy, PolicyError};
use crate::nav::GridPlanner;

/// Makes one policy per episode.
pub trait PolicyFactory: Send + Sync + std::fmt::Debug {
    /// Name in reports (`latentpilot`, …).
    fn name(&self) -> &str;
    /// What identifies the policy in a run directory's `campaign.json` (a model's file and digest, …): a folder
    /// holds the results of one.
    fn identity(&self) -> serde_json::Value;
    /// A fresh policy for one episode, on the episode's `planner` (the oracle's, for factories that wrap it) and
    /// the run's `seed`.
    fn build(&self, planner: &GridPlanner, seed: u64) -> Result<Box<dyn Policy>, PolicyError>;
}
