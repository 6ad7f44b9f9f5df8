//! The network: vision encoder E_φ, decision backbone F_θ (a causal transformer), action head and Pilot module G_ψ.
//!
//! One decision reads the sequence `[instruction tokens ; visual tokens of o_t ; action history ; Pilot slot ;
//! action position]` (the action history only in a model configured with one).
//! The action head reads the last position; G_ψ (one linear layer) reads the Pilot position and gives z_t, the
//! model's guess of the pooled visual features two frames ahead. At inference the slot holds z_{t−1} from the
//! PilotCache (the learned placeholder z_0 at an episode's first decision); in training it holds the pooled
//! features of the next frame (the privileged input), see `crate::train`.

use std::path::Path;

use candle_core::{DType, Device, Tensor, D};

use super::config::ModelConfig;
use super::error::{LatentPilotError, LatentPilotResult};
use super::layers::{causal_mask, Block, DownConv, LayerNorm, Linear};
use super::params::{Init, ParamStore};
use crate::control::DiscreteAction;

/// Actions in the order of the action head's outputs (VLN-CE's codes).
pub const ACTIONS: [DiscreteAction; 4] = [
    DiscreteAction::Stop,
    DiscreteAction::Forward,
    DiscreteAction::TurnLeft,
    DiscreteAction::TurnRight,
];

/// The head output index of `action`.
pub fn action_index(action: DiscreteAction) -> u32 {
    match action {
        DiscreteAction::Stop => 0,
        DiscreteAction::Forward => 1,
        DiscreteAction::TurnLeft => 2,
        DiscreteAction::TurnRight => 3,
    }
}

/// The previous-action input of an episode's first decision ("none yet"), after the four action codes.
pub const NO_PREVIOUS_ACTION: u32 = 4;

/// The network and its parameters.
#[derive(Debug)]
pub struct LatentPilotNet {
    config: ModelConfig,
    params: ParamStore,
    convs: [DownConv; 4],
    visual_position: Tensor,
    word_embedding: Tensor,
    text_position: Tensor,
    pilot_type: Tensor,
    placeholder: Tensor,
    action_query: Tensor,
    previous_action: Option<Tensor>,
    step_embedding: Option<Tensor>,
    history: Option<History>,
    blocks: Vec<Block>,
    final_norm: LayerNorm,
    action_head: Linear,
    pilot_module: Linear,
    mask: Tensor,
}

/// The action-history tokens' parameters: an embedding per action code (and "none yet") and one per position.
#[derive(Debug)]
struct History {
    action: Tensor,
    position: Tensor,
}

/// What a batch of decisions knows of its episodes' past, besides z_{t−1}.
#[derive(Clone, Debug)]
pub struct Past {
    /// Executed actions, most recent first, [B, [`ModelConfig::past_actions`]] u32: column k holds the action
    /// k + 1 decisions back, or [`NO_PREVIOUS_ACTION`] before the episode's first decision.
    pub actions: Tensor,
    /// [`ModelConfig::step_bucket`] of the decisions already taken in the episode, [B] u32.
    pub steps: Tensor,
}

impl Past {
    /// From rows of `config.past_actions()` action codes (most recent first) and each row's earlier decisions.
    pub fn new(
        config: &ModelConfig,
        actions: Vec<u32>,
        steps: &[usize],
    ) -> LatentPilotResult<Past> {
        let batch = steps.len();
        let columns = config.past_actions();
        if actions.len() != batch * columns {
            return Err(LatentPilotError::Input(format!(
                "{} past actions for {batch} decisions of {columns}",
                actions.len()
            )));
        }
        if let Some(bad) = actions.iter().find(|&&a| a > NO_PREVIOUS_ACTION) {
            return Err(LatentPilotError::Input(format!(
                "past action code {bad} is not an action (0..=3) or none yet ({NO_PREVIOUS_ACTION})"
            )));
        }
        let buckets: Vec<u32> = steps.iter().map(|&s| config.step_bucket(s)).collect();
        Ok(Past {
            actions: Tensor::from_vec(actions, (batch, columns), &Device::Cpu)?,
            steps: Tensor::from_vec(buckets, batch, &Device::Cpu)?,
        })
    }
}

/// What one batch of decisions produced.
#[derive(Clone, Debug)]
pub struct Decision {
    /// Action logits, [B, 4] in [`ACTIONS`] order.
    pub logits: Tensor,
    /// Pilot Tokens z_t, [B, d].
    pub pilot: Tensor,
}

impl LatentPilotNet {
    /// A new network of `config`, initial values drawn from `seed`.
    pub fn new(config: ModelConfig, seed: u64) -> LatentPilotResult<LatentPilotNet> {
        config.validate(Path::new("<model configuration>"))?;
        let mut params = ParamStore::new(seed, Device::Cpu);
        let d = config.d_model;
        let [c1, c2, c3] = config.conv_channels;
        let convs = [
            DownConv::new(&mut params, "encoder.conv0", config.frame_channels(), c1)?,
            DownConv::new(&mut params, "encoder.conv1", c1, c2)?,
            DownConv::new(&mut params, "encoder.conv2", c2, c3)?,
            DownConv::new(&mut params, "encoder.conv3", c3, d)?,
        ];
        let visual_position = params.create(
            "encoder.position",
            &[config.visual_tokens(), d],
            Init::Normal(0.02),
        )?;
        let word_embedding = params.create(
            "text.embedding",
            &[config.vocab.len(), d],
            Init::Normal(0.02),
        )?;
        let text_position = params.create(
            "text.position",
            &[config.max_instruction_tokens, d],
            Init::Normal(0.02),
        )?;
        let pilot_type = params.create("pilot.type", &[1, d], Init::Normal(0.02))?;
        let placeholder = params.create("pilot.placeholder", &[1, d], Init::Normal(0.02))?;
        let action_query = params.create("action.query", &[1, d], Init::Normal(0.02))?;
        let previous_action = if config.previous_action {
            Some(params.create(
                "action.previous",
                &[ACTIONS.len() + 1, d],
                Init::Normal(0.02),
            )?)
        } else {
            None
        };
        let step_embedding = if config.step_buckets > 0 {
            Some(params.create("action.step", &[config.step_buckets, d], Init::Normal(0.02))?)
        } else {
            None
        };
        let history = if config.action_history > 0 {
            Some(History {
                action: params.create(
                    "history.action",
                    &[ACTIONS.len() + 1, d],
                    Init::Normal(0.02),
                )?,
                position: params.create(
                    "history.position",
                    &[config.action_history, d],
                    Init::Normal(0.02),
                )?,
            })
        } else {
            None
        };
        let blocks = (0..config.layers)
            .map(|i| Block::new(&mut params, i, d, config.heads, config.mlp_ratio))
            .collect::<LatentPilotResult<Vec<_>>>()?;
        let final_norm = LayerNorm::new(&mut params, "final_norm", d)?;
        let action_head = Linear::new(&mut params, "action.head", d, ACTIONS.len())?;
        let pilot_module = Linear::new(&mut params, "pilot.module", d, d)?;
        let mask = causal_mask(config.sequence_len(), params.device())?;
        Ok(LatentPilotNet {
            config,
            params,
            convs,
            visual_position,
            word_embedding,
            text_position,
            pilot_type,
            placeholder,
            action_query,
            previous_action,
            step_embedding,
            history,
            blocks,
            final_norm,
            action_head,
            pilot_module,
            mask,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ModelConfig {
        &self.config
    }

    /// The parameters (for the optimizer and for saving).
    pub fn params(&self) -> &ParamStore {
        &self.params
    }

    /// The learned placeholder z_0, [1, d].
    pub fn placeholder(&self) -> &Tensor {
        &self.placeholder
    }

    /// Frames as the encoder's input: `rgb` holds `count` frames of image_size² × 3 bytes (row-major, top row
    /// first), `depth` their depth codes (image_size² bytes a frame, [`super::depth_code`]), read only by a model
    /// with [`ModelConfig::depth`] → [count, 3 or 4, S, S] in [−0.5, 0.5].
    pub fn frames_tensor(
        &self,
        rgb: &[u8],
        depth: Option<&[u8]>,
        count: usize,
    ) -> LatentPilotResult<Tensor> {
        let side = self.config.image_size as usize;
        let expected = count * side * side * 3;
        if rgb.len() != expected {
            return Err(LatentPilotError::Input(format!(
                "{} bytes of RGB for {count} frames of {side}x{side}: expected {expected}",
                rgb.len()
            )));
        }
        let unit = |bytes: &[u8], channels: usize| -> LatentPilotResult<Tensor> {
            let tensor = Tensor::from_slice(bytes, (count, side, side, channels), &Device::Cpu)?
                .to_dtype(DType::F32)?
                .permute((0, 3, 1, 2))?;
            Ok(((tensor / 255.0)? - 0.5)?)
        };
        let colour = unit(rgb, 3)?;
        if !self.config.depth {
            return Ok(colour.contiguous()?);
        }
        let depth = depth.ok_or_else(|| {
            LatentPilotError::Input("the model reads depth, and the frames came without it".into())
        })?;
        if depth.len() != count * side * side {
            return Err(LatentPilotError::Input(format!(
                "{} depth codes for {count} frames of {side}x{side}: expected {}",
                depth.len(),
                count * side * side
            )));
        }
        Ok(Tensor::cat(&[colour, unit(depth, 1)?], 1)?.contiguous()?)
    }

    /// E_φ: frames [B, 3, S, S] → visual tokens [B, N_v, d] (without position embeddings).
    pub fn encode(&self, frames: &Tensor) -> LatentPilotResult<Tensor> {
        let mut x = frames.clone();
        for conv in &self.convs {
            x = conv.forward(&x)?.relu()?;
        }
        let (batch, d, h, w) = x.dims4()?;
        Ok(x.reshape((batch, d, h * w))?
            .transpose(1, 2)?
            .contiguous()?)
    }

    /// v̄: the mean of a frame's visual tokens, [B, N_v, d] → [B, d].
    pub fn pool(visual: &Tensor) -> LatentPilotResult<Tensor> {
        Ok(visual.mean(1)?)
    }

    /// Instruction tokens as [B, L] u32 (`tokens` holds B rows of `max_instruction_tokens`).
    pub fn tokens_tensor(&self, tokens: &[u32], batch: usize) -> LatentPilotResult<Tensor> {
        let len = self.config.max_instruction_tokens;
        if tokens.len() != batch * len {
            return Err(LatentPilotError::Input(format!(
                "{} instruction tokens for {batch} rows of {len}",
                tokens.len()
            )));
        }
        if let Some(bad) = tokens
            .iter()
            .find(|&&t| t as usize >= self.config.vocab.len())
        {
            return Err(LatentPilotError::Input(format!(
                "instruction token {bad} is outside the vocabulary of {}",
                self.config.vocab.len()
            )));
        }
        Ok(Tensor::from_slice(tokens, (batch, len), &Device::Cpu)?)
    }

    /// F_θ, the action head and G_ψ for a batch: `tokens` [B, L] u32, `visual` [B, N_v, d] from
    /// [`Self::encode`], `slot` [B, d] (z_{t−1}, the placeholder, or a privileged input in training),
    /// `past` the executed actions and decision counts (read only as the configuration asks: the previous
    /// action, the decision index, the action history).
    pub fn decide(
        &self,
        tokens: &Tensor,
        visual: &Tensor,
        slot: &Tensor,
        past: &Past,
    ) -> LatentPilotResult<Decision> {
        let (batch, _) = tokens.dims2()?;
        let d = self.config.d_model;
        let words = self
            .word_embedding
            .index_select(&tokens.flatten_all()?, 0)?
            .reshape((batch, self.config.max_instruction_tokens, d))?
            .broadcast_add(&self.text_position)?;
        let visual = visual.broadcast_add(&self.visual_position)?;
        let slot = slot.unsqueeze(1)?.broadcast_add(&self.pilot_type)?;
        let query = self.action_query.unsqueeze(0)?.repeat((batch, 1, 1))?;
        let query = match &self.previous_action {
            Some(table) => {
                let previous = past.actions.narrow(1, 0, 1)?.squeeze(1)?.contiguous()?;
                (query + table.index_select(&previous, 0)?.unsqueeze(1)?)?
            }
            None => query,
        };
        let query = match &self.step_embedding {
            Some(table) => (query + table.index_select(&past.steps, 0)?.unsqueeze(1)?)?,
            None => query,
        };
        let mut parts = vec![words, visual];
        if let Some(history) = &self.history {
            let k = self.config.action_history;
            let codes = past.actions.narrow(1, 0, k)?.flatten_all()?.contiguous()?;
            let embedded = history
                .action
                .index_select(&codes, 0)?
                .reshape((batch, k, d))?
                .broadcast_add(&history.position)?;
            parts.push(embedded);
        }
        parts.push(slot);
        parts.push(query);
        let mut x = Tensor::cat(&parts, 1)?;
        for block in &self.blocks {
            x = block.forward(&x, &self.mask)?;
        }
        let x = self.final_norm.forward(&x)?;
        let tokens_total = x.dim(1)?;
        let pilot_hidden = x.narrow(1, tokens_total - 2, 1)?.squeeze(1)?;
        let action_hidden = x.narrow(1, tokens_total - 1, 1)?.squeeze(1)?;
        Ok(Decision {
            logits: self.action_head.forward(&action_hidden)?,
            pilot: self.pilot_module.forward(&pilot_hidden)?,
        })
    }

    /// Writes the weights to `weights` and the configuration to the `.json` beside it.
    pub fn save(&self, weights: &Path) -> LatentPilotResult<()> {
        let config_path = config_path(weights);
        let text = serde_json::to_string_pretty(&self.config).map_err(|e| {
            LatentPilotError::Input(format!("model configuration not serialisable: {e}"))
        })?;
        std::fs::write(&config_path, text + "\n").map_err(|source| LatentPilotError::Io {
            path: config_path.clone(),
            source,
        })?;
        self.params.save(weights)
    }

    /// Reads a model written by [`Self::save`]: `weights` and the `.json` configuration beside it.
    pub fn load(weights: &Path) -> LatentPilotResult<LatentPilotNet> {
        let config_path = config_path(weights);
        let text =
            std::fs::read_to_string(&config_path).map_err(|source| LatentPilotError::Io {
                path: config_path.clone(),
                source,
            })?;
        let config: ModelConfig =
            serde_json::from_str(&text).map_err(|e| LatentPilotError::Config {
                path: config_path.clone(),
                message: format!("not a LatentPilot model configuration: {e}"),
            })?;
        config.validate(&config_path)?;
        let net = LatentPilotNet::new(config, 0)?;
        net.params.load(weights)?;
        Ok(net)
    }
}

/// `<stem>.json` beside `<stem>.safetensors`.
pub fn config_path(weights: &Path) -> std::path::PathBuf {
    weights.with_extension("json")
}

/// The index of the largest logit of each row of `logits` [B, 4].
pub fn argmax_rows(logits: &Tensor) -> LatentPilotResult<Vec<u32>> {
    Ok(logits.argmax(D::Minus1)?.to_vec1::<u32>()?)
}
