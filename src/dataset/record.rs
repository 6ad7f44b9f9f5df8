//! One decision as training data.

use serde::{Deserialize, Serialize};

/// What the policy saw and what was done at one decision.
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionRecord {
    /// Decision number in its episode (0 first).
    pub step: u32,
    /// Measured base pose (x [m], y [m], heading [rad]) in the world when the frame was rendered.
    pub pose: [f32; 3],
    /// What the expert (the oracle) would do here, VLN-CE's code (0 STOP, 1 FORWARD, 2 LEFT, 3 RIGHT).
    pub expert: u8,
    /// What was executed here: the expert's action while it drives (imitation data, a takeover), else the
    /// learned policy's.
    pub executed: u8,
    /// True when the expert drove this decision (always, in imitation data).
    pub expert_drove: bool,
    /// The frame, image_size² × 3 bytes, row-major, top row first.
    pub rgb: Vec<u8>,
    /// The frame's depth codes (`policy::latentpilot::depth_code`), image_size² bytes; empty when the dataset
    /// records no depth.
    pub depth: Vec<u8>,
    /// The learned policy's Pilot Token z_t after this decision (rollouts only; empty in imitation data).
    pub pilot: Vec<f32>,
}

/// One recorded episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeEntry {
    /// Episode id in the episode file.
    pub episode_id: String,
    /// Scene id.
    pub scene_id: String,
    /// Instruction text.
    pub instruction: String,
    /// Shard file (in the dataset folder) holding its decisions.
    pub shard: String,
    /// First row of its decisions in the shard.
    pub first_row: usize,
    /// Decisions recorded.
    pub decisions: usize,
    /// The episode ended with a STOP inside the success radius.
    pub success: bool,
}
