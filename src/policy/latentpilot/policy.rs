//! LatentPilot as a [`Policy`]: one RGB frame per decision, the Pilot Token carried in a [`PilotCache`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use candle_core::Tensor;

use super::cache::PilotCache;
use super::error::{LatentPilotError, LatentPilotResult};
use super::model::{argmax_rows, LatentPilotNet, ACTIONS};
use super::tokens::Tokenizer;
use crate::control::DiscreteAction;
use crate::nav::GridPlanner;
use crate::policy::{
    EpisodeContext, Observation, Policy, PolicyError, PolicyFactory, SensorRequest,
};
use crate::robot::CameraConfig;

/// A trained model loaded once per run and shared by every episode's policy.
#[derive(Debug)]
pub struct LatentPilotModel {
    net: LatentPilotNet,
    path: PathBuf,
    sha256: String,
}

impl LatentPilotModel {
    /// Loads `weights` (`.safetensors`) and the configuration beside it (`.json`).
    pub fn load(weights: &Path) -> LatentPilotResult<LatentPilotModel> {
        let bytes = std::fs::read(weights).map_err(|source| LatentPilotError::Io {
            path: weights.to_path_buf(),
            source,
        })?;
        let net = LatentPilotNet::load(weights)?;
        Ok(LatentPilotModel {
            net,
            path: weights.to_path_buf(),
            sha256: crate::scenegen::sha256_hex(&bytes),
        })
    }

    /// A model from a network in memory (training evaluates its current weights this way).
    pub fn from_net(net: LatentPilotNet, name: &str) -> LatentPilotModel {
        LatentPilotModel {
            net,
            path: PathBuf::from(name),
            sha256: String::new(),
        }
    }

    /// The network.
    pub fn net(&self) -> &LatentPilotNet {
        &self.net
    }

    /// The camera the model was trained with: square, its image size and field of view, the `ego` camera.
    pub fn camera(&self) -> CameraConfig {
        let config = self.net.config();
        CameraConfig {
            width: config.image_size,
            height: config.image_size,
            hfov_deg: config.hfov_deg,
            ..CameraConfig::default()
        }
    }
}

/// Builds a [`LatentPilotPolicy`] per episode.
#[derive(Clone, Debug)]
pub struct LatentPilotFactory {
    model: Arc<LatentPilotModel>,
}

impl LatentPilotFactory {
    /// A factory sharing `model`.
    pub fn new(model: Arc<LatentPilotModel>) -> LatentPilotFactory {
        LatentPilotFactory { model }
    }
}

impl PolicyFactory for LatentPilotFactory {
    fn name(&self) -> &str {
        "latentpilot"
    }

    fn identity(&self) -> serde_json::Value {
        serde_json::json!({
            "model": self.model.path.to_string_lossy(),
            "sha256": self.model.sha256,
        })
    }

    fn build(&self, _planner: &GridPlanner, _seed: u64) -> Result<Box<dyn Policy>, PolicyError> {
        Ok(Box::new(LatentPilotPolicy::new(Arc::clone(&self.model))))
    }
}

/// One episode's LatentPilot: the instruction's tokens and the PilotCache.
#[derive(Debug)]
pub struct LatentPilotPolicy {
    model: Arc<LatentPilotModel>,
    tokenizer: Tokenizer,
    sensors: SensorRequest,
    cache: PilotCache,
    tokens: Option<Tensor>,
}

impl LatentPilotPolicy {
    /// A policy on `model`; call [`Policy::reset`] before the first decision.
    pub fn new(model: Arc<LatentPilotModel>) -> LatentPilotPolicy {
        let config = model.net.config();
        LatentPilotPolicy {
            tokenizer: Tokenizer::new(&config.vocab, config.max_instruction_tokens),
            sensors: SensorRequest {
                camera: model.camera(),
                rgb: true,
                depth: false,
            },
            cache: PilotCache::new(model.net.placeholder().clone()),
            tokens: None,
            model,
        }
    }

    /// Starts an episode with `instruction`: z back to z_0.
    pub fn start(&mut self, instruction: &str) -> LatentPilotResult<()> {
        let ids = self.tokenizer.encode(instruction);
        self.tokens = Some(self.model.net.tokens_tensor(&ids, 1)?);
        self.cache.reset();
        Ok(())
    }

    /// One decision on the current frame alone (`rgb`: image_size² × 3 bytes): reads z_{t−1} from the cache,
    /// writes z_t into it, returns the most likely action.
    pub fn decide(&mut self, rgb: &[u8]) -> LatentPilotResult<DiscreteAction> {
        let tokens = self.tokens.as_ref().ok_or_else(|| {
            LatentPilotError::Input("decision before the episode started (no instruction)".into())
        })?;
        let net = &self.model.net;
        let frames = net.frames_tensor(rgb, 1)?;
        let visual = net.encode(&frames)?;
        let decision = net.decide(tokens, &visual, self.cache.read())?;
        self.cache.write(&decision.pilot);
        let index = argmax_rows(&decision.logits)?.first().copied().unwrap_or(0);
        Ok(ACTIONS[index as usize % ACTIONS.len()])
    }

    /// The PilotCache (z_t after the last decision).
    pub fn cache(&self) -> &PilotCache {
        &self.cache
    }
}

impl Policy for LatentPilotPolicy {
    fn name(&self) -> &str {
        "latentpilot"
    }

    fn sensors(&self) -> Option<&SensorRequest> {
        Some(&self.sensors)
    }

    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError> {
        self.start(&episode.instruction).map_err(failed)
    }

    fn act(&mut self, observation: &Observation<'_>) -> Result<Vec<DiscreteAction>, PolicyError> {
        let frame = observation.camera.ok_or_else(|| {
            failed(LatentPilotError::Input(
                "no camera frame in the observation".into(),
            ))
        })?;
        let side = self.model.net.config().image_size;
        if frame.intrinsics.width != side || frame.intrinsics.height != side {
            return Err(failed(LatentPilotError::Input(format!(
                "the frame is {}x{}, the model reads {side}x{side}",
                frame.intrinsics.width, frame.intrinsics.height
            ))));
        }
        Ok(vec![self.decide(&frame.rgb).map_err(failed)?])
    }
}

fn failed(error: LatentPilotError) -> PolicyError {
    PolicyError::Failed {
        policy: "latentpilot".into(),
        message: error.to_string(),
    }
}
