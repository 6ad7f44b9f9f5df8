//! Holding the `home` keyframe with stiff joint PD and gravity feed-forward.

use crate::robot::{JointCommand, JointGains, Robot, RobotError, RobotState};

/// Holds every actuated joint at its home angle.
#[derive(Clone, Debug)]
pub struct StandController {
    home_q: Vec<f64>,
    gains: Vec<JointGains>,
    gravity_feedforward: bool,
}

impl StandController {
    /// Home angles from the model's `home` keyframe, gains from the robot's `[stand.gains]` (by joint name).
    pub fn new(robot: &Robot) -> Result<StandController, RobotError> {
        let (home_q, _) = robot.home()?;
        let gains = robot.joints.gains_by_index(
            &robot.config.stand.gains,
            &robot.config.file(),
            "stand.gains",
        )?;
        Ok(StandController {
            home_q,
            gains,
            gravity_feedforward: robot.config.stand.gravity_feedforward,
        })
    }

    /// The command for this tick.
    pub fn update(&self, state: &RobotState, out: &mut JointCommand) {
        for i in 0..self.home_q.len() {
            out.q_target[i] = self.home_q[i];
            out.dq_target[i] = 0.0;
            out.kp[i] = self.gains[i].kp;
            out.kd[i] = self.gains[i].kd;
            out.tau_ff[i] = if self.gravity_feedforward {
                state.bias_torque[i]
            } else {
                0.0
            };
        }
    }
}
