//! Robots: configuration, the compiled model's names, name-based maps, and typed per-tick state.

pub mod camera;
pub mod config;
pub mod error;
pub mod joint_map;
pub mod model_info;
#[allow(clippy::module_inception)]
pub mod robot;
pub mod state;

pub use camera::{CameraConfig, CameraFrame, CameraIntrinsics, CameraMount, CameraPreset};
pub use config::{FootConfig, JointGains, RobotConfig, StandConfig};
pub use error::RobotError;
pub use joint_map::{ActuatedJoint, FreeJoint, JointMap};
pub use model_info::ModelInfo;
pub use robot::Robot;
pub use state::{FootState, JointCommand, RobotState};
