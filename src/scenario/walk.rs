//! A walk: one velocity command held for a while, with pushes and friction changes on the way, measured as
//! distance, heading-frame displacement, unwrapped yaw and outcome.

use std::time::Instant;

use serde::Serialize;

use crate::control::{ExecutionMode, Pose2, VelocityCommand};
use crate::paths::ProjectPaths;
use crate::robot::RobotState;

use super::{
    Body, Outcome, Perturbation, PerturbationSchedule, Scenario, ScenarioError, Timing,
    UnwrappedYaw, TIME_EPSILON_S,
};

/// What to walk.
#[derive(Clone, Debug, PartialEq)]
pub struct WalkPlan {
    /// Velocity command in the base's heading frame, held for the whole walk.
    pub command: VelocityCommand,
    /// How long to walk [s of sim time] (> 0).
    pub duration_s: f64,
    /// Friction coefficient of every geom, set when walking starts [-] (default: the model's).
    pub friction: Option<f64>,
    /// Pushes and friction changes, timed from when walking starts (default: none).
    pub perturbations: Vec<Perturbation>,
}

/// What a walk measured. The JSON of `gaitgap walk --json` is this report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WalkReport {
    /// Robot name.
    pub robot: String,
    /// Gait controller name.
    pub gait: &'static str,
    /// Commanded forward speed [m/s].
    pub command_vx_m_s: f64,
    /// Commanded leftward speed [m/s].
    pub command_vy_m_s: f64,
    /// Commanded yaw rate [rad/s].
    pub command_wz_rad_s: f64,
    /// Planned duration [s].
    pub seconds: f64,
    /// Straight-line distance from the start to the end position [m].
    pub distance_m: f64,
    /// Commanded speed × planned duration [m].
    pub commanded_distance_m: f64,
    /// Distance error relative to the commanded distance [%] (0 when nothing was commanded).
    pub distance_error_pct: f64,
    /// End position along the start heading [m].
    pub forward_m: f64,
    /// End position across the start heading, to the left [m].
    pub lateral_m: f64,
    /// Heading turned, unwrapped [deg].
    pub yaw_deg: f64,
    /// Commanded yaw rate × planned duration [deg].
    pub commanded_yaw_deg: f64,
    /// Mean forward speed over the time walked, in the base's heading frame at each tick [m/s]: the path walked
    /// along the heading, tick by tick, over the time. On an arc (a yaw rate) this is what tracks `vx`, while
    /// `forward_m` is along the start heading only.
    pub mean_forward_m_s: f64,
    /// Mean leftward speed, the same way [m/s].
    pub mean_lateral_m_s: f64,
    /// Mean yaw rate over the time walked (unwrapped yaw turned / time) [rad/s].
    pub mean_yaw_rate_rad_s: f64,
    /// How it ended.
    #[serde(flatten)]
    pub outcome: Outcome,
    /// Sim time walked (less than planned after a fall or stuck event) and wall time.
    #[serde(flatten)]
    pub timing: Timing,
    /// Base pose when walking started (not in the JSON).
    #[serde(skip)]
    pub start: Pose2,
    /// Base pose at the end (not in the JSON).
    #[serde(skip)]
    pub end: Pose2,
}

/// `amount` per second of `elapsed` [s] (0 when no time passed).
fn per_second(amount: f64, elapsed: f64) -> f64 {
    if elapsed > 0.0 {
        amount / elapsed
    } else {
        0.0
    }
}

impl WalkPlan {
    /// `command` for `duration_s` [s], no friction change, no perturbation.
    pub fn new(command: VelocityCommand, duration_s: f64) -> WalkPlan {
        WalkPlan {
            command,
            duration_s,
            friction: None,
            perturbations: Vec::new(),
        }
    }

    /// This plan with `perturbation` added.
    pub fn with(mut self, perturbation: Perturbation) -> WalkPlan {
        self.perturbations.push(perturbation);
        self
    }

    /// Checks the duration, the command, the friction and every perturbation.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let invalid = |message: String| Err(ScenarioError::Invalid(message));
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return invalid(format!(
                "the walk must last a positive number of seconds, got {}",
                self.duration_s
            ));
        }
        let VelocityCommand { vx, vy, wz } = self.command;
        if !(vx.is_finite() && vy.is_finite() && wz.is_finite()) {
            return invalid(format!("the command {:?} is not finite", self.command));
        }
        if let Some(mu) = self.friction {
            if !(mu.is_finite() && mu > 0.0) {
                return invalid(format!("friction must be a finite number > 0, got {mu}"));
            }
        }
        for perturbation in &self.perturbations {
            perturbation
                .validate()
                .map_err(|e| ScenarioError::Invalid(format!("{perturbation:?}: {e}")))?;
        }
        Ok(())
    }

    /// Walks `body` from its current state.
    pub fn run_on(&self, body: &mut (impl Body + ?Sized)) -> Result<WalkReport, ScenarioError> {
        self.run_observed(body, &mut |_| {})
    }

    /// Walks `body` from its current state, handing every tick's state to `observe` (the last one too, when the
    /// walk ends in a fall or stuck event).
    pub fn run_observed(
        &self,
        body: &mut (impl Body + ?Sized),
        observe: &mut dyn FnMut(&RobotState),
    ) -> Result<WalkReport, ScenarioError> {
        self.validate()?;
        if let Some(mu) = self.friction {
            body.session_mut().set_friction(mu)?;
        }
        let mut schedule = PerturbationSchedule::new(&self.perturbations);
        let start = Pose2::of_base(body.state());
        let t0 = body.state().time;
        let wall = Instant::now();
        let mut yaw = UnwrappedYaw::new(start.yaw);
        let moving = self.command != VelocityCommand::ZERO;
        // Path walked in the heading frame of each tick: (along, left) [m].
        let mut body_path = (0.0, 0.0);
        while body.state().time - t0 < self.duration_s - TIME_EPSILON_S {
            let before = Pose2::of_base(body.state());
            match schedule.due(body.state().time - t0) {
                Some(Perturbation::Push { vx, vy, .. }) => body.session_mut().push(vx, vy),
                Some(Perturbation::Friction { mu, .. }) => body.session_mut().set_friction(mu)?,
                None => {}
            }
            let termination = body.tick(self.command, moving)?;
            observe(body.state());
            let after = Pose2::of_base(body.state());
            let (along, left) = before.offset_in_heading_frame(after.x, after.y);
            body_path = (body_path.0 + along, body_path.1 + left);
            if termination.is_some() {
                break;
            }
            yaw.update(body.state().base_yaw());
        }
        let wall_seconds = wall.elapsed().as_secs_f64();
        let end = Pose2::of_base(body.state());
        let elapsed = body.state().time - t0;
        let VelocityCommand { vx, vy, wz } = self.command;
        let commanded_distance = vx.hypot(vy) * self.duration_s;
        let distance = (end.x - start.x).hypot(end.y - start.y);
        let (forward, lateral) = start.offset_in_heading_frame(end.x, end.y);
        Ok(WalkReport {
            robot: body.robot_name().to_string(),
            gait: body.gait_name(),
            command_vx_m_s: vx,
            command_vy_m_s: vy,
            command_wz_rad_s: wz,
            seconds: self.duration_s,
            distance_m: distance,
            commanded_distance_m: commanded_distance,
            distance_error_pct: if commanded_distance > 0.0 {
                100.0 * (distance - commanded_distance) / commanded_distance
            } else {
                0.0
            },
            forward_m: forward,
            lateral_m: lateral,
            yaw_deg: yaw.turned().to_degrees(),
            commanded_yaw_deg: (wz * self.duration_s).to_degrees(),
            mean_forward_m_s: per_second(body_path.0, elapsed),
            mean_lateral_m_s: per_second(body_path.1, elapsed),
            mean_yaw_rate_rad_s: per_second(yaw.turned(), elapsed),
            outcome: Outcome::of(body.termination()),
            timing: Timing::new(elapsed, wall_seconds),
            start,
            end,
        })
    }
}

impl Scenario {
    /// Walks the robot in its scene through the walker (warm-up, fall and stuck monitor).
    pub fn walk(&self, paths: &ProjectPaths, plan: &WalkPlan) -> Result<WalkReport, ScenarioError> {
        plan.validate()?;
        let mut walker = self.start_walker(paths, ExecutionMode::ClosedLoop)?;
        let report = plan.run_on(&mut walker)?;
        walker.close()?;
        Ok(report)
    }
}
