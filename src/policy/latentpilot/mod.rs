//! LatentPilot (the seed paper's method) at a scale that trains on two CPU cores, in candle.
//!
//! A vision encoder turns the current RGB frame into visual tokens; a small causal transformer reads the
//! instruction's tokens, the visual tokens, one **Pilot slot** and the action position; a linear head gives the
//! action and one linear layer (the Pilot module) turns the slot's hidden state into the **Pilot Token** z_t. At
//! inference z_t is kept in the [`PilotCache`] and read into the next decision's slot, so the policy carries a
//! learned guess of what it will see next at the cost of one token. Training (privileged future frames, PilotLoop)
//! is in `crate::train`; the design and the measured results are in `docs/latentpilot.md`.

pub mod cache;
pub mod config;
pub mod depth;
pub mod error;
pub mod layers;
pub mod model;
pub mod params;
pub mod policy;
pub mod tokens;

pub use cache::PilotCache;
pub use config::ModelConfig;
pub use depth::{depth_code, depth_codes, DEPTH_STEP_M};
pub use error::{LatentPilotError, LatentPilotResult};
pub use model::{action_index, Decision, LatentPilotNet, Past, ACTIONS};
pub use policy::{LatentPilotFactory, LatentPilotModel, LatentPilotPolicy};
pub use tokens::{vocabulary, Tokenizer};
