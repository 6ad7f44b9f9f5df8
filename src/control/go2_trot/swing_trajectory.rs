//! The swing foot's path: a cosine blend from lift-off to touchdown in the horizontal plane, a half-sine lift.

use nalgebra::Vector3;

/// Swing path of one foot, in the world [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingTrajectory {
    /// Height of the path's apex above `ground_height_m` [m].
    pub apex_height_m: f64,
    /// World z of the foot-body origin when the foot is on the ground [m].
    pub ground_height_m: f64,
}

impl SwingTrajectory {
    /// Foot position at `progress` ∈ [0, 1] of the swing from `liftoff` to `touchdown` (world) [m].
    ///
    /// Horizontal: `liftoff + (touchdown − liftoff) · (1 − cos πs) / 2`, so the foot starts and lands with zero
    /// horizontal velocity. Vertical: `ground + apex · sin πs`.
    pub fn position(
        &self,
        liftoff: &Vector3<f64>,
        touchdown: &Vector3<f64>,
        progress: f64,
    ) -> Vector3<f64> {
        let s = progress.clamp(0.0, 1.0);
        let blend = 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
        let horizontal = liftoff + (touchdown - liftoff) * blend;
        Vector3::new(
            horizontal.x,
            horizontal.y,
            self.ground_height_m + self.apex_height_m * (std::f64::consts::PI * s).sin(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const SWING: SwingTrajectory = SwingTrajectory {
        apex_height_m: 0.07,
        ground_height_m: 0.022,
    };

    #[test]
    fn starts_at_liftoff_peaks_midway_and_lands_on_target() {
        let liftoff = Vector3::new(0.1, 0.2, 0.022);
        let touchdown = Vector3::new(0.3, 0.1, 0.022);
        assert_relative_eq!(
            SWING.position(&liftoff, &touchdown, 0.0),
            liftoff,
            epsilon = 1e-12
        );
        let mid = SWING.position(&liftoff, &touchdown, 0.5);
        assert_relative_eq!(mid, Vector3::new(0.2, 0.15, 0.092), epsilon = 1e-12);
        assert_relative_eq!(
            SWING.position(&liftoff, &touchdown, 1.0),
            touchdown,
            epsilon = 1e-12
        );
    }

    #[test]
    fn never_dips_below_the_ground() {
        let liftoff = Vector3::new(0.0, 0.0, 0.05);
        let touchdown = Vector3::new(0.1, 0.0, 0.022);
        for i in 0..=100 {
            let p = SWING.position(&liftoff, &touchdown, f64::from(i) / 100.0);
            assert!(p.z >= SWING.ground_height_m - 1e-12, "{p:?}");
        }
    }
}
