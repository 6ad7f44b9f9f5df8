//! One episode: a fresh sim with the robot at the episode's start pose, the policy deciding from the measured
//! pose, each action executed physically (or teleported, in flash), and both metric variants at the end.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use nalgebra::Point3;

use super::results::{EpisodeRow, FinishedEpisode};
use crate::control::{DiscreteAction, ExecutionMode, Pose2};
use crate::episodes::{Episode, RecordId};
use crate::log::{EpisodeLog, EpisodeLogMeta};
use crate::metrics::{EpisodeMetrics, EpisodeTrace, GeodesicDistance, MetricsConfig};
use crate::paths::ProjectPaths;
use crate::policy::{EpisodeContext, Observation, Policy};
use crate::recorder::{EpisodeRecorder, RecordConfig};
use crate::robot::RobotState;
use crate::safety::TerminationReason;
use crate::session::SessionOptions;
use crate::walker::{Walker, WalkerOptions};

/// What the runner needs besides the episode.
pub struct EpisodeSetup<'a> {
    /// Project locations.
    pub paths: &'a ProjectPaths,
    /// Robot name.
    pub robot: &'a str,
    /// Execution mode.
    pub mode: ExecutionMode,
    /// Resolved MJCF of the episode's scene.
    pub scene: &'a std::path::Path,
    /// The policy (reset here).
    pub policy: &'a mut dyn Policy,
    /// Geodesic distances for the VLN-CE metrics.
    pub geodesic: &'a dyn GeodesicDistance,
    /// Success radius and nDTW threshold.
    pub metrics: &'a MetricsConfig,
    /// Action cap (VLN-CE: 500).
    pub max_actions: usize,
    /// Index of the episode in its file.
    pub index: usize,
    /// Write an MCAP log of the episode.
    pub record: Option<&'a RecordSetup>,
    /// This episode's noise (None: the robot and its sensors as modelled).
    pub noise: Option<crate::noise::EpisodeNoise>,
    /// How the two processes wait (None: the session default, hybrid).
    pub wait: Option<crate::bridge::WaitStrategy>,
}

/// Where and how episodes are logged.
#[derive(Clone, Debug)]
pub struct RecordSetup {
    /// What to record.
    pub config: RecordConfig,
    /// Folder of the per-episode files (`<run>/mcap`).
    pub dir: PathBuf,
    /// Fields every file's `episode` metadata record carries (robot, exec, policy, seed, …).
    pub meta: EpisodeLogMeta,
}

impl RecordSetup {
    /// The log file of `episode_id`: its characters outside `[A-Za-z0-9._-]` become `_`.
    pub fn path_for(&self, episode_id: &str) -> PathBuf {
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
        self.dir.join(format!("episode_{name}.mcap"))
    }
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

fn id_text(id: &RecordId) -> String {
    match id {
        RecordId::Int(v) => v.to_string(),
        RecordId::Str(s) => s.clone(),
    }
}

/// Runs `episode`; a sim or policy failure ends it as `error` with the text, never as a panic.
pub fn run_episode(setup: EpisodeSetup<'_>, episode: &Episode) -> FinishedEpisode {
    let wall = Instant::now();
    let floor_z = episode.start_position().z;
    let on_floor = |p: nalgebra::Vector3<f64>| Point3::new(p.x, p.y, floor_z);
    let mut step_positions = Vec::new();
    let mut action_positions = Vec::new();
    let mut actions = 0usize;
    let mut stop_called = false;
    let mut sim_time = 0.0;
    let mut control_ticks = 0usize;
    let mut mujoco_version = String::new();
    let mut recording: Option<(EpisodeRecorder, RobotState)> = None;
    let termination = (|| -> Result<TerminationReason, String> {
        let mut options = WalkerOptions::new(setup.robot);
        options.mode = setup.mode;
        options.noise = setup.noise;
        options.session = SessionOptions {
            scene: setup.scene.to_string_lossy().into_owned(),
            base_xy_yaw: [
                episode.start_position().x,
                episode.start_position().y,
                episode.start_yaw(),
            ],
            camera: setup.record.and_then(|r| r.config.camera.clone()),
            ..SessionOptions::new(setup.robot)
        };
        if let Some(wait) = setup.wait {
            options.session.wait = wait;
        }
        let mut walker = Walker::start(setup.paths, &options).map_err(|e| e.to_string())?;
        mujoco_version = walker.session().robot.model.mujoco_version.clone();
        let t0 = walker.state().time;
        if let Some(record) = setup.record {
            let meta = EpisodeLogMeta {
                episode_id: episode.id().to_string(),
                scene_id: episode.scene_id().to_string(),
                instruction: episode.instruction_text().to_string(),
                ..record.meta.clone()
            };
            let path = record.path_for(episode.id());
            let log = EpisodeLog::create(&path, &meta, &record.config.log)
                .map_err(|e| format!("MCAP log {}: {e}", path.display()))?;
            let names = walker
                .session()
                .robot
                .joints
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect();
            // Each episode has its own sim, whose clock starts with the episode: log on that clock, so log times and the
            // times in the detectors' messages agree (the warm-up before `t0` is simply not logged).
            let mut recorder = EpisodeRecorder::new(log, record.config.clone(), names, 0.0);
            recorder
                .episode_start(
                    episode.reference_path(),
                    episode.goal_position(),
                    episode.instruction_text(),
                )
                .map_err(|e| format!("MCAP log: {e}"))?;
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
            .map_err(|e| e.to_string())?;
        action_positions.push(on_floor(walker.state().base_pos()));
        let reason = 'episode: loop {
            walker.record_decision_frame().map_err(|e| e.to_string())?;
            let observation = Observation {
                pose: Pose2::of_base(walker.state()),
                step: actions,
                time_s: walker.state().time - t0,
            };
            let chunk = setup.policy.act(&observation).map_err(|e| e.to_string())?;
            if chunk.is_empty() {
                return Err(format!(
                    "policy `{}` returned no action",
                    setup.policy.name()
                ));
            }
            for action in chunk {
                if action == DiscreteAction::Stop {
                    stop_called = true;
                    break 'episode TerminationReason::Stop;
                }
                if actions >= setup.max_actions {
                    break 'episode TerminationReason::MaxSteps;
                }
                let run = walker.act(action).map_err(|e| e.to_string())?;
                actions += 1;
                action_positions.push(on_floor(walker.state().base_pos()));
                if let Some(termination) = run.termination {
                    break 'episode TerminationReason::from(termination);
                }
            }
        };
        sim_time = walker.state().time - t0;
        step_positions = walker
            .trajectory()
            .iter()
            .map(|p| on_floor(p.coords))
            .collect();
        control_ticks = walker.trajectory().len().saturating_sub(1);
        if let Some(recorder) = walker.take_recorder() {
            recording = Some((recorder, walker.state().clone()));
        }
        walker.close().map_err(|e| e.to_string())?;
        Ok(reason)
    })()
    .unwrap_or_else(TerminationReason::Error);
    if step_positions.is_empty() {
        step_positions = action_positions.clone();
    }
    if step_positions.is_empty() {
        step_positions.push(episode.start_position());
        action_positions.push(episode.start_position());
    }
    let trace = EpisodeTrace {
        episode_id: episode.id().to_string(),
        step_positions,
        action_positions,
        num_actions: actions,
        stop_called,
        termination: termination.clone(),
        reference_path: episode.reference_path().to_vec(),
        goal_position: episode.goal_position(),
        start_geodesic_distance_m: episode.geodesic_distance(),
    };
    let mut metrics = match EpisodeMetrics::evaluate(&trace, setup.geodesic, setup.metrics) {
        Ok(metrics) => metrics,
        // A trace the metrics refuse (e.g. a diverged sim's NaN positions): an `error` episode with zero metrics.
        Err(e) => EpisodeMetrics {
            episode_id: trace.episode_id.clone(),
            termination: TerminationReason::Error(format!("{termination}; metrics: {e}")),
            vln_ce: Default::default(),
            vln_pe: Default::default(),
        },
    };
    if let Some((recorder, final_state)) = recording {
        // A log that cannot be completed is a failed artifact of this episode: say so in its result.
        if let Err(e) = recorder.finish(
            &final_state,
            &metrics.termination,
            &metrics_record(&metrics),
        ) {
            metrics.termination = TerminationReason::Error(format!(
                "{}; MCAP log could not be finished: {e}",
                metrics.termination
            ));
        }
    }
    FinishedEpisode {
        row: EpisodeRow {
            episode_id: episode.id().to_string(),
            trajectory_id: id_text(episode.trajectory_id()),
            scene_id: episode.scene_id().to_string(),
            termination: metrics.termination.as_str().to_string(),
            termination_detail: metrics.termination.to_string(),
            actions,
            control_ticks,
            sim_time_s: sim_time,
            wall_time_s: wall.elapsed().as_secs_f64(),
            mujoco_version,
        },
        metrics,
    }
}
