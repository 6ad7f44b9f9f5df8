//! The interface every walking controller implements: a base-frame velocity command in, joint commands out.

use crate::robot::{JointCommand, RobotState};

/// A velocity command in the base's heading frame (x forward, y left, z up).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityCommand {
    /// Forward speed [m/s].
    pub vx: f64,
    /// Leftward speed [m/s].
    pub vy: f64,
    /// Yaw rate, counter-clockwise seen from above [rad/s].
    pub wz: f64,
}

impl VelocityCommand {
    /// Zero command: stand (Go2) or step in place (H1).
    pub const ZERO: VelocityCommand = VelocityCommand {
        vx: 0.0,
        vy: 0.0,
        wz: 0.0,
    };
}

/// A walking controller, run once per control tick.
pub trait Locomotion: Send {
    /// Short name for reports ("go2-trot", "h1-dcm").
    fn name(&self) -> &'static str;
    /// Re-initialises from the measured state (episode start, after a reset or a teleport).
    fn reset(&mut self, state: &RobotState);
    /// Sim time after [`Locomotion::reset`] during which the gait settles and ignores commands [s] (default 0);
    /// the walker stands at least this long before the first action.
    fn settle_s(&self) -> f64 {
        0.0
    }
    /// Computes this tick's joint command for `command`; `dt` is the control period [s].
    fn update(
        &mut self,
        state: &RobotState,
        command: VelocityCommand,
        dt: f64,
        out: &mut JointCommand,
    );
}
