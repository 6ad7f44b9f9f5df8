//! One episode: a fresh sim with the robot at the episode's start pose, the policy deciding from the measured
//! pose, each action executed physically (or teleported, in flash), and both metric variants at the end.

use std::time::Instant;

use nalgebra::Point3;

use super::results::{EpisodeRow, FinishedEpisode};
use crate::control::{DiscreteAction, ExecutionMode, Pose2};
use crate::episodes::{Episode, RecordId};
use crate::metrics::{EpisodeMetrics, EpisodeTrace, GeodesicDistance, MetricsConfig};
use crate::paths::ProjectPaths;
use crate::policy::{EpisodeContext, Observation, Policy};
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
    /// This episode's noise (None: the robot and its sensors as modelled).
    pub noise: Option<crate::noise::EpisodeNoise>,
    /// How the two processes wait (None: the session default, hybrid).
    pub wait: Option<crate::bridge::WaitStrategy>,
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
            ..SessionOptions::new(setup.robot)
        };
        if let Some(wait) = setup.wait {
            options.session.wait = wait;
        }
        let mut walker = Walker::start(setup.paths, &options).map_err(|e| e.to_string())?;
        mujoco_version = walker.session().robot.model.mujoco_version.clone();
        let t0 = walker.state().time;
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
    let metrics = match EpisodeMetrics::evaluate(&trace, setup.geodesic, setup.metrics) {
        Ok(metrics) => metrics,
        // A trace the metrics refuse (e.g. a diverged sim's NaN positions): an `error` episode with zero metrics.
        Err(e) => EpisodeMetrics {
            episode_id: trace.episode_id.clone(),
            termination: TerminationReason::Error(format!("{termination}; metrics: {e}")),
            vln_ce: Default::default(),
            vln_pe: Default::default(),
        },
    };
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
