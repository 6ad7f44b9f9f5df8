//! Swing-foot trajectory: cosine blend in xy and yaw from lift-off to the target, a sine arc in height.

use nalgebra::{Vector2, Vector3};

/// One swing, from lift-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingTrajectory {
    /// Ankle position at lift-off in the world [m].
    pub lift_off: Vector3<f64>,
    /// Foot yaw at lift-off [rad].
    pub lift_off_yaw: f64,
    /// Apex height above the ground level [m].
    pub height: f64,
}

impl SwingTrajectory {
    /// Blend weight at `phase` ∈ [0, 1]: (1 − cos πs)/2, zero velocity at both ends.
    pub fn blend(phase: f64) -> f64 {
        (1.0 - (std::f64::consts::PI * phase.clamp(0.0, 1.0)).cos()) / 2.0
    }

    /// Ankle position at `phase` ∈ [0, 1] towards `target` (xy) with the ankle at `ground_z` at both ends [m].
    pub fn position(&self, target: Vector2<f64>, ground_z: f64, phase: f64) -> Vector3<f64> {
        let s = Self::blend(phase);
        let xy = self.lift_off.xy() * (1.0 - s) + target * s;
        let z = ground_z + self.height * (std::f64::consts::PI * phase.clamp(0.0, 1.0)).sin();
        Vector3::new(xy.x, xy.y, z)
    }

    /// Foot yaw at `phase` towards `target_yaw` [rad].
    pub fn yaw(&self, target_yaw: f64, phase: f64) -> f64 {
        let s = Self::blend(phase);
        self.lift_off_yaw * (1.0 - s) + target_yaw * s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn swing_starts_at_lift_off_peaks_mid_way_and_lands_on_target() {
        let swing = SwingTrajectory {
            lift_off: Vector3::new(0.1, 0.2, 0.08),
            lift_off_yaw: 0.1,
            height: 0.07,
        };
        let target = Vector2::new(0.3, 0.1);
        assert_relative_eq!(
            swing.position(target, 0.07, 0.0),
            Vector3::new(0.1, 0.2, 0.07),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            swing.position(target, 0.07, 0.5),
            Vector3::new(0.2, 0.15, 0.14),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            swing.position(target, 0.07, 1.0),
            Vector3::new(0.3, 0.1, 0.07),
            epsilon = 1e-12
        );
        assert_relative_eq!(swing.yaw(0.3, 1.0), 0.3, epsilon = 1e-12);
        assert_relative_eq!(swing.yaw(0.3, 0.0), 0.1, epsilon = 1e-12);
    }
}
