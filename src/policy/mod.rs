//! Navigation policies: observation in, an action or a chunk of actions out, `reset` per episode.
//!
//! Built in: [`OraclePolicy`] (Habitat's shortest-path follower, re-planned from the measured pose every decision),
//! [`RandomPolicy`] and [`ForwardPolicy`] (baselines), and [`remote`]: a VLN model server over HTTP
//! (`docs/remote-policies.md`). Learned policies implement the same trait.
//!
//! A policy that sees pixels says so with [`Policy::sensors`]: the episode then renders exactly one camera frame per
//! decision, hands it to the policy in [`Observation::camera`] and logs that same frame. Blind policies render
//! nothing, so their results do not depend on whether a camera exists.
//!
//! Dependency rule: may import `control` (actions), `nav` (planning), `episodes` and `robot` (the camera's
//! configuration and frames); never `bridge` or `session`.

pub mod factory;
pub mod forward;
pub mod kind;
pub mod latentpilot;
pub mod oracle;
pub mod random;
pub mod remote;

use nalgebra::Point3;

use crate::control::{DiscreteAction, Pose2};
use crate::robot::{CameraConfig, CameraFrame};

pub use factory::PolicyFactory;
pub use forward::ForwardPolicy;
pub use kind::PolicyKind;
pub use oracle::{OracleConfig, OraclePolicy};
pub use random::RandomPolicy;

/// What a policy learns at the start of an episode.
#[derive(Clone, Debug)]
pub struct EpisodeContext {
    /// Episode id.
    pub episode_id: String,
    /// Instruction text (what a VLN model is given).
    pub instruction: String,
    /// Goal position, z-up world [m]. **Privileged**: only privileged policies such as the oracle may use it; a
    /// policy evaluated as a VLN agent reads the instruction and the camera.
    pub goal: Point3<f64>,
    /// Episode index in its file (seeds per-episode randomness).
    pub index: usize,
}

/// What a policy sees at each decision.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Measured base pose (x, y, heading) in the world. **Privileged**: a real robot has no such map frame; only
    /// privileged policies (the oracle) may use it.
    pub pose: Pose2,
    /// Actions taken so far in this episode.
    pub step: usize,
    /// Sim time since the episode started [s].
    pub time_s: f64,
    /// The egocentric frame rendered for this decision: RGB (u8, H×W×3, row-major), metric depth (f32 [m]), the
    /// intrinsics and the optical camera frame in the world. `Some` exactly when [`Policy::sensors`] asks for it.
    pub camera: Option<&'a CameraFrame>,
}

/// What a policy needs rendered at each decision. The sim renders RGB and depth together in one frame (depth is a
/// second pass of the same scene update), so `rgb` and `depth` declare what the policy reads rather than select
/// passes.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorRequest {
    /// The camera: resolution and horizontal field of view (its `name` is the model camera, `ego` by default).
    pub camera: CameraConfig,
    /// The policy reads the RGB image.
    pub rgb: bool,
    /// The policy reads the metric depth image.
    pub depth: bool,
}

/// A policy failure (the episode ends as `error` with this text).
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// The policy cannot act (a remote server down, a planner failure, …).
    #[error("policy `{policy}` failed: {message}")]
    Failed {
        /// Policy name.
        policy: String,
        /// What happened.
        message: String,
    },
}

/// A navigation policy.
pub trait Policy: Send {
    /// Short name for reports.
    fn name(&self) -> &str;
    /// What the policy needs rendered at each decision (default: nothing, a blind policy).
    fn sensors(&self) -> Option<&SensorRequest> {
        None
    }
    /// Prepares for a new episode.
    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError>;
    /// The next action(s): a chunk of one or more actions, executed in order (a STOP ends the episode).
    fn act(&mut self, observation: &Observation<'_>) -> Result<Vec<DiscreteAction>, PolicyError>;
}
