//! Raibert foot placement: where a swing foot should touch down so that the stance that follows balances the
//! base at the commanded velocity.

use nalgebra::{Rotation3, Vector2, Vector3};

use crate::control::VelocityCommand;

/// `p = R(ω* T_st / 2) · p_nominal + v T_st / 2 + k_v (v − v*)`, in the heading frame relative to the base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaibertPlacement {
    /// Stance duration `T_st` [s].
    pub stance_duration_s: f64,
    /// Velocity-error gain `k_v` [s]: how far the foot lands ahead per m/s of excess speed.
    pub velocity_gain_s: f64,
}

impl RaibertPlacement {
    /// Touchdown point relative to the base origin, in the heading frame (yaw only) [m].
    ///
    /// `nominal_in_heading` is the foot's neutral point (under its hip-pitch joint), `vel_in_heading` the
    /// measured horizontal base velocity in the heading frame [m/s]. The rotation by half a stance of the
    /// commanded yaw rate places the foot where the neutral point will be mid-stance when turning. The result
    /// keeps the neutral point's z.
    pub fn touchdown_in_heading(
        &self,
        nominal_in_heading: &Vector3<f64>,
        vel_in_heading: &Vector2<f64>,
        command: VelocityCommand,
    ) -> Vector3<f64> {
        let half_stance = 0.5 * self.stance_duration_s;
        let turning = Rotation3::from_axis_angle(&Vector3::z_axis(), command.wz * half_stance);
        let commanded = Vector2::new(command.vx, command.vy);
        let shift =
            vel_in_heading * half_stance + (vel_in_heading - commanded) * self.velocity_gain_s;
        turning * nominal_in_heading + Vector3::new(shift.x, shift.y, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const PLACEMENT: RaibertPlacement = RaibertPlacement {
        stance_duration_s: 0.15,
        velocity_gain_s: 0.1,
    };

    #[test]
    fn at_rest_the_foot_lands_on_its_neutral_point() {
        let nominal = Vector3::new(0.19, 0.14, 0.0);
        let target =
            PLACEMENT.touchdown_in_heading(&nominal, &Vector2::zeros(), VelocityCommand::ZERO);
        assert_relative_eq!(target, nominal);
    }

    #[test]
    fn tracking_the_command_lands_half_a_stance_ahead() {
        let nominal = Vector3::new(-0.19, -0.14, 0.0);
        let command = VelocityCommand {
            vx: 0.5,
            vy: -0.2,
            wz: 0.0,
        };
        let target = PLACEMENT.touchdown_in_heading(&nominal, &Vector2::new(0.5, -0.2), command);
        assert_relative_eq!(
            target,
            nominal + Vector3::new(0.0375, -0.015, 0.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn excess_speed_steps_further_ahead() {
        let nominal = Vector3::zeros();
        let target = PLACEMENT.touchdown_in_heading(
            &nominal,
            &Vector2::new(0.0, 0.3),
            VelocityCommand::ZERO,
        );
        assert_relative_eq!(
            target,
            Vector3::new(0.0, 0.3 * 0.075 + 0.03, 0.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn turning_rotates_the_neutral_point_by_half_a_stance_of_yaw() {
        let nominal = Vector3::new(0.2, 0.0, 0.0);
        let command = VelocityCommand {
            vx: 0.0,
            vy: 0.0,
            wz: 1.0,
        };
        let target = PLACEMENT.touchdown_in_heading(&nominal, &Vector2::zeros(), command);
        let angle = 0.075_f64;
        assert_relative_eq!(
            target,
            Vector3::new(0.2 * angle.cos(), 0.2 * angle.sin(), 0.0),
            epsilon = 1e-12
        );
    }
}
