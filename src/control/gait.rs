//! Which gait controller each robot walks with, loaded from its TOML file in the robot folder.

use crate::robot::{Robot, RobotConfig};

use super::go2_trot::{Go2Trot, Go2TrotConfig, Go2TrotError};
use super::h1_dcm::{ControlError as H1DcmError, H1Dcm, H1DcmConfig};
use super::locomotion::Locomotion;

/// A gait that could not be configured.
#[derive(Debug, thiserror::Error)]
pub enum GaitError {
    /// The Go2 trot configuration or binding failed.
    #[error(transparent)]
    Go2Trot(#[from] Go2TrotError),
    /// The H1 DCM configuration or binding failed.
    #[error(transparent)]
    H1Dcm(#[from] H1DcmError),
    /// No gait is known for this robot.
    #[error("no gait controller for robot `{0}` (known: go2 → robots/go2/trot.toml, h1 → robots/h1/dcm.toml)")]
    NoGait(String),
}

/// A loaded gait configuration, before it is bound to a model.
#[derive(Clone, Debug)]
pub enum GaitConfig {
    /// Go2 kinematic trot (`robots/go2/trot.toml`).
    Go2Trot(Go2TrotConfig),
    /// H1 capture-point stepping (`robots/h1/dcm.toml`).
    H1Dcm(H1DcmConfig),
}

impl GaitConfig {
    /// The gait of `robot`, from its folder.
    pub fn load_for(robot: &RobotConfig) -> Result<GaitConfig, GaitError> {
        match robot.name.as_str() {
            "go2" => Ok(GaitConfig::Go2Trot(Go2TrotConfig::load_from_robot_dir(
                &robot.dir,
            )?)),
            "h1" => Ok(GaitConfig::H1Dcm(H1DcmConfig::load(
                &robot.dir.join("dcm.toml"),
            )?)),
            other => Err(GaitError::NoGait(other.to_string())),
        }
    }

    /// Physics steps per control tick the gait was tuned for.
    pub fn decimation(&self) -> u32 {
        match self {
            GaitConfig::Go2Trot(config) => config.decimation,
            GaitConfig::H1Dcm(config) => config.decimation,
        }
    }

    /// Binds the gait to the loaded model (joints by name).
    pub fn build(self, robot: &Robot) -> Result<Box<dyn Locomotion>, GaitError> {
        Ok(match self {
            GaitConfig::Go2Trot(config) => Box::new(Go2Trot::new(config, robot)?),
            GaitConfig::H1Dcm(config) => Box::new(H1Dcm::new(config, robot)?),
        })
    }
}
