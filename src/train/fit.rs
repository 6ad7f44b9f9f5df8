//! The optimisation loop: epochs of shuffled windows, one AdamW step per batch, a report per step.

use std::time::Instant;

use candle_core::Tensor;

use super::adamw::AdamW;
use super::batch::{TrainingSet, Window};
use super::error::TrainError;
use super::loss::losses;
use crate::policy::latentpilot::LatentPilotNet;
use crate::rng::Rng;

/// What one run of epochs does.
#[derive(Clone, Copy, Debug)]
pub struct FitSettings {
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
    let windows = set.windows(settings.window, Some(&mut rng));
    let batches: Vec<&[Window]> = windows.chunks(settings.windows_per_batch.max(1)).collect();
    let (mut action_sum, mut pilot_sum, mut correct, mut count) = (0.0, 0.0, 0usize, 0usize);
    for (i, windows) in batches.iter().enumerate() {
        let batch = set.batch(net, windows, settings.stop_weight as f32)?;
        let l = losses(net, &batch, settings.lambda)?;
        if !(l.action.is_finite() && l.pilot.is_finite()) {
            return Err(TrainError::Diverged {
                epoch,
                step: i + 1,
                loss: l.action + settings.lambda * l.pilot,
            });
        }
        let grads = l.total.backward()?;
        adam.step(&grads)?;
        action_sum += l.action;
        pilot_sum += l.pilot;
        correct += l.correct;
        count += l.count;
        let done = (i + 1) as f64;
        report(
            i + 1,
            batches.len(),
            action_sum / done,
            pilot_sum / done,
            started.elapsed().as_secs_f64(),
        );
    }
    let n = batches.len().max(1) as f64;
    let wall_s = started.elapsed().as_secs_f64();
    Ok(EpochStats {
        action_loss: action_sum / n,
        pilot_loss: pilot_sum / n,
        accuracy: correct as f64 / count.max(1) as f64,
        wall_s,
        decisions_per_s: count as f64 / wall_s.max(1e-9),
    })
}

/// Loss and accuracy on `set` without training (validation), in a fixed order.
pub fn score(
    net: &LatentPilotNet,
    set: &TrainingSet,
    settings: &FitSettings,
) -> Result<EpochStats, TrainError> {
    let started = Instant::now();
    let windows = set.windows(settings.window, None);
    let (mut action_sum, mut pilot_sum, mut correct, mut count, mut batches) =
        (0.0, 0.0, 0usize, 0usize, 0usize);
    for windows in windows.chunks(settings.windows_per_batch.max(1)) {
        let batch = set.batch(net, windows, settings.stop_weight as f32)?;
        let l = losses(net, &batch, settings.lambda)?;
        action_sum += l.action;
        pilot_sum += l.pilot;
        correct += l.correct;
        count += l.count;
        batches += 1;
    }
    let n = batches.max(1) as f64;
    let wall_s = started.elapsed().as_secs_f64();
    Ok(EpochStats {
        action_loss: action_sum / n,
        pilot_loss: pilot_sum / n,
        accuracy: correct as f64 / count.max(1) as f64,
        wall_s,
        decisions_per_s: count as f64 / wall_s.max(1e-9),
    })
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
