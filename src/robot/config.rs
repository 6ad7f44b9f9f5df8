//! Per-robot configuration (`robots/<name>/robot.toml`), keyed by joint name.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::error::RobotError;

/// Position and velocity gains of one joint.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointGains {
    /// Stiffness [N·m/rad].
    pub kp: f64,
    /// Damping [N·m·s/rad].
    pub kd: f64,
}

/// A foot: the body whose position and Jacobian the controllers use, and its touch sensor.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FootConfig {
    /// Short name ("left", "FL", …).
    pub name: String,
    /// Body at the foot (H1: the ankle link; Go2: the foot sphere body).
    pub body: String,
    /// `touch` sensor summing the foot's normal contact force [N].
    pub touch_sensor: String,
}

/// Holding the home pose with joint PD.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StandConfig {
    /// Add MuJoCo's bias forces (`qfrc_bias`: gravity and Coriolis) of each joint as feed-forward torque
    /// (default: true).
    #[serde(default = "default_true")]
    pub gravity_feedforward: bool,
    /// Gains per actuated joint, by joint name. Every actuated joint must appear.
    pub gains: BTreeMap<String, JointGains>,
}

fn default_true() -> bool {
    true
}

/// Everything gaitgap needs to know about a robot beyond its MJCF.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Robot name ("h1", "go2").
    pub name: String,
    /// MJCF file, relative to the robot folder.
    pub mjcf: String,
    /// Root body carrying the free joint.
    pub base_body: String,
    /// Feet, in the order controllers index them.
    pub feet: Vec<FootConfig>,
    /// Standing controller.
    pub stand: StandConfig,
    /// Folder the file was loaded from (not in the file).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// Robots shipped in `robots/`.
pub const KNOWN_ROBOTS: [&str; 2] = ["h1", "go2"];

impl RobotConfig {
    /// Loads `robots/<name>/robot.toml` under `robots_dir`.
    pub fn load_named(robots_dir: &Path, name: &str) -> Result<RobotConfig, RobotError> {
        if !KNOWN_ROBOTS.contains(&name) {
            return Err(RobotError::UnknownRobot {
                name: name.to_string(),
                known: KNOWN_ROBOTS.join(", "),
            });
        }
        Self::load(&robots_dir.join(name).join("robot.toml"))
    }

    /// Loads a robot configuration file.
    pub fn load(path: &Path) -> Result<RobotConfig, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut config: RobotConfig = toml::from_str(&text).map_err(|e| RobotError::Config {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        config.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(config)
    }

    /// Absolute path of the MJCF.
    pub fn mjcf_path(&self) -> PathBuf {
        self.dir.join(&self.mjcf)
    }

    /// The file this configuration came from (for messages).
    pub fn file(&self) -> PathBuf {
        self.dir.join("robot.toml")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_are_refused_with_their_name() {
        let text = r#"
            name = "x"
            mjcf = "x.xml"
            base_body = "base"
            feet = []
            colour = "red"
            [stand]
            gains = {}
        "#;
        let err = toml::from_str::<RobotConfig>(text).unwrap_err().to_string();
        assert!(err.contains("colour"), "{err}");
    }

    #[test]
    fn unknown_robot_lists_the_known_ones() {
        let err = RobotConfig::load_named(Path::new("/nonexistent"), "spot")
            .unwrap_err()
            .to_string();
        assert!(err.contains("spot") && err.contains("h1, go2"), "{err}");
    }
}
