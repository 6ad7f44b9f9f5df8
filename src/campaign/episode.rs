//! One episode: a sim with the robot at the episode's start pose (new, or the worker's last one reset to a fresh
//! sim's state), the policy deciding from the measured pose, each action executed physically (or teleported, in
//! flash), and both metric variants at the end.
//!
//! Every failure becomes an [`EpisodeFailure`] whose kind is decided from the typed error where it arose. A finished
//! episode is complete when it ends: a problem shutting its sim down afterwards is a warning on the result, never an
//! error (the process is killed and reaped either way). A failed episode never hands its sim on.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use nalgebra::Point3;

use super::job::{AgentPose, EpisodeOutcome, FinishedEpisode};
use super::sim_cache::SimCache;
use super::spec::JobSettings;
use crate::bridge::{BridgeError, WaitStrategy};
use crate::control::{DiscreteAction, Pose2};
use crate::episode::{EpisodeFailure, FailureKind, TerminationReason};
use crate::episodes::Episode;
use crate::log::{EpisodeLog, EpisodeLogMeta, LogError};
use crate::metrics::{EpisodeMetrics, EpisodeTrace, MetricsError};
use crate::nav::{GridPlanner, OccupancyGrid};
use crate::noise::EpisodeNoise;
use crate::paths::ProjectPaths;
use crate::policy::{EpisodeContext, Observation, Policy, PolicyError};
use crate::profile::RobotProfile;
use crate::recorder::{EpisodeRecorder, RecordConfig};
use crate::session::{SessionError, SessionOptions};
use crate::walker::{FlashMotion, Walker, WalkerError, WalkerOptions};

/// What one episode needs besides the episode itself.
pub struct EpisodeSetup<'a> {
    /// Project locations.
    pub paths: &'a ProjectPaths,
    /// The robot.
    pub profile: &'a Arc<RobotProfile>,
    /// How the episode runs.
    pub settings: &'a JobSettings,
    /// Resolved MJCF of the episode's scene.
    pub scene: &'a Path,
    /// The policy (reset here).
    pub policy: &'a mut dyn Policy,
    /// The robot's planner in the scene: geodesic distances for the VLN-CE metrics.
    pub planner: &'a Arc<GridPlanner>,
    /// The robot's body grid in the scene, on which flash moves are collision-checked (None: no check).
    pub flash_grid: Option<&'a Arc<OccupancyGrid>>,
    /// The episode's ground-truth locations (VLN-CE's nDTW reference), z-up.
    pub ground_truth: Option<&'a [Point3<f64>]>,
    /// Index of the episode in its file.
    pub index: usize,
    /// Write an MCAP log of the episode to this file.
    pub record: Option<EpisodeLogTarget<'a>>,
    /// This episode's noise (None: the robot and its sensors as modelled).
    pub noise: Option<EpisodeNoise>,
    /// How the two processes wait (None: the session default, hybrid).
    pub wait: Option<WaitStrategy>,
    /// The worker's sim from its last episode, reused when it runs the same launch; this episode's sim goes back
    /// here when it ends cleanly.
    pub sims: &'a mut SimCache,
}

/// Where and how an episode is logged.
#[derive(Clone, Copy, Debug)]
pub struct EpisodeLogTarget<'a> {
    /// What to record.
    pub config: &'a RecordConfig,
    /// The file.
    pub path: &'a Path,
    /// Fields every file's `episode` metadata record carries (robot, exec, policy, seed, …).
    pub meta: &'a EpisodeLogMeta,
}

/// The log file of `episode_id` in `dir`: its characters outside `[A-Za-z0-9._-]` become `_`.
pub fn log_file_name(dir: &Path, episode_id: &str) -> PathBuf {
    let name: String = episode_id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    dir.join(format!("episode_{name}.mcap"))
}

/// The kind of a walker failure, from its type.
fn walker_failure(error: WalkerError) -> EpisodeFailure {
    let kind = match &error {
        WalkerError::Session(SessionError::Bridge(bridge)) => match bridge {
            // A signal from outside (or a crash) during start-up is a death a fresh sim may not repeat.
            BridgeError::SimDied { .. }
            | BridgeError::StartupFailed {
                signal: Some(_), ..
            } => FailureKind::SimDied,
            BridgeError::Timeout { .. } | BridgeError::Interrupted => FailureKind::SimHung,
            BridgeError::Diverged { .. } => FailureKind::SimDiverged,
            _ => FailureKind::SimStart,
        },
        WalkerError::Session(SessionError::SceneNotFound { .. }) => FailureKind::Scene,
        WalkerError::Log(log) => log_kind(log),
        _ => FailureKind::Walker,
    };
    EpisodeFailure::new(kind, error.to_string())
}

fn policy_failure(error: PolicyError) -> EpisodeFailure {
    EpisodeFailure::new(FailureKind::Policy, error.to_string())
}

/// A log that cannot be written for a full or read-only disk stops the run (`storage`); any other is the log's own.
fn log_kind(error: &LogError) -> FailureKind {
    if error.storage_fault().is_some() {
        FailureKind::Storage
    } else {
        FailureKind::Log
    }
}

/// `context: error: causes…`: the whole chain, since an MCAP I/O error's own text does not name the OS error.
fn log_failure(error: &LogError, context: &str) -> EpisodeFailure {
    EpisodeFailure::new(
        log_kind(error),
        format!("{context}: {}", crate::log::error_chain(error)),
    )
}

/// A trace the metrics refuse: NaN positions are a diverged sim; anything else is the metrics' own failure.
fn metrics_failure(error: MetricsError) -> EpisodeFailure {
    let kind = match error {
        MetricsError::NonFinitePosition { .. } => FailureKind::SimDiverged,
        _ => FailureKind::Metrics,
    };
    EpisodeFailure::new(kind, error.to_string())
}

/// The metrics as flat `variant.metric` → value pairs, for the log's `metrics` metadata record.
fn metrics_record(metrics: &EpisodeMetrics) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    out.insert(
        "termination".to_string(),
        metrics.termination.as_str().to_string(),
    );
    out.insert(
        "termination_detail".to_string(),
        metrics.termination.to_string(),
    );
    for (variant, value) in [
        ("vln_ce", serde_json::to_value(&metrics.vln_ce)),
        ("vln_pe", serde_json::to_value(&metrics.vln_pe)),
    ] {
        if let Ok(serde_json::Value::Object(fields)) = value {
            for (key, value) in fields {
                out.insert(format!("{variant}.{key}"), value.to_string());
            }
        }
    }
    out
}

fn agent_pose(walker: &Walker) -> AgentPose {
    let pose = Pose2::of_base(walker.state());
    AgentPose {
        x_m: pose.x,
        y_m: pose.y,
        yaw_rad: pose.yaw,
    }
}

/// How far an episode got, kept when it fails part-way.
#[derive(Default)]
struct Progress {
    mujoco_version: String,
    actions: usize,
    sim_time_s: f64,
    /// T/Act samples [ms per action], one per decision.
    policy_ms_per_action: Vec<f64>,
    policy_wall_s: f64,
}

/// What an episode that ran leaves for its metrics and its result.
struct Run {
    termination: TerminationReason,
    actions: usize,
    agent_path: Vec<AgentPose>,
    /// The agent after each action that moved it (the start first; the STOP adds none).
    boundaries: usize,
    step_positions: Vec<Point3<f64>>,
    sim_time_s: f64,
    recording: Option<(EpisodeRecorder, crate::robot::RobotState)>,
    warnings: Vec<String>,
}

/// Runs `episode`; every failure ends it as an error with its kind, never as a panic.
pub fn run_episode(mut setup: EpisodeSetup<'_>, episode: &Episode) -> FinishedEpisode {
    let wall = Instant::now();
    let floor_z = episode.start_position().z;
    let mut progress = Progress::default();
    let ran = drive(&mut setup, episode, &mut progress);
    let mut finished =
        FinishedEpisode::failed(episode, EpisodeFailure::new(FailureKind::Walker, "not run"));
    finished.actions = progress.actions;
    finished.sim_time_s = progress.sim_time_s;
    finished.mujoco_version = progress.mujoco_version;
    finished.policy_ms_per_action = progress.policy_ms_per_action;
    finished.policy_wall_s = progress.policy_wall_s;
    finished.outcome = match ran {
        Err(failure) => EpisodeOutcome::Failed(failure),
        Ok(run) => {
            finished.actions = run.actions;
            finished.control_ticks = run.step_positions.len().saturating_sub(1);
            finished.sim_time_s = run.sim_time_s;
            finished.warnings = run.warnings;
            let on_floor = |pose: &AgentPose| Point3::new(pose.x_m, pose.y_m, floor_z);
            let action_positions: Vec<Point3<f64>> = run.agent_path[..run.boundaries]
                .iter()
                .map(on_floor)
                .collect();
            let step_positions = if run.step_positions.is_empty() {
                action_positions.clone()
            } else {
                run.step_positions
                    .iter()
                    .map(|p| Point3::new(p.x, p.y, floor_z))
                    .collect()
            };
            let trace = EpisodeTrace {
                episode_id: episode.id().to_string(),
                step_positions,
                action_positions,
                num_actions: run.actions,
                stop_called: run.termination == TerminationReason::Stop,
                termination: run.termination.clone(),
                reference_path: episode.reference_path().to_vec(),
                ground_truth_locations: setup.ground_truth.map(<[_]>::to_vec),
                goal_position: episode.goal_position(),
                start_geodesic_distance_m: episode.geodesic_distance(),
            };
            finished.agent_path = run.agent_path;
            let outcome = match run.termination {
                // A diverged state ends the episode before the metrics: it has none.
                TerminationReason::Error(failure) => EpisodeOutcome::Failed(failure),
                _ => match EpisodeMetrics::evaluate(
                    &trace,
                    setup.planner.as_ref(),
                    &setup.settings.metrics,
                ) {
                    Ok(metrics) => EpisodeOutcome::Ran(metrics),
                    Err(e) => EpisodeOutcome::Failed(metrics_failure(e)),
                },
            };
            match (run.recording, &outcome) {
                (Some((recorder, state)), EpisodeOutcome::Ran(metrics)) => {
                    match recorder.finish(&state, &metrics.termination, &metrics_record(metrics)) {
                        Ok(_) => outcome,
                        // An episode whose log cannot be completed is incomplete: it runs again next time.
                        Err(e) => EpisodeOutcome::Failed(log_failure(
                            &e,
                            "the MCAP log could not be finished",
                        )),
                    }
                }
                (Some((recorder, state)), EpisodeOutcome::Failed(failure)) => {
                    let reason = TerminationReason::Error(failure.clone());
                    // Best effort: the episode is already an error; its log still says why.
                    let _ = recorder.finish(&state, &reason, &BTreeMap::new());
                    outcome
                }
                (None, _) => outcome,
            }
        }
    };
    if finished.failure().is_some() {
        finished.agent_path.clear();
    }
    finished.wall_time_s = wall.elapsed().as_secs_f64();
    finished
}

/// Starts the walker, runs the policy until the episode ends, and stops the sim.
fn drive(
    setup: &mut EpisodeSetup<'_>,
    episode: &Episode,
    progress: &mut Progress,
) -> Result<Run, EpisodeFailure> {
    let robot = setup.profile.name();
    // A policy that sees pixels sets the camera; the log then holds exactly the frames it saw.
    let sensors = setup.policy.sensors().cloned();
    let sensors = sensors.as_ref();
    let mut options = WalkerOptions::new(robot);
    options.mode = setup.settings.exec;
    options.noise.clone_from(&setup.noise);
    options.profile = Some(Arc::clone(setup.profile));
    options.fall_check = setup.settings.fall_check;
    options.flash_collision = setup.flash_grid.map(|grid| FlashMotion {
        rule: setup.settings.flash_collision,
        grid: Arc::clone(grid),
    });
    options.session = SessionOptions {
        scene: setup.scene.to_string_lossy().into_owned(),
        base_xy_yaw: [
            episode.start_position().x,
            episode.start_position().y,
            episode.start_yaw(),
        ],
        camera: sensors
            .map(|s| s.camera.clone())
            .or_else(|| setup.record.and_then(|r| r.config.camera.clone())),
        ..SessionOptions::new(robot)
    };
    if let Some(wait) = setup.wait {
        options.session.wait = wait;
    }
    let walker = Walker::start_reusing(setup.paths, &options, setup.sims.take());
    if !walker.as_ref().is_ok_and(Walker::sim_reused) {
        setup.sims.count_start();
    }
    let mut walker = walker.map_err(walker_failure)?;
    progress
        .mujoco_version
        .clone_from(&walker.session().robot.model.mujoco_version);
    let t0 = walker.state().time;
    if let Some(target) = setup.record {
        let meta = EpisodeLogMeta {
            episode_id: episode.id().to_string(),
            scene_id: episode.scene_id().to_string(),
            instruction: episode.instruction_text().to_string(),
            ..target.meta.clone()
        };
        let log = EpisodeLog::create(target.path, &meta, &target.config.log)
            .map_err(|e| log_failure(&e, &format!("MCAP log {}", target.path.display())))?;
        let names = walker
            .session()
            .robot
            .joints
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect();
        let mut config = target.config.clone();
        if let Some(sensors) = sensors {
            config.camera = Some(sensors.camera.clone());
        }
        // The sim clock starts at 0 with each episode (a new sim, or a reused one reset): log on that clock, so log
        // times and the times in the detectors' messages agree (the warm-up before `t0` is simply not logged).
        let mut recorder = EpisodeRecorder::new(log, config, names, 0.0);
        recorder
            .episode_start(
                episode.reference_path(),
                episode.goal_position(),
                episode.instruction_text(),
            )
            .map_err(|e| log_failure(&e, "MCAP log"))?;
        walker.attach_recorder(recorder);
    }
    setup
        .policy
        .reset(&EpisodeContext {
            episode_id: episode.id().to_string(),
            instruction: episode.instruction_text().to_string(),
            goal: episode.goal_position(),
            index: setup.index,
        })
        .map_err(policy_failure)?;
    let max_actions = setup.settings.max_actions;
    let mut actions = 0usize;
    let mut agent_path = vec![agent_pose(&walker)];
    let mut boundaries = 1usize;
    let termination = 'episode: loop {
        let frame = walker
            .decision_frame(sensors.is_some())
            .map_err(walker_failure)?;
        let observation = Observation {
            pose: Pose2::of_base(walker.state()),
            step: actions,
            time_s: walker.state().time - t0,
            camera: frame.as_ref(),
        };
        let asked = Instant::now();
        let chunk = setup.policy.act(&observation).map_err(policy_failure)?;
        let wall_s = asked.elapsed().as_secs_f64();
        progress.policy_wall_s += wall_s;
        progress
            .policy_ms_per_action
            .push(1e3 * wall_s / chunk.len().max(1) as f64);
        if chunk.is_empty() {
            return Err(EpisodeFailure::new(
                FailureKind::Policy,
                format!("policy `{}` returned no action", setup.policy.name()),
            ));
        }
        for action in chunk {
            // The cap counts every action, STOP included: the 501st is never taken.
            if actions >= max_actions {
                break 'episode TerminationReason::MaxSteps;
            }
            actions += 1;
            if action == DiscreteAction::Stop {
                agent_path.push(agent_pose(&walker));
                break 'episode TerminationReason::Stop;
            }
            progress.actions = actions;
            let run = walker.act(action).map_err(walker_failure);
            progress.sim_time_s = walker.state().time - t0;
            let run = run?;
            agent_path.push(agent_pose(&walker));
            boundaries += 1;
            if let Some(termination) = run.termination {
                break 'episode TerminationReason::from(termination);
            }
        }
    };
    let sim_time_s = walker.state().time - t0;
    let step_positions = walker
        .trajectory()
        .iter()
        .map(|p| Point3::from(p.coords))
        .collect();
    let recording = walker
        .take_recorder()
        .map(|recorder| (recorder, walker.state().clone()));
    let mut warnings = Vec::new();
    if let Err(e) = setup.sims.keep(walker.into_session()) {
        warnings.push(format!(
            "the sim did not shut down cleanly after the episode ended (the result is complete): {e}"
        ));
    }
    Ok(Run {
        termination,
        actions,
        agent_path,
        boundaries,
        step_positions,
        sim_time_s,
        recording,
        warnings,
    })
}
