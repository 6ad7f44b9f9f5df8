//! Forward and analytic inverse kinematics of one Go2 leg (abduction about x, hip and knee about y).
//!
//! Frames: a foot position "in hip" is the foot-body origin relative to the abduction joint, with the axes of
//! the base. With the abduction angle `q_hip`, the hip-pitch angle `q_thigh` and the knee angle `q_calf`:
//!
//! ```text
//! foot_in_hip = Rx(q_hip) · ( (0, s·thigh_offset, 0) + Ry(q_thigh) · ( (0, 0, −thigh_length)
//!                                                                      + Ry(q_calf) · (foot_offset_x, 0, −calf_length) ) )
//! ```
//!
//! where `s` is +1 for a left leg and −1 for a right one. The inverse picks the branch with the knee bent
//! backwards (`q_calf < 0`, as the Go2's knee range requires) and the foot below the hip.

use nalgebra::Vector3;
use serde::Deserialize;

use super::leg::{Leg, Side};
use crate::math::wrap_angle;

/// Joint angles of one leg [rad].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegAngles {
    /// Abduction (`*_hip_joint`, about base x) [rad].
    pub hip: f64,
    /// Hip pitch (`*_thigh_joint`, about y) [rad].
    pub thigh: f64,
    /// Knee (`*_calf_joint`, about y, negative = flexed) [rad].
    pub calf: f64,
}

impl LegAngles {
    /// As `[hip, thigh, calf]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.hip, self.thigh, self.calf]
    }
}

/// Leg geometry of the Go2 (all legs alike up to the signs of their offsets). Defaults: `robots/go2/go2.xml`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LegGeometry {
    /// Forward offset of each abduction joint from the base origin, ± for front/rear [m] (default: 0.1934).
    pub hip_offset_x_m: f64,
    /// Lateral offset of each abduction joint from the base origin, ± for left/right [m] (default: 0.0465).
    pub hip_offset_y_m: f64,
    /// Lateral offset of the hip-pitch joint from the abduction joint, ± for left/right [m] (default: 0.0955).
    pub thigh_offset_m: f64,
    /// Hip-pitch joint to knee joint [m] (default: 0.213).
    pub thigh_length_m: f64,
    /// Knee joint to foot-body origin, along the calf [m] (default: 0.213).
    pub calf_length_m: f64,
    /// Forward offset of the foot-body origin from the calf axis, in the calf frame [m] (default: −0.002).
    pub foot_offset_x_m: f64,
}

impl Default for LegGeometry {
    fn default() -> LegGeometry {
        LegGeometry {
            hip_offset_x_m: 0.1934,
            hip_offset_y_m: 0.0465,
            thigh_offset_m: 0.0955,
            thigh_length_m: 0.213,
            calf_length_m: 0.213,
            foot_offset_x_m: -0.002,
        }
    }
}

impl LegGeometry {
    /// Position of the leg's abduction joint in the base frame [m].
    pub fn hip_in_base(&self, leg: Leg) -> Vector3<f64> {
        let x = if leg.is_front() {
            self.hip_offset_x_m
        } else {
            -self.hip_offset_x_m
        };
        Vector3::new(x, leg.side().sign() * self.hip_offset_y_m, 0.0)
    }

    /// Foot position in the base frame when the leg stands straight down under its hip-pitch joint, at `height`
    /// below the base origin [m].
    pub fn nominal_foot_in_base(&self, leg: Leg, height: f64) -> Vector3<f64> {
        self.hip_in_base(leg) + Vector3::new(0.0, leg.side().sign() * self.thigh_offset_m, -height)
    }

    /// Length of the straight line from the knee joint to the foot-body origin [m].
    fn calf_reach(&self) -> f64 {
        self.foot_offset_x_m.hypot(self.calf_length_m)
    }

    /// Angle from the calf axis to the knee-to-foot line, about y [rad].
    fn calf_skew(&self) -> f64 {
        (-self.foot_offset_x_m).atan2(self.calf_length_m)
    }

    /// Forward kinematics: the foot position relative to the abduction joint (base axes) [m].
    pub fn forward(&self, side: Side, angles: LegAngles) -> Vector3<f64> {
        let knee = angles.thigh + angles.calf;
        // Foot in the abduction body's frame: x forward, z down the leg, in the plane of the thigh and calf.
        let x = -self.thigh_length_m * angles.thigh.sin() + self.foot_offset_x_m * knee.cos()
            - self.calf_length_m * knee.sin();
        let z = -self.thigh_length_m * angles.thigh.cos()
            - self.foot_offset_x_m * knee.sin()
            - self.calf_length_m * knee.cos();
        let y = side.sign() * self.thigh_offset_m;
        let (sin_hip, cos_hip) = angles.hip.sin_cos();
        Vector3::new(x, y * cos_hip - z * sin_hip, y * sin_hip + z * cos_hip)
    }

    /// Forward kinematics in the base frame [m].
    pub fn foot_in_base(&self, leg: Leg, angles: LegAngles) -> Vector3<f64> {
        self.hip_in_base(leg) + self.forward(leg.side(), angles)
    }

    /// Inverse kinematics: joint angles that put the foot at `foot_in_hip` (relative to the abduction joint,
    /// base axes) [m].
    ///
    /// A target out of reach gives the angles of the nearest configuration on the same branch (leg fully
    /// stretched or fully folded towards it); it never fails or returns NaN.
    pub fn inverse(&self, side: Side, foot_in_hip: &Vector3<f64>) -> LegAngles {
        let (x, y, z) = (foot_in_hip.x, foot_in_hip.y, foot_in_hip.z);
        let lateral = side.sign() * self.thigh_offset_m;
        // The abduction rotates (lateral, −leg_height) onto (y, z); leg_height is the thigh-calf plane's share.
        let leg_height = (y * y + z * z - lateral * lateral).max(1e-12).sqrt();
        let hip = wrap_angle(z.atan2(y) - (-leg_height).atan2(lateral));
        // Planar two-link problem in the thigh-calf plane, with the calf replaced by its knee-to-foot line.
        let reach = self.calf_reach();
        let skew = self.calf_skew();
        let l1 = self.thigh_length_m;
        let cos_knee = ((x * x + leg_height * leg_height - l1 * l1 - reach * reach)
            / (2.0 * l1 * reach))
            .clamp(-1.0, 1.0);
        let knee_line = -cos_knee.acos();
        let thigh =
            (-x).atan2(leg_height) - (reach * knee_line.sin()).atan2(l1 + reach * knee_line.cos());
        LegAngles {
            hip,
            thigh,
            calf: knee_line - skew,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> + Clone {
        (0..n).map(move |i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
    }

    #[test]
    fn inverse_round_trips_forward_over_reachable_foot_positions() {
        let geometry = LegGeometry::default();
        let mut checked = 0;
        for side in [Side::Left, Side::Right] {
            let lateral = side.sign() * geometry.thigh_offset_m;
            for x in grid(-0.2, 0.2, 9) {
                for dy in grid(-0.1, 0.1, 9) {
                    for z in grid(-0.40, -0.10, 13) {
                        let target = Vector3::new(x, lateral + dy, z);
                        // Reachable: the thigh-calf plane distance lies between folded and stretched.
                        let leg_height_sq =
                            target.y * target.y + target.z * target.z - lateral * lateral;
                        let planar = (x * x + leg_height_sq.max(0.0)).sqrt();
                        let (l1, l2) = (geometry.thigh_length_m, geometry.calf_reach());
                        if leg_height_sq < 0.01
                            || planar > l1 + l2 - 1e-3
                            || planar < (l1 - l2).abs() + 0.05
                        {
                            continue;
                        }
                        let angles = geometry.inverse(side, &target);
                        let reached = geometry.forward(side, angles);
                        assert_relative_eq!(reached, target, epsilon = 1e-9);
                        assert!(angles.calf < 0.0, "knee must bend backwards: {angles:?}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} reachable grid points");
    }

    #[test]
    fn inverse_recovers_the_angles_of_the_workspace_branch() {
        let geometry = LegGeometry::default();
        for side in [Side::Left, Side::Right] {
            for hip in grid(-0.6, 0.6, 7) {
                for thigh in grid(-0.5, 1.8, 9) {
                    for calf in grid(-2.6, -0.9, 9) {
                        let angles = LegAngles { hip, thigh, calf };
                        let foot = geometry.forward(side, angles);
                        // Foot below the hip-pitch joint in the leg plane: the branch the inverse solves for.
                        let lateral = side.sign() * geometry.thigh_offset_m;
                        let (sin_hip, cos_hip) = hip.sin_cos();
                        let plane_z = -foot.y * sin_hip + foot.z * cos_hip;
                        let plane_y = foot.y * cos_hip + foot.z * sin_hip;
                        assert_relative_eq!(plane_y, lateral, epsilon = 1e-12);
                        if plane_z > -0.02 {
                            continue;
                        }
                        let solved = geometry.inverse(side, &foot);
                        assert_relative_eq!(solved.hip, hip, epsilon = 1e-9);
                        assert_relative_eq!(solved.thigh, thigh, epsilon = 1e-9);
                        assert_relative_eq!(solved.calf, calf, epsilon = 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn straight_leg_points_down_under_the_thigh_joint() {
        let geometry = LegGeometry::default();
        let foot = geometry.foot_in_base(Leg::FrontLeft, LegAngles::default());
        assert_relative_eq!(foot.x, 0.1934 - 0.002, epsilon = 1e-12);
        assert_relative_eq!(foot.y, 0.0465 + 0.0955, epsilon = 1e-12);
        assert_relative_eq!(foot.z, -0.426, epsilon = 1e-12);
        let rear_right = geometry.hip_in_base(Leg::RearRight);
        assert_relative_eq!(
            rear_right,
            Vector3::new(-0.1934, -0.0465, 0.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn out_of_reach_targets_give_finite_angles() {
        let geometry = LegGeometry::default();
        for target in [
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::zeros(),
            Vector3::new(0.5, 0.5, 0.5),
        ] {
            let angles = geometry.inverse(Side::Right, &target);
            assert!(
                angles.to_array().iter().all(|a| a.is_finite()),
                "{target:?} -> {angles:?}"
            );
        }
    }
}
