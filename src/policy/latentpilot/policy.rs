//! LatentPilot as a [`Policy`]: one RGB frame per decision, the Pilot Token carried in a [`PilotCache`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use candle_core::{Tensor, D};

use super::cache::PilotCache;
use super::depth::depth_codes;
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

/// Builds a [`LatentPilotPolicy`] per episode: one model, or an ensemble of models that see the same frame.
#[derive(Clone, Debug)]
pub struct LatentPilotFactory {
    members: Vec<Arc<LatentPilotModel>>,
}

impl LatentPilotFactory {
    /// A factory sharing `model`.
    pub fn new(model: Arc<LatentPilotModel>) -> LatentPilotFactory {
        LatentPilotFactory {
            members: vec![model],
        }
    }

    /// An ensemble of `members` (see [`LatentPilotPolicy::ensemble`]); refused when it is empty or when the
    /// members were trained on different cameras.
    pub fn ensemble(members: Vec<Arc<LatentPilotModel>>) -> LatentPilotResult<LatentPilotFactory> {
        check_members(&members)?;
        Ok(LatentPilotFactory { members })
    }
}

/// Members of an ensemble read one frame per decision, so they must share its size and field of view.
fn check_members(members: &[Arc<LatentPilotModel>]) -> LatentPilotResult<()> {
    let first = members
        .first()
        .ok_or_else(|| LatentPilotError::Input("an ensemble needs at least one model".into()))?;
    for member in &members[1..] {
        let (a, b) = (first.camera(), member.camera());
        if (a.width, a.hfov_deg) != (b.width, b.hfov_deg) {
            return Err(LatentPilotError::Config {
                path: member.path.clone(),
                message: format!(
                    "trained on a {}x{} camera at {}°, but {} on {}x{} at {}°: the members of an ensemble \
                     see one frame, so train them with the same image size and field of view",
                    b.width,
                    b.height,
                    b.hfov_deg,
                    first.path.display(),
                    a.width,
                    a.height,
                    a.hfov_deg
                ),
            });
        }
    }
    Ok(())
}

impl PolicyFactory for LatentPilotFactory {
    fn name(&self) -> &str {
        "latentpilot"
    }

    fn identity(&self) -> serde_json::Value {
        let identity = |model: &LatentPilotModel| {
            serde_json::json!({
                "model": model.path.to_string_lossy(),
                "sha256": model.sha256,
            })
        };
        match self.members.as_slice() {
            [only] => identity(only),
            members => serde_json::json!({
                "ensemble": members.iter().map(|m| identity(m)).collect::<Vec<_>>(),
            }),
        }
    }

    fn build(&self, _planner: &GridPlanner, _seed: u64) -> Result<Box<dyn Policy>, PolicyError> {
        LatentPilotPolicy::ensemble(self.members.clone())
            .map(|policy| Box::new(policy) as Box<dyn Policy>)
            .map_err(failed)
    }
}

/// One episode's LatentPilot: per model, the instruction's tokens and the PilotCache.
///
/// An ensemble runs every member on the decision's frame, each with its own PilotCache, and takes the action of
/// highest mean probability; every member then remembers that action as its previous one. One member decides by
/// its own logits, as a single model always has.
#[derive(Debug)]
pub struct LatentPilotPolicy {
    /// The first model (the only one unless this is an ensemble).
    lead: Member,
    /// The other members of an ensemble.
    rest: Vec<Member>,
    sensors: SensorRequest,
}

/// One model's state within an episode.
#[derive(Debug)]
struct Member {
    model: Arc<LatentPilotModel>,
    tokenizer: Tokenizer,
    cache: PilotCache,
    tokens: Option<Tensor>,
    /// Executed actions of the episode, most recent first (`past_actions` of them, "none yet" before its start).
    past_actions: Vec<u32>,
}

impl Member {
    fn new(model: Arc<LatentPilotModel>) -> Member {
        let config = model.net.config();
        Member {
            tokenizer: Tokenizer::new(&config.vocab, config.max_instruction_tokens),
            cache: PilotCache::new(model.net.placeholder().clone()),
            tokens: None,
            past_actions: vec![NO_PREVIOUS_ACTION; config.past_actions()],
            model,
        }
    }

    fn start(&mut self, instruction: &str) -> LatentPilotResult<()> {
        let ids = self.tokenizer.encode(instruction);
        self.tokens = Some(self.model.net.tokens_tensor(&ids, 1)?);
        self.cache.reset();
        self.past_actions.fill(NO_PREVIOUS_ACTION);
        Ok(())
    }

    /// The action logits of one decision on `rgb`; reads z_{t−1} from the cache (z_0 at every decision for a
    /// model without Pilot feedback) and writes z_t into it.
    fn logits(&mut self, rgb: &[u8], depth: Option<&[u8]>) -> LatentPilotResult<Tensor> {
        let tokens = self.tokens.as_ref().ok_or_else(|| {
            LatentPilotError::Input("decision before the episode started (no instruction)".into())
        })?;
        let net = &self.model.net;
        let frames = net.frames_tensor(rgb, depth, 1)?;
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
        Ok(decision.logits)
    }

    /// Remembers `action` as the one executed at the last decision.
    fn remember(&mut self, action: u32, replaces_last: bool) {
        if !replaces_last {
            self.past_actions.rotate_right(1);
        }
        if let Some(last) = self.past_actions.first_mut() {
            *last = action;
        }
    }
}

impl LatentPilotPolicy {
    /// A policy on `model`; call [`Policy::reset`] before the first decision.
    pub fn new(model: Arc<LatentPilotModel>) -> LatentPilotPolicy {
        let camera = model.camera();
        let depth = model.net.config().depth;
        LatentPilotPolicy {
            lead: Member::new(model),
            rest: Vec::new(),
            sensors: SensorRequest {
                camera,
                rgb: true,
                depth,
            },
        }
    }

    /// A policy on an ensemble of `models` that see the same camera; refused when there is none or the cameras
    /// differ.
    pub fn ensemble(models: Vec<Arc<LatentPilotModel>>) -> LatentPilotResult<LatentPilotPolicy> {
        check_members(&models)?;
        let mut models = models.into_iter();
        let lead = models.next().ok_or_else(|| {
            LatentPilotError::Input("an ensemble needs at least one model".into())
        })?;
        let mut policy = LatentPilotPolicy::new(lead);
        policy.rest = models.map(Member::new).collect();
        policy.sensors.depth |= policy.rest.iter().any(|m| m.model.net.config().depth);
        Ok(policy)
    }

    fn members_mut(&mut self) -> impl Iterator<Item = &mut Member> {
        std::iter::once(&mut self.lead).chain(self.rest.iter_mut())
    }

    /// Starts an episode with `instruction`: z back to z_0.
    pub fn start(&mut self, instruction: &str) -> LatentPilotResult<()> {
        self.members_mut().try_for_each(|m| m.start(instruction))
    }

    /// One decision on the current frame alone (`rgb`: image_size² × 3 bytes): each member reads z_{t−1} from its
    /// cache and writes z_t into it; returns the most likely action (of the mean probability for an ensemble).
    pub fn decide(&mut self, rgb: &[u8]) -> LatentPilotResult<DiscreteAction> {
        self.decide_with_depth(rgb, None)
    }

    /// [`LatentPilotPolicy::decide`] with the frame's depth codes (image_size² bytes, [`super::depth_code`]),
    /// which a model trained with depth needs and one without ignores.
    pub fn decide_with_depth(
        &mut self,
        rgb: &[u8],
        depth: Option<&[u8]>,
    ) -> LatentPilotResult<DiscreteAction> {
        let lead = self.lead.logits(rgb, depth)?;
        let scores = if self.rest.is_empty() {
            lead
        } else {
            // Probabilities, not logits: members' logits have their own scales.
            let mut sum = candle_nn::ops::softmax(&lead, D::Minus1)?;
            for member in &mut self.rest {
                sum = (sum + candle_nn::ops::softmax(&member.logits(rgb, depth)?, D::Minus1)?)?;
            }
            sum
        };
        let index = argmax_rows(&scores)?.first().copied().unwrap_or(0);
        let action = ACTIONS[index as usize % ACTIONS.len()];
        self.members_mut()
            .for_each(|m| m.remember(action_index(action), false));
        Ok(action)
    }

    /// Tells the policy that `action` was executed instead of its own choice (an expert takeover), so its next
    /// decision reads the action that really happened.
    pub fn executed(&mut self, action: DiscreteAction) {
        self.members_mut()
            .for_each(|m| m.remember(action_index(action), true));
    }

    /// The PilotCache (z_t after the last decision) of the first model.
    pub fn cache(&self) -> &PilotCache {
        &self.lead.cache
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
        let side = self.sensors.camera.width;
        if frame.intrinsics.width != side || frame.intrinsics.height != side {
            return Err(failed(LatentPilotError::Input(format!(
                "the frame is {}x{}, the model reads {side}x{side}",
                frame.intrinsics.width, frame.intrinsics.height
            ))));
        }
        let depth = self.sensors.depth.then(|| depth_codes(&frame.depth_m));
        Ok(vec![self
            .decide_with_depth(&frame.rgb, depth.as_deref())
            .map_err(failed)?])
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
            .encode(&net.frames_tensor(frame, None, 1).expect("f"))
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

    fn argmax(values: &[f32]) -> usize {
        (0..values.len())
            .max_by(|&i, &j| values[i].total_cmp(&values[j]))
            .unwrap_or(0)
    }

    fn probabilities(logits: &Tensor) -> Vec<f32> {
        values(&candle_nn::ops::softmax(logits, D::Minus1).expect("softmax"))
    }

    #[test]
    fn an_ensemble_takes_the_action_of_highest_mean_probability_and_each_member_keeps_its_own_cache(
    ) {
        let models = vec![model(11), model(12), model(12)];
        let mut ensemble = LatentPilotPolicy::ensemble(models.clone()).expect("ensemble");
        assert_eq!(ensemble.rest.len(), 2);
        // The same three models by hand: mean of their probabilities, each told the action taken.
        let mut by_hand: Vec<Member> = models.into_iter().map(Member::new).collect();
        let instruction = "go past the sofa and stop by the bed";
        ensemble.start(instruction).expect("start");
        by_hand
            .iter_mut()
            .for_each(|m| m.start(instruction).expect("start"));
        let mut lead_alone_differs = 0;
        for frame in frames(24, 8) {
            let per_member: Vec<Vec<f32>> = by_hand
                .iter_mut()
                .map(|m| probabilities(&m.logits(&frame, None).expect("logits")))
                .collect();
            let mean: Vec<f32> = (0..ACTIONS.len())
                .map(|a| per_member.iter().map(|p| p[a]).sum::<f32>() / 3.0)
                .collect();
            let expected = ACTIONS[argmax(&mean)];
            lead_alone_differs += usize::from(ACTIONS[argmax(&per_member[0])] != expected);
            by_hand
                .iter_mut()
                .for_each(|m| m.remember(action_index(expected), false));
            assert_eq!(ensemble.decide(&frame).expect("decide"), expected);
            assert_eq!(
                values(ensemble.cache().read()),
                values(by_hand[0].cache.read())
            );
            assert_eq!(
                values(ensemble.rest[1].cache.read()),
                values(by_hand[2].cache.read())
            );
        }
        assert!(
            lead_alone_differs > 0,
            "the first model alone agreed with the ensemble at every decision (the test would prove nothing)"
        );
        // A takeover reaches every member's memory of the last action.
        ensemble.executed(DiscreteAction::TurnLeft);
        assert!(ensemble
            .members_mut()
            .all(|m| m.past_actions[0] == action_index(DiscreteAction::TurnLeft)));
    }

    #[test]
    fn an_ensemble_of_one_model_is_that_model() {
        let model = model(14);
        let frames = frames(6, 9);
        let alone = roll(&mut LatentPilotPolicy::new(Arc::clone(&model)), &frames);
        let one = LatentPilotPolicy::ensemble(vec![Arc::clone(&model)]).expect("ensemble");
        assert_eq!(roll(&mut { one }, &frames), alone);
        let factory = LatentPilotFactory::ensemble(vec![Arc::clone(&model)]).expect("factory");
        assert_eq!(
            factory.identity(),
            LatentPilotFactory::new(model).identity()
        );
    }

    #[test]
    fn an_ensemble_of_models_that_see_different_cameras_is_refused_with_the_file() {
        let small = {
            let config = ModelConfig {
                image_size: 16,
                d_model: 32,
                conv_channels: [8, 8, 16],
                max_instruction_tokens: 10,
                ..ModelConfig::with_vocab(vocabulary(&["stop"]))
            };
            let net = LatentPilotNet::new(config, 1).expect("net");
            Arc::new(LatentPilotModel::from_net(net, "small.safetensors"))
        };
        let message = LatentPilotFactory::ensemble(vec![model(1), small])
            .expect_err("cameras differ")
            .to_string();
        assert!(
            message.contains("small.safetensors")
                && message.contains("16x16")
                && message.contains("32x32"),
            "{message}"
        );
        assert!(LatentPilotFactory::ensemble(Vec::new()).is_err());
    }

    #[test]
    fn a_depth_model_asks_for_depth_and_reads_it() {
        let config = ModelConfig {
            image_size: 32,
            d_model: 32,
            conv_channels: [8, 8, 16],
            max_instruction_tokens: 10,
            depth: true,
            ..ModelConfig::with_vocab(vocabulary(&["go past the sofa and stop by the bed"]))
        };
        let net = LatentPilotNet::new(config, 5).expect("net");
        let reads_depth = Arc::new(LatentPilotModel::from_net(net, "depth"));
        let mut policy = LatentPilotPolicy::new(Arc::clone(&reads_depth));
        assert!(policy.sensors().is_some_and(|s| s.depth && s.rgb));
        // An ensemble asks for depth when any member reads it.
        let mixed = LatentPilotPolicy::ensemble(vec![model_with_feedback(1, true), reads_depth])
            .expect("ensemble");
        assert!(mixed.sensors().is_some_and(|s| s.depth));
        assert!(!LatentPilotPolicy::new(model(1))
            .sensors()
            .is_some_and(|s| s.depth));
        let frame = &frames(1, 3)[0];
        policy.start("go past the sofa").expect("start");
        let message = policy.decide(frame).expect_err("no depth").to_string();
        assert!(message.contains("depth"), "{message}");
        // Two depth images give two Pilot Tokens: the depth is read.
        let z = |policy: &mut LatentPilotPolicy, code: u8| {
            policy.start("go past the sofa").expect("start");
            policy
                .decide_with_depth(frame, Some(&[code; 32 * 32]))
                .expect("decide");
            values(policy.cache().read())
        };
        assert_ne!(z(&mut policy, 10), z(&mut policy, 200));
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
