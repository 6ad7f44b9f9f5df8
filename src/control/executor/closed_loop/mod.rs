//! Closed-loop execution (the default): a P controller on the measured base pose drives the robot to the goal
//! pose, with minimum speeds (walking controllers have dead-bands), acceleration limits and a timeout. Done within
//! 5 cm and 2° held for the settle time. This is how the LatentPilot real-robot client executes actions.

pub mod config;
pub mod stride_filter;

pub use config::{BipedConfig, ClosedLoopConfig};
pub use stride_filter::StrideFilter;

use super::pose2::Pose2;
use super::step::Progress;
use super::TIME_EPSILON_S;
use crate::control::{CommandRamp, DiscreteAction, VelocityCommand};
use crate::math::wrap_angle;
use crate::robot::RobotState;

/// Within this fraction of `position_tolerance_m` along the heading, FORWARD commands no forward speed instead of
/// at least `min_speed_m_s`, which would carry the robot past a goal it has as good as reached.
const FORWARD_HOLD_FRACTION: f64 = 0.5;

/// Largest extra heading toward the goal line while driving forward [rad]: 14.9°, just under one 15° TURN. Kept
/// at the value it was tuned with: exactly 15° (`sizes.turn_deg`) makes the H1's steer saturate differently in
/// demo episode 9 and changes its trajectory.
const MAX_CROSS_TRACK_STEER_RAD: f64 = 0.26;

/// `value` with its magnitude clamped into [`minimum`, `maximum`], keeping its sign.
fn with_minimum(value: f64, minimum: f64, maximum: f64) -> f64 {
    value.signum() * value.abs().clamp(minimum, maximum)
}

/// The closed-loop law and what it carries from tick to tick.
#[derive(Clone, Debug)]
pub(super) struct ClosedLoop {
    config: ClosedLoopConfig,
    filter: StrideFilter,
    /// The acceleration limits, carried across actions.
    ramp: CommandRamp,
    /// Sim time of the last ramped command.
    last_time: Option<f64>,
    /// Sim time since which the pose has been within both tolerances (this action).
    settled_since: Option<f64>,
}

impl ClosedLoop {
    /// The law for `config`.
    pub(super) fn new(config: ClosedLoopConfig) -> ClosedLoop {
        ClosedLoop {
            config,
            filter: StrideFilter::new(config.biped.stride_filter_s),
            ramp: CommandRamp::new(config.max_accel_m_s2, config.max_yaw_accel_rad_s2),
            last_time: None,
            settled_since: None,
        }
    }

    /// Episode start: the command at rest, the filter empty.
    pub(super) fn reset(&mut self) {
        self.ramp.reset();
        self.last_time = None;
        self.filter.reset();
        self.settled_since = None;
    }

    /// A new action starts (the ramp and the filter carry on).
    pub(super) fn begin(&mut self) {
        self.settled_since = None;
    }

    /// This tick of `action` (not STOP), `elapsed` [s] after it began, toward `goal`.
    pub(super) fn tick(
        &mut self,
        action: DiscreteAction,
        goal: Pose2,
        elapsed: f64,
        state: &RobotState,
    ) -> Progress {
        let c = self.config;
        let b = c.biped;
        let measured = Pose2::of_base(state);
        let (x, y) = self.filter.filter(state.time, measured.x, measured.y);
        let here = Pose2 { x, y, ..measured };
        let (along, across) = here.offset_in_heading_frame(goal.x, goal.y);
        let yaw_error = wrap_angle(goal.yaw - here.yaw);
        if b.pass_through_forward
            && action == DiscreteAction::Forward
            && along - b.pass_through_lead_s * self.ramp.current().vx.max(0.0)
                < c.position_tolerance_m
        {
            return Progress::Finished { timed_out: false };
        }
        let is_turn = action != DiscreteAction::Forward;
        let position_ok =
            along.hypot(across) < c.position_tolerance_m || (is_turn && b.turn_done_on_yaw);
        let yaw_ok = yaw_error.abs() < c.yaw_tolerance_deg.to_radians();
        if position_ok && yaw_ok {
            let since = *self.settled_since.get_or_insert(state.time);
            if state.time - since >= c.settle_s - TIME_EPSILON_S {
                return Progress::Finished { timed_out: false };
            }
        } else {
            self.settled_since = None;
        }
        if elapsed >= c.timeout_s {
            return Progress::Finished { timed_out: true };
        }
        // The minimum speed beats walking dead-bands on FORWARD; during a TURN it would make the robot chase its
        // own sway back and forth, so position is held with the plain P law there.
        let turn_gain = match action {
            DiscreteAction::Forward => None,
            _ => b.turn_position_gain,
        };
        let vx = if action != DiscreteAction::Forward {
            (turn_gain.unwrap_or(c.position_gain) * along).clamp(-c.max_speed_m_s, c.max_speed_m_s)
        } else if along.abs() > FORWARD_HOLD_FRACTION * c.position_tolerance_m {
            with_minimum(c.position_gain * along, c.min_speed_m_s, c.max_speed_m_s)
        } else {
            0.0
        };
        let lateral_gain = match (action, b.forward_lateral_gain) {
            (DiscreteAction::Forward, Some(gain)) => gain,
            _ => turn_gain.unwrap_or(c.lateral_gain),
        };
        let vy = (lateral_gain * across).clamp(-c.max_lateral_m_s, c.max_lateral_m_s);
        // Steer toward the goal line while driving forward; never during a TURN, whose position hold also
        // commands vx > 0 when the robot is behind its goal: the steer then moved the heading the turn settles on
        // by `cross_track_yaw_gain` × the cross-track error (3° at 5 cm for the H1), outside the yaw tolerance,
        // and the turn never ended.
        let steer = if action == DiscreteAction::Forward && vx > 0.0 {
            (b.cross_track_yaw_gain * across)
                .clamp(-MAX_CROSS_TRACK_STEER_RAD, MAX_CROSS_TRACK_STEER_RAD)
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
        Progress::Drive(self.ramp(VelocityCommand { vx, vy, wz }, state.time))
    }

    /// `target` within the acceleration limits since the last command.
    fn ramp(&mut self, target: VelocityCommand, time: f64) -> VelocityCommand {
        let dt = self.last_time.map_or(0.0, |t| (time - t).max(0.0));
        self.last_time = Some(time);
        self.ramp.step(target, dt)
    }
}

#[cfg(test)]
mod tests {
    use crate::control::executor::test_state::state_at;
    use crate::control::executor::{ActionExecutor, ExecutorConfig, ExecutorStep};
    use crate::control::{DiscreteAction, VelocityCommand};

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
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&later) else {
            panic!()
        };
        assert!(
            (cmd.vx - 0.375).abs() < 1e-9 && cmd.vy.abs() < 1e-9 && cmd.wz.abs() < 1e-9,
            "{cmd:?}"
        );
        // Nearly there: speed is held at the minimum (reached within the ramp's 0.5 m/s in 0.5 s).
        let near = state_at(1.0, 2.18, std::f64::consts::FRAC_PI_2, 1.5);
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&near) else {
            panic!()
        };
        assert!((cmd.vx - 0.12).abs() < 1e-9, "{cmd:?}");
        // Ramp: 10 ms later and 0.1 m further back, the command may rise by only 0.01 m/s.
        let back = state_at(1.0, 2.08, std::f64::consts::FRAC_PI_2, 1.51);
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&back) else {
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
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&almost) else {
            panic!()
        };
        assert!((cmd.wz + 0.15).abs() < 1e-9, "{cmd:?}");
    }

    #[test]
    fn forward_holds_still_within_half_the_tolerance_of_its_goal() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.max_accel_m_s2 = 1e6;
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let vx_at = |x: f64| {
            let mut executor = ActionExecutor::new(config);
            executor.reset(&start);
            executor.begin(DiscreteAction::Forward, &start);
            let Some(ExecutorStep::Drive(cmd)) = executor.tick(&state_at(x, 0.0, 0.0, 1.0)) else {
                panic!()
            };
            cmd.vx
        };
        // 3 cm short of the goal: the minimum speed; 2 cm short (< 2.5 cm): none.
        assert!((vx_at(0.22) - 0.12).abs() < 1e-9);
        assert_eq!(vx_at(0.23), 0.0);
    }

    #[test]
    fn turn_position_gain_softens_the_position_hold_of_turns_only() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.biped.turn_position_gain = Some(0.5);
        config.closed_loop.max_accel_m_s2 = 100.0;
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let mut executor = ActionExecutor::new(config);
        executor.reset(&start);
        executor.begin(DiscreteAction::TurnLeft, &start);
        // 0.1 m behind and 0.1 m to the right of the goal, 1 s later.
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&state_at(-0.1, -0.1, 0.0, 1.0)) else {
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
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&state_at(0.0, 0.0, 0.0, 1.0)) else {
            panic!()
        };
        assert!((cmd.vx - 0.375).abs() < 1e-9, "{cmd:?}");
    }

    /// Ticks a TURN_LEFT begun at the origin with the robot held at (`x`, `y`) with the goal's heading from
    /// 0.1 s to `until` [s] every 10 ms; returns the last step.
    fn turn_left_held_at(config: ExecutorConfig, x: f64, y: f64, until: f64) -> ExecutorStep {
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let mut executor = ActionExecutor::new(config);
        executor.reset(&start);
        let mut last = executor.begin(DiscreteAction::TurnLeft, &start);
        let mut k = 10;
        while matches!(last, ExecutorStep::Drive(_)) && f64::from(k) * 0.01 <= until + 1e-9 {
            let turned = state_at(x, y, 15f64.to_radians(), f64::from(k) * 0.01);
            last = executor.tick(&turned).expect("an action in progress");
            k += 1;
        }
        last
    }

    #[test]
    fn a_turn_done_on_yaw_ends_with_its_position_error_left_in_the_goal() {
        // Turned exactly, but 7 cm from the goal position: outside the 5 cm tolerance.
        let mut config = ExecutorConfig::default();
        // Both tolerances (default): the turn never ends before its timeout.
        let ExecutorStep::Done(outcome) = turn_left_held_at(config, -0.07, 0.0, 10.0) else {
            panic!("no end")
        };
        assert!(outcome.timed_out, "{outcome:?}");
        // Done on yaw: after the settle, not timed out, the error reported.
        config.closed_loop.biped.turn_done_on_yaw = true;
        let ExecutorStep::Done(outcome) = turn_left_held_at(config, -0.07, 0.0, 10.0) else {
            panic!("no end")
        };
        assert!(
            !outcome.timed_out
                && outcome.duration_s < 0.5
                && (outcome.position_error_m - 0.07).abs() < 1e-9,
            "{outcome:?}"
        );
    }

    #[test]
    fn pass_through_lead_ends_forward_early_by_the_commanded_speed() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.biped.pass_through_forward = true;
        config.closed_loop.max_accel_m_s2 = 100.0;
        config.closed_loop.max_speed_m_s = 0.3;
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let run = |lead: f64| {
            let mut config = config;
            config.closed_loop.biped.pass_through_lead_s = lead;
            let mut executor = ActionExecutor::new(config);
            executor.reset(&start);
            executor.begin(DiscreteAction::Forward, &start);
            // Commanded 0.3 m/s on the first tick; 0.1 m short of the goal 1 s later.
            assert!(matches!(
                executor.tick(&state_at(0.0, 0.0, 0.0, 0.01)),
                Some(ExecutorStep::Drive(_))
            ));
            executor.tick(&state_at(0.15, 0.0, 0.0, 1.0))
        };
        // Off (default): 0.1 m along-track error keeps driving.
        assert!(matches!(run(0.0), Some(ExecutorStep::Drive(_))));
        // 0.5 s × 0.3 m/s = 0.15 m lead: done.
        let Some(ExecutorStep::Done(outcome)) = run(0.5) else {
            panic!()
        };
        assert!(!outcome.timed_out && (outcome.position_error_m - 0.1).abs() < 1e-9);
    }

    #[test]
    fn cross_track_steering_is_at_most_just_under_one_turn() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.biped.cross_track_yaw_gain = 100.0;
        config.closed_loop.max_yaw_accel_rad_s2 = 1e6;
        config.closed_loop.max_yaw_rate_rad_s = 100.0;
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        let mut executor = ActionExecutor::new(config);
        executor.reset(&start);
        executor.begin(DiscreteAction::Forward, &start);
        // 0.5 m right of the goal line, heading along it: the steer to the left saturates, so
        // wz = yaw_gain × the steer limit.
        let Some(ExecutorStep::Drive(cmd)) = executor.tick(&state_at(0.0, -0.5, 0.0, 1.0)) else {
            panic!()
        };
        assert!(
            (cmd.wz - 2.0 * super::MAX_CROSS_TRACK_STEER_RAD).abs() < 1e-9,
            "{cmd:?}"
        );
    }

    #[test]
    fn a_turn_holding_position_does_not_steer_off_its_heading() {
        let mut config = ExecutorConfig::default();
        config.closed_loop.biped.cross_track_yaw_gain = 1.0;
        config.closed_loop.biped.turn_position_gain = Some(0.6);
        config.closed_loop.max_accel_m_s2 = 100.0;
        config.closed_loop.max_yaw_accel_rad_s2 = 100.0;
        // At the turn's goal heading, 5 cm behind and 5 cm right of its position: the hold walks forward (vx > 0)
        // and left, and the heading is already right, so no yaw rate.
        let ExecutorStep::Drive(cmd) = turn_left_held_at(config, -0.05, -0.05, 0.1) else {
            panic!("the turn ended")
        };
        assert!(cmd.vx > 0.0 && cmd.vy > 0.0, "{cmd:?}");
        assert!(cmd.wz.abs() < 1e-9, "{cmd:?}");
    }

    #[test]
    fn closed_loop_times_out() {
        let config = ExecutorConfig::default();
        let mut executor = ActionExecutor::new(config);
        let start = state_at(0.0, 0.0, 0.0, 0.0);
        executor.reset(&start);
        executor.begin(DiscreteAction::Forward, &start);
        let Some(ExecutorStep::Done(outcome)) = executor.tick(&state_at(0.0, 0.0, 0.0, 8.0)) else {
            panic!()
        };
        assert!(outcome.timed_out && (outcome.position_error_m - 0.25).abs() < 1e-12);
    }
}
