//! Controllers: per-joint PD, standing, and (in their own files) gaits and the discrete-action executor.
//!
//! Dependency rule: may import `robot`; never `bridge`, `session` or anything above.

pub mod pd;
pub mod stand;

pub use stand::StandController;
