//! Carrying out discrete VLN actions with a walking robot, three ways:
//!
//! - `closed-loop` (default): each action moves a goal pose (x, y, heading) by 0.25 m or 15° — from the previous
//!   *goal*, so errors do not accumulate — and a P controller on the measured base pose drives the robot there, with
//!   minimum speeds (walking controllers have dead-bands) and a timeout. Done within 5 cm and 2°. This is how the
//!   LatentPilot real-robot client executes actions.
//! - `vlnpe`: VLN-PE's open-loop timing: a constant 1.0 m/s (FORWARD) or 1.047 rad/s (TURN) command for 0.25 s, then
//!   the next action, with nothing checking what was achieved.
//! - `flash`: the base is set exactly to the goal pose (roll and pitch zeroed, velocities zeroed): VLN-CE's ideal motion.

use serde::{Deserialize, Serialize};

use super::discrete_action::{ActionSizes, DiscreteAction};
use super::locomotion::VelocityCommand;
use crate::math::wrap_angle;
use crate::robot::RobotState;

/// How discrete actions are executed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExecutionMode {
    /// Drive to the goal pose on the measured pose.
    #[default]
    ClosedLoop,
    /// VLN-PE's constant command for a fixed time.
    Vlnpe,
    /// Teleport the base to the goal pose.
    Flash,
}

impl ExecutionMode {
    /// Name as used on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            ExecutionMode::ClosedLoop => "closed-loop",
            ExecutionMode::Vlnpe => "vlnpe",
            ExecutionMode::Flash => "flash",
        }
    }
}

/// Gains and limits of closed-loop execution.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClosedLoopConfig {
    /// Done when the position error is below this [m] (default 0.05).
    pub position_tolerance_m: f64,
    /// … and the heading error below this [deg] (default 2).
    pub yaw_tolerance_deg: f64,
    /// Forward speed per metre of error along the heading [1/s] (default 1.5).
    pub position_gain: f64,
    /// Lateral speed per metre of error across the heading [1/s] (default 0.5; low, because a trotting or stepping
    /// robot answers a lateral command slowly and a stiff loop makes it sway).
    pub lateral_gain: f64,
    /// Lateral gain used during FORWARD actions instead of `lateral_gain` [1/s] (default: unset, `lateral_gain`).
    /// A stepping robot that handles a lateral command badly while walking forward sets this to 0 and steers
    /// with `cross_track_yaw_gain`, while still closing lateral errors in place during TURN actions.
    pub forward_lateral_gain: Option<f64>,
    /// Largest forward speed commanded [m/s] (default 0.5).
    pub max_speed_m_s: f64,
    /// Smallest forward speed commanded while outside the tolerance [m/s] (default 0.12).
    pub min_speed_m_s: f64,
    /// Extra heading toward the goal line per metre of cross-track error while driving forward [rad/m]
    /// (default 0.0; robots that answer lateral commands poorly, like the H1, steer with this instead).
    pub cross_track_yaw_gain: f64,
    /// Largest lateral speed commanded [m/s] (default 0.1).
    pub max_lateral_m_s: f64,
    /// Largest change of the forward/lateral command [m/s²] (default 1.0): walking controllers fall on steps.
    pub max_accel_m_s2: f64,
    /// Largest change of the yaw-rate command [rad/s²] (default 2.0).
    pub max_yaw_accel_rad_s2: f64,
    /// Yaw rate per radian of heading error [1/s] (default 2.0).
    pub yaw_gain: f64,
    /// Largest yaw rate commanded [rad/s] (default 0.6).
    pub max_yaw_rate_rad_s: f64,
    /// Smallest yaw rate commanded while outside the tolerance [rad/s] (default 0.15).
    pub min_yaw_rate_rad_s: f64,
    /// The pose must stay within both tolerances this long before the action is done [s] (default 0.2); the P
    /// loop keeps closing the error meanwhile, so the action ends well inside the tolerance, not on its edge.
    pub settle_s: f64,
    /// An action that has not converged after this long ends as timed out [s] (default 8).
    pub timeout_s: f64,
    /// FORWARD only: done, without settling and whatever the heading error, as soon as the along-track error
    /// (goal minus position along the measured heading) is below `position_tolerance_m`, including a goal already
    /// passed (default false). Consecutive FORWARD actions then make one continuous walk instead of a stop (down
    /// to `min_speed_m_s`), a settle and a restart every 0.25 m; cross-track and heading errors are still closed
    /// while walking, and an overshoot is closed by the next action.
    pub pass_through_forward: bool,
    /// Stride filter on the measured position [s] (default 0.0: off, the raw base position is used). When > 0, the
    /// P law and the done checks use `mean(p over the last pose_filter_s) + (p(t) − p(t − pose_filter_s)) / 2`
    /// instead of p(t): a moving average with its constant-velocity lag added back, so steady walking is tracked
    /// without lag while a periodic sway whose period is `pose_filter_s` (a stepping biped's stride, two steps)
    /// cancels exactly. Without it a stepping robot's ±4 cm sway makes the loop chase its own sway (alternating
    /// forward/backward and lateral commands) and the 5 cm tolerance is met only by chance. The reported
    /// `ActionOutcome` errors always use the raw pose.
    pub pose_filter_s: f64,
    /// Forward and lateral speed per metre of position error while holding position during TURN actions [1/s]
    /// (default: unset, `position_gain` forward and `lateral_gain` lateral). A robot whose velocity lags its
    /// command (~0.5 s for a stepping biped) oscillates back and forth around the goal under a stiff hold; a soft
    /// one still closes a small error within the turn's settle.
    pub turn_position_gain: Option<f64>,
    /// With `pass_through_forward`: FORWARD is done once the along-track error minus this lead times the current
    /// forward command is below `position_tolerance_m` [s] (default 0.0: off). A robot whose velocity lags its
    /// command (~0.5 s for the stepping H1) coasts that far past the goal after the action ends; if a TURN follows,
    /// its position hold must then walk back against the coasting motion while turning, and the H1 swayed into roll
    /// falls. With the lead the robot coasts into the goal instead; a following FORWARD is unaffected (its goal is
    /// still 0.25 m further on, goals accumulate from the previous goal).
    pub pass_through_lead_s: f64,
}

impl Default for ClosedLoopConfig {
    fn default() -> Self {
        ClosedLoopConfig {
            position_tolerance_m: 0.05,
            yaw_tolerance_deg: 2.0,
            position_gain: 1.5,
            lateral_gain: 0.5,
            forward_lateral_gain: None,
            cross_track_yaw_gain: 0.0,
            max_speed_m_s: 0.5,
            min_speed_m_s: 0.12,
            max_lateral_m_s: 0.1,
            max_accel_m_s2: 1.0,
            max_yaw_accel_rad_s2: 2.0,
            yaw_gain: 2.0,
            max_yaw_rate_rad_s: 0.6,
            min_yaw_rate_rad_s: 0.15,
            settle_s: 0.2,
            timeout_s: 8.0,
            pass_through_forward: false,
            pose_filter_s: 0.0,
            turn_position_gain: None,
            pass_through_lead_s: 0.0,
        }
    }
}

/// VLN-PE's open-loop action timing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VlnpeConfig {
    /// FORWARD speed [m/s] (default 1.0: 0.25 m over 50 steps at 200 Hz).
    pub forward_speed_m_s: f64,
    /// TURN rate [rad/s] (default 1.047: 15° over 0.25 s).
    pub yaw_rate_rad_s: f64,
    /// How long each action's command is held [s] (default 0.25).
    pub duration_s: f64,
}

impl Default for VlnpeConfig {
    fn default() -> Self {
        VlnpeConfig {
            forward_speed_m_s: 1.0,
            yaw_rate_rad_s: 1.047,
            duration_s: 0.25,
        }
    }
}

/// Everything about executing actions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExecutorConfig {
    /// Execution mode (default closed-loop).
    pub mode: ExecutionMode,
    /// Action sizes.
    pub sizes: ActionSizes,
    /// Closed-loop gains.
    pub closed_loop: ClosedLoopConfig,
    /// VLN-PE timing.
    pub vlnpe: VlnpeConfig,
}

/// An unreadable or invalid `actions.toml`.
#[derive(Debug, thiserror::Error)]
#[error("invalid action configuration {path}: {message}")]
pub struct ExecutorConfigError {
    /// The file.
    pub path: std::path::PathBuf,
    /// What is wrong, with the key.
    pub message: String,
}

impl ExecutorConfig {
    /// File name of a robot's action-execution overrides, in its folder.
    pub const FILE_NAME: &'static str = "actions.toml";

    /// The robot's configuration: `robot_dir/actions.toml` if it exists (missing keys take the defaults), else the
    /// defaults.
    pub fn load_for_robot(
        robot_dir: &std::path::Path,
    ) -> Result<ExecutorConfig, ExecutorConfigError> {
        let path = robot_dir.join(Self::FILE_NAME);
        if !path.exists() {
            return Ok(ExecutorConfig::default());
        }
        let error = |message: String| ExecutorConfigError {
            path: path.clone(),
            message,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| error(e.to_string()))?;
        let config: ExecutorConfig = toml::from_str(&text).map_err(|e| error(e.to_string()))?;
        config.validate().map_err(error)?;
        Ok(config)
    }

    /// Checks that every gain, limit and duration is finite and in range.
    pub fn validate(&self) -> Result<(), String> {
        let c = &self.closed_loop;
        let positive = [
            ("sizes.forward_m", self.sizes.forward_m),
            ("sizes.turn_deg", self.sizes.turn_deg),
            ("closed_loop.position_tolerance_m", c.position_tolerance_m),
            ("closed_loop.yaw_tolerance_deg", c.yaw_tolerance_deg),
            ("closed_loop.max_speed_m_s", c.max_speed_m_s),
            ("closed_loop.max_yaw_rate_rad_s", c.max_yaw_rate_rad_s),
            ("closed_loop.max_accel_m_s2", c.max_accel_m_s2),
            ("closed_loop.max_yaw_accel_rad_s2", c.max_yaw_accel_rad_s2),
            ("closed_loop.timeout_s", c.timeout_s),
            ("vlnpe.duration_s", self.vlnpe.duration_s),
        ];
        let non_negative = [
            ("closed_loop.position_gain", c.position_gain),
            ("closed_loop.lateral_gain", c.lateral_gain),
            ("closed_loop.cross_track_yaw_gain", c.cross_track_yaw_gain),
            ("closed_loop.max_lateral_m_s", c.max_lateral_m_s),
            ("closed_loop.min_speed_m_s", c.min_speed_m_s),
            ("closed_loop.yaw_gain", c.yaw_gain),
            ("closed_loop.min_yaw_rate_rad_s", c.min_yaw_rate_rad_s),
            ("closed_loop.settle_s", c.settle_s),
            ("closed_loop.pose_filter_s", c.pose_filter_s),
            ("closed_loop.pass_through_lead_s", c.pass_through_lead_s),
            ("vlnpe.forward_speed_m_s", self.vlnpe.forward_speed_m_s),
            ("vlnpe.yaw_rate_rad_s", self.vlnpe.yaw_rate_rad_s),
        ];
        for (key, gain) in [
            ("forward_lateral_gain", c.forward_lateral_gain),
            ("turn_position_gain", c.turn_position_gain),
        ] {
            if let Some(gain) = gain {
                if !(gain.is_finite() && gain >= 0.0) {
                    return Err(format!(
                        "`closed_loop.{key}` = {gain} must be a finite number >= 0"
                    ));
                }
            }
        }
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("`{key}` = {value} must be a finite number > 0"));
            }
        }
        for (key, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("`{key}` = {value} must be a finite number >= 0"));
            }
        }
        if c.min_speed_m_s > c.max_speed_m_s || c.min_yaw_rate_rad_s > c.max_yaw_rate_rad_s {
            return Err("minimum speeds must not exceed the maximum speeds".into());
        }
        Ok(())
    }
}

/// A planar pose: position [m] and heading [rad] (the goal's heading is unwrapped).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// x [m].
    pub x: f64,
    /// y [m].
    pub y: f64,
    /// Heading about world z [rad].
    pub yaw: f64,
}

impl Pose2 {
    /// The measured planar pose of the base.
    pub fn of_base(state: &RobotState) -> Pose2 {
        let p = state.base_pos();
        Pose2 {
            x: p.x,
            y: p.y,
            yaw: state.base_yaw(),
        }
    }

    /// This pose moved by `forward` along its heading and turned by `turn`.
    pub fn moved(self, forward: f64, turn: f64) -> Pose2 {
        Pose2 {
            x: self.x + forward * self.yaw.cos(),
            y: self.y + forward * self.yaw.sin(),
            yaw: self.yaw + turn,
        }
    }
}

/// How an action ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ActionOutcome {
    /// The action.
    pub action: DiscreteAction,
    /// Sim time it took [s].
    pub duration_s: f64,
    /// Closed loop only: it did not converge within the timeout.
    pub timed_out: bool,
    /// Distance from the measured base position to the goal at the end [m].
    pub position_error_m: f64,
    /// Heading error at the end [deg].
    pub yaw_error_deg: f64,
}

/// What the executor wants this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExecutorStep {
    /// Walk with this command.
    Drive(VelocityCommand),
    /// Put the base exactly at this pose (flash mode); the action is then done.
    Teleport(Pose2),
    /// The current action finished.
    Done(ActionOutcome),
}

#[derive(Clone, Copy, Debug)]
struct Active {
    action: DiscreteAction,
    started_at: f64,
    /// Sim time since which the pose has been within tolerance (closed loop).
    settled_since: Option<f64>,
}

/// Turns discrete actions into velocity commands (or teleports) tick by tick.
#[derive(Clone, Debug)]
pub struct ActionExecutor {
    config: ExecutorConfig,
    goal: Pose2,
    active: Option<Active>,
    /// Last closed-loop command and its sim time, for the acceleration limits (carried across actions).
    last_command: VelocityCommand,
    last_time: Option<f64>,
    /// Recent measured positions (sim time, x, y) for `pose_filter_s`, oldest first.
    history: std::collections::VecDeque<(f64, f64, f64)>,
}

fn with_minimum(value: f64, minimum: f64, maximum: f64) -> f64 {
    value.signum() * value.abs().clamp(minimum, maximum)
}

impl ActionExecutor {
    /// An executor with the goal at the origin; call [`ActionExecutor::reset`] before the first action.
    pub fn new(config: ExecutorConfig) -> ActionExecutor {
        ActionExecutor {
            config,
            goal: Pose2::default(),
            active: None,
            last_command: VelocityCommand::ZERO,
            last_time: None,
            history: std::collections::VecDeque::new(),
        }
    }

    /// The measured pose with the stride filter of `pose_filter_s` applied to its position (the raw pose when off).
    fn filtered_pose(&mut self, state: &RobotState) -> Pose2 {
        let here = Pose2::of_base(state);
        let window = self.config.closed_loop.pose_filter_s;
        if window <= 0.0 {
            return here;
        }
        if self.history.back().is_some_and(|&(t, _, _)| state.time < t) {
            self.history.clear();
        }
        self.history.push_back((state.time, here.x, here.y));
        // Keep one sample at or before the start of the window.
        while self.history.len() > 1 && self.history[1].0 <= state.time - window + 1e-9 {
            self.history.pop_front();
        }
        let n = self.history.len() as f64;
        let (sx, sy) = self
            .history
            .iter()
            .fold((0.0, 0.0), |(sx, sy), &(_, x, y)| (sx + x, sy + y));
        let &(_, x0, y0) = self
            .history
            .front()
            .unwrap_or(&(state.time, here.x, here.y));
        Pose2 {
            x: sx / n + 0.5 * (here.x - x0),
            y: sy / n + 0.5 * (here.y - y0),
            yaw: here.yaw,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ExecutorConfig {
        &self.config
    }

    /// Puts the goal at the measured pose (episode start) and drops any action in progress.
    pub fn reset(&mut self, state: &RobotState) {
        self.goal = Pose2::of_base(state);
        self.active = None;
        self.last_command = VelocityCommand::ZERO;
        self.last_time = None;
        self.history.clear();
    }

    /// Limits how fast the closed-loop command changes.
    fn ramp(&mut self, target: VelocityCommand, time: f64) -> VelocityCommand {
        let c = &self.config.closed_loop;
        let dt = self.last_time.map_or(0.0, |t| (time - t).max(0.0));
        let step = |from: f64, to: f64, rate: f64| from + (to - from).clamp(-rate * dt, rate * dt);
        let command = VelocityCommand {
            vx: step(self.last_command.vx, target.vx, c.max_accel_m_s2),
            vy: step(self.last_command.vy, target.vy, c.max_accel_m_s2),
            wz: step(self.last_command.wz, target.wz, c.max_yaw_accel_rad_s2),
        };
        self.last_command = command;
        self.last_time = Some(time);
        command
    }

    /// The current goal pose.
    pub fn goal(&self) -> Pose2 {
        self.goal
    }

    /// Whether an action is in progress.
    pub fn busy(&self) -> bool {
        self.active.is_some()
    }

    /// Starts `action`: moves the goal and returns the first step.
    pub fn begin(&mut self, action: DiscreteAction, state: &RobotState) -> ExecutorStep {
        let (forward, turn) = action.displacement(&self.config.sizes);
        self.goal = self.goal.moved(forward, turn);
        self.active = Some(Active {
            action,
            started_at: state.time,
            settled_since: None,
        });
        if self.config.mode == ExecutionMode::Flash && action != DiscreteAction::Stop {
            return ExecutorStep::Teleport(self.goal);
        }
        self.tick(state)
    }

    fn outcome(&self, active: Active, state: &RobotState, timed_out: bool) -> ActionOutcome {
        let here = Pose2::of_base(state);
        ActionOutcome {
            action: active.action,
            duration_s: state.time - active.started_at,
            timed_out,
            position_error_m: (self.goal.x - here.x).hypot(self.goal.y - here.y),
            yaw_error_deg: wrap_angle(self.goal.yaw - here.yaw).to_degrees(),
        }
    }

    /// The step for this control tick of the action in progress (`Done` if there is none).
    pub fn tick(&mut self, state: &RobotState) -> ExecutorStep {
        let Some(active) = self.active else {
            return ExecutorStep::Done(ActionOutcome {
                action: DiscreteAction::Stop,
                duration_s: 0.0,
                timed_out: false,
                position_error_m: 0.0,
                yaw_error_deg: 0.0,
            });
        };
        let elapsed = state.time - active.started_at;
        let finish = |this: &mut Self, timed_out: bool| {
            this.active = None;
            ExecutorStep::Done(this.outcome(active, state, timed_out))
        };
        if active.action == DiscreteAction::Stop {
            return finish(self, false);
        }
        match self.config.mode {
            ExecutionMode::Flash => finish(self, false),
            ExecutionMode::Vlnpe => {
                let c = &self.config.vlnpe;
                // Half a tick of slack so a duration that is a whole number of ticks is not one tick long.
                if elapsed >= c.duration_s - 1e-9 {
                    return finish(self, false);
                }
                let command = match active.action {
                    DiscreteAction::Forward => VelocityCommand {
                        vx: c.forward_speed_m_s,
                        ..VelocityCommand::ZERO
                    },
                    DiscreteAction::TurnLeft => VelocityCommand {
                        wz: c.yaw_rate_rad_s,
                        ..VelocityCommand::ZERO
                    },
                    DiscreteAction::TurnRight => VelocityCommand {
                        wz: -c.yaw_rate_rad_s,
                        ..VelocityCommand::ZERO
                    },
                    DiscreteAction::Stop => VelocityCommand::ZERO,
                };
                ExecutorStep::Drive(command)
            }
            ExecutionMode::ClosedLoop => {
                let c = self.config.closed_loop;
                let here = self.filtered_pose(state);
                let (dx_world, dy_world) = (self.goal.x - here.x, self.goal.y - here.y);
                let (s, co) = here.yaw.sin_cos();
                let along = co * dx_world + s * dy_world;
                let across = -s * dx_world + co * dy_world;
                let yaw_error = wrap_angle(self.goal.yaw - here.yaw);
                if c.pass_through_forward
                    && active.action == DiscreteAction::Forward
                    && along - c.pass_through_lead_s * self.last_command.vx.max(0.0)
                        < c.position_tolerance_m
                {
                    return finish(self, false);
                }
                let position_ok = along.hypot(across) < c.position_tolerance_m;
                let yaw_ok = yaw_error.abs() < c.yaw_tolerance_deg.to_radians();
                if position_ok && yaw_ok {
                    let since = match self.active.as_mut() {
                        Some(a) => *a.settled_since.get_or_insert(state.time),
                        None => state.time,
                    };
                    if state.time - since >= c.settle_s - 1e-9 {
                        return finish(self, false);
                    }
                } else if let Some(a) = self.active.as_mut() {
                    a.settled_since = None;
                }
                if elapsed >= c.timeout_s {
                    return finish(self, true);
                }
                // The minimum speed beats walking dead-bands on FORWARD; during a TURN it would make the robot chase
                // its own sway back and forth, so position is held with the plain P law there.
                let turn_gain = match active.action {
                    DiscreteAction::Forward => None,
                    _ => c.turn_position_gain,
                };
                let vx = if active.action != DiscreteAction::Forward {
                    (turn_gain.unwrap_or(c.position_gain) * along)
                        .clamp(-c.max_speed_m_s, c.max_speed_m_s)
                } else if along.abs() > 0.5 * c.position_tolerance_m {
                    with_minimum(c.position_gain * along, c.min_speed_m_s, c.max_speed_m_s)
                } else {
                    0.0
                };
                let lateral_gain = match (active.action, c.forward_lateral_gain) {
                    (DiscreteAction::Forward, Some(gain)) => gain,
                    _ => turn_gain.unwrap_or(c.lateral_gain),
                };
                let vy = (lateral_gain * across).clamp(-c.max_lateral_m_s, c.max_lateral_m_s);
                // Steer toward the goal line while driving forward (at most 15° off the goal heading).
                let steer = if vx > 0.0 {
                    (c.cross_track_yaw_gain * across).clamp(-0.26, 0.26)
                } else {
                    0.0
                };
                let yaw_error = yaw_error + steer;
                let wz = if yaw_ok {
                    c.yaw_gain * yaw_error
                } else {
                    with_minimum(
                        c.yaw_gain * yaw_error,
                        c.min_yaw_rate_rad_s,
                        c.max_yaw_rate_rad_s,
                    )
                };
                ExecutorStep::Drive(self.ramp(VelocityCommand { vx, vy, wz }, state.time))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn state_at(x: f64, y: f64, yaw: f64, time: f64) -> RobotState {
        let mut s = RobotState::zeros(0, 0);
        s.world_from_base = Isometry3::from_parts(
            Translation3::new(x, y, 0.3),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        );
        s.time = time;
        s
    }

    #[test]
    fn goals_accumulate_from_the_previous_goal_not_the_measured_pose() {
        let mut executor = ActionExecutor::new(ExecutorConfig::default());
        executor.reset(&state_at(0.0, 0.0, 0.0, 0.0));
        executor.begin(DiscreteAction::Forward, &state_at(0.0, 0.0, 0.0, 0.0));
        // The robot overshoots to 0.27 m: within tolerance, so after the settle time the action ends.
        assert!(matches!(
            executor.tick(&state_at(0.27, 0.0, 0.0, 1.0)),
            ExecutorStep::Drive(_)
        ));
        assert!(matches!(
            executor.tick(&state_at(0.27, 0.0, 0.0, 1.2)),
            ExecutorStep::Done(_)
        ));
        executor.begin(DiscreteAction::TurnLeft, &state_at(0.27, 0.0, 0.0, 1.2));
        let goal = executor.goal();
        assert!((goal.x - 0.25).abs() < 1e-12 && (goal.yaw - 15f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn closed_loop_drives_toward_the_goal_with_minimum_speeds_and_ramps() {
        let mut executor = ActionExecutor::new(ExecutorConfig::default());
        let start = state_at(1.0, 2.0, std::f64::consts::FRAC_PI_2, 0.0);
        executor.reset(&start);
        // The first tick starts from rest: the acceleration limit holds the command at zero.
        let ExecutorStep::Drive(cmd) = executor.begin(DiscreteAction::Forward, &start) else {
            panic!()
        };
        assert_eq!(cmd, VelocityCommand::ZERO);
        // 1 s later the ramp allows 1 m/s, so the P law's 1.5 × 0.25 m passes unchanged.
        let later = state_at(1.0, 2.0, std::f64::consts::FRAC_PI_2, 1.0);
        let ExecutorStep::Drive(cmd) = executor.tick(&later) else {
            panic!()
        };
        assert!(
            (cmd.vx - 0.375).abs() < 1e-9 && cmd.vy.abs() < 1e-9 && cmd.wz.abs() < 1e-9,
            "{cmd:?}"
        );
        // Nearly there: speed is held at the minimum (reached within the ramp's 0.5 m/s in 0.5 s).
        let near = state_at(1.0, 2.18, std::f64::consts::FRAC_PI_2, 1.5);
        let ExecutorStep::Drive(cmd) = executor.tick(&near) else {
            panic!()
        };
        assert!((cmd.vx - 0.12).abs() < 1e-9, "{cmd:?}");
        // Ramp: 10 ms later and 0.1 m further back, the command may rise by only 0.01 m/s.
        let back = state_at(1.0, 2.08, std::f64::consts::FRAC_PI_2, 1.51);
        let ExecutorStep::Drive(cmd) = executor.tick(&back) else {
            panic!()
        };
        assert!((cmd.vx - 0.13).abs() < 1e-9, "{cmd:?}");
        // A turn that has 3° left to go still turns at the minimum rate.
        let mut executor = ActionExecutor::new(ExecutorConfig::default());
        executor.reset(&start);
        executor.begin(DiscreteAction::TurnRight, &start);
        let almost = state_at(
            1.0,
            2.0,
            std::f64::consts::FRAC_PI_2 - 12f64.to_radians(),
            0.5,
        );
        let ExecutorStep::Drive(cmd) = executor.tick(&almost) else {
            panic!()
        };
        assert!((cmd.wz + 0.15).abs() < 1e-9, "{cmd:?}");
    }

    #[test]
    fn pose_filter_cancels_a_stride_periodic_sway_but_tracks_steady_motion() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.pose_filter_s = 0.8;
        let mut executor = ActionExecutor::new(config);
        // Walking at 0.3 m/s along x with a ±4 cm lateral sway of period 0.8 s, sampled at 250 Hz.
        let pose_at = |t: f64| (0.3 * t, 0.04 * (std::f64::consts::TAU * t / 0.8).sin());
        executor.reset(&state_at(0.0, 0.0, 0.0, 0.0));
        let mut filtered = Pose2::default();
        for k in 0..=500 {
            let t = k as f64 * 0.004;
            let (x, y) = pose_at(t);
            filtered = executor.filtered_pose(&state_at(x, y, 0.0, t));
        }
        let (x, y) = pose_at(2.0);
        assert!((filtered.x - x).abs() < 2e-3, "{filtered:?} vs x {x}");
        assert!(filtered.y.abs() < 2e-3 && y.abs() < 1e-9, "{filtered:?}");
        // Off by default: the raw pose.
        let mut raw = ActionExecutor::new(ExecutorConfig::default());
        assert_eq!(
            raw.filtered_pose(&state_at(0.1, 0.04, 0.2, 1.0)),
            Pose2 {
                x: 0.1,
                y: 0.04,
                yaw: 0.2
            }
        );
    }

    #[test]
    fn turn_position_gain_softens_the_position_hold_of_turns_only() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.turn_position_gain = Some(0.5);
        config.closed_loop.max_accel_m_s2 = 100.0;
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let mut executor = ActionExecutor::new(config);
        executor.reset(&start);
        executor.begin(DiscreteAction::TurnLeft, &start);
        // 0.1 m behind and 0.1 m to the right of the goal, 1 s later.
        let ExecutorStep::Drive(cmd) = executor.tick(&state_at(-0.1, -0.1, 0.0, 1.0)) else {
            panic!()
        };
        assert!(
            (cmd.vx - 0.05).abs() < 1e-9 && (cmd.vy - 0.05).abs() < 1e-9,
            "{cmd:?}"
        );
        // FORWARD keeps `position_gain`.
        let mut executor = ActionExecutor::new(config);
        executor.reset(&start);
        executor.begin(DiscreteAction::Forward, &start);
        let ExecutorStep::Drive(cmd) = executor.tick(&state_at(0.0, 0.0, 0.0, 1.0)) else {
            panic!()
        };
        assert!((cmd.vx - 0.375).abs() < 1e-9, "{cmd:?}");
        let mut bad = ExecutorConfig::default();
        bad.closed_loop.turn_position_gain = Some(-1.0);
        assert!(bad.validate().is_err());
        bad.closed_loop.turn_position_gain = None;
        bad.closed_loop.pose_filter_s = f64::NAN;
        assert!(bad.validate().is_err());
    }

    #[test]
    fn pass_through_lead_ends_forward_early_by_the_commanded_speed() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.pass_through_forward = true;
        config.closed_loop.max_accel_m_s2 = 100.0;
        config.closed_loop.max_speed_m_s = 0.3;
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let run = |lead: f64| {
            let mut config = config;
            config.closed_loop.pass_through_lead_s = lead;
            let mut executor = ActionExecutor::new(config);
            executor.reset(&start);
            executor.begin(DiscreteAction::Forward, &start);
            // Commanded 0.3 m/s on the first tick; 0.1 m short of the goal 1 s later.
            assert!(matches!(
                executor.tick(&state_at(0.0, 0.0, 0.0, 0.01)),
                ExecutorStep::Drive(_)
            ));
            executor.tick(&state_at(0.15, 0.0, 0.0, 1.0))
        };
        // Off (default): 0.1 m along-track error keeps driving.
        assert!(matches!(run(0.0), ExecutorStep::Drive(_)));
        // 0.5 s × 0.3 m/s = 0.15 m lead: done.
        let ExecutorStep::Done(outcome) = run(0.5) else {
            panic!()
        };
        assert!(!outcome.timed_out && (outcome.position_error_m - 0.1).abs() < 1e-9);
        let mut bad = ExecutorConfig::default();
        bad.closed_loop.pass_through_lead_s = -0.1;
        assert!(bad.validate().is_err());
    }

    #[test]
    fn closed_loop_times_out() {
        let config = ExecutorConfig::default();
        let mut executor = ActionExecutor::new(config);
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        executor.reset(&start);
        executor.begin(DiscreteAction::Forward, &start);
        let ExecutorStep::Done(outcome) = executor.tick(&state_at(0.0, 0.0, 0.0, 8.0)) else {
            panic!()
        };
        assert!(outcome.timed_out && (outcome.position_error_m - 0.25).abs() < 1e-12);
    }

    #[test]
    fn vlnpe_holds_a_constant_command_for_a_quarter_second() {
        let mut executor = ActionExecutor::new(ExecutorConfig {
            mode: ExecutionMode::Vlnpe,
            ..ExecutorConfig::default()
        });
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        executor.reset(&start);
        let ExecutorStep::Drive(cmd) = executor.begin(DiscreteAction::TurnLeft, &start) else {
            panic!()
        };
        assert_eq!(cmd.wz, 1.047);
        assert!(matches!(
            executor.tick(&state_at(0.0, 0.0, 0.0, 0.248)),
            ExecutorStep::Drive(_)
        ));
        assert!(matches!(
            executor.tick(&state_at(0.0, 0.0, 0.0, 0.25)),
            ExecutorStep::Done(_)
        ));
    }

    #[test]
    fn flash_teleports_to_the_moved_goal() {
        let mut executor = ActionExecutor::new(ExecutorConfig {
            mode: ExecutionMode::Flash,
            ..ExecutorConfig::default()
        });
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        executor.reset(&start);
        let ExecutorStep::Teleport(pose) = executor.begin(DiscreteAction::Forward, &start) else {
            panic!()
        };
        assert!((pose.x - 0.25).abs() < 1e-12 && pose.y.abs() < 1e-12);
    }
}
