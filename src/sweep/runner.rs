//! Running a sweep: every (cell, episode, seed) not yet in the folder is a job on a shared queue; `workers` threads
//! each take whole jobs and run them with `eval::run_episode` (a fresh sim per episode, futex waits: co-located
//! pairs must not spin); one coordinator thread (the caller's) records each result and reports progress.
//!
//! A job whose sim process died (killed, crashed) is retried once on a fresh sim; if that fails too it is recorded as
//! `error` and the sweep goes on. Nothing about a job depends on the worker or the order: its noise comes from
//! `(seed, episode index)`, its policy is built fresh.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::config::SweepConfig;
use super::grid::{cells, Cell};
use super::results::{CellSummary, SweepDir, SweepEpisode};
use super::SweepError;
use crate::bridge::WaitStrategy;
use crate::episodes::{self, Episode};
use crate::eval::{
    check_feasible, error_episode, resolve_scene, run_episode, EpisodeSetup, FinishedEpisode,
};
use crate::metrics::MetricsConfig;
use crate::nav::{grid_for_scene, GridPlanner, NavConfig};
use crate::noise::EpisodeNoise;
use crate::paths::ProjectPaths;
use crate::robot::RobotConfig;
use crate::safety::TerminationReason;
use crate::workers::WorkerPool;

/// Progress after each recorded episode.
#[derive(Clone, Debug)]
pub struct SweepProgress {
    /// Runs finished (including those kept from an earlier run).
    pub done: usize,
    /// Runs in the sweep (cells × episodes × seeds).
    pub total: usize,
    /// Runs done by this run.
    pub run_now: usize,
    /// Wall time of this run [s].
    pub elapsed_s: f64,
    /// The run just recorded.
    pub last: Option<SweepEpisode>,
}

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
}

/// One run to do.
#[derive(Clone, Copy, Debug)]
struct Job {
    cell: usize,
    episode: usize,
    seed: u64,
}

/// Everything the workers read, built before any of them starts.
struct Plan<'a> {
    paths: &'a ProjectPaths,
    config: &'a SweepConfig,
    cells: Vec<Cell>,
    episodes: Vec<(usize, Episode)>,
    episodes_file: PathBuf,
    robots: BTreeMap<String, RobotConfig>,
    /// (robot, episode position) → planner of its scene, or why there is none.
    planners: BTreeMap<(String, PathBuf), Result<GridPlanner, String>>,
    scenes: Vec<Result<PathBuf, String>>,
    metrics: MetricsConfig,
}

/// True when `finished` ended because the sim process died (not a sim-side error it reported itself).
fn sim_died(finished: &FinishedEpisode) -> Option<String> {
    match &finished.metrics.termination {
        TerminationReason::Error(text)
            if text.contains("sim process died") || text.contains("killed by signal") =>
        {
            Some(text.clone())
        }
        _ => None,
    }
}

impl Plan<'_> {
    fn attempt(&self, job: Job) -> FinishedEpisode {
        let cell = &self.cells[job.cell];
        let (index, episode) = &self.episodes[job.episode];
        let scene = match &self.scenes[job.episode] {
            Ok(scene) => scene,
            Err(text) => return error_episode(episode, text.clone()),
        };
        let planner = match self.planners.get(&(cell.robot.clone(), scene.clone())) {
            Some(Ok(planner)) => planner,
            Some(Err(text)) => return error_episode(episode, text.clone()),
            None => return error_episode(episode, format!("no planner for {}", scene.display())),
        };
        if let Err(text) = check_feasible(&self.episodes_file, *index, episode, planner) {
            return error_episode(episode, text);
        }
        let Some(robot) = self.robots.get(&cell.robot) else {
            return error_episode(episode, format!("robot `{}` not loaded", cell.robot));
        };
        let noise = match EpisodeNoise::sample(&cell.noise, job.seed, *index as u32, robot) {
            Ok(noise) => noise,
            Err(e) => return error_episode(episode, e.to_string()),
        };
        let mut policy = self.config.policy.build(planner, job.seed, *index);
        run_episode(
            EpisodeSetup {
                paths: self.paths,
                robot: &cell.robot,
                mode: self.config.exec,
                scene,
                policy: policy.as_mut(),
                geodesic: planner,
                metrics: &self.metrics,
                max_actions: self.config.max_actions,
                index: *index,
                noise: Some(noise),
                wait: Some(WaitStrategy::Futex),
                record: None,
            },
            episode,
        )
    }

    /// Runs `job`, once more on a fresh sim if the first sim died.
    fn run(&self, job: Job) -> SweepEpisode {
        let cell_id = self.cells[job.cell].id.clone();
        let episode_index = self.episodes[job.episode].0;
        let first = self.attempt(job);
        let (episode, attempts, retried_because) = match sim_died(&first) {
            Some(reason) if !crate::bridge::interrupt::requested() => {
                (self.attempt(job), 2, Some(reason))
            }
            _ => (first, 1, None),
        };
        SweepEpisode {
            cell_id,
            episode_index,
            seed: job.seed,
            attempts,
            retried_because,
            episode,
        }
    }
}

fn resolve_episodes_file(paths: &ProjectPaths, file: &Path) -> PathBuf {
    if file.is_absolute() || file.exists() {
        file.to_path_buf()
    } else {
        paths.root.join(file)
    }
}

/// Runs (or resumes) the sweep `config` into `out` on `workers` parallel sim/controller pairs.
pub fn run_sweep(
    paths: &ProjectPaths,
    config: &SweepConfig,
    out: &Path,
    execution: WorkerPool,
    on_progress: &mut dyn FnMut(&SweepProgress),
) -> Result<SweepRun, SweepError> {
    config.validate()?;
    let workers = execution.workers.max(1);
    let cells = cells(config)?;
    let mut robots = BTreeMap::new();
    for robot in &config.robots {
        robots.insert(
            robot.clone(),
            RobotConfig::load_named(&paths.robots_dir(), robot)?,
        );
    }
    // Names the noise refers to (the weak joint) are checked per robot now, not when the first episode runs.
    for cell in &cells {
        if let Some(robot) = robots.get(&cell.robot) {
            EpisodeNoise::sample(&cell.noise, config.seeds[0], 0, robot).map_err(|e| {
                super::SweepConfigError::Invalid {
                    key: format!("noise.{}", e.key),
                    message: format!("{} (robot {}): {}", e.value, cell.robot, e.rule),
                }
            })?;
        }
    }
    let episodes_file = resolve_episodes_file(paths, &config.episodes);
    let loaded = episodes::load(&episodes_file)?;
    let mut episodes: Vec<(usize, Episode)> = loaded.episodes.into_iter().enumerate().collect();
    if let Some(limit) = config.limit {
        episodes.truncate(limit);
    }
    let episodes_dir = episodes_file
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let scenes: Vec<Result<PathBuf, String>> = episodes
        .iter()
        .map(|(_, e)| {
            resolve_scene(e.scene_id(), &paths.scenes_dir(), &episodes_dir)
                .map_err(|e| e.to_string())
        })
        .collect();
    // Navigation grids are built (and cached on disk) here, once, before the workers exist.
    let mut planners = BTreeMap::new();
    for robot in &config.robots {
        let nav = NavConfig::for_robot(robot).ok_or_else(|| super::SweepConfigError::Invalid {
            key: "robots".into(),
            message: format!("no navigation preset for robot `{robot}`"),
        })?;
        for scene in scenes.iter().flatten() {
            planners
                .entry((robot.clone(), scene.clone()))
                .or_insert_with(|| {
                    grid_for_scene(paths, scene, &nav)
                        .map(GridPlanner::new)
                        .map_err(|e| e.to_string())
                });
        }
    }
    let identity = serde_json::to_value(config).unwrap_or_default();
    let mut dir = SweepDir::open(out, &identity, &cells)?;
    let finished = dir.finished_keys();
    let mut queue = VecDeque::new();
    let mut total = 0usize;
    for (c, cell) in cells.iter().enumerate() {
        for (e, (_, episode)) in episodes.iter().enumerate() {
            for &seed in &config.seeds {
                total += 1;
                if !finished.contains(&(cell.id.clone(), episode.id().to_string(), seed)) {
                    queue.push_back(Job {
                        cell: c,
                        episode: e,
                        seed,
                    });
                }
            }
        }
    }
    let kept = total - queue.len();
    let plan = Plan {
        paths,
        config,
        cells: cells.clone(),
        episodes,
        episodes_file,
        robots,
        planners,
        scenes,
        metrics: MetricsConfig {
            success_distance_m: config.success_distance_m,
            ..MetricsConfig::default()
        },
    };
    let started = Instant::now();
    let (mut run_now, mut retried_now) = (0usize, 0usize);
    on_progress(&SweepProgress {
        done: kept,
        total,
        run_now: 0,
        elapsed_s: 0.0,
        last: None,
    });
    let mut record_error = None;
    execution.run(
        queue,
        |job| plan.run(job),
        |episode| {
            // An episode cut short by Ctrl-C is not a result: it runs again next time.
            if crate::bridge::interrupt::requested() {
                return ControlFlow::Break(());
            }
            retried_now += usize::from(episode.attempts > 1);
            run_now += 1;
            let last = episode.clone();
            if let Err(e) = dir.record(episode) {
                record_error = Some(e);
                return ControlFlow::Break(());
            }
            on_progress(&SweepProgress {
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
        return Err(e.into());
    }
    if crate::bridge::interrupt::requested() {
        return Err(SweepError::Interrupted {
            done: kept + run_now,
            total,
        });
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let episodes_per_minute = if wall_time_s > 0.0 {
        60.0 * run_now as f64 / wall_time_s
    } else {
        0.0
    };
    let wanted: BTreeSet<String> = plan
        .episodes
        .iter()
        .map(|(_, e)| e.id().to_string())
        .collect();
    let summaries = dir.summarise(&cells, &wanted, &config.seeds);
    let parameters: Vec<String> = config.grid.keys().cloned().collect();
    let summary = serde_json::json!({
        "config": config,
        "versions": crate::eval::versions(
            dir.finished().iter().map(|e| e.episode.row.mujoco_version.as_str())
        ),
        "runs": total,
        "rejected_episodes": loaded.rejected.iter().map(ToString::to_string).collect::<Vec<_>>(),
        "this_run": {
            "runs_done": run_now,
            "runs_kept_from_earlier_runs": kept,
            "runs_retried_on_a_fresh_sim": retried_now,
            "workers": workers,
            "wall_time_s": wall_time_s,
            "episodes_per_minute": episodes_per_minute,
        },
        "metric_variants": {
            "sr, os, ne_m, spl, ndtw": "VLN-PE: Euclidean xy NE, success at termination, nearest-point nDTW",
            "vlnce_*": "habitat / VLN-CE: geodesic NE, success needs STOP",
            "fr, str": "VLN-PE fall and stuck rates",
            "intervals": "95 %: Wilson for rates, Student t for means",
        },
    });
    dir.write_reports(&parameters, &summaries, &summary)?;
    let plots = super::plot::write_plots(&out.join("plots"), &parameters, &summaries)?;
    Ok(SweepRun {
        cells: summaries,
        parameters,
        total,
        run_now,
        kept,
        retried_now,
        workers,
        wall_time_s,
        episodes_per_minute,
        out: out.to_path_buf(),
        plots,
    })
}
