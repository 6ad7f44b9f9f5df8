//! Controllers: per-joint PD, standing, gaits (one folder each) and the discrete-action executor.
//!
//! Dependency rule: may import `robot`; never `bridge`, `session` or anything above.

pub mod action_executor;
pub mod discrete_action;
pub mod gait;
pub mod locomotion;
pub mod pd;
pub mod stand;

pub use action_executor::{
    ActionExecutor, ActionOutcome, ExecutionMode, ExecutorConfig, ExecutorConfigError,
    ExecutorStep, Pose2,
};
pub use discrete_action::{ActionSizes, DiscreteAction};
pub use locomotion::{Locomotion, VelocityCommand};
pub use stand::StandController;
pub mod go2_trot;
pub mod h1_dcm;
