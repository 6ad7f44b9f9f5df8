//! Configuration of the H1 DCM stepping controller (`robots/h1/dcm.toml`). Every field has a default, so an
//! empty file is the reference configuration; unknown keys are refused.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::command_limits::CommandLimits;
use super::error::H1DcmError;
use super::leg_kinematics::LegGeometry;
use crate::config_check::{require, require_all, Rule};

/// PD target and gains of one upper-body joint.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UpperBodyJoint {
    /// Target angle [rad].
    pub q: f64,
    /// Stiffness [N·m/rad].
    pub kp: f64,
    /// Damping [N·m·s/rad].
    pub kd: f64,
}

/// H1 DCM controller settings. Units SI; defaults in each field's doc.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct H1DcmConfig {
    /// Physics steps per control tick this controller is tuned for; `Session` callers should use it
    /// (default: 2, i.e. 250 Hz control on the 2 ms physics step).
    pub decimation: u32,
    /// Single-support duration; support switches on time, without contact sensing [s] (default: 0.4).
    pub step_time_s: f64,
    /// Lateral distance between the feet of the periodic gait [m] (default: 0.22).
    pub step_width_m: f64,
    /// Apex height of the swing ankle above the stance ankle [m] (default: 0.07).
    pub step_height_m: f64,
    /// Pelvis origin above the stance ankle axis, held constant; the pelvis is kept level [m] (default: 0.885).
    pub pelvis_height_m: f64,
    /// Ankle axis above the sole, used to measure the COM height above the ground for ω [m] (default: 0.07).
    pub ankle_height_m: f64,
    /// Centre-of-pressure reference ahead of the ankle; trims the sagittal COM bias [m] (default: 0.030).
    pub cop_offset_m: f64,
    /// Raibert trim: foothold shift per unit of COM-velocity error along the walking heading [s] (default: 0.1).
    pub raibert_gain_s: f64,
    /// Raibert trim across the heading [s] (default: 0.15). Damps the lateral rebound after a capture step: at 0.1
    /// a 0.4 m/s side push was caught by a full-reach step and then overshot into a fall towards the other side.
    pub lateral_raibert_gain_s: f64,
    /// Integral trim: foothold shift per metre of accumulated drift ∫(v − v*) dt; removes the steady velocity
    /// bias of the CoP model [m/m] (default: 0.0, off: its lateral part destabilises push recovery).
    pub integral_gain: f64,
    /// Step vector fed forward for a commanded velocity v, as a fraction of the LIPM's v·T [1] (default: 0.7). On
    /// this model the stepper walks ~30 % faster than the LIPM predicts (0.25 m/s for 10 s: 3.30 m at 1.0, 2.72 m
    /// at 0.7); a larger Raibert gain or a sagittal integral trim destabilised discrete actions instead.
    pub step_length_scale: f64,
    /// The same fraction for a backward command [1] (default: 0.85). Backward walking does not share the forward
    /// speed-up: at 0.7, −0.1 to −0.3 m/s walked 17–18 % slow; at 0.85 −0.2 m/s walks 9 % slow
    /// (robots/h1/NOTES-dcm.md, "Tracking the whole grid").
    pub backward_step_length_scale: f64,
    /// The same fraction across the heading, for a commanded lateral velocity [1] (default: 1.25). The stepper's
    /// sagittal speed-up does not happen laterally: 0.1 m/s walked 0.069 m/s at 0.7, 0.081 at 1.0, 0.092 at 1.25
    /// (robots/h1/NOTES-dcm.md, "Tracking the whole grid"; at 1.15 a 0.2 m/s leftward command, outside the
    /// envelope, fell in the first steps).
    pub lateral_step_length_scale: f64,
    /// The command envelope measured to walk without a fall (`[command_limits]`; defaults in [`CommandLimits`]).
    pub command_limits: CommandLimits,
    /// Bound on each heading-frame component of the accumulated drift (anti-windup) [m] (default: 0.3).
    pub max_drift_m: f64,
    /// Largest horizontal distance from the stance ankle to a foothold [m] (default: 0.6).
    pub max_step_reach_m: f64,
    /// Smallest lateral distance (in the heading frame) from the stance ankle to a foothold on the swing foot's
    /// own side, so the feet never cross or touch [m] (default: 0.12).
    pub min_step_width_m: f64,
    /// Linear command acceleration limit [m/s²] (default: 0.5).
    pub accel_limit_m_s2: f64,
    /// Yaw-rate command acceleration limit [rad/s²] (default: 2.0).
    pub yaw_accel_limit_rad_s2: f64,
    /// Largest hip-yaw angle the IK may use [rad] (default: 0.4).
    pub max_hip_yaw_rad: f64,
    /// Double-support settle after `reset`: lowers the pelvis to `pelvis_height_m` and shifts the COM over the
    /// first stance (right) foot before the first step [s] (default: 1.0).
    pub settle_time_s: f64,
    /// Leg joint stiffness, all five joints [N·m/rad] (default: 800).
    pub leg_kp: f64,
    /// Leg joint damping [N·m·s/rad] (default: 20).
    pub leg_kd: f64,
    /// Hip roll stiffness, both legs, instead of `leg_kp` [N·m/rad] (default: 3200). In single support the
    /// stance hip roll alone holds the pelvis level over the foot (the ankle has no roll joint); at `leg_kp` it
    /// gave way by ±3.5° every step and the sway grew into roll falls during turns.
    pub hip_roll_kp: f64,
    /// Hip roll damping instead of `leg_kd` [N·m·s/rad] (default: 80).
    pub hip_roll_kd: f64,
    /// Add MuJoCo's bias torque (gravity, Coriolis) as feed-forward on every joint (default: true).
    pub gravity_feedforward: bool,
    /// Add the stance-contact feed-forward −Jᵀ(0, 0, M g), split evenly in double support (default: true).
    pub contact_feedforward: bool,
    /// Where the single-support contact feed-forward force acts, ahead of the stance ankle along the foot [m]
    /// (default: 0.0, at the ankle).
    pub stance_load_ahead_m: f64,
    /// Leg link offsets (default: the H1's, `robots/h1/README.md`).
    pub leg: LegGeometry,
    /// Upper-body PD by joint name; every non-leg actuated joint must appear (default: torso 0 at 400/10; arms
    /// shoulder pitch 0, roll ±0.2, yaw 0, elbow 1.14 at 100/3).
    pub upper_body: BTreeMap<String, UpperBodyJoint>,
}

impl Default for H1DcmConfig {
    fn default() -> Self {
        let mut upper_body = BTreeMap::new();
        let joint = |q, kp, kd| UpperBodyJoint { q, kp, kd };
        upper_body.insert("torso".to_string(), joint(0.0, 400.0, 10.0));
        for (side, sign) in [("left", 1.0), ("right", -1.0)] {
            upper_body.insert(format!("{side}_shoulder_pitch"), joint(0.0, 100.0, 3.0));
            upper_body.insert(
                format!("{side}_shoulder_roll"),
                joint(sign * 0.2, 100.0, 3.0),
            );
            upper_body.insert(format!("{side}_shoulder_yaw"), joint(0.0, 100.0, 3.0));
            upper_body.insert(format!("{side}_elbow"), joint(1.14, 100.0, 3.0));
        }
        H1DcmConfig {
            decimation: 2,
            step_time_s: 0.4,
            step_width_m: 0.22,
            step_height_m: 0.07,
            pelvis_height_m: 0.885,
            ankle_height_m: 0.07,
            cop_offset_m: 0.030,
            raibert_gain_s: 0.1,
            lateral_raibert_gain_s: 0.15,
            integral_gain: 0.0,
            step_length_scale: 0.7,
            backward_step_length_scale: 0.85,
            lateral_step_length_scale: 1.25,
            command_limits: CommandLimits::default(),
            max_drift_m: 0.3,
            max_step_reach_m: 0.6,
            min_step_width_m: 0.12,
            accel_limit_m_s2: 0.5,
            yaw_accel_limit_rad_s2: 2.0,
            max_hip_yaw_rad: 0.4,
            settle_time_s: 1.0,
            leg_kp: 800.0,
            leg_kd: 20.0,
            hip_roll_kp: 3200.0,
            hip_roll_kd: 80.0,
            gravity_feedforward: true,
            contact_feedforward: true,
            stance_load_ahead_m: 0.0,
            leg: LegGeometry::default(),
            upper_body,
        }
    }
}

impl H1DcmConfig {
    /// Reads and validates a TOML file.
    pub fn load(path: &Path) -> Result<H1DcmConfig, H1DcmError> {
        let text = std::fs::read_to_string(path).map_err(|source| H1DcmError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let config: H1DcmConfig = toml::from_str(&text).map_err(|source| H1DcmError::Parse {
            path: path.to_path_buf(),
            source,
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks the invariants the controller relies on.
    pub fn validate(&self) -> Result<(), H1DcmError> {
        require_all(
            &[
                ("step_time_s", self.step_time_s),
                ("step_width_m", self.step_width_m),
                ("pelvis_height_m", self.pelvis_height_m),
                ("ankle_height_m", self.ankle_height_m),
                ("max_step_reach_m", self.max_step_reach_m),
                ("accel_limit_m_s2", self.accel_limit_m_s2),
                ("yaw_accel_limit_rad_s2", self.yaw_accel_limit_rad_s2),
                ("settle_time_s", self.settle_time_s),
                ("leg_kp", self.leg_kp),
                ("hip_roll_kp", self.hip_roll_kp),
                ("step_length_scale", self.step_length_scale),
                (
                    "backward_step_length_scale",
                    self.backward_step_length_scale,
                ),
                ("lateral_step_length_scale", self.lateral_step_length_scale),
                ("leg.thigh_length_m", self.leg.thigh_length_m),
                ("leg.shank_length_m", self.leg.shank_length_m),
            ],
            Rule::Positive,
        )?;
        require_all(
            &[
                ("step_height_m", self.step_height_m),
                ("raibert_gain_s", self.raibert_gain_s),
                ("lateral_raibert_gain_s", self.lateral_raibert_gain_s),
                ("integral_gain", self.integral_gain),
                ("max_drift_m", self.max_drift_m),
                ("min_step_width_m", self.min_step_width_m),
                ("max_hip_yaw_rad", self.max_hip_yaw_rad),
                ("leg_kd", self.leg_kd),
                ("hip_roll_kd", self.hip_roll_kd),
            ],
            Rule::NonNegative,
        )?;
        self.command_limits.validate()?;
        require("decimation", f64::from(self.decimation), Rule::AtLeast(1.0))?;
        // The stretched leg must reach below the pelvis height: hip depth + thigh + shank.
        let reach_m = self.leg.hip_yaw_in_pelvis_m[2].abs()
            + self.leg.thigh_length_m
            + self.leg.shank_length_m;
        require(
            "pelvis_height_m",
            self.pelvis_height_m,
            Rule::open(0.0, reach_m),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_toml_is_the_default() -> Result<(), toml::de::Error> {
        let config: H1DcmConfig = toml::from_str("")?;
        assert_eq!(config, H1DcmConfig::default());
        Ok(())
    }

    #[test]
    fn shipped_file_loads_and_equals_the_default() -> Result<(), H1DcmError> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/h1/dcm.toml");
        assert_eq!(H1DcmConfig::load(&path)?, H1DcmConfig::default());
        Ok(())
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused() {
        assert!(toml::from_str::<H1DcmConfig>("step_tme = 0.4").is_err());
        let config = H1DcmConfig {
            step_time_s: 0.0,
            ..H1DcmConfig::default()
        };
        assert!(matches!(
            config.validate(),
            Err(H1DcmError::InvalidConfig(e)) if e.key == "step_time_s"
        ));
        let config = H1DcmConfig {
            pelvis_height_m: 1.2,
            ..H1DcmConfig::default()
        };
        assert!(matches!(
            config.validate(),
            Err(H1DcmError::InvalidConfig(e)) if e.key == "pelvis_height_m"
        ));
    }
}
