//! What a campaign runs: its cells, the episode file, the seeds, and the settings every job runs with.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Serialize;

use crate::control::ExecutionMode;
use crate::metrics::MetricsConfig;
use crate::nav::FlashCollision;
use crate::noise::NoiseConfig;
use crate::policy::remote::{RemoteProtocol, ServerPool};
use crate::policy::PolicyKind;
use crate::recorder::RecordConfig;
use crate::safety::FallCheck;
use crate::workers::WorkerPool;

use super::shard::{CampaignKind, Shard, ShardMarker, SHARD_KEY};
use super::CampaignError;

/// One point of a campaign: a robot and the noise it runs under.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Stable id: the robot, then `name=value` per swept parameter in name order (`go2_friction=0.6`).
    pub id: String,
    /// Robot (a folder under `robots/`).
    pub robot: String,
    /// The swept parameters' values, by name (empty for an eval).
    pub values: BTreeMap<String, f64>,
    /// The noise of this cell (`None`: the robot and its sensors exactly as modelled).
    pub noise: Option<NoiseConfig>,
}

/// How every job of a campaign runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct JobSettings {
    /// How actions are executed.
    pub exec: ExecutionMode,
    /// The policy, built fresh per job.
    pub policy: PolicyKind,
    /// The protocol of a remote policy (`policy` is then `remote`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub remote_protocol: Option<RemoteProtocol>,
    /// Action cap per episode, STOP included (VLN-CE: 500).
    pub max_actions: usize,
    /// Success radius and VLN-CE's nDTW distance.
    pub metrics: MetricsConfig,
    /// What a collision does to a flash FORWARD.
    pub flash_collision: FlashCollision,
    /// When falls and stuck events end an episode.
    pub fall_check: FallCheck,
}

impl JobSettings {
    /// Whether flash teleports are collision-checked (and need the robots' body grids).
    pub fn checks_flash_collisions(&self) -> bool {
        self.exec == ExecutionMode::Flash && self.flash_collision != FlashCollision::None
    }
}

/// A campaign: cells × episodes × seeds, run on a pool of sim/controller pairs into one run directory.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The command it comes from.
    pub kind: CampaignKind,
    /// The configuration as the user gave it (a JSON object): with the shard, the identity of the run directory (a
    /// folder holds one; see [`Campaign::run_identity`]).
    pub identity: serde_json::Value,
    /// The cells, in report order.
    pub cells: Vec<Cell>,
    /// Swept parameter names (empty for an eval).
    pub parameters: Vec<String>,
    /// Episode file (R2R-CE layout), as the campaign resolves it.
    pub episodes_file: PathBuf,
    /// Only the first N valid episodes.
    pub limit: Option<usize>,
    /// Seeds; each episode runs once per seed (noise and random policies draw from `(seed, episode index)`).
    pub seeds: Vec<u64>,
    /// How every job runs.
    pub settings: JobSettings,
    /// Write one MCAP log per job under `out/mcap/` (default none).
    pub record: Option<RecordConfig>,
    /// The run directory.
    pub out: PathBuf,
    /// Parallel sim/controller pairs.
    pub pool: WorkerPool,
    /// A worker keeps its sim for its next episode of the same launch (default true; `--fresh-sims` turns it off).
    /// Not part of the run's identity: episodes on a reused sim are bit-identical to episodes on new ones.
    pub reuse_sims: bool,
    /// The policy servers of a remote policy (one per worker), checked before any job runs.
    pub servers: Option<std::sync::Arc<ServerPool>>,
    /// Makes each episode's policy when it is built from something loaded once (a trained model, a data
    /// collector); takes precedence over `settings.policy`'s built-in kind.
    pub factory: Option<std::sync::Arc<dyn crate::policy::PolicyFactory>>,
    /// Run only this part of the jobs (default `None`: all of them).
    pub shard: Option<Shard>,
}

impl Campaign {
    /// What the run directory's `campaign.json` holds: the configuration, and for a shard the `shard` key
    /// ([`ShardMarker`]: part, command, limit, partition model).
    pub fn run_identity(&self) -> Result<serde_json::Value, CampaignError> {
        let Some(shard) = self.shard else {
            return Ok(self.identity.clone());
        };
        let invalid = |message: &str| CampaignError::Invalid {
            key: "identity".into(),
            message: message.into(),
        };
        let mut identity = self.identity.clone();
        let object = identity
            .as_object_mut()
            .ok_or_else(|| invalid("a sharded campaign's configuration must be a JSON object"))?;
        if object.contains_key(SHARD_KEY) {
            return Err(invalid("the configuration already has a `shard` key"));
        }
        let marker = ShardMarker::new(shard, self.kind, self.limit);
        object.insert(
            SHARD_KEY.into(),
            serde_json::to_value(marker).unwrap_or_default(),
        );
        Ok(identity)
    }
}
