//! Running a sweep: a campaign (see [`crate::campaign`]) whose cells are the grid × robots and whose jobs are
//! cells × episodes × seeds, each with its own noise; then the plots.

use std::path::{Path, PathBuf};

use super::config::SweepConfig;
use super::grid::cells;
use super::SweepError;
use crate::campaign::{
    self, Campaign, CampaignError, CampaignKind, CampaignRun, CellSummary, JobSettings, Progress,
    RunSummary, Shard,
};
use crate::metrics::MetricsConfig;
use crate::paths::ProjectPaths;
use crate::workers::WorkerPool;

/// The outcome of a sweep run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SweepRun {
    /// Per-cell results over everything in the folder.
    pub cells: Vec<CellSummary>,
    /// Swept parameter names (the grid's keys).
    pub parameters: Vec<String>,
    /// Runs in the sweep.
    pub total: usize,
    /// Runs done now.
    pub run_now: usize,
    /// Runs kept from earlier runs.
    pub kept: usize,
    /// Runs retried on a fresh sim in this run.
    pub retried_now: usize,
    /// Worker pairs used.
    pub workers: usize,
    /// Wall time [s].
    pub wall_time_s: f64,
    /// Runs per minute of wall time in this run.
    pub episodes_per_minute: f64,
    /// Output folder.
    pub out: PathBuf,
    /// Plots written.
    pub plots: Vec<PathBuf>,
    /// `results.json`.
    #[serde(skip)]
    pub results: RunSummary,
}

fn resolve_episodes_file(paths: &ProjectPaths, file: &Path) -> PathBuf {
    if file.is_absolute() || file.exists() {
        file.to_path_buf()
    } else {
        paths.root.join(file)
    }
}

/// The campaign `config` describes, into `out` on `pool` (only `shard`'s part of it, when given).
pub fn campaign_of(
    paths: &ProjectPaths,
    config: &SweepConfig,
    out: &Path,
    pool: WorkerPool,
    shard: Option<Shard>,
) -> Result<Campaign, SweepError> {
    config.validate()?;
    Ok(Campaign {
        kind: CampaignKind::Sweep,
        identity: serde_json::to_value(config).unwrap_or_default(),
        cells: cells(config)?,
        parameters: config.grid.keys().cloned().collect(),
        episodes_file: resolve_episodes_file(paths, &config.episodes),
        limit: config.limit,
        seeds: config.seeds.clone(),
        settings: JobSettings {
            exec: config.exec,
            policy: config.policy,
            remote_protocol: None,
            max_actions: config.max_actions,
            metrics: MetricsConfig {
                success_distance_m: config.success_distance_m,
                ..MetricsConfig::default()
            },
            flash_collision: config.flash_collision,
            fall_check: config.fall_check,
        },
        record: None,
        out: out.to_path_buf(),
        pool,
        reuse_sims: true,
        servers: None,
        factory: None,
        shard,
    })
}

/// Runs (or resumes) the sweep `config` into `out` on `pool`'s parallel sim/controller pairs.
pub fn run_sweep(
    paths: &ProjectPaths,
    config: &SweepConfig,
    out: &Path,
    pool: WorkerPool,
    on_progress: &mut dyn FnMut(&Progress),
) -> Result<SweepRun, SweepError> {
    run_sweep_part(paths, config, out, pool, None, on_progress)
}

/// Runs (or resumes) `shard`'s part of the sweep `config` (all of it with `None`) into `out`; the plots show the
/// cells as far as the part covers them.
pub fn run_sweep_part(
    paths: &ProjectPaths,
    config: &SweepConfig,
    out: &Path,
    pool: WorkerPool,
    shard: Option<Shard>,
    on_progress: &mut dyn FnMut(&Progress),
) -> Result<SweepRun, SweepError> {
    let campaign = campaign_of(paths, config, out, pool, shard)?;
    let run = campaign::run(paths, &campaign, on_progress).map_err(|e| match e {
        CampaignError::Interrupted { done, total, .. } => SweepError::Interrupted { done, total },
        other => SweepError::Campaign(other),
    })?;
    let plots =
        super::plot::write_plots(&out.join("plots"), &campaign.parameters, &run.summary.cells)?;
    Ok(SweepRun::of(run, campaign.parameters, plots))
}

impl SweepRun {
    /// The outcome of a finished (or merged) sweep campaign with `parameters`, its plots written as `plots`.
    pub fn of(run: CampaignRun, parameters: Vec<String>, plots: Vec<PathBuf>) -> SweepRun {
        let results = run.summary;
        SweepRun {
            cells: results.cells.clone(),
            parameters,
            total: results.jobs,
            run_now: results.this_run.jobs_run,
            kept: results.this_run.jobs_kept,
            retried_now: results.this_run.jobs_retried,
            workers: results.this_run.workers,
            wall_time_s: results.this_run.wall_time_s,
            episodes_per_minute: results.this_run.episodes_per_minute,
            out: run.out,
            plots,
            results,
        }
    }
}
