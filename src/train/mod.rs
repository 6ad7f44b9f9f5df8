//! Training LatentPilot: imitation of the oracle with two-step future privilege, then PilotLoop.
//!
//! - [`batch`]: windows of consecutive decisions; each decision's privileged Pilot input is the pooled features
//!   of the next frame, its Pilot target those of the frame after.
//! - [`loss`]: L_act + λ·L_pil, and why both future features are stop-gradient.
//! - [`fit`]: epochs and AdamW steps ([`adamw`]: checkpointable moments).
//! - [`schedule`]: the learning rate over a stage's steps.
//! - [`run`]: the bootstrap and the PilotLoop rounds, checkpoints, resume, evaluations.
//!
//! Dependency rule: may import `policy::latentpilot`, `dataset`, `eval`; nothing imports it but the binary.

pub mod adamw;
pub mod batch;
pub mod config;
pub mod error;
pub mod fit;
pub mod loss;
pub mod plots;
pub mod run;
pub mod schedule;

pub use config::{LabelSource, TrainConfig};
pub use error::TrainError;
pub use fit::{EpochStats, StepReport};
pub use run::{run, StageResult, TrainReport};
