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
    /// The gait controller the robot walks with (`h1_dcm`, `go2_trot`); its own file sits beside this one.
    pub gait: String,
    /// `[safety]`: fall and stuck rules, read by `profile::RobotProfile` into `safety::SafetyConfig` (kept raw here:
    /// the robot layer does not depend on `safety`).
    #[serde(default)]
    pub safety: toml::Table,
    /// `[nav]`: footprint and height band of the navigation grid, read by `profile::RobotProfile` into
    /// `nav::NavConfig`.
    #[serde(default)]
    pub nav: toml::Table,
    /// Folder the file was loaded from (not in the file).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// The robots under `robots_dir`: every folder holding a `robot.toml`, sorted by name.
pub fn robot_names(robots_dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(robots_dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|entry| entry.path().join("robot.toml").is_file())
        .filter_map(|entry| entry.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    names
}

impl RobotConfig {
    /// Loads `robots/<name>/robot.toml` under `robots_dir`; a name without such a folder is refused listing the
    /// robots there.
    pub fn load_named(robots_dir: &Path, name: &str) -> Result<RobotConfig, RobotError> {
        let path = robots_dir.join(name).join("robot.toml");
        let plain_name =
            !name.is_empty() && !name.contains(['/', '\\']) && name != "." && name != "..";
        if !plain_name || !path.is_file() {
            return Err(RobotError::UnknownRobot {
                name: name.to_string(),
                known: robot_names(robots_dir).join(", "),
            });
        }
        Self::load(&path)
    }

    /// Loads a robot configuration file.
    pub fn load(path: &Path) -> Result<RobotConfig, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(path, &text)
    }

    /// Parses `text`, read from `path` (named in messages; its folder is where the MJCF is looked for).
    pub fn from_toml(path: &Path, text: &str) -> Result<RobotConfig, RobotError> {
        let mut config: RobotConfig = toml::from_str(text).map_err(|e| RobotError::Config {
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
            gait = "g"
            colour = "red"
            [stand]
            gains = {}
        "#;
        let err = toml::from_str::<RobotConfig>(text).unwrap_err().to_string();
        assert!(err.contains("colour"), "{err}");
    }

    #[test]
    fn unknown_robot_lists_the_robot_folders() {
        let robots = crate::paths::ProjectPaths::discover().robots_dir();
        let err = RobotConfig::load_named(&robots, "spot")
            .unwrap_err()
            .to_string();
        assert!(err.contains("spot") && err.contains("go2, h1"), "{err}");
        assert!(RobotConfig::load_named(&robots, "../robots/h1").is_err());
        assert_eq!(robot_names(&robots), ["go2", "h1"]);
    }
}
