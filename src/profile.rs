//! A robot's profile: everything every module needs to know about one robot, loaded once from its folder
//! `robots/<name>/`: `robot.toml` (model, feet, standing gains, which gait, `[safety]`, `[nav]`), the gait's own
//! file beside it, and `actions.toml` (how discrete actions are executed, optional).
//!
//! No module matches on a robot's name: a new robot is a new folder (and, if it walks in a new way, a new gait).
//!
//! Dependency rule: imports `robot`, `control`, `safety` and `nav`; `walker` and everything above read profiles.

use std::path::Path;

use crate::control::gait::{GaitConfig, GaitError};
use crate::control::{ExecutorConfig, ExecutorConfigError};
use crate::nav::NavConfig;
use crate::robot::{RobotConfig, RobotError};
use crate::safety::{SafetyConfig, SafetyError, SafetyMonitor};

/// A profile that cannot be loaded: the file and key are in the message.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// `robot.toml` is missing or invalid.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The gait or its file is unknown or invalid.
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// `actions.toml` is invalid.
    #[error(transparent)]
    Executor(#[from] ExecutorConfigError),
    /// A `[safety]` or `[nav]` section is invalid or incomplete.
    #[error("{path}: [{section}] {message}")]
    Section {
        /// The robot's `robot.toml`.
        path: std::path::PathBuf,
        /// `safety` or `nav`.
        section: &'static str,
        /// What is wrong and how to fix it.
        message: String,
    },
}

/// One robot, fully configured.
#[derive(Clone, Debug)]
pub struct RobotProfile {
    /// `robot.toml`: model, feet, standing gains.
    pub robot: RobotConfig,
    /// The gait controller's configuration.
    pub gait: GaitConfig,
    /// Fall and stuck rules.
    pub safety: SafetyConfig,
    /// Navigation-grid settings (footprint, height band).
    pub nav: NavConfig,
    /// How discrete actions are executed (defaults when there is no `actions.toml`).
    pub executor: ExecutorConfig,
}

impl RobotProfile {
    /// Loads the robot `name` from `robots_dir/<name>/`.
    pub fn load(robots_dir: &Path, name: &str) -> Result<RobotProfile, ProfileError> {
        Self::from_config(RobotConfig::load_named(robots_dir, name)?)
    }

    /// The profile of a parsed `robot.toml`: its `[safety]` and `[nav]` checked, the gait and actions files read
    /// from its folder.
    pub fn from_config(robot: RobotConfig) -> Result<RobotProfile, ProfileError> {
        let path = robot.file();
        let section_error = |section: &'static str, message: String| ProfileError::Section {
            path: path.clone(),
            section,
            message,
        };
        let safety: SafetyConfig = toml::Value::Table(robot.safety.clone())
            .try_into()
            .map_err(|e: toml::de::Error| {
                section_error(
                    "safety",
                    format!(
                        "{}; the height rule is the robot's own: set [safety.fall] min_base_height_above_foot_m \
                         and foot_to_sole_offset_m",
                        e.message()
                    ),
                )
            })?;
        SafetyMonitor::new(safety)
            .map_err(|e: SafetyError| section_error("safety", e.to_string()))?;
        for key in NavConfig::ROBOT_KEYS {
            if !robot.nav.contains_key(key) {
                return Err(section_error(
                    "nav",
                    format!(
                        "is missing `{key}`: the robot's own footprint and height must be given"
                    ),
                ));
            }
        }
        let nav: NavConfig = toml::Value::Table(robot.nav.clone())
            .try_into()
            .map_err(|e: toml::de::Error| section_error("nav", e.message().to_string()))?;
        nav.validate()
            .map_err(|e| section_error("nav", e.to_string()))?;
        let gait = GaitConfig::load_for(&robot)?;
        let executor = ExecutorConfig::load_for_robot(&robot.dir)?;
        Ok(RobotProfile {
            robot,
            gait,
            safety,
            nav,
            executor,
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.robot.name
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::paths::ProjectPaths;

    fn robots() -> std::path::PathBuf {
        ProjectPaths::discover().robots_dir()
    }

    #[test]
    fn the_shipped_robots_load() {
        let h1 = RobotProfile::load(&robots(), "h1").unwrap();
        assert_eq!(h1.name(), "h1");
        assert_eq!(h1.safety.fall.min_base_height_above_foot_m, 0.5);
        assert_eq!(h1.nav.max_block_height_m, 1.8);
        assert!(matches!(h1.gait, GaitConfig::H1Dcm(_)));
        let go2 = RobotProfile::load(&robots(), "go2").unwrap();
        assert_eq!(go2.safety.fall.min_base_height_above_foot_m, 0.15);
        assert_eq!(go2.nav.max_block_height_m, 0.45);
        assert!(matches!(go2.gait, GaitConfig::Go2Trot(_)));
    }

    /// A copy of the H1's folder under a temporary directory, with `robot.toml` edited by `edit`.
    fn edited_h1(name: &str, edit: impl Fn(&str) -> String) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("gaitgap-profile-{}-{name}", std::process::id()));
        let robot_dir = dir.join("h1");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&robot_dir).unwrap();
        for entry in std::fs::read_dir(robots().join("h1")).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), robot_dir.join(entry.file_name())).unwrap();
        }
        let text = std::fs::read_to_string(robot_dir.join("robot.toml")).unwrap();
        std::fs::write(robot_dir.join("robot.toml"), edit(&text)).unwrap();
        dir
    }

    #[test]
    fn a_robot_without_its_height_rule_is_refused_naming_the_file_and_keys() {
        let dir = edited_h1("no-fall", |t| {
            t.replace("min_base_height_above_foot_m = 0.5\n", "")
        });
        let err = RobotProfile::load(&dir, "h1").unwrap_err().to_string();
        assert!(
            err.contains("robot.toml")
                && err.contains("[safety]")
                && err.contains("min_base_height_above_foot_m"),
            "{err}"
        );
        let dir = edited_h1("no-nav", |t| t.replace("max_block_height_m = 1.8\n", ""));
        let err = RobotProfile::load(&dir, "h1").unwrap_err().to_string();
        assert!(
            err.contains("[nav]") && err.contains("max_block_height_m"),
            "{err}"
        );
        let dir = edited_h1("typo", |t| t.replace("[nav]\n", "[nav]\nradius = 2.0\n"));
        let err = RobotProfile::load(&dir, "h1").unwrap_err().to_string();
        assert!(err.contains("radius"), "{err}");
    }

    #[test]
    fn an_unknown_gait_names_the_known_ones() {
        let dir = edited_h1("gait", |t| {
            t.replace("gait = \"h1_dcm\"", "gait = \"h1_mpc\"")
        });
        let err = RobotProfile::load(&dir, "h1").unwrap_err().to_string();
        assert!(
            err.contains("h1_mpc") && err.contains("h1_dcm") && err.contains("go2_trot"),
            "{err}"
        );
    }

    mod hostile {
        use proptest::prelude::*;

        use super::*;
        use crate::hostile_input::{apply_bytes, apply_values, byte_edits, cases, value_edits};

        const ROBOTS: [&str; 2] = ["h1", "go2"];

        /// Any text as a robot's `robot.toml` gives a profile or an error that names a file (`robot.toml`, or the
        /// gait's file it points to) and what in it is wrong.
        fn loads_or_names_the_file(robot: &str, text: &str) -> Result<(), TestCaseError> {
            let path = robots().join(robot).join("robot.toml");
            let result = RobotConfig::from_toml(&path, text)
                .map_err(ProfileError::from)
                .and_then(RobotProfile::from_config);
            if let Err(e) = result {
                let message = e.to_string();
                prop_assert!(
                    message.contains(".toml") || message.contains("gait"),
                    "{}",
                    message
                );
            }
            Ok(())
        }

        proptest! {
            #![proptest_config(cases())]

            #[test]
            fn edited_values_load_or_name_the_file(robot in 0..ROBOTS.len(), edits in value_edits()) {
                let path = robots().join(ROBOTS[robot]).join("robot.toml");
                let text = std::fs::read_to_string(path).unwrap();
                let root: serde_json::Value = toml::from_str(&text).unwrap();
                // Edits TOML cannot hold (null, arrays of mixed tables) are skipped, not tested.
                if let Ok(edited) = toml::to_string(&apply_values(root, &edits)) {
                    loads_or_names_the_file(ROBOTS[robot], &edited)?;
                }
            }

            #[test]
            fn edited_bytes_load_or_name_the_file(robot in 0..ROBOTS.len(), edits in byte_edits()) {
                let path = robots().join(ROBOTS[robot]).join("robot.toml");
                let bytes = apply_bytes(&std::fs::read(path).unwrap(), &edits);
                loads_or_names_the_file(ROBOTS[robot], &String::from_utf8_lossy(&bytes))?;
            }
        }
    }
}
