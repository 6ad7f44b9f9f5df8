//! The campaign core: one pipeline for `eval`, `sweep` and everything built on them (see `docs/campaign.md`).
//!
//! - [`spec`]: what a campaign runs ([`Campaign`]: cells, episode file, seeds, [`JobSettings`]).
//! - [`episode_set`]: the episodes prepared once: scenes, one shared planner per robot and scene, feasibility.
//! - [`job`]: a job and what a finished one records ([`JobRecord`], [`FinishedEpisode`]).
//! - [`episode`]: one episode on a fresh sim, its failures typed.
//! - [`run_dir`]: the resumable run directory (identity, append-and-flush resume log, atomic reports).
//! - [`summary`]: `episodes.csv`, `cells.csv` and the typed `results.json` ([`RunSummary`]).
//! - [`predictions`]: the agents' paths in VLN-CE's inference layout.
//! - [`runner`]: the jobs on the worker pool, retries by failure kind, progress, reports.
//! - [`reports`]: every report of a run directory from its finished jobs (runs, shards and merges alike).
//! - [`shard`], [`job_list`], [`job_cost`], [`partition`]: part K of N of the jobs, cut by expected cost.
//! - [`merge`]: the shards of one configuration back into the run directory a single run writes.
//! - [`scene_resolver`]: where an episode's `scene_id` lives on disk.
//!
//! Dependency rule: the top of the library below the commands; imports everything else.

pub mod episode;
pub mod episode_set;
pub mod job;
pub mod job_cost;
pub mod job_list;
pub mod merge;
pub mod partition;
pub mod policy_time;
pub mod predictions;
pub mod reports;
pub mod run_dir;
pub mod runner;
pub mod scene_resolver;
pub mod shard;
pub mod sim_cache;
pub mod spec;
pub mod summary;

use std::path::PathBuf;

pub use episode_set::{EpisodeEntry, EpisodeSet, NdtwReference};
pub use job::{AgentPose, EpisodeOutcome, FinishedEpisode, Job, JobKey, JobRecord};
pub use merge::{merge, MergeError, ShardDir};
pub use policy_time::PolicyTime;
pub use run_dir::{RunDir, RunDirError};
pub use runner::{run, CampaignRun, Progress};
pub use scene_resolver::{resolve_scene, SceneNotFound};
pub use shard::{CampaignKind, Shard, ShardMarker};
pub use sim_cache::SimCache;
pub use spec::{Campaign, Cell, JobSettings};
pub use summary::{CellSummary, ErrorCounts, RunSummary};

use crate::episodes::EpisodeFileError;
use crate::profile::ProfileError;

/// A campaign that cannot start or cannot save (a failing episode is an error episode instead).
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The episode file is unusable as a whole.
    #[error(transparent)]
    Episodes(#[from] EpisodeFileError),
    /// The ground-truth file beside the episode file is unusable.
    #[error(transparent)]
    GroundTruth(#[from] crate::episodes::GroundTruthError),
    /// The run directory failed.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// A robot's profile could not be loaded.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// A policy server is unusable before the run starts (nothing answers at its URL).
    #[error("the run did not start: {0}")]
    PolicyServer(#[from] crate::policy::remote::RemoteError),
    /// A setting is invalid.
    #[error("invalid setting `{key}`: {message}")]
    Invalid {
        /// The setting.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A full, over-quota or read-only file system: the run stopped there; every job recorded before is kept.
    #[error(
        "the run stopped: cannot write {path}: {message}; the {kept} finished jobs recorded before are kept in \
         {out}: free space (or make it writable) and re-run the same command to resume"
    )]
    Storage {
        /// The file that could not be written.
        path: PathBuf,
        /// The OS error.
        message: String,
        /// Jobs recorded in the resume log (this run's and earlier runs').
        kept: usize,
        /// The run directory.
        out: PathBuf,
    },
    /// Ctrl-C or SIGTERM: the jobs in flight finished or were dropped, every finished one is kept.
    #[error("interrupted after {done} of {total} jobs; finished results are kept in {out} (re-run to resume)")]
    Interrupted {
        /// Jobs finished.
        done: usize,
        /// Jobs in the campaign.
        total: usize,
        /// The run directory.
        out: PathBuf,
    },
}
