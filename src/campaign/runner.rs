//! Running a campaign: every job not yet in the run directory goes on one queue; the pool's workers each take whole
//! jobs and run them on a sim of their own (kept from their last job when it runs the same launch, reset to a fresh
//! sim's state); the caller's thread records each result durably and reports progress; at the end (or on Ctrl-C,
//! after the jobs in flight) every report is written from the finished jobs.
//!
//! A job whose sim died or hung is retried once on a fresh sim (decided by the failure's kind); a second failure is
//! recorded and the campaign goes on. Nothing about a job depends on the worker or the order.

use std::collections::{BTreeMap, VecDeque};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use super::episode::{log_file_name, run_episode, EpisodeLogTarget, EpisodeSetup};
use super::episode_set::EpisodeSet;
use super::job::{FinishedEpisode, Job, JobRecord};
use super::job_list::campaign_jobs;
use super::reports::{is_single, write_reports};
use super::run_dir::{RunDir, RunDirError};
use super::sim_cache::SimCache;
use super::spec::Campaign;
use super::summary::{RunSummary, ThisRun};
use super::CampaignError;
use crate::bridge::{interrupt, WaitStrategy};
use crate::episode::{EpisodeFailure, FailureKind};
use crate::log::EpisodeLogMeta;
use crate::noise::EpisodeNoise;
use crate::paths::ProjectPaths;
use crate::policy::remote::RemotePolicy;
use crate::policy::{OracleConfig, Policy, PolicyKind};
use crate::profile::RobotProfile;

/// Progress after each recorded job.
#[derive(Clone, Debug)]
pub struct Progress {
    /// Jobs finished (including those kept from an earlier run).
    pub done: usize,
    /// Jobs in the campaign.
    pub total: usize,
    /// Jobs run by this run.
    pub run_now: usize,
    /// Wall time of this run [s].
    pub elapsed_s: f64,
    /// The job just recorded (None for the first report).
    pub last: Option<JobRecord>,
}

/// A finished campaign.
#[derive(Clone, Debug)]
pub struct CampaignRun {
    /// What `results.json` holds.
    pub summary: RunSummary,
    /// The run directory.
    pub out: PathBuf,
}

/// Everything the workers read, prepared before any of them starts.
struct Plan<'a> {
    paths: &'a ProjectPaths,
    campaign: &'a Campaign,
    profiles: BTreeMap<String, Arc<RobotProfile>>,
    set: EpisodeSet,
    log_meta: EpisodeLogMeta,
    wait: Option<WaitStrategy>,
    /// One cell and one seed: files are named by episode alone.
    single: bool,
}

impl Plan<'_> {
    fn attempt(&self, job: Job, sims: &mut SimCache) -> FinishedEpisode {
        let cell = &self.campaign.cells[job.cell];
        let entry = &self.set.entries[job.episode];
        let failed = |failure| FinishedEpisode::failed(&entry.episode, failure);
        let planner = match self.set.planner(&cell.robot, job.episode) {
            Ok(planner) => planner,
            Err(failure) => return failed(failure),
        };
        let (Some(profile), Ok(scene)) = (self.profiles.get(&cell.robot), &entry.scene) else {
            return failed(EpisodeFailure::new(
                FailureKind::Walker,
                format!("robot `{}` was not loaded", cell.robot),
            ));
        };
        let noise = match &cell.noise {
            None => None,
            Some(config) => {
                match EpisodeNoise::sample(config, job.seed, entry.index as u32, &profile.robot) {
                    Ok(noise) => Some(noise),
                    Err(e) => {
                        return failed(EpisodeFailure::new(FailureKind::Walker, e.to_string()))
                    }
                }
            }
        };
        let flash_grid = if self.campaign.settings.checks_flash_collisions() {
            match self.set.body_grid(&cell.robot, job.episode) {
                Ok(grid) => Some(grid),
                Err(failure) => return failed(failure),
            }
        } else {
            None
        };
        let log_path = self.log_path(job);
        if let Some(parent) = log_path.parent().filter(|_| self.campaign.record.is_some()) {
            if let Err(e) = std::fs::create_dir_all(parent) {
                let kind = if crate::storage::is_storage_fault(e.kind()) {
                    FailureKind::Storage
                } else {
                    FailureKind::Log
                };
                return failed(EpisodeFailure::new(
                    kind,
                    format!("{}: {e}", parent.display()),
                ));
            }
        }
        let log_meta = EpisodeLogMeta {
            robot: cell.robot.clone(),
            seed: job.seed,
            ..self.log_meta.clone()
        };
        let built = match (
            &self.campaign.factory,
            &self.campaign.servers,
            self.campaign.settings.policy,
        ) {
            (Some(factory), _, _) => match factory.build(planner, job.seed) {
                Ok(policy) => Some(policy),
                Err(e) => return failed(EpisodeFailure::new(FailureKind::Policy, e.to_string())),
            },
            (None, Some(servers), PolicyKind::Remote) => {
                Some(Box::new(RemotePolicy::new(servers)) as Box<dyn Policy>)
            }
            (None, _, kind) => kind.build(
                planner,
                job.seed,
                OracleConfig::for_exec(self.campaign.settings.exec),
            ),
        };
        let Some(mut policy) = built else {
            return failed(EpisodeFailure::new(
                FailureKind::Policy,
                "a remote policy needs its servers (--policy URL)",
            ));
        };
        run_episode(
            EpisodeSetup {
                paths: self.paths,
                profile,
                settings: &self.campaign.settings,
                scene,
                policy: policy.as_mut(),
                planner,
                flash_grid,
                ground_truth: entry.ground_truth.as_deref(),
                index: entry.index,
                record: self
                    .campaign
                    .record
                    .as_ref()
                    .map(|config| EpisodeLogTarget {
                        config,
                        path: &log_path,
                        meta: &log_meta,
                    }),
                noise,
                wait: self.wait,
                sims,
            },
            &entry.episode,
        )
    }

    /// Where `job`'s MCAP log goes.
    fn log_path(&self, job: Job) -> PathBuf {
        let cell = &self.campaign.cells[job.cell];
        let entry = &self.set.entries[job.episode];
        let log_dir = self.campaign.out.join("mcap");
        if self.single {
            log_file_name(&log_dir, entry.episode.id())
        } else {
            log_file_name(
                &log_dir.join(&cell.id).join(format!("seed_{}", job.seed)),
                entry.episode.id(),
            )
        }
    }

    /// Runs `job` (on the worker's kept sim when it fits), once more on a fresh sim if the first sim died or hung.
    /// A storage fault is no result: it stops the run (the only file an episode writes is its log).
    fn run(&self, job: Job, sims: &mut SimCache) -> Result<JobRecord, StorageStop> {
        let first = self.attempt(job, sims);
        let retry = first
            .failure()
            .filter(|f| f.kind.is_retryable() && !interrupt::requested())
            .cloned();
        let (episode, attempts) = match &retry {
            // The failed attempt dropped its sim: the retry starts a new one.
            Some(_) => (self.attempt(job, sims), 2),
            None => (first, 1),
        };
        if let Some(failure) = episode.failure().filter(|f| f.kind == FailureKind::Storage) {
            return Err(StorageStop {
                path: self.log_path(job),
                message: failure.message.clone(),
            });
        }
        Ok(JobRecord {
            cell_id: self.campaign.cells[job.cell].id.clone(),
            episode_index: self.set.entries[job.episode].index,
            seed: job.seed,
            attempts,
            retried_because: retry,
            episode,
        })
    }
}

/// A job that met a full or read-only file system: the file and the OS error.
struct StorageStop {
    path: PathBuf,
    message: String,
}

/// A run-directory error, as a [`CampaignError::Storage`] when a full or read-only file system caused it.
fn saving_error(error: RunDirError, kept: usize, out: &Path) -> CampaignError {
    match error {
        RunDirError::Io { path, source } if crate::storage::is_storage_fault(source.kind()) => {
            CampaignError::Storage {
                path,
                message: source.to_string(),
                kept,
                out: out.to_path_buf(),
            }
        }
        other => other.into(),
    }
}

/// Checks what can be checked before anything runs.
fn validate(campaign: &Campaign) -> Result<(), CampaignError> {
    let invalid = |key: &str, message: String| {
        Err(CampaignError::Invalid {
            key: key.to_string(),
            message,
        })
    };
    if campaign.cells.is_empty() {
        return invalid("cells", "a campaign needs at least one cell".into());
    }
    if campaign.seeds.is_empty() {
        return invalid("seeds", "give at least one seed".into());
    }
    if campaign.settings.max_actions == 0 {
        return invalid("max_actions", "must be at least 1".into());
    }
    if campaign.limit == Some(0) {
        return invalid("limit", "must be at least 1".into());
    }
    campaign
        .settings
        .metrics
        .validate()
        .or_else(|e| invalid("metrics", e.to_string()))?;
    if let Some(record) = &campaign.record {
        record.validate().or_else(|e| invalid("logging", e))?;
    }
    match (&campaign.servers, campaign.settings.policy) {
        (None, PolicyKind::Remote) => {
            return invalid("policy", "a remote policy needs at least one server URL".into())
        }
        (None, PolicyKind::Latentpilot) if campaign.factory.is_none() => {
            return invalid("policy", "a LatentPilot policy needs its model (--model FILE)".into())
        }
        (Some(servers), _) if campaign.pool.workers > servers.len() => {
            return invalid(
                "workers",
                format!(
                    "{} workers need {} policy servers, one each (a server holds one episode at a time);                      give --policy URL once per worker or lower --workers",
                    campaign.pool.workers,
                    campaign.pool.workers
                ),
            )
        }
        _ => {}
    }
    Ok(())
}

/// Runs (or resumes) `campaign`, calling `on_progress` after each recorded job.
pub fn run(
    paths: &ProjectPaths,
    campaign: &Campaign,
    on_progress: &mut dyn FnMut(&Progress),
) -> Result<CampaignRun, CampaignError> {
    validate(campaign)?;
    if let Some(servers) = &campaign.servers {
        // A server that is not there refuses the run now, not as one error per episode.
        servers.probe_all()?;
    }
    let mut profiles = BTreeMap::new();
    for cell in &campaign.cells {
        if !profiles.contains_key(&cell.robot) {
            let profile = RobotProfile::load(&paths.robots_dir(), &cell.robot)?;
            profiles.insert(cell.robot.clone(), Arc::new(profile));
        }
    }
    // Names the noise refers to (a weak joint) are checked per robot now, not when the first episode runs.
    for cell in &campaign.cells {
        if let (Some(config), Some(profile)) = (&cell.noise, profiles.get(&cell.robot)) {
            EpisodeNoise::sample(config, campaign.seeds[0], 0, &profile.robot).map_err(|e| {
                CampaignError::Invalid {
                    key: format!("noise.{}", e.key),
                    message: format!("{} (robot {}): {}", e.value, cell.robot, e.rule),
                }
            })?;
        }
    }
    let bodies = campaign.settings.checks_flash_collisions();
    let set = EpisodeSet::load(
        paths,
        &campaign.episodes_file,
        campaign.limit,
        &profiles,
        bodies,
    )?;
    let mut dir = RunDir::open(&campaign.out, &campaign.run_identity()?)?;
    let plan = Plan {
        paths,
        campaign,
        profiles,
        set,
        log_meta: EpisodeLogMeta {
            exec: campaign.settings.exec.as_str().to_string(),
            policy: campaign
                .settings
                .remote_protocol
                .map_or(campaign.settings.policy.as_str(), |p| p.as_str())
                .to_string(),
            extra: [(
                "episodes_file".to_string(),
                campaign.episodes_file.to_string_lossy().into_owned(),
            )]
            .into(),
            ..Default::default()
        },
        // Co-located pairs must not spin; a single unpinned pair keeps the session default (hybrid).
        wait: (campaign.pool.pin_cores || campaign.pool.workers > 1).then_some(WaitStrategy::Futex),
        single: is_single(campaign),
    };
    let jobs = campaign_jobs(campaign, &plan.set);
    let finished = dir.finished_keys();
    let queue: VecDeque<Job> = jobs
        .iter()
        .filter(|listed| !finished.contains(&listed.key))
        .map(|listed| listed.job)
        .collect();
    let total = jobs.len();
    let kept = total - queue.len();
    let started = Instant::now();
    let (mut run_now, mut retried_now, mut sim_total) = (0usize, 0usize, 0.0f64);
    on_progress(&Progress {
        done: kept,
        total,
        run_now: 0,
        elapsed_s: 0.0,
        last: None,
    });
    let mut record_error = None;
    let sims_started = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    plan.campaign.pool.run_with_state(
        queue,
        || SimCache::new(plan.campaign.reuse_sims, Arc::clone(&sims_started)),
        |sims, job| plan.run(job, sims),
        |record| {
            // A job cut short by Ctrl-C is not a result: it runs again next time.
            if interrupt::requested() {
                return ControlFlow::Break(());
            }
            let record = match record {
                Ok(record) => record,
                Err(StorageStop { path, message }) => {
                    record_error = Some(CampaignError::Storage {
                        path,
                        message,
                        kept: dir.finished_count(),
                        out: campaign.out.clone(),
                    });
                    return ControlFlow::Break(());
                }
            };
            run_now += 1;
            retried_now += usize::from(record.attempts > 1);
            sim_total += record.episode.sim_time_s;
            let last = record.clone();
            if let Err(e) = dir.record(record) {
                record_error = Some(saving_error(e, dir.finished_count(), &campaign.out));
                return ControlFlow::Break(());
            }
            on_progress(&Progress {
                done: kept + run_now,
                total,
                run_now,
                elapsed_s: started.elapsed().as_secs_f64(),
                last: Some(last),
            });
            ControlFlow::Continue(())
        },
    );
    if let Some(e) = record_error {
        return Err(e);
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let per_wall = |x: f64| {
        if wall_time_s > 0.0 {
            x / wall_time_s
        } else {
            0.0
        }
    };
    let this_run = ThisRun {
        jobs_run: run_now,
        jobs_kept: kept,
        jobs_retried: retried_now,
        sims_started: sims_started.load(std::sync::atomic::Ordering::Relaxed),
        workers: campaign.pool.workers.max(1),
        wall_time_s,
        episodes_per_minute: per_wall(60.0 * run_now as f64),
        real_time_factor: per_wall(sim_total),
    };
    let summary = write_reports(campaign, &plan.set, dir.dir(), &jobs, &dir, this_run).map_err(
        |e| match e {
            CampaignError::RunDir(e) => saving_error(e, dir.finished_count(), &campaign.out),
            other => other,
        },
    )?;
    if interrupt::requested() {
        return Err(CampaignError::Interrupted {
            done: kept + run_now,
            total,
            out: campaign.out.clone(),
        });
    }
    Ok(CampaignRun {
        summary,
        out: campaign.out.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_or_read_only_disk_under_the_run_directory_is_a_storage_stop() {
        let out = Path::new("/runs/x");
        for errno in [libc::ENOSPC, libc::EROFS] {
            let error = RunDirError::Io {
                path: out.join("results.json.tmp"),
                source: std::io::Error::from_raw_os_error(errno),
            };
            let text = saving_error(error, 4, out).to_string();
            assert!(
                text.contains("/runs/x/results.json.tmp")
                    && text.contains("the 4 finished jobs")
                    && text.contains("re-run the same command to resume"),
                "{text}"
            );
        }
        let other = RunDirError::Io {
            path: out.join("episodes.jsonl"),
            source: std::io::Error::from(std::io::ErrorKind::PermissionDenied),
        };
        assert!(matches!(
            saving_error(other, 0, out),
            CampaignError::RunDir(_)
        ));
    }
}
