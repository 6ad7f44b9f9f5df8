//! `gaitgap train --config FILE`: the recipe as TOML. Paths are relative to the file's folder.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::adamw::AdamWConfig;
use super::error::TrainError;
use super::schedule::LrDecay;

/// Which action a decision is trained towards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LabelSource {
    /// The action that was executed (the paper's "collected" action: the policy's own, or the expert's after a
    /// takeover).
    Executed,
    /// The expert's action at every visited state (DAgger).
    Expert,
}

/// What the Pilot slot holds in training.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SlotTraining {
    /// The pooled features of the next frame, v̄_{t+1} (the paper's future privilege; stop-gradient).
    #[default]
    Future,
    /// The model's own z_{t−1}, as at inference: each batch takes the next window of `windows_per_batch`
    /// streams of whole episodes, a window's decisions run one after another with the gradient passing
    /// through the slot (truncated back-propagation over `window` decisions), and the last z of a window is
    /// carried, detached, into the stream's next window. z_t is then trained by the action losses of the
    /// decisions after it: memory, where the paper's slot input never comes from the model.
    Recurrent,
}

impl SlotTraining {
    fn is_future(&self) -> bool {
        *self == SlotTraining::Future
    }
}

/// The network's shape (the vocabulary comes from the training data, the image size from its frames).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelShape {
    /// Token width (default 64).
    pub d_model: usize,
    /// Transformer blocks (default 2).
    pub layers: usize,
    /// Attention heads (default 4).
    pub heads: usize,
    /// MLP width as a multiple of `d_model` (default 2).
    pub mlp_ratio: usize,
    /// Channels of the first three convolutions (default 16, 32, 48).
    pub conv_channels: [usize; 3],
    /// Instruction tokens kept (default 48).
    pub max_instruction_tokens: usize,
    /// Feed the previous executed action to the action position (default true).
    pub previous_action: bool,
    /// Buckets of the decision-index embedding (decisions already taken, capped at the last bucket) added to
    /// the action position (default 0: none).
    pub step_buckets: usize,
    /// The last K executed actions as K tokens before the Pilot slot (default 0: none).
    pub action_history: usize,
    /// Carry z_{t−1} in the Pilot slot (default true; false: the slot always holds z_0, see `ModelConfig`).
    pub pilot_feedback: bool,
    /// The encoder reads each frame's depth as a fourth channel (default false; the training data must be
    /// recorded with `gaitgap dataset collect --depth`). Left out of the run's configuration hash when false.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub depth: bool,
}

impl Default for ModelShape {
    fn default() -> Self {
        ModelShape {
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
        }
    }
}

/// PilotLoop: rounds of rollouts with expert takeover, aggregated and fine-tuned on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PilotLoopConfig {
    /// Episodes rolled out each round (training scenes: the rollouts are training data).
    pub episodes: PathBuf,
    /// Their scene folder (every episode's scene must be in it).
    pub scenes: Option<PathBuf>,
    /// Distance from the reference path beyond which the expert drives [m] (default 1.5: half the 3 m success
    /// radius, so an agent the expert hands back is still on a course that can succeed).
    #[serde(default = "default_takeover_m")]
    pub takeover_m: f64,
    /// Fine-tuning epochs over the aggregated buffer per round (default 2).
    #[serde(default = "default_round_epochs")]
    pub epochs: usize,
    /// Learning rate of the fine-tuning (default 5e-4).
    #[serde(default = "default_round_lr")]
    pub lr: f64,
    /// Labels of the rollout decisions (default `executed`, the paper's collected actions: one round from the
    /// same bootstrap and the same rollouts scored SR 20.0 % with them against 14.0 % with `expert`, DAgger;
    /// README).
    #[serde(default = "default_round_labels")]
    pub labels: LabelSource,
    /// Only the first N episodes per round (default all).
    pub limit: Option<usize>,
    /// Action cap of a rollout (default 200: over twice an oracle episode of the built-in scenes; a policy that
    /// wanders past it records only more of the same).
    #[serde(default = "default_rollout_actions")]
    pub max_actions: usize,
}

fn default_rollout_actions() -> usize {
    200
}

fn default_takeover_m() -> f64 {
    1.5
}
fn default_round_epochs() -> usize {
    2
}
fn default_round_lr() -> f64 {
    5e-4
}
fn default_round_labels() -> LabelSource {
    LabelSource::Executed
}

/// Closed-loop evaluation of a trained model (after training and after each PilotLoop round).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalSpec {
    /// Episode file (unseen scenes).
    pub episodes: PathBuf,
    /// Only the first N episodes (default all).
    pub limit: Option<usize>,
    /// Robot (default `h1`; flash execution).
    #[serde(default = "default_robot")]
    pub robot: String,
}

fn default_robot() -> String {
    "h1".into()
}

/// A training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Seed of the initial weights and of the batch order (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Training dataset folders (`gaitgap dataset collect`).
    pub train: Vec<PathBuf>,
    /// Validation dataset folder (loss and accuracy after each epoch; default none).
    pub val: Option<PathBuf>,
    /// Output folder: checkpoint, `train_log.jsonl`, `model.safetensors` + `model.json`.
    pub out: PathBuf,
    /// Epochs of the imitation bootstrap (default 4).
    #[serde(default = "default_epochs")]
    pub epochs: usize,
    /// Windows of consecutive decisions per batch (default 8).
    #[serde(default = "default_windows")]
    pub windows_per_batch: usize,
    /// Decisions per window (default 8): a window's frames are encoded once and give both the privileged
    /// inputs (t+1) and targets (t+2) of its decisions.
    #[serde(default = "default_window")]
    pub window: usize,
    /// Weight λ of the Pilot loss (default 0.1, the paper's; 0 trains on the action loss alone).
    #[serde(default = "default_lambda")]
    pub lambda: f64,
    /// Weight of STOP in the action loss (default 4: one STOP per ~40 decisions would otherwise be ignored).
    #[serde(default = "default_stop_weight")]
    pub stop_weight: f64,
    /// Mirror half the training windows left to right, frames, turns and the words "left" and "right" together
    /// (default false). Validation is never mirrored.
    #[serde(default)]
    pub mirror: bool,
    /// Probability that a training window's action history (the model's `action_history` tokens beyond the
    /// previous action) reads "none yet" (default 0). Validation never drops it.
    #[serde(default)]
    pub history_dropout: f64,
    /// Random shift of the training frames [px] (default 0: off). Each training window's frames are translated
    /// by an offset drawn uniformly from [−shift, shift] in each axis, the same for all of the window's frames
    /// (its decisions', the privileged next frame, the Pilot target) and their depth, with the border pixels
    /// repeated into the uncovered strip. Validation is never shifted. Must be under half the image size. Left
    /// out of the run's configuration hash at 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub shift: u32,
    /// What the Pilot slot holds in training (default `future`; see [`SlotTraining`]). Left out of the
    /// run's configuration hash at its default, so runs written before the key existed still resume.
    #[serde(default, skip_serializing_if = "SlotTraining::is_future")]
    pub slot: SlotTraining,
    /// How the learning rate moves over each stage's steps (default `constant`; `cosine`: half a cosine from
    /// the stage's rate to zero, see [`LrDecay`]). Left out of the run's configuration hash at its default.
    #[serde(default, skip_serializing_if = "LrDecay::is_constant")]
    pub lr_decay: LrDecay,
    /// Labels of the bootstrap data (default `expert`; identical to `executed` for oracle data).
    #[serde(default = "default_labels")]
    pub labels: LabelSource,
    /// The network's shape.
    #[serde(default)]
    pub model: ModelShape,
    /// The optimizer.
    #[serde(default)]
    pub optimizer: AdamWConfig,
    /// PilotLoop (used with `--pilotloop ROUNDS`).
    pub pilotloop: Option<PilotLoopConfig>,
    /// Evaluation on unseen scenes after training and each round (default none).
    pub eval: Option<EvalSpec>,
}

fn is_zero(value: &u32) -> bool {
    *value == 0
}
fn default_epochs() -> usize {
    4
}
fn default_windows() -> usize {
    8
}
fn default_window() -> usize {
    8
}
fn default_lambda() -> f64 {
    0.1
}
fn default_stop_weight() -> f64 {
    4.0
}
fn default_labels() -> LabelSource {
    LabelSource::Expert
}

impl TrainConfig {
    /// Reads `path`; relative paths in it are resolved against its folder.
    pub fn load(path: &Path) -> Result<TrainConfig, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut config: TrainConfig = toml::from_str(&text).map_err(|e| TrainError::Config {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        let resolve = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        };
        config.train.iter_mut().for_each(resolve);
        config.val.iter_mut().for_each(resolve);
        resolve(&mut config.out);
        if let Some(loop_config) = &mut config.pilotloop {
            resolve(&mut loop_config.episodes);
            loop_config.scenes.iter_mut().for_each(resolve);
        }
        if let Some(eval) = &mut config.eval {
            resolve(&mut eval.episodes);
        }
        config.validate(path)?;
        Ok(config)
    }

    /// Checks ranges; `origin` names the file in the message.
    pub fn validate(&self, origin: &Path) -> Result<(), TrainError> {
        let fail = |message: String| {
            Err(TrainError::Config {
                path: origin.to_path_buf(),
                message,
            })
        };
        if self.train.is_empty() {
            return fail("`train` needs at least one dataset folder".into());
        }
        if self.windows_per_batch == 0 || self.window == 0 {
            return fail("`windows_per_batch` and `window` must be at least 1".into());
        }
        if !(0.0..=1.0).contains(&self.history_dropout) {
            return fail(format!(
                "`history_dropout` {} must be a probability in [0, 1]",
                self.history_dropout
            ));
        }
        if self.slot == SlotTraining::Recurrent && !self.model.pilot_feedback {
            return fail(
                "`slot = \"recurrent\"` trains the slot on the model's own z_{t-1}, which \
                 `[model] pilot_feedback = false` never reads: drop one of the two"
                    .into(),
            );
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return fail(format!("`lambda` {} must be >= 0", self.lambda));
        }
        if !(self.stop_weight.is_finite() && self.stop_weight > 0.0) {
            return fail(format!("`stop_weight` {} must be > 0", self.stop_weight));
        }
        if !(self.optimizer.lr.is_finite() && self.optimizer.lr > 0.0) {
            return fail(format!("`optimizer.lr` {} must be > 0", self.optimizer.lr));
        }
        if let Some(p) = &self.pilotloop {
            if !(p.takeover_m.is_finite() && p.takeover_m > 0.0) {
                return fail(format!(
                    "`pilotloop.takeover_m` {} must be > 0 m",
                    p.takeover_m
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<TrainConfig, TrainError> {
        let config: TrainConfig = toml::from_str(text).map_err(|e| TrainError::Config {
            path: "recipe.toml".into(),
            message: e.to_string(),
        })?;
        config.validate(Path::new("recipe.toml"))?;
        Ok(config)
    }

    const BASE: &str = "train = [\"data\"]\nout = \"run\"\n";

    /// The recipe `extra` + BASE and the serialisation its run's configuration hash is taken of.
    fn hashed(extra: &str) -> (TrainConfig, String) {
        let config = parse(&format!("{extra}{BASE}")).expect("recipe");
        let json = serde_json::to_string(&config).expect("json");
        (config, json)
    }

    // A run started before one of these keys existed hashed the serialisation without it: at its default the key
    // must stay out of it, or the run could no longer resume.

    #[test]
    fn the_slot_key_defaults_to_the_future_and_stays_out_of_the_run_hash() {
        let (plain, json) = hashed("");
        assert_eq!(plain.slot, SlotTraining::Future);
        assert!(!json.contains("slot"), "{json}");
        let (recurrent, json) = hashed("slot = \"recurrent\"\n");
        assert_eq!(recurrent.slot, SlotTraining::Recurrent);
        assert!(json.contains("\"slot\":\"recurrent\""), "{json}");
    }

    #[test]
    fn the_shift_key_defaults_to_off_and_stays_out_of_the_run_hash() {
        let (plain, json) = hashed("");
        assert_eq!(plain.shift, 0);
        assert!(!json.contains("shift"), "{json}");
        let (shifted, json) = hashed("shift = 4\n");
        assert_eq!(shifted.shift, 4);
        assert!(json.contains("\"shift\":4"), "{json}");
    }

    #[test]
    fn the_lr_decay_key_defaults_to_constant_and_stays_out_of_the_run_hash() {
        let (plain, json) = hashed("");
        assert_eq!(plain.lr_decay, LrDecay::Constant);
        assert!(!json.contains("lr_decay"), "{json}");
        let (cosine, json) = hashed("lr_decay = \"cosine\"\n");
        assert_eq!(cosine.lr_decay, LrDecay::Cosine);
        assert!(json.contains("\"lr_decay\":\"cosine\""), "{json}");
        let typo = parse(&format!("lr_decay = \"cosin\"\n{BASE}"))
            .expect_err("refused")
            .to_string();
        assert!(typo.contains("cosine"), "{typo}");
    }

    #[test]
    fn a_recurrent_slot_without_pilot_feedback_is_refused() {
        let text = format!("slot = \"recurrent\"\n{BASE}[model]\npilot_feedback = false\n");
        let message = parse(&text).expect_err("refused").to_string();
        assert!(
            message.contains("recipe.toml") && message.contains("pilot_feedback"),
            "{message}"
        );
        let typo = parse(&format!("slot = \"recurent\"\n{BASE}"))
            .expect_err("refused")
            .to_string();
        assert!(typo.contains("recurrent"), "{typo}");
    }
}
