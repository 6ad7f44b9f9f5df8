//! The shared-memory bridge to the sim process: segment, supervision, lockstep. The wire itself (layout,
//! per-tick records, futex signalling, mapping) is the `gaitgap-wire` crate, re-exported as [`wire`].
//!
//! Dependency rule: nothing here imports from `robot`, `control` or anything above.

#[allow(unsafe_code)]
pub mod affinity;
pub mod divergence;
pub mod error;
pub mod interrupt;
pub mod link;
#[allow(unsafe_code)]
pub mod process;
pub mod segment;
pub mod stale;

pub use gaitgap_wire as wire;

pub use error::BridgeError;
pub use link::{LinkOptions, SimCommand, SimLink, SimState};
pub use process::SimProgram;
pub use segment::Segment;
pub use wire::{command_flags, Capacity, CommandHeader, StateHeader, WaitStrategy};
