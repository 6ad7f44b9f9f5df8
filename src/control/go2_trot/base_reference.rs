//! The desired base pose: integrated from the velocity command and kept close to the measured pose.
//!
//! Integrating the command gives the stance legs something to push towards (a desired pose equal to the
//! measured one would give zero propulsion); clamping it near the measured pose keeps a push or a slip from
//! winding up a large error (unitree_guide's `State_Trotting::calcCmd`).

use nalgebra::{Rotation3, Vector2, Vector3};

use crate::control::VelocityCommand;
use crate::math::wrap_angle;

/// Desired base position and heading in the world; level attitude at a fixed height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseReference {
    /// Desired base x, y in the world [m].
    xy_in_world: Vector2<f64>,
    /// Desired heading [rad], in [−π, π).
    yaw: f64,
    /// Desired base height: world z of the base origin [m].
    pub height_m: f64,
    /// Largest distance, per horizontal axis, of the desired from the measured position [m].
    pub max_position_lead_m: f64,
    /// Largest heading difference of the desired from the measured heading [rad].
    pub max_yaw_lead_rad: f64,
}

impl BaseReference {
    /// A reference at the world origin; call [`BaseReference::reset`] before use.
    pub fn new(height_m: f64, max_position_lead_m: f64, max_yaw_lead_rad: f64) -> BaseReference {
        BaseReference {
            xy_in_world: Vector2::zeros(),
            yaw: 0.0,
            height_m,
            max_position_lead_m,
            max_yaw_lead_rad,
        }
    }

    /// Puts the reference on the measured base position `xy_in_world` [m] and heading `yaw` [rad].
    pub fn reset(&mut self, xy_in_world: Vector2<f64>, yaw: f64) {
        self.xy_in_world = xy_in_world;
        self.yaw = wrap_angle(yaw);
    }

    /// Integrates `command` (heading frame of the measured base) over `dt` [s], then clamps to the measured
    /// position `xy_in_world` [m] and heading `yaw` [rad].
    pub fn update(
        &mut self,
        xy_in_world: Vector2<f64>,
        yaw: f64,
        command: VelocityCommand,
        dt: f64,
    ) {
        let (sin_yaw, cos_yaw) = yaw.sin_cos();
        let vel_in_world = Vector2::new(
            cos_yaw * command.vx - sin_yaw * command.vy,
            sin_yaw * command.vx + cos_yaw * command.vy,
        );
        let lead = self.xy_in_world + vel_in_world * dt - xy_in_world;
        let limit = self.max_position_lead_m;
        self.xy_in_world = xy_in_world + lead.map(|d| d.clamp(-limit, limit));
        let yaw_lead = wrap_angle(self.yaw + command.wz * dt - yaw)
            .clamp(-self.max_yaw_lead_rad, self.max_yaw_lead_rad);
        self.yaw = wrap_angle(yaw + yaw_lead);
    }

    /// Desired base origin in the world [m].
    pub fn position_in_world(&self) -> Vector3<f64> {
        Vector3::new(self.xy_in_world.x, self.xy_in_world.y, self.height_m)
    }

    /// Desired heading [rad].
    pub fn yaw(&self) -> f64 {
        self.yaw
    }

    /// Rotation of the desired (level) base frame in the world.
    pub fn world_from_desired_rotation(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn integrates_the_command_in_the_heading_frame() {
        let mut reference = BaseReference::new(0.3, 0.05, 0.15);
        let yaw = std::f64::consts::FRAC_PI_2;
        reference.reset(Vector2::new(1.0, 2.0), yaw);
        let command = VelocityCommand {
            vx: 0.5,
            vy: 0.0,
            wz: 0.2,
        };
        reference.update(Vector2::new(1.0, 2.0), yaw, command, 0.01);
        assert_relative_eq!(
            reference.position_in_world(),
            Vector3::new(1.0, 2.005, 0.3),
            epsilon = 1e-12
        );
        assert_relative_eq!(reference.yaw(), yaw + 0.002, epsilon = 1e-12);
    }

    #[test]
    fn stays_within_the_leads_of_the_measured_pose() {
        let mut reference = BaseReference::new(0.3, 0.05, 0.15);
        reference.reset(Vector2::zeros(), 0.0);
        let command = VelocityCommand {
            vx: 1.0,
            vy: -1.0,
            wz: 1.0,
        };
        for _ in 0..1000 {
            reference.update(Vector2::zeros(), 0.0, command, 0.002);
        }
        assert_relative_eq!(
            reference.position_in_world(),
            Vector3::new(0.05, -0.05, 0.3),
            epsilon = 1e-12
        );
        assert_relative_eq!(reference.yaw(), 0.15, epsilon = 1e-12);
    }

    #[test]
    fn heading_lead_is_measured_across_the_wrap() {
        let mut reference = BaseReference::new(0.3, 0.05, 0.15);
        let measured = std::f64::consts::PI - 0.01;
        reference.reset(Vector2::zeros(), measured);
        let command = VelocityCommand {
            vx: 0.0,
            vy: 0.0,
            wz: 10.0,
        };
        reference.update(Vector2::zeros(), measured, command, 0.1);
        assert_relative_eq!(
            wrap_angle(reference.yaw() - measured),
            0.15,
            epsilon = 1e-12
        );
        assert!(reference.yaw() < 0.0, "wrapped: {}", reference.yaw());
    }
}
