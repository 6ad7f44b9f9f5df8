//! The model's configuration: written as `<model>.json` beside `<model>.safetensors`.

use serde::{Deserialize, Serialize};

use super::error::{LatentPilotError, LatentPilotResult};

/// Shape of a LatentPilot network. Every size is fixed when the model is created; the weights file holds exactly
/// the tensors this configuration implies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Side of the square RGB input [px] (default 64). Must be a multiple of 16: the encoder halves it four times.
    pub image_size: u32,
    /// Horizontal field of view of the camera the model was trained with [deg] (default 90, R2R-CE's).
    pub hfov_deg: f64,
    /// Width of every token (default 64).
    pub d_model: usize,
    /// Transformer blocks (default 2).
    pub layers: usize,
    /// Attention heads; must divide `d_model` (default 4).
    pub heads: usize,
    /// Hidden width of each block's MLP, as a multiple of `d_model` (default 2).
    pub mlp_ratio: usize,
    /// Output channels of the first three convolutions (the fourth outputs `d_model`) (default 16, 32, 48).
    pub conv_channels: [usize; 3],
    /// Instruction tokens kept (longer instructions are cut at the end, shorter ones padded) (default 48).
    pub max_instruction_tokens: usize,
    /// The previous executed action (a learned embedding of STOP/FORWARD/LEFT/RIGHT, or of "none yet") is added
    /// to the action position (default true; models written before it lack the key and read false).
    #[serde(default)]
    pub previous_action: bool,
    /// Buckets of the decision-index embedding added to the action position: the number of decisions already
    /// taken in the episode, capped at `step_buckets − 1` (default 0: none; models written before it read 0).
    #[serde(default)]
    pub step_buckets: usize,
    /// The last K executed actions, most recent first, as K tokens before the Pilot slot (default 0: none;
    /// models written before it read 0).
    #[serde(default)]
    pub action_history: usize,
    /// The Pilot slot carries z_{t−1} from decision to decision (default true: LatentPilot, trained with the
    /// next frame's pooled features v̄_{t+1} in the slot; models written before it read true). False: the slot
    /// holds the placeholder z_0 at every decision, in training and at inference, so the network sees no
    /// privileged input in training and no latent memory at inference (z_t is still computed and cached).
    #[serde(default = "default_pilot_feedback")]
    pub pilot_feedback: bool,
    /// The encoder reads the frame's depth too, as a fourth channel of depth codes (4 cm steps up to 10.2 m,
    /// [`super::depth_code`]) (default false: RGB only; written only when true, so models without it keep
    /// their files).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub depth: bool,
    /// Instruction vocabulary: `<pad>`, `<unk>`, then the training episodes' words sorted. A word not in it reads
    /// as `<unk>`.
    pub vocab: Vec<String>,
}

fn default_pilot_feedback() -> bool {
    true
}

impl ModelConfig {
    /// The default shape with `vocab`.
    pub fn with_vocab(vocab: Vec<String>) -> ModelConfig {
        ModelConfig {
            image_size: 64,
            hfov_deg: 90.0,
            d_model: 64,
            layers: 2,
            heads: 4,
            mlp_ratio: 2,
            conv_channels: [16, 32, 48],
            max_instruction_tokens: 48,
            previous_action: true,
            step_buckets: 0,
            action_history: 0,
            pilot_feedback: true,
            depth: false,
            vocab,
        }
    }

    /// Channels of a frame as the encoder reads it: RGB, and depth when [`ModelConfig::depth`].
    pub fn frame_channels(&self) -> usize {
        3 + usize::from(self.depth)
    }

    /// Visual tokens per frame: the encoder's output grid, (image_size / 16)².
    pub fn visual_tokens(&self) -> usize {
        let side = self.image_size as usize / 16;
        side * side
    }

    /// Tokens per decision: instruction, visual tokens, the action history, the Pilot slot and the action
    /// position.
    pub fn sequence_len(&self) -> usize {
        self.max_instruction_tokens + self.visual_tokens() + self.action_history + 2
    }

    /// Columns of a decision's past actions ([`super::model::Past::actions`]): the history, or at least the
    /// previous action.
    pub fn past_actions(&self) -> usize {
        self.action_history.max(1)
    }

    /// The decision-index embedding's row for a decision after `steps` earlier ones (0 without the embedding).
    pub fn step_bucket(&self, steps: usize) -> u32 {
        steps.min(self.step_buckets.saturating_sub(1)) as u32
    }

    /// Checks the sizes; `origin` names the file in the message.
    pub fn validate(&self, origin: &std::path::Path) -> LatentPilotResult<()> {
        let fail = |message: String| {
            Err(LatentPilotError::Config {
                path: origin.to_path_buf(),
                message,
            })
        };
        if self.image_size < 16 || !self.image_size.is_multiple_of(16) || self.image_size > 512 {
            return fail(format!(
                "image_size {} must be a multiple of 16 in 16..=512",
                self.image_size
            ));
        }
        if self.d_model == 0 || self.heads == 0 || !self.d_model.is_multiple_of(self.heads) {
            return fail(format!(
                "d_model {} must be a positive multiple of heads {}",
                self.d_model, self.heads
            ));
        }
        if self.layers == 0 || self.mlp_ratio == 0 || self.max_instruction_tokens == 0 {
            return fail("layers, mlp_ratio and max_instruction_tokens must be at least 1".into());
        }
        if self.action_history > 64 || self.step_buckets > 4096 {
            return fail(format!(
                "action_history {} must be at most 64 and step_buckets {} at most 4096",
                self.action_history, self.step_buckets
            ));
        }
        if self.conv_channels.contains(&0) {
            return fail("conv_channels must all be at least 1".into());
        }
        if self.vocab.len() < 2 || self.vocab[0] != "<pad>" || self.vocab[1] != "<unk>" {
            return fail("vocab must start with \"<pad>\", \"<unk>\"".into());
        }
        if !(self.hfov_deg > 1.0 && self.hfov_deg < 170.0) {
            return fail(format!("hfov_deg {} is outside (1, 170)", self.hfov_deg));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_file_without_the_newer_keys_reads_them_as_the_first_models_had_them() {
        let text = r#"{"image_size": 64, "hfov_deg": 90.0, "d_model": 64, "layers": 2, "heads": 4,
            "mlp_ratio": 2, "conv_channels": [16, 32, 48], "max_instruction_tokens": 48,
            "vocab": ["<pad>", "<unk>", "go"]}"#;
        let config: ModelConfig = serde_json::from_str(text).expect("old model file");
        assert!(!config.previous_action);
        assert_eq!((config.step_buckets, config.action_history), (0, 0));
        assert!(config.pilot_feedback);
        assert!(config.validate(std::path::Path::new("model.json")).is_ok());
    }
}
