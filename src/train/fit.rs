//! The optimisation loop: epochs of shuffled windows, one AdamW step per batch, a report per step.

use std::time::Instant;

use candle_core::Tensor;

use super::adamw::AdamW;
use super::batch::{StreamWindow, TrainingSet, Window};
use super::config::SlotTraining;
use super::error::TrainError;
use super::loss::{losses, recurrent_losses, Losses, Recurrent};
use super::schedule::LrDecay;
use crate::policy::latentpilot::LatentPilotNet;
use crate::rng::Rng;

/// What one run of epochs does.
#[derive(Clone, Debug)]
pub struct FitSettings {
    /// The run's folder (named in an interruption's message).
    pub out: std::path::PathBuf,
    /// Seed of the batch order.
    pub seed: u64,
    /// Stream of the batch order (the stage: 0 bootstrap, k round k), so each stage's order is its own.
    pub stage: u32,
    /// Windows per batch.
    pub windows_per_batch: usize,
    /// Decisions per window.
    pub window: usize,
    /// λ.
    pub lambda: f64,
    /// STOP's weight in the action loss.
    pub stop_weight: f64,
    /// Mirror each window left to right with probability 1/2 (augmentation; see `batch`).
    pub mirror: bool,
    /// Probability that a window's action history beyond the previous action is dropped (see `batch`).
    pub history_dropout: f64,
    /// Largest random shift of a window's frames [px], 0 for none (see `batch`).
    pub shift: u32,
    /// What the Pilot slot holds (see [`SlotTraining`]).
    pub slot: SlotTraining,
    /// The stage's learning rate (the bootstrap's `optimizer.lr`, a round's `pilotloop.lr`).
    pub lr: f64,
    /// How the rate moves over the stage's steps (see [`LrDecay`]).
    pub lr_decay: LrDecay,
    /// Epochs of the stage (the length of the decay).
    pub epochs: usize,
}

/// Where training is, after each step.
#[derive(Clone, Debug)]
pub struct StepReport {
    /// `bootstrap` or `round k`.
    pub stage: String,
    /// Epoch (0-based) and epochs of the stage.
    pub epoch: usize,
    /// Epochs of the stage.
    pub epochs: usize,
    /// Step (1-based) in the epoch.
    pub step: usize,
    /// Steps per epoch.
    pub steps: usize,
    /// Running mean of L_act over the epoch.
    pub action_loss: f64,
    /// Running mean of L_pil over the epoch.
    pub pilot_loss: f64,
    /// Wall time of the epoch so far [s].
    pub elapsed_s: f64,
}

/// One finished epoch.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EpochStats {
    /// Mean L_act.
    pub action_loss: f64,
    /// Mean L_pil.
    pub pilot_loss: f64,
    /// Training accuracy of the argmax action.
    pub accuracy: f64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Decisions per second.
    pub decisions_per_s: f64,
}

/// Sums over an epoch's batches.
#[derive(Default)]
struct Tally {
    action: f64,
    pilot: f64,
    correct: usize,
    count: usize,
    batches: usize,
}

impl Tally {
    fn add(&mut self, l: &super::loss::Losses) {
        self.action += l.action;
        self.pilot += l.pilot;
        self.correct += l.correct;
        self.count += l.count;
        self.batches += 1;
    }

    fn stats(&self, started: Instant) -> EpochStats {
        let n = self.batches.max(1) as f64;
        let wall_s = started.elapsed().as_secs_f64();
        EpochStats {
            action_loss: self.action / n,
            pilot_loss: self.pilot / n,
            accuracy: self.correct as f64 / self.count.max(1) as f64,
            wall_s,
            decisions_per_s: self.count as f64 / wall_s.max(1e-9),
        }
    }
}

/// Runs epoch `epoch` of a stage over `set`.
pub fn run_epoch(
    net: &LatentPilotNet,
    adam: &mut AdamW,
    set: &TrainingSet,
    settings: &FitSettings,
    epoch: usize,
    report: &mut dyn FnMut(usize, usize, f64, f64, f64),
) -> Result<EpochStats, TrainError> {
    let started = Instant::now();
    let mut rng = Rng::for_stream(
        settings.seed ^ 0x7a11_b001,
        settings.stage * 10_000 + epoch as u32,
    );
    let mut batches = batches(set, settings, Some(&mut rng));
    augment(&mut batches, set, settings, &mut rng);
    let mut tally = Tally::default();
    let mut carried: Vec<Option<Tensor>> = vec![None; settings.windows_per_batch.max(1)];
    let count = batches.len();
    for (i, windows) in batches.iter().enumerate() {
        if crate::bridge::interrupt::requested() {
            // The epoch is abandoned: resuming repeats it from the last checkpoint, so the result is unchanged.
            return Err(TrainError::Interrupted {
                out: settings.out.clone(),
            });
        }
        let l = batch_losses(net, set, settings, windows, &mut carried)?;
        if !(l.action.is_finite() && l.pilot.is_finite()) {
            return Err(TrainError::Diverged {
                epoch,
                step: i + 1,
                loss: l.action + settings.lambda * l.pilot,
            });
        }
        let grads = l.total.backward()?;
        if !settings.lr_decay.is_constant() {
            let rate =
                settings
                    .lr_decay
                    .rate(settings.lr, epoch * count + i, settings.epochs * count);
            adam.set_lr(rate);
        }
        adam.step(&grads)?;
        tally.add(&l);
        let done = tally.batches as f64;
        report(
            i + 1,
            count,
            tally.action / done,
            tally.pilot / done,
            started.elapsed().as_secs_f64(),
        );
    }
    Ok(tally.stats(started))
}

/// Draws the training augmentations of `batches` from `rng`, after the shuffle (so a run without one keeps its
/// batch order): the mirror coins, per window, or per episode for a recurrent slot, whose memory crosses
/// windows; then the history-dropout coins, per window; then the shifts, per window.
fn augment(
    batches: &mut [Vec<StreamWindow>],
    set: &TrainingSet,
    settings: &FitSettings,
    rng: &mut Rng,
) {
    if settings.mirror {
        match settings.slot {
            SlotTraining::Future => {
                for w in batches.iter_mut().flatten() {
                    w.window.mirrored = rng.chance(0.5);
                }
            }
            SlotTraining::Recurrent => {
                let coins: Vec<bool> = set.data.episodes.iter().map(|_| rng.chance(0.5)).collect();
                for w in batches.iter_mut().flatten() {
                    w.window.mirrored = coins[w.window.episode];
                }
            }
        }
    }
    if settings.history_dropout > 0.0 {
        for w in batches.iter_mut().flatten() {
            w.window.history_dropped = rng.chance(settings.history_dropout);
        }
    }
    if settings.shift > 0 {
        let span = 2 * settings.shift as usize + 1;
        let shift = settings.shift as i32;
        for w in batches.iter_mut().flatten() {
            let dx = rng.below(span) as i32 - shift;
            let dy = rng.below(span) as i32 - shift;
            w.window.shift = (dx, dy);
        }
    }
}

/// The epoch's batches: shuffled windows (`rng`) or in file order, `windows_per_batch` each; for a recurrent
/// slot, the streams of [`TrainingSet::stream_batches`].
fn batches(
    set: &TrainingSet,
    settings: &FitSettings,
    rng: Option<&mut Rng>,
) -> Vec<Vec<StreamWindow>> {
    let per_batch = settings.windows_per_batch.max(1);
    match settings.slot {
        SlotTraining::Future => set
            .windows(settings.window, rng)
            .chunks(per_batch)
            .map(|chunk| {
                chunk
                    .iter()
                    .enumerate()
                    .map(|(stream, &window)| StreamWindow { stream, window })
                    .collect()
            })
            .collect(),
        SlotTraining::Recurrent => set.stream_batches(settings.window, per_batch, rng),
    }
}

/// The losses of one batch: the privileged slot input, or the model's own z_{t−1} (see [`recurrent_batch`]).
fn batch_losses(
    net: &LatentPilotNet,
    set: &TrainingSet,
    settings: &FitSettings,
    windows: &[StreamWindow],
    carried: &mut [Option<Tensor>],
) -> Result<Losses, TrainError> {
    match settings.slot {
        SlotTraining::Future => {
            let plain: Vec<Window> = windows.iter().map(|w| w.window).collect();
            let batch = set.batch(net, &plain, settings.stop_weight as f32)?;
            Ok(losses(net, &batch, settings.lambda)?)
        }
        SlotTraining::Recurrent => {
            Ok(recurrent_batch(net, set, settings, windows, carried)?.losses)
        }
    }
}

/// One batch of a recurrent slot: each window's first decision reads `carried` at its stream (one entry per
/// stream), which is then set to the window's last z_t.
fn recurrent_batch(
    net: &LatentPilotNet,
    set: &TrainingSet,
    settings: &FitSettings,
    windows: &[StreamWindow],
    carried: &mut [Option<Tensor>],
) -> Result<Recurrent, TrainError> {
    let plain: Vec<Window> = windows.iter().map(|w| w.window).collect();
    let batch = set.batch(net, &plain, settings.stop_weight as f32)?;
    let inputs: Vec<Option<Tensor>> = windows
        .iter()
        .map(|w| carried.get(w.stream).cloned().flatten())
        .collect();
    let out = recurrent_losses(net, &batch, &plain, &inputs, settings.lambda)?;
    for (w, z) in windows.iter().zip(&out.last_pilot) {
        if let Some(slot) = carried.get_mut(w.stream) {
            *slot = Some(z.clone());
        }
    }
    Ok(out)
}

/// Loss and accuracy on `set` without training (validation), in a fixed order.
pub fn score(
    net: &LatentPilotNet,
    set: &TrainingSet,
    settings: &FitSettings,
) -> Result<EpochStats, TrainError> {
    let started = Instant::now();
    let batches = batches(set, settings, None);
    let mut tally = Tally::default();
    let mut carried: Vec<Option<Tensor>> = vec![None; settings.windows_per_batch.max(1)];
    for windows in &batches {
        tally.add(&batch_losses(net, set, settings, windows, &mut carried)?);
    }
    Ok(tally.stats(started))
}

/// Whether every parameter of `net` has a non-zero gradient in `grads` (the names of those that have none).
pub fn parameters_without_gradient(
    net: &LatentPilotNet,
    grads: &candle_core::backprop::GradStore,
) -> Result<Vec<String>, TrainError> {
    let mut missing = Vec::new();
    for (name, var) in net.params().vars() {
        let nonzero = match grads.get(var.as_tensor()) {
            Some(g) => g.abs()?.sum_all()?.to_scalar::<f32>()? > 0.0,
            None => false,
        };
        if !nonzero {
            missing.push(name.clone());
        }
    }
    Ok(missing)
}

/// A copy of every parameter's current value, by name (to compare before and after a step).
pub fn snapshot(net: &LatentPilotNet) -> Result<Vec<(String, Tensor)>, TrainError> {
    net.params()
        .vars()
        .iter()
        .map(|(name, var)| Ok((name.clone(), var.as_tensor().copy()?)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::shard::{synthetic, Dataset};
    use crate::policy::latentpilot::{vocabulary, ModelConfig, Tokenizer};
    use crate::train::adamw::AdamWConfig;
    use crate::train::config::LabelSource;

    fn small_config(texts: &[String]) -> ModelConfig {
        ModelConfig {
            d_model: 32,
            heads: 4,
            max_instruction_tokens: 12,
            conv_channels: [8, 8, 16],
            step_buckets: 6,
            action_history: 3,
            ..ModelConfig::with_vocab(vocabulary(texts))
        }
    }

    fn setup(seed: u64) -> (LatentPilotNet, TrainingSet) {
        setup_on(synthetic(3, 9, 32, 5), false, seed)
    }

    /// A small network (reading depth when `depth`) and the training set of `data` (32 px frames).
    fn setup_on(data: Dataset, depth: bool, seed: u64) -> (LatentPilotNet, TrainingSet) {
        let texts: Vec<String> = data
            .episodes
            .iter()
            .map(|e| e.instruction.clone())
            .collect();
        let config = ModelConfig {
            image_size: 32,
            depth,
            ..small_config(&texts)
        };
        let tokenizer = Tokenizer::new(&config.vocab, config.max_instruction_tokens);
        let net = LatentPilotNet::new(config, seed).expect("net");
        (net, TrainingSet::new(data, &tokenizer, LabelSource::Expert))
    }

    fn settings() -> FitSettings {
        FitSettings {
            out: "unused".into(),
            seed: 1,
            stage: 0,
            windows_per_batch: 4,
            window: 4,
            lambda: 0.1,
            stop_weight: 4.0,
            mirror: false,
            history_dropout: 0.0,
            shift: 0,
            slot: SlotTraining::Future,
            lr: 1e-3,
            lr_decay: LrDecay::Constant,
            epochs: 1,
        }
    }

    #[test]
    fn every_parameter_gets_a_gradient_and_changes_after_one_step() {
        let (net, set) = setup(3);
        let windows = set.windows(4, None);
        // Windows from the start of episodes (placeholder), the middle and the end (no t+2 target).
        let batch = set.batch(&net, &windows, 4.0).expect("batch");
        let l = losses(&net, &batch, 0.1).expect("losses");
        let grads = l.total.backward().expect("backward");
        let missing = parameters_without_gradient(&net, &grads).expect("check");
        assert!(missing.is_empty(), "no gradient reached {missing:?}");
        let before = snapshot(&net).expect("snapshot");
        let config = AdamWConfig {
            weight_decay: 0.0, // Decay alone would move every tensor; only the gradient may here.
            ..AdamWConfig::default()
        };
        let mut adam = AdamW::new(net.params().vars(), config).expect("adam");
        adam.step(&grads).expect("step");
        for (name, old) in before {
            let new = net.params().vars()[&name].as_tensor();
            let moved = (new - &old)
                .and_then(|d| d.abs()?.max_all()?.to_scalar::<f32>())
                .expect("diff");
            assert!(
                moved > 0.0,
                "parameter {name} did not change after one AdamW step"
            );
        }
    }

    #[test]
    fn a_depth_model_reads_the_recorded_depth_as_a_fourth_channel_and_trains_every_parameter() {
        let mut data = synthetic(3, 9, 32, 5);
        let mut rng = crate::rng::Rng::from_seed(8);
        data.has_depth = true;
        data.depth = (0..data.rows() * 32 * 32)
            .map(|_| rng.below(256) as u8)
            .collect();
        let (net, set) = setup_on(data, true, 3);
        let window = set.windows(4, None)[0];
        // The first frame's four channels as the window reads them (mirrored, shifted).
        let channels = |mirrored: bool, shift: (i32, i32)| -> Vec<Vec<f32>> {
            let w = Window {
                mirrored,
                shift,
                ..window
            };
            let batch = set.batch(&net, &[w], 4.0).expect("batch");
            assert_eq!(batch.frames.dims()[1], 4);
            (0..4)
                .map(|c| {
                    batch
                        .frames
                        .get(0)
                        .and_then(|f| f.get(c))
                        .and_then(|c| c.flatten_all())
                        .and_then(|c| c.to_vec1())
                        .expect("channel")
                })
                .collect()
        };
        let depth_channel = |mirrored: bool| channels(mirrored, (0, 0)).swap_remove(3);
        // The window's first frame's fourth channel is its depth codes, scaled as the colours are.
        let row = set.data.episodes[window.episode].first_row + window.start;
        let codes = set.data.frame_depth(row);
        for (got, &code) in depth_channel(false).iter().zip(codes) {
            assert!((got - (f32::from(code) / 255.0 - 0.5)).abs() < 1e-6);
        }
        // Mirrored, each line of depth is reversed with the colours.
        let mirrored = depth_channel(true);
        let plain = depth_channel(false);
        for (m, p) in mirrored.chunks_exact(32).zip(plain.chunks_exact(32)) {
            assert!(m.iter().eq(p.iter().rev()));
        }
        // Shifted, every channel is read at the same offset, the border repeated: depth with the colours.
        for mirrored in [false, true] {
            let base = channels(mirrored, (0, 0));
            let moved = channels(mirrored, (3, -2));
            for (b, m) in base.iter().zip(&moved) {
                for y in 0..32i32 {
                    for x in 0..32i32 {
                        let (sx, sy) = ((x + 3).clamp(0, 31), (y - 2).clamp(0, 31));
                        assert_eq!(m[(y * 32 + x) as usize], b[(sy * 32 + sx) as usize]);
                    }
                }
            }
            assert_ne!(base, moved);
        }
        // The encoder's first layer, now of four input channels, gets a gradient like every other parameter.
        let batch = set.batch(&net, &set.windows(4, None), 4.0).expect("batch");
        let grads = losses(&net, &batch, 0.1)
            .and_then(|l| Ok(l.total.backward()?))
            .expect("backward");
        let missing = parameters_without_gradient(&net, &grads).expect("check");
        assert!(missing.is_empty(), "no gradient reached {missing:?}");
        // Without its depth the batch is refused rather than read as zeros.
        let mut no_depth = set.data.clone();
        no_depth.depth.clear();
        let (_, blind) = setup_on(no_depth, true, 3);
        assert!(blind.batch(&net, &[window], 4.0).is_err());
    }

    fn recurrent() -> FitSettings {
        FitSettings {
            slot: SlotTraining::Recurrent,
            window: 3,
            windows_per_batch: 2,
            ..settings()
        }
    }

    /// Every decision's logits as an episode-by-episode inference would give them: z_0, then each decision's
    /// z_t in the next one's slot.
    fn logits_by_inference(net: &LatentPilotNet, set: &TrainingSet) -> Vec<Vec<f32>> {
        let mut out = Vec::new();
        for (episode, entry) in set.data.episodes.iter().enumerate() {
            let mut z = net.placeholder().clone();
            for start in 0..entry.decisions {
                let one = Window {
                    episode,
                    start,
                    len: 1,
                    mirrored: false,
                    history_dropped: false,
                    shift: (0, 0),
                };
                let batch = set.batch(net, &[one], 4.0).expect("batch");
                let visual = net.encode(&batch.frames).expect("encode");
                let own = visual.index_select(&batch.own_frame, 0).expect("own");
                let d = net
                    .decide(&batch.tokens, &own, &z, &batch.past)
                    .expect("decide");
                out.push(d.logits.flatten_all().and_then(|l| l.to_vec1()).expect("v"));
                z = d.pilot;
            }
        }
        out
    }

    #[test]
    fn a_recurrent_slot_trains_on_the_decisions_inference_makes() {
        // Windows of 3 on 2 streams: decisions inside a window read the z_t before them through the graph, a
        // window's first decision reads the z_t carried from the stream's previous batch. Each decision's
        // logits must be the ones an episode-by-episode inference computes.
        let (net, set) = setup(4);
        let fit = recurrent();
        let mut by_row: Vec<Option<Vec<f32>>> = vec![None; set.rows()];
        let mut carried: Vec<Option<Tensor>> = vec![None; fit.windows_per_batch];
        for windows in batches(&set, &fit, None) {
            let out = recurrent_batch(&net, &set, &fit, &windows, &mut carried).expect("batch");
            let mut row = 0;
            for w in &windows {
                let first = set.data.episodes[w.window.episode].first_row + w.window.start;
                for k in 0..w.window.len {
                    let logits = out.decision.logits.get(row).and_then(|l| l.to_vec1());
                    by_row[first + k] = Some(logits.expect("logits"));
                    row += 1;
                }
            }
        }
        let expected = logits_by_inference(&net, &set);
        for (row, (got, want)) in by_row.iter().zip(&expected).enumerate() {
            let got = got.as_ref().expect("every decision is trained");
            let worst = got
                .iter()
                .zip(want)
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            assert!(worst < 1e-4, "row {row}: {got:?} against {want:?}");
        }
        // The privileged slot gives other logits: the comparison above can fail.
        let future = set.batch(&net, &set.windows(3, None), 4.0).expect("batch");
        let visual = net.encode(&future.frames).expect("encode");
        let pooled = LatentPilotNet::pool(&visual).expect("pool");
        let slot = Tensor::cat(&[&pooled, net.placeholder()], 0)
            .and_then(|s| s.index_select(&future.slot_source, 0))
            .expect("slot");
        let own = visual.index_select(&future.own_frame, 0).expect("own");
        let privileged = net
            .decide(&future.tokens, &own, &slot, &future.past)
            .expect("decide");
        let second = privileged.logits.get(1).and_then(|l| l.to_vec1::<f32>());
        assert_ne!(second.expect("logits"), expected[1]);
    }

    #[test]
    fn a_recurrent_slot_trains_the_pilot_module_without_the_pilot_loss() {
        // λ = 0: with the privileged slot nothing reaches G_ψ; with the model's own z_{t−1} the later decisions'
        // action losses do, through the slot.
        let (net, set) = setup(3);
        let fit = recurrent();
        let batches = batches(&set, &fit, None);
        let plain: Vec<Window> = batches[0].iter().map(|w| w.window).collect();
        let batch = set.batch(&net, &plain, 4.0).expect("batch");
        let carried = vec![None; plain.len()];
        let out = recurrent_losses(&net, &batch, &plain, &carried, 0.0).expect("losses");
        let grads = out.losses.total.backward().expect("backward");
        let missing = parameters_without_gradient(&net, &grads).expect("check");
        assert!(missing.is_empty(), "no gradient reached {missing:?}");
        let plain_losses = losses(&net, &batch, 0.0).expect("losses");
        let grads = plain_losses.total.backward().expect("backward");
        let missing = parameters_without_gradient(&net, &grads).expect("check");
        assert!(
            missing.iter().any(|name| name.starts_with("pilot.module")),
            "{missing:?}"
        );
    }

    #[test]
    fn a_recurrent_epoch_is_deterministic_and_differs_from_the_privileged_one() {
        let weights = |fit: &FitSettings| {
            let (net, set) = setup(9);
            let mut adam = AdamW::new(net.params().vars(), AdamWConfig::default()).expect("adam");
            run_epoch(&net, &mut adam, &set, fit, 0, &mut |_, _, _, _, _| {}).expect("epoch");
            let values = snapshot(&net).expect("snapshot");
            values
                .into_iter()
                .map(|(_, t)| t.flatten_all().and_then(|t| t.to_vec1::<f32>()).expect("v"))
                .collect::<Vec<_>>()
        };
        let fit = recurrent();
        let a = weights(&fit);
        assert_eq!(a, weights(&fit));
        let future = FitSettings {
            slot: SlotTraining::Future,
            ..recurrent()
        };
        assert_ne!(a, weights(&future));
    }

    #[test]
    fn a_cosine_stage_sets_each_steps_rate_and_a_constant_one_never_touches_it() {
        let steps = batches(&setup(4).1, &settings(), None).len();
        assert!(steps > 1, "{steps}");
        // Each run from the same initial weights (the seed's).
        let train = |fit: &FitSettings, epoch: usize| {
            let (net, set) = setup(4);
            let mut adam = AdamW::new(net.params().vars(), AdamWConfig::default()).expect("adam");
            run_epoch(&net, &mut adam, &set, fit, epoch, &mut |_, _, _, _, _| {}).expect("epoch");
            let weights: Vec<Vec<f32>> = snapshot(&net)
                .expect("snapshot")
                .into_iter()
                .map(|(_, t)| t.flatten_all().and_then(|t| t.to_vec1::<f32>()).expect("v"))
                .collect();
            (adam.lr(), weights)
        };
        let cosine = FitSettings {
            lr: 2e-3,
            lr_decay: LrDecay::Cosine,
            epochs: 2,
            ..settings()
        };
        // The second of two epochs ends on the stage's last step, from the stage's own rate.
        let (last_rate, _) = train(&cosine, 1);
        assert_eq!(
            last_rate,
            LrDecay::Cosine.rate(2e-3, 2 * steps - 1, 2 * steps)
        );
        // The first epoch starts at the full rate and falls: its weights differ from the constant rate's.
        let (first_rate, decayed) = train(&cosine, 0);
        assert_eq!(first_rate, LrDecay::Cosine.rate(2e-3, steps - 1, 2 * steps));
        assert!(0.0 < last_rate && last_rate < first_rate && first_rate < 2e-3);
        let constant = FitSettings {
            lr: 2e-3,
            ..settings()
        };
        let (kept, plain) = train(&constant, 0);
        // A constant schedule leaves the optimizer's rate alone (runs before the key train as they did).
        assert_eq!(kept, AdamWConfig::default().lr);
        assert_ne!(decayed, plain);
    }

    #[test]
    fn a_recurrent_slot_mirrors_whole_episodes() {
        let (_, set) = setup(2);
        let fit = FitSettings {
            mirror: true,
            ..recurrent()
        };
        let mut rng = Rng::from_seed(7);
        let mut batches = batches(&set, &fit, Some(&mut rng));
        augment(&mut batches, &set, &fit, &mut rng);
        let flags = |episode: usize| -> Vec<bool> {
            batches
                .iter()
                .flatten()
                .filter(|w| w.window.episode == episode)
                .map(|w| w.window.mirrored)
                .collect()
        };
        for episode in 0..set.data.episodes.len() {
            let f = flags(episode);
            assert!(
                f.len() > 1 && f.iter().all(|&m| m == f[0]),
                "{episode}: {f:?}"
            );
        }
    }

    #[test]
    fn shifts_are_drawn_per_window_within_the_bound_and_none_without_one() {
        let (_, set) = setup_on(synthetic(4, 40, 32, 5), false, 2);
        let draw = |shift: u32| -> (Vec<(i32, i32)>, u64) {
            let fit = FitSettings {
                shift,
                ..settings()
            };
            let mut rng = Rng::from_seed(7);
            let mut batches = batches(&set, &fit, Some(&mut rng));
            augment(&mut batches, &set, &fit, &mut rng);
            let shifts = batches.iter().flatten().map(|w| w.window.shift).collect();
            (shifts, rng.next_u64())
        };
        let (none, after_none) = draw(0);
        assert!(none.iter().all(|&s| s == (0, 0)));
        let (some, after_some) = draw(2);
        assert!(some
            .iter()
            .all(|&(dx, dy)| (-2..=2).contains(&dx) && (-2..=2).contains(&dy)));
        // Every offset of the span is drawn in both axes, and the windows do not share one.
        for v in -2..=2 {
            assert!(
                some.iter().any(|s| s.0 == v) && some.iter().any(|s| s.1 == v),
                "{v}: {some:?}"
            );
        }
        // Off, the generator is not touched, so a recipe without `shift` keeps its later draws.
        let mut fresh = Rng::from_seed(7);
        let _ = batches(&set, &settings(), Some(&mut fresh));
        assert_eq!(after_none, fresh.next_u64());
        assert_ne!(after_none, after_some);
    }

    #[test]
    fn the_gradient_check_catches_a_fused_layer_norm() {
        // candle-nn's fused layer norm has no backward pass: the weights upstream of it get no gradient, and no
        // error says so. The check above must report them.
        let mut params =
            crate::policy::latentpilot::params::ParamStore::new(1, candle_core::Device::Cpu);
        let first = crate::policy::latentpilot::layers::Linear::new(&mut params, "first", 4, 8)
            .expect("linear");
        let x =
            Tensor::ones((2, 4), candle_core::DType::F32, &candle_core::Device::Cpu).expect("x");
        let gain =
            Tensor::ones(8, candle_core::DType::F32, &candle_core::Device::Cpu).expect("gain");
        let bias =
            Tensor::zeros(8, candle_core::DType::F32, &candle_core::Device::Cpu).expect("bias");
        let hidden = first.forward(&x).expect("forward");
        let normed = candle_nn::ops::layer_norm(&hidden, &gain, &bias, 1e-5).expect("fused");
        let grads = normed
            .sqr()
            .and_then(|t| t.sum_all())
            .and_then(|l| l.backward())
            .expect("bw");
        let cut: Vec<&String> = params
            .vars()
            .iter()
            .filter(|(_, v)| grads.get(v.as_tensor()).is_none())
            .map(|(n, _)| n)
            .collect();
        assert_eq!(
            cut.len(),
            2,
            "the fused op no longer cuts gradients: {cut:?}"
        );
        // The hand-written layer norm passes them on.
        let own =
            crate::policy::latentpilot::layers::LayerNorm::new(&mut params, "own", 8).expect("ln");
        let grads = own
            .forward(&first.forward(&x).expect("forward"))
            .and_then(|t| (t.sqr()? * 0.5)?.sum_all())
            .and_then(|l| l.backward())
            .expect("bw");
        assert!(params
            .vars()
            .values()
            .all(|v| grads.get(v.as_tensor()).is_some()));
    }

    #[test]
    fn training_is_deterministic_for_a_seed() {
        let weights = |seed: u64| {
            let (net, set) = setup(seed);
            let mut adam = AdamW::new(net.params().vars(), AdamWConfig::default()).expect("adam");
            run_epoch(
                &net,
                &mut adam,
                &set,
                &settings(),
                0,
                &mut |_, _, _, _, _| {},
            )
            .expect("epoch");
            snapshot(&net)
                .expect("snapshot")
                .into_iter()
                .map(|(n, t)| {
                    (
                        n,
                        t.flatten_all()
                            .and_then(|t| t.to_vec1::<f32>())
                            .expect("values"),
                    )
                })
                .collect::<Vec<_>>()
        };
        let a = weights(9);
        assert_eq!(
            a,
            weights(9),
            "same seed, same data: the weights must be bit-identical"
        );
        assert_ne!(
            a,
            weights(10),
            "a different seed must give different weights"
        );
    }
}
