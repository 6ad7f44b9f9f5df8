//! LatentPilot as a [`Policy`]: one RGB frame per decision, the Pilot Token carried in a [`PilotCache`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use candle_core::Tensor;

use super::cache::PilotCache;
use super::error::{LatentPilotError, LatentPilotResult};
use super::model::{action_index, argmax_rows, LatentPilotNet, Past, ACTIONS, NO_PREVIOUS_ACTION};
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

    /// A model from a network in memory, for tests (runs load models from files, so their digest names them).
    #[cfg(test)]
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
    /// Executed actions of the episode, most recent first (`past_actions` of them, "none yet" before its start).
    past_actions: Vec<u32>,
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
            past_actions: vec![NO_PREVIOUS_ACTION; config.past_actions()],
            model,
        }
    }

    /// Starts an episode with `instruction`: z back to z_0.
    pub fn start(&mut self, instruction: &str) -> LatentPilotResult<()> {
        let ids = self.tokenizer.encode(instruction);
        self.tokens = Some(self.model.net.tokens_tensor(&ids, 1)?);
        self.cache.reset();
        self.past_actions.fill(NO_PREVIOUS_ACTION);
        Ok(())
    }

    /// One decision on the current frame alone (`rgb`: image_size² × 3 bytes): reads z_{t−1} from the cache
    /// (z_0 at every decision for a model without Pilot feedback), writes z_t into it, returns the most likely
    /// action.
    pub fn decide(&mut self, rgb: &[u8]) -> LatentPilotResult<DiscreteAction> {
        let tokens = self.tokens.as_ref().ok_or_else(|| {
            LatentPilotError::Input("decision before the episode started (no instruction)".into())
        })?;
        let net = &self.model.net;
        let frames = net.frames_tensor(rgb, 1)?;
        let visual = net.encode(&frames)?;
        // The cache is written once per decision, so its count is the decisions already taken.
        let past = Past::new(
            net.config(),
            self.past_actions.clone(),
            &[self.cache.writes()],
        )?;
        let slot = if net.config().pilot_feedback {
            self.cache.read()
        } else {
            net.placeholder()
        };
        let decision = net.decide(tokens, &visual, slot, &past)?;
        self.cache.write(&decision.pilot);
        let index = argmax_rows(&decision.logits)?.first().copied().unwrap_or(0);
        let action = ACTIONS[index as usize % ACTIONS.len()];
        self.past_actions.rotate_right(1);
        self.past_actions[0] = action_index(action);
        Ok(action)
    }

    /// Tells the policy that `action` was executed instead of its own choice (an expert takeover), so its next
    /// decision reads the action that really happened.
    pub fn executed(&mut self, action: DiscreteAction) {
        if let Some(last) = self.past_actions.first_mut() {
            *last = action_index(action);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::latentpilot::{vocabulary, ModelConfig};
    use crate::rng::Rng;

    fn model(seed: u64) -> Arc<LatentPilotModel> {
        model_with_feedback(seed, true)
    }

    fn model_with_feedback(seed: u64, pilot_feedback: bool) -> Arc<LatentPilotModel> {
        let config = ModelConfig {
            image_size: 32,
            d_model: 32,
            conv_channels: [8, 8, 16],
            max_instruction_tokens: 10,
            step_buckets: 4,
            action_history: 3,
            pilot_feedback,
            ..ModelConfig::with_vocab(vocabulary(&["go past the sofa and stop by the bed"]))
        };
        let net = LatentPilotNet::new(config, seed).expect("net");
        Arc::new(LatentPilotModel::from_net(net, "test"))
    }

    fn frames(count: usize, seed: u64) -> Vec<Vec<u8>> {
        let mut rng = Rng::from_seed(seed);
        (0..count)
            .map(|_| (0..32 * 32 * 3).map(|_| rng.below(256) as u8).collect())
            .collect()
    }

    fn values(t: &Tensor) -> Vec<f32> {
        t.flatten_all().and_then(|t| t.to_vec1()).expect("values")
    }

    /// The instruction tokens of "go past the sofa" and the visual tokens of `frame`, as `decide` takes them.
    fn inputs(net: &LatentPilotNet, frame: &[u8]) -> (Tensor, Tensor) {
        let tokens = net
            .tokens_tensor(
                &Tokenizer::new(&net.config().vocab, 10).encode("go past the sofa"),
                1,
            )
            .expect("tokens");
        let visual = net
            .encode(&net.frames_tensor(frame, 1).expect("f"))
            .expect("enc");
        (tokens, visual)
    }

    /// Actions and the Pilot Token after each decision.
    fn roll(policy: &mut LatentPilotPolicy, frames: &[Vec<u8>]) -> Vec<(DiscreteAction, Vec<f32>)> {
        policy
            .start("go past the sofa and stop by the bed")
            .expect("start");
        frames
            .iter()
            .map(|f| {
                let action = policy.decide(f).expect("decide");
                (action, values(policy.cache().read()))
            })
            .collect()
    }

    #[test]
    fn the_pilot_cache_carries_z_to_the_next_decision_and_resets_per_episode() {
        let model = model(1);
        let net = model.net();
        let mut policy = LatentPilotPolicy::new(Arc::clone(&model));
        let frames = frames(2, 4);
        policy.start("go past the sofa").expect("start");
        assert_eq!(policy.cache().writes(), 0);
        assert_eq!(values(policy.cache().read()), values(net.placeholder()));
        let first = policy.decide(&frames[0]).expect("first");
        let z1 = values(policy.cache().read());
        // The second decision by hand, with z1 in the slot, gives the cache's next value.
        let (tokens, visual) = inputs(net, &frames[1]);
        let slot = Tensor::from_vec(z1.clone(), (1, 32), &candle_core::Device::Cpu).expect("slot");
        // The history holds the first action, then "none yet"; one decision was taken.
        let past = Past::new(
            net.config(),
            vec![action_index(first), NO_PREVIOUS_ACTION, NO_PREVIOUS_ACTION],
            &[1],
        )
        .expect("past");
        let by_hand = net.decide(&tokens, &visual, &slot, &past).expect("decide");
        policy.decide(&frames[1]).expect("second");
        assert_eq!(values(policy.cache().read()), values(&by_hand.pilot));
        assert_ne!(values(policy.cache().read()), z1);
        // A new episode starts from z_0 again, and decides as the first episode did.
        policy.start("go past the sofa").expect("restart");
        assert_eq!(policy.cache().writes(), 0);
        assert_eq!(values(policy.cache().read()), values(net.placeholder()));
        policy.decide(&frames[0]).expect("first again");
        assert_eq!(values(policy.cache().read()), z1);
    }

    #[test]
    fn without_pilot_feedback_every_decision_reads_the_placeholder() {
        let model = model_with_feedback(1, false);
        let net = model.net();
        let mut policy = LatentPilotPolicy::new(Arc::clone(&model));
        let frames = frames(2, 4);
        policy.start("go past the sofa").expect("start");
        let first = policy.decide(&frames[0]).expect("first");
        let z1 = values(policy.cache().read());
        policy.decide(&frames[1]).expect("second");
        // The second decision by hand with z_0 in the slot, not z1, gives what the policy cached.
        let (tokens, visual) = inputs(net, &frames[1]);
        let past = Past::new(
            net.config(),
            vec![action_index(first), NO_PREVIOUS_ACTION, NO_PREVIOUS_ACTION],
            &[1],
        )
        .expect("past");
        let with_z0 = net
            .decide(&tokens, &visual, net.placeholder(), &past)
            .expect("decide");
        let slot = Tensor::from_vec(z1, (1, 32), &candle_core::Device::Cpu).expect("slot");
        let with_z1 = net.decide(&tokens, &visual, &slot, &past).expect("decide");
        assert_eq!(values(policy.cache().read()), values(&with_z0.pilot));
        assert_ne!(values(&with_z1.pilot), values(&with_z0.pilot));
        assert_eq!(policy.cache().writes(), 2);
    }

    #[test]
    fn the_decision_index_and_each_remembered_action_reach_the_logits() {
        let model = model(3);
        let net = model.net();
        let (tokens, visual) = inputs(net, &frames(1, 6)[0]);
        let logits = |actions: Vec<u32>, steps: usize| {
            let past = Past::new(net.config(), actions, &[steps]).expect("past");
            values(
                &net.decide(&tokens, &visual, net.placeholder(), &past)
                    .expect("decide")
                    .logits,
            )
        };
        let base = logits(vec![1, 2, 3], 3);
        // Another decision index (buckets 0..=3; 7 reads as 3, the last).
        assert_ne!(logits(vec![1, 2, 3], 1), base);
        assert_eq!(logits(vec![1, 2, 3], 7), base);
        // Each remembered action, the oldest too.
        assert_ne!(logits(vec![0, 2, 3], 3), base);
        assert_ne!(logits(vec![1, 2, 0], 3), base);
        // A code that is not an action is refused.
        assert!(Past::new(net.config(), vec![1, 2, 9], &[3]).is_err());
    }

    #[test]
    fn a_decision_never_depends_on_a_later_frame() {
        let model = model(2);
        let mut policy = LatentPilotPolicy::new(model);
        let original = frames(8, 5);
        let mut changed = original.clone();
        for (t, replacement) in frames(4, 99).into_iter().enumerate() {
            changed[4 + t] = replacement;
        }
        let a = roll(&mut policy, &original);
        let b = roll(&mut policy, &changed);
        assert_eq!(
            a[..4],
            b[..4],
            "decisions 0..4 changed when only frames 4.. did"
        );
        assert_ne!(
            a[4..],
            b[4..],
            "the later frames were not read at all (the test would prove nothing)"
        );
    }

    #[test]
    fn save_and_load_give_bit_identical_decisions() {
        let model = model(3);
        let dir = std::env::temp_dir().join(format!("gaitgap-lp-roundtrip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let weights = dir.join("model.safetensors");
        model.net().save(&weights).expect("save");
        let loaded = Arc::new(LatentPilotModel::load(&weights).expect("load"));
        assert_eq!(loaded.net().config(), model.net().config());
        let frames = frames(6, 7);
        let a = roll(&mut LatentPilotPolicy::new(model), &frames);
        let b = roll(&mut LatentPilotPolicy::new(loaded), &frames);
        let bits = |r: &[(DiscreteAction, Vec<f32>)]| -> Vec<(DiscreteAction, Vec<u32>)> {
            r.iter()
                .map(|(a, z)| (*a, z.iter().map(|v| v.to_bits()).collect()))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn weights_that_do_not_match_their_configuration_are_refused_with_the_tensor() {
        let model = model(4);
        let dir = std::env::temp_dir().join(format!("gaitgap-lp-mismatch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let weights = dir.join("model.safetensors");
        model.net().save(&weights).expect("save");
        let config_path = crate::policy::latentpilot::model::config_path(&weights);
        let text = std::fs::read_to_string(&config_path).expect("config");
        std::fs::write(&config_path, text.replace("\"layers\": 2", "\"layers\": 3")).expect("edit");
        let message = LatentPilotModel::load(&weights)
            .expect_err("mismatch")
            .to_string();
        assert!(
            message.contains("block2") && message.contains("model.safetensors"),
            "{message}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_frame_of_another_size_is_refused_with_both_sizes() {
        let mut policy = LatentPilotPolicy::new(model(5));
        policy.start("stop").expect("start");
        let message = policy
            .decide(&[0u8; 16 * 16 * 3])
            .expect_err("size")
            .to_string();
        assert!(message.contains("32x32"), "{message}");
    }
}
