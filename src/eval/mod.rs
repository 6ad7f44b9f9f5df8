//! Evaluating a policy on an episode file with one embodiment: a campaign with one cell and no noise (see
//! [`crate::campaign`]). Every episode runs in a fresh sim, both metric variants are reported, and results survive
//! a crash and resume where they stopped.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::campaign::{
    self, Campaign, CampaignError, CampaignKind, CampaignRun, Cell, ErrorCounts, JobSettings,
    Progress, RunSummary, Shard,
};
use crate::control::ExecutionMode;
use crate::metrics::{Aggregate, MetricsConfig};
use crate::nav::FlashCollision;
use crate::paths::ProjectPaths;
use crate::policy::remote::ServerPool;
use crate::policy::PolicyKind;
use crate::recorder::RecordConfig;
use crate::robot::CameraConfig;
use crate::safety::FallCheck;
use crate::workers::WorkerPool;

/// What to evaluate.
#[derive(Clone, Debug)]
pub struct EvalConfig {
    /// Robot (a folder under `robots/`).
    pub robot: String,
    /// Execution mode.
    pub mode: ExecutionMode,
    /// Policy (`remote` needs `servers`).
    pub policy: PolicyKind,
    /// The servers of a remote policy, one per worker (default none).
    pub servers: Option<std::sync::Arc<ServerPool>>,
    /// Makes each episode's policy from something loaded once, a trained model (default none).
    pub factory: Option<std::sync::Arc<dyn crate::policy::PolicyFactory>>,
    /// Episode file (`.json` / `.json.gz`, R2R-CE layout).
    pub episodes: PathBuf,
    /// Output folder.
    pub out: PathBuf,
    /// Evaluate only the first N valid episodes.
    pub limit: Option<usize>,
    /// Seed of the random policy.
    pub seed: u64,
    /// Success radius and VLN-CE's nDTW distance (default 3.0 m each).
    pub metrics: MetricsConfig,
    /// Action cap per episode, STOP included (default 500, as VLN-CE).
    pub max_actions: usize,
    /// What a collision does to a flash FORWARD (default: slide, VLN-CE's).
    pub flash_collision: FlashCollision,
    /// When falls and stuck events end an episode (default: every tick).
    pub fall_check: FallCheck,
    /// Write one MCAP log per episode under `out/mcap/` (default none).
    pub record: Option<RecordConfig>,
    /// Episodes run at once, each a sim/controller pair (default 1). With more than one, each pair is pinned to
    /// its own core and waits with futexes; no result depends on this.
    pub workers: usize,
    /// Run only this part of the episodes (default `None`: all; see [`crate::campaign::shard`]).
    pub shard: Option<Shard>,
    /// A worker reuses its sim for its next episode of the same scene (default true); false starts a new sim per
    /// episode (`--fresh-sims`). No result depends on it ([`crate::campaign::SimCache`]).
    pub reuse_sims: bool,
}

/// What defines an evaluation: its run directory holds results of exactly one (the episode limit is not part of
/// it, so a later run with a larger limit extends the folder). Written as `campaign.json`, read back by `merge`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EvalIdentity {
    robot: String,
    exec: ExecutionMode,
    policy: PolicyKind,
    /// A remote policy's protocol and camera (absent for built-in policies, so their folders stay valid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    remote_protocol: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    remote_camera: Option<CameraConfig>,
    /// A policy built from a loaded model: its file and digest (absent for the others).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    policy_model: Option<serde_json::Value>,
    episodes: String,
    seed: u64,
    metrics: MetricsConfig,
    max_actions: usize,
    flash_collision: FlashCollision,
    fall_check: FallCheck,
}

/// The outcome of an evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct EvalSummary {
    /// Aggregate metrics of both variants over the episodes that ran.
    pub aggregate: Aggregate,
    /// Episodes that ended as an error, by kind (in no mean).
    pub errors: ErrorCounts,
    /// Episodes kept from an earlier run of the same configuration.
    pub resumed: usize,
    /// Episodes run now.
    pub run_now: usize,
    /// Episodes refused at load time, with the reason.
    pub rejected: Vec<String>,
    /// Where the results are.
    pub out: PathBuf,
    /// Episodes per minute of wall time in this run.
    pub episodes_per_minute: f64,
    /// Sim time / wall time over the episodes run now.
    pub real_time_factor: f64,
    /// `results.json`.
    #[serde(skip)]
    pub results: RunSummary,
}

impl EvalConfig {
    /// The oracle on every episode of `episodes` with `robot` in `mode`, into `out`, with every other setting at
    /// its default (seed 0, 3 m success radius, 500 actions, sliding flash, falls checked every tick, no log, one
    /// worker).
    pub fn new(robot: &str, mode: ExecutionMode, episodes: PathBuf, out: PathBuf) -> EvalConfig {
        EvalConfig {
            robot: robot.to_string(),
            mode,
            policy: PolicyKind::Oracle,
            servers: None,
            factory: None,
            episodes,
            out,
            limit: None,
            seed: 0,
            metrics: MetricsConfig::default(),
            max_actions: 500,
            flash_collision: FlashCollision::default(),
            fall_check: FallCheck::default(),
            record: None,
            workers: 1,
            shard: None,
            reuse_sims: true,
        }
    }

    /// The evaluation whose `campaign.json` configuration is `identity` (as a shard's records it), limited to
    /// `limit` episodes, into `out`, on one worker and without logs.
    pub fn from_identity(
        identity: &serde_json::Value,
        limit: Option<usize>,
        out: PathBuf,
    ) -> Result<EvalConfig, CampaignError> {
        let id: EvalIdentity =
            serde_json::from_value(identity.clone()).map_err(|e| CampaignError::Invalid {
                key: "campaign.json".into(),
                message: format!("not the configuration of an eval: {e}"),
            })?;
        if id.policy_model.is_some() {
            return Err(CampaignError::Invalid {
                key: "campaign.json".into(),
                message:
                    "shards of an eval with a learned model cannot be merged yet; run it unsharded"
                        .into(),
            });
        }
        if let Some(protocol) = &id.remote_protocol {
            // The servers are not part of the identity, so the campaign cannot be rebuilt from it.
            return Err(CampaignError::Invalid {
                key: "campaign.json".into(),
                message: format!(
                    "shards of an eval with a remote policy ({protocol}) cannot be merged yet; run it unsharded"
                ),
            });
        }
        Ok(EvalConfig {
            policy: id.policy,
            limit,
            seed: id.seed,
            metrics: id.metrics,
            max_actions: id.max_actions,
            flash_collision: id.flash_collision,
            fall_check: id.fall_check,
            ..EvalConfig::new(&id.robot, id.exec, PathBuf::from(id.episodes), out)
        })
    }

    /// The campaign this evaluation is: one cell (the robot, no noise), one seed.
    pub fn campaign(&self) -> Campaign {
        let identity = EvalIdentity {
            robot: self.robot.clone(),
            exec: self.mode,
            policy: self.policy,
            remote_protocol: self
                .servers
                .as_ref()
                .map(|s| s.config().protocol.as_str().to_string()),
            remote_camera: self.servers.as_ref().map(|s| s.config().camera.clone()),
            policy_model: self.factory.as_ref().map(|f| f.identity()),
            episodes: self.episodes.to_string_lossy().into_owned(),
            seed: self.seed,
            metrics: self.metrics,
            max_actions: self.max_actions,
            flash_collision: self.flash_collision,
            fall_check: self.fall_check,
        };
        Campaign {
            kind: CampaignKind::Eval,
            identity: serde_json::to_value(identity).unwrap_or_default(),
            cells: vec![Cell {
                id: self.robot.clone(),
                robot: self.robot.clone(),
                values: Default::default(),
                noise: None,
            }],
            parameters: Vec::new(),
            episodes_file: self.episodes.clone(),
            limit: self.limit,
            seeds: vec![self.seed],
            settings: JobSettings {
                exec: self.mode,
                policy: self.policy,
                remote_protocol: self.servers.as_ref().map(|s| s.config().protocol),
                max_actions: self.max_actions,
                metrics: self.metrics,
                flash_collision: self.flash_collision,
                fall_check: self.fall_check,
            },
            record: self.record.clone(),
            out: self.out.clone(),
            pool: WorkerPool {
                workers: self.workers.max(1),
                pin_cores: self.workers > 1,
            },
            reuse_sims: self.reuse_sims,
            servers: self.servers.clone(),
            factory: self.factory.clone(),
            shard: self.shard,
        }
    }
}

/// Runs the evaluation, calling `on_progress` after each episode.
pub fn evaluate(
    paths: &ProjectPaths,
    config: &EvalConfig,
    on_progress: &mut dyn FnMut(&Progress),
) -> Result<EvalSummary, CampaignError> {
    let run = campaign::run(paths, &config.campaign(), on_progress)?;
    Ok(EvalSummary::of(run))
}

impl EvalSummary {
    /// The summary of a finished (or merged) evaluation campaign.
    pub fn of(run: CampaignRun) -> EvalSummary {
        let results = run.summary;
        let cell = results.cells.first();
        EvalSummary {
            aggregate: cell.map_or_else(|| Aggregate::from_episodes(&[]), |c| c.aggregate.clone()),
            errors: results.errors.clone(),
            resumed: results.this_run.jobs_kept,
            run_now: results.this_run.jobs_run,
            rejected: results.rejected_episodes.clone(),
            out: run.out,
            episodes_per_minute: results.this_run.episodes_per_minute,
            real_time_factor: results.this_run.real_time_factor,
            results,
        }
    }
}
