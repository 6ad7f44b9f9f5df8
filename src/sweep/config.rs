//! A sweep's configuration (`SWEEP.toml`, or the same from command-line flags): robots, execution mode, episodes,
//! seeds, the grid of swept parameters and the base noise every cell starts from. Everything is checked before
//! anything runs; each error names the key.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::control::ExecutionMode;
use crate::nav::FlashCollision;
use crate::noise::NoiseConfig;
use crate::paths::ProjectPaths;
use crate::policy::PolicyKind;
use crate::robot::config::robot_names;
use crate::safety::FallCheck;

/// A configuration that cannot run; the message names the key.
#[derive(Debug, thiserror::Error)]
pub enum SweepConfigError {
    /// The TOML is unreadable or has an unknown key.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde's message (names the key and line).
        message: String,
    },
    /// A key's value is invalid.
    #[error("sweep key `{key}`: {message}")]
    Invalid {
        /// TOML path (`grid.friction`, `robots`, `noise.physical.strength`).
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

fn invalid(key: impl Into<String>, message: impl Into<String>) -> SweepConfigError {
    SweepConfigError::Invalid {
        key: key.into(),
        message: message.into(),
    }
}

/// One sweepable parameter: a name on the command line and in `[grid]`, and the noise key it sets.
#[derive(Clone, Copy, Debug)]
pub struct SweepParameter {
    /// Name in `[grid]` and in `--param NAME=…`.
    pub name: &'static str,
    /// The noise configuration key it sets (its range is that key's).
    pub key: &'static str,
    /// Unit of the values.
    pub unit: &'static str,
    /// Values must be whole numbers.
    pub integer: bool,
    apply: fn(&mut NoiseConfig, f64),
}

/// Every sweepable parameter.
pub const PARAMETERS: &[SweepParameter] = &[
    SweepParameter {
        name: "friction",
        key: "physical.friction",
        unit: "-",
        integer: false,
        apply: |n, v| n.physical.friction = Some(v),
    },
    SweepParameter {
        name: "push",
        key: "pushes.magnitude_m_s",
        unit: "m/s",
        integer: false,
        apply: |n, v| n.pushes.magnitude_m_s = v,
    },
    SweepParameter {
        name: "push_rate",
        key: "pushes.rate_hz",
        unit: "1/s",
        integer: false,
        apply: |n, v| n.pushes.rate_hz = v,
    },
    SweepParameter {
        name: "mass",
        key: "physical.payload_kg",
        unit: "kg",
        integer: false,
        apply: |n, v| n.physical.payload_kg = v,
    },
    SweepParameter {
        name: "com_offset",
        key: "physical.payload_offset_m",
        unit: "m",
        integer: false,
        apply: |n, v| n.physical.payload_offset_m = v,
    },
    SweepParameter {
        name: "strength",
        key: "physical.strength",
        unit: "-",
        integer: false,
        apply: |n, v| n.physical.strength = v,
    },
    SweepParameter {
        name: "weak_joint_strength",
        key: "physical.weak_joint_strength",
        unit: "-",
        integer: false,
        apply: |n, v| n.physical.weak_joint_strength = v,
    },
    SweepParameter {
        name: "damping",
        key: "physical.damping_scale",
        unit: "-",
        integer: false,
        apply: |n, v| n.physical.damping_scale = v,
    },
    SweepParameter {
        name: "frictionloss",
        key: "physical.frictionloss_nm",
        unit: "N·m",
        integer: false,
        apply: |n, v| n.physical.frictionloss_nm = v,
    },
    SweepParameter {
        name: "armature",
        key: "physical.armature_kgm2",
        unit: "kg·m²",
        integer: false,
        apply: |n, v| n.physical.armature_kgm2 = v,
    },
    SweepParameter {
        name: "bumps",
        key: "physical.bump_height_m",
        unit: "m",
        integer: false,
        apply: |n, v| n.physical.bump_height_m = v,
    },
    SweepParameter {
        name: "latency",
        key: "signal.latency_ticks",
        unit: "control ticks",
        integer: true,
        apply: |n, v| n.signal.latency_ticks = v as u32,
    },
    SweepParameter {
        name: "imu_noise",
        key: "signal.imu_tilt_std_rad",
        unit: "rad",
        integer: false,
        apply: |n, v| n.signal.imu_tilt_std_rad = v,
    },
    SweepParameter {
        name: "gyro_noise",
        key: "signal.imu_gyro_std_rad_s",
        unit: "rad/s",
        integer: false,
        apply: |n, v| n.signal.imu_gyro_std_rad_s = v,
    },
    SweepParameter {
        name: "velocity_noise",
        key: "signal.velocity_std_m_s",
        unit: "m/s",
        integer: false,
        apply: |n, v| n.signal.velocity_std_m_s = v,
    },
    SweepParameter {
        name: "encoder_noise",
        key: "signal.encoder_std_rad",
        unit: "rad",
        integer: false,
        apply: |n, v| n.signal.encoder_std_rad = v,
    },
    SweepParameter {
        name: "torque_noise",
        key: "signal.torque_std_nm",
        unit: "N·m",
        integer: false,
        apply: |n, v| n.signal.torque_std_nm = v,
    },
];

/// The parameter called `name`.
pub fn parameter(name: &str) -> Option<&'static SweepParameter> {
    PARAMETERS.iter().find(|p| p.name == name)
}

/// Names of every sweepable parameter, comma-separated.
pub fn parameter_names() -> String {
    PARAMETERS
        .iter()
        .map(|p| p.name)
        .collect::<Vec<_>>()
        .join(", ")
}

impl SweepParameter {
    /// `base` with this parameter set to `value`, checked against the key's range.
    pub fn apply(&self, base: &NoiseConfig, value: f64) -> Result<NoiseConfig, SweepConfigError> {
        let here = format!("grid.{}", self.name);
        if self.integer && !(value.is_finite() && value >= 0.0 && value.fract() == 0.0) {
            return Err(invalid(
                here,
                format!("{value} is not a whole number of {}", self.unit),
            ));
        }
        let mut noise = base.clone();
        (self.apply)(&mut noise, value);
        noise.validate().map_err(|e| {
            invalid(
                here,
                format!(
                    "{value} [{}] is out of range: {} {}",
                    self.unit, e.key, e.rule
                ),
            )
        })?;
        Ok(noise)
    }
}

fn default_robots() -> Vec<String> {
    vec!["h1".to_string()]
}
fn default_episodes() -> PathBuf {
    PathBuf::from("scenes/episodes/demo.json.gz")
}
fn default_seeds() -> Vec<u64> {
    vec![0]
}
fn default_max_actions() -> usize {
    500
}
fn default_success_distance() -> f64 {
    3.0
}
fn default_policy() -> PolicyKind {
    PolicyKind::Oracle
}

/// A sweep: every cell of the grid (× robot) runs every episode with every seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Robots (default `["h1"]`); each is a separate set of cells.
    #[serde(default = "default_robots")]
    pub robots: Vec<String>,
    /// Execution mode: `closed-loop` (default), `vlnpe` or `flash`.
    #[serde(default)]
    pub exec: ExecutionMode,
    /// Policy: `oracle` (default), `random` or `forward`.
    #[serde(default = "default_policy")]
    pub policy: PolicyKind,
    /// Episode file, relative to the checkout when not absolute (default `scenes/episodes/demo.json.gz`).
    #[serde(default = "default_episodes")]
    pub episodes: PathBuf,
    /// Only the first N valid episodes (default: all).
    #[serde(default)]
    pub limit: Option<usize>,
    /// Noise seeds; each episode runs once per seed (default `[0]`).
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// Action cap per episode (default 500, as VLN-CE).
    #[serde(default = "default_max_actions")]
    pub max_actions: usize,
    /// Success radius [m] (default 3.0).
    #[serde(default = "default_success_distance")]
    pub success_distance_m: f64,
    /// What a collision does to a flash FORWARD: `slide` (default, VLN-CE's), `cancel` (VLN-PE's) or `none`.
    #[serde(default)]
    pub flash_collision: FlashCollision,
    /// When falls and stuck events end an episode: `tick` (default) or `action-end` (VLN-PE's).
    #[serde(default)]
    pub fall_check: FallCheck,
    /// Swept parameters and their values, e.g. `friction = [1.0, 0.6, 0.4]` (see [`PARAMETERS`]).
    #[serde(default)]
    pub grid: BTreeMap<String, Vec<f64>>,
    /// Noise every cell starts from before its grid values are set (default: none).
    #[serde(default)]
    pub noise: NoiseConfig,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            robots: default_robots(),
            exec: ExecutionMode::ClosedLoop,
            policy: default_policy(),
            episodes: default_episodes(),
            limit: None,
            seeds: default_seeds(),
            max_actions: default_max_actions(),
            success_distance_m: default_success_distance(),
            flash_collision: FlashCollision::default(),
            fall_check: FallCheck::default(),
            grid: BTreeMap::new(),
            noise: NoiseConfig::default(),
        }
    }
}

impl SweepConfig {
    /// Reads and checks `path`.
    pub fn load(path: &std::path::Path) -> Result<SweepConfig, SweepConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_toml(path, &text)
    }

    /// Parses `text`, read from `path` (named in messages). Checks nothing beyond the syntax and types: call
    /// [`SweepConfig::validate`] before running.
    pub fn from_toml(path: &std::path::Path, text: &str) -> Result<SweepConfig, SweepConfigError> {
        toml::from_str(text).map_err(|e| SweepConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Parses `--param name=v1,v2,…` into the grid (replacing that parameter's values).
    pub fn set_param(&mut self, text: &str) -> Result<(), SweepConfigError> {
        let Some((name, values)) = text.split_once('=') else {
            return Err(invalid(
                "--param",
                format!(
                    "`{text}` is not NAME=V1,V2,… (names: {})",
                    parameter_names()
                ),
            ));
        };
        let name = name.trim();
        let values: Result<Vec<f64>, _> = values
            .split(',')
            .filter(|v| !v.trim().is_empty())
            .map(|v| v.trim().parse::<f64>())
            .collect();
        let values =
            values.map_err(|e| invalid(format!("grid.{name}"), format!("`{text}`: {e}")))?;
        self.grid.insert(name.to_string(), values);
        Ok(())
    }

    /// Checks every key; the first error names it. Nothing has run yet when this fails.
    pub fn validate(&self) -> Result<(), SweepConfigError> {
        if self.robots.is_empty() {
            return Err(invalid("robots", "is empty; give at least one of h1, go2"));
        }
        let known = robot_names(&ProjectPaths::discover().robots_dir());
        for (i, robot) in self.robots.iter().enumerate() {
            if !known.contains(robot) {
                return Err(invalid(
                    format!("robots[{i}]"),
                    format!(
                        "unknown robot `{robot}` (no robots/{robot}/robot.toml); known: {}",
                        known.join(", ")
                    ),
                ));
            }
            if self.robots[..i].contains(robot) {
                return Err(invalid(
                    format!("robots[{i}]"),
                    format!("`{robot}` is listed twice"),
                ));
            }
        }
        if self.seeds.is_empty() {
            return Err(invalid(
                "seeds",
                "is empty; give at least one seed, e.g. [0]",
            ));
        }
        if self.max_actions == 0 {
            return Err(invalid("max_actions", "must be at least 1"));
        }
        if !(self.success_distance_m.is_finite() && self.success_distance_m > 0.0) {
            return Err(invalid(
                "success_distance_m",
                format!("must be > 0 m, got {}", self.success_distance_m),
            ));
        }
        if self.limit == Some(0) {
            return Err(invalid("limit", "must be at least 1"));
        }
        self.noise.validate().map_err(|e| {
            invalid(
                format!("noise.{}", e.key),
                format!("{} {}", e.value, e.rule),
            )
        })?;
        if self.grid.is_empty() {
            return Err(invalid(
                "grid",
                format!(
                    "is empty: sweep at least one parameter, e.g. friction = [1.0, 0.5] (parameters: {})",
                    parameter_names()
                ),
            ));
        }
        for (name, values) in &self.grid {
            let Some(param) = parameter(name) else {
                return Err(invalid(
                    format!("grid.{name}"),
                    format!("unknown sweep parameter; valid: {}", parameter_names()),
                ));
            };
            if values.is_empty() {
                return Err(invalid(format!("grid.{name}"), "has no values"));
            }
            for (i, value) in values.iter().enumerate() {
                if values[..i].contains(value) {
                    return Err(invalid(
                        format!("grid.{name}"),
                        format!("{value} is listed twice"),
                    ));
                }
                param.apply(&self.noise, *value)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(text: &str) -> Result<SweepConfig, SweepConfigError> {
        let config = SweepConfig::from_toml(std::path::Path::new("test.toml"), text)?;
        config.validate()?;
        Ok(config)
    }

    fn key_of(err: SweepConfigError) -> String {
        match err {
            SweepConfigError::Invalid { key, .. } => key,
            SweepConfigError::Parse { message, .. } => message,
        }
    }

    #[test]
    fn a_valid_config_with_defaults() {
        let c =
            config("robots = [\"h1\", \"go2\"]\n[grid]\nfriction = [1.0, 0.5]\npush = [0, 0.5]\n")
                .unwrap();
        assert_eq!(c.seeds, [0]);
        assert_eq!(c.exec, ExecutionMode::ClosedLoop);
        assert_eq!(c.grid.len(), 2);
    }

    #[test]
    fn unknown_parameter_is_refused_listing_the_valid_ones() {
        let err = config("[grid]\nfrction = [1.0]\n").unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("grid.frction") && text.contains("friction, push"),
            "{text}"
        );
    }

    #[test]
    fn out_of_range_value_names_the_key_and_range() {
        let err = config("[grid]\nfriction = [1.0, 3.0]\n").unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("grid.friction") && text.contains("(0, 2]"),
            "{text}"
        );
        assert_eq!(
            key_of(config("[grid]\nstrength = [0.0]\n").unwrap_err()),
            "grid.strength"
        );
        assert_eq!(
            key_of(config("[grid]\nlatency = [1.5]\n").unwrap_err()),
            "grid.latency"
        );
        assert_eq!(
            key_of(config("[grid]\npush = [-1]\n").unwrap_err()),
            "grid.push"
        );
    }

    #[test]
    fn empty_grids_are_refused() {
        assert_eq!(key_of(config("robots = [\"go2\"]\n").unwrap_err()), "grid");
        assert_eq!(
            key_of(config("[grid]\nfriction = []\n").unwrap_err()),
            "grid.friction"
        );
    }

    #[test]
    fn other_keys_are_checked() {
        let err = config("robot = [\"h1\"]\n[grid]\nfriction = [1.0]\n").unwrap_err();
        assert!(key_of(err).contains("robot"));
        assert_eq!(
            key_of(config("robots = [\"atlas\"]\n[grid]\nfriction = [1.0]\n").unwrap_err()),
            "robots[0]"
        );
        assert_eq!(
            key_of(config("seeds = []\n[grid]\nfriction = [1.0]\n").unwrap_err()),
            "seeds"
        );
        assert_eq!(
            key_of(
                config("[noise.physical]\nstrength = 2.0\n[grid]\nfriction = [1.0]\n").unwrap_err()
            ),
            "noise.physical.strength"
        );
        let err =
            config("[noise.physical]\nstrenght = 1.0\n[grid]\nfriction = [1.0]\n").unwrap_err();
        assert!(key_of(err).contains("strenght"));
    }

    #[test]
    fn flags_build_the_same_grid() {
        let mut c = SweepConfig::default();
        c.set_param("friction=1.0,0.6, 0.4").unwrap();
        assert_eq!(c.grid["friction"], [1.0, 0.6, 0.4]);
        assert!(c.set_param("friction").is_err());
        assert_eq!(key_of(c.set_param("push=0,x").unwrap_err()), "grid.push");
    }

    mod hostile {
        use proptest::prelude::*;

        use super::*;
        use crate::hostile_input::{apply_bytes, apply_values, byte_edits, cases, value_edits};

        const SAMPLES: [&str; 2] = [
            include_str!("../../sweeps/friction_push.toml"),
            include_str!("../../sweeps/push_fine.toml"),
        ];

        /// Any text is a config or a parse error naming the file; a config validates or names the key.
        fn parses_or_names_the_problem(text: &str) -> Result<(), TestCaseError> {
            match SweepConfig::from_toml(std::path::Path::new("hostile-sweep.toml"), text) {
                Ok(config) => match config.validate() {
                    Ok(()) => {
                        // A config that validates has only finite grid values.
                        prop_assert!(config.grid.values().flatten().all(|v| v.is_finite()));
                    }
                    Err(SweepConfigError::Invalid { key, message }) => {
                        prop_assert!(!key.is_empty() && !message.is_empty());
                    }
                    Err(e) => prop_assert!(false, "validation gave a parse error: {}", e),
                },
                Err(e) => prop_assert!(e.to_string().contains("hostile-sweep.toml"), "{}", e),
            }
            Ok(())
        }

        proptest! {
            #![proptest_config(cases())]

            #[test]
            fn edited_values_parse_or_name_the_problem(sample in 0..SAMPLES.len(), edits in value_edits()) {
                let root: serde_json::Value = toml::from_str(SAMPLES[sample]).expect("the samples are TOML");
                // Edits TOML cannot hold (null, arrays of mixed tables) are skipped, not tested.
                if let Ok(text) = toml::to_string(&apply_values(root, &edits)) {
                    parses_or_names_the_problem(&text)?;
                }
            }

            #[test]
            fn edited_bytes_parse_or_name_the_problem(sample in 0..SAMPLES.len(), edits in byte_edits()) {
                let bytes = apply_bytes(SAMPLES[sample].as_bytes(), &edits);
                parses_or_names_the_problem(&String::from_utf8_lossy(&bytes))?;
            }
        }
    }
}
