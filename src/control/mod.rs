//! Controllers: per-joint PD, standing, gaits (one folder each) and the discrete-action executor.
//!
//! Dependency rule: may import `robot`; never `bridge`, `session` or anything above.

pub mod locomotion;
pub mod pd;
pub mod stand;

pub use locomotion::{Locomotion, VelocityCommand};
pub use stand::StandController;
