//! Training data for learned policies: per decision the frame the policy would see, the expert's action, the
//! executed action and the pose, recorded in shards that training reads without re-rendering.
//!
//! [`collect`] runs an evaluation whose policy records while it drives ([`collector`]): the oracle (imitation data)
//! or a learned policy with the oracle taking over (PilotLoop's rollouts). [`shard`] is the folder format.
//! Splits are separate folders recorded from separate scene folders (`docs/latentpilot.md`).
//!
//! Dependency rule: may import `campaign`, `eval`, `policy`, `episodes`; nothing imports it but `train`.

pub mod collect;
pub mod collector;
pub mod error;
pub mod record;
pub mod shard;

pub use collect::{collect, reference_paths, CollectConfig, Collected};
pub use collector::{distance_to_path, Driver, RecordingFactory};
pub use error::DatasetError;
pub use record::{DecisionRecord, EpisodeEntry};
pub use shard::{Dataset, DatasetIndex, DatasetWriter};
