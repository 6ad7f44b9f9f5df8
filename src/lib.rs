//! gaitgap: physics-embodiment evaluation for vision-and-language navigation on MuJoCo.
//!
//! A Rust policy process drives a MuJoCo simulation in a Python process through shared memory, in lockstep.
//! See `docs/architecture.md` for the module map and the dependency rule.

// `unsafe` (shared memory, futexes, signals, CPU affinity) lives in `bridge` only; each module there that needs it
// opts in.
#![deny(unsafe_code)]

pub mod bridge;
pub mod campaign;
pub mod config_check;
pub mod control;
pub mod dataset;
pub mod episode;
pub mod episodegen;
pub mod episodes;
pub mod eval;
#[cfg(test)]
pub(crate) mod hostile_input;
pub mod log;
pub mod math;
pub mod metrics;
pub mod nav;
pub mod noise;
pub mod paths;
pub mod policy;
pub mod process_stats;
pub mod profile;
pub mod recorder;
pub mod rng;
pub mod robot;
pub mod safety;
pub mod scenario;
pub mod scenegen;
pub mod session;
pub mod storage;
pub mod sweep;
pub mod train;
pub mod walker;
pub mod workers;
