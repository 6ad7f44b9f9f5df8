//! The objective: L_act + λ·L_pil.
//!
//! - L_act: cross-entropy of the action head against the label, STOP weighted (see `TrainConfig::stop_weight`),
//!   averaged over the batch's weights.
//! - L_pil: squared error between z_t and v̄_{t+2}, the mean-pooled visual tokens of the frame two decisions
//!   ahead, averaged over the d dimensions and the decisions that have such a frame.
//! - The privileged slot input v̄_{t+1} and the target v̄_{t+2} are both **stop-gradient**: the encoder is trained
//!   only through the action loss on the current frame. A target the encoder could move would let it shrink every
//!   frame's features towards one point, which drives L_pil to zero without teaching anything (collapse); and an
//!   input the encoder could shape would let it pass the future's action-relevant content through a channel that
//!   does not exist at inference.

use candle_core::{Tensor, D};

use super::batch::Batch;
use crate::policy::latentpilot::{LatentPilotNet, LatentPilotResult};

/// The losses of one batch (scalars; `total` keeps the graph for backward).
#[derive(Debug)]
pub struct Losses {
    /// L_act + λ·L_pil.
    pub total: Tensor,
    /// L_act.
    pub action: f64,
    /// L_pil.
    pub pilot: f64,
    /// Decisions whose argmax equals the label.
    pub correct: usize,
    /// Decisions.
    pub count: usize,
}

/// Forward pass and losses of `batch`.
pub fn losses(net: &LatentPilotNet, batch: &Batch, lambda: f64) -> LatentPilotResult<Losses> {
    let visual = net.encode(&batch.frames)?;
    let pooled = LatentPilotNet::pool(&visual)?.detach();
    let own = visual.index_select(&batch.own_frame, 0)?;
    let slot_source = Tensor::cat(&[&pooled, net.placeholder()], 0)?;
    let slot = slot_source.index_select(&batch.slot_source, 0)?;
    let decision = net.decide(&batch.tokens, &own, &slot, &batch.past)?;

    let log_p = candle_nn::ops::log_softmax(&decision.logits, D::Minus1)?;
    let picked = log_p.gather(&batch.labels.unsqueeze(1)?, 1)?.squeeze(1)?;
    let weight_sum = batch.weights.sum_all()?;
    let action = (picked.mul(&batch.weights)?.sum_all()?.neg()? / weight_sum)?;

    let target = pooled.index_select(&batch.target_frame, 0)?;
    let squared = (decision.pilot - target)?.sqr()?.mean(1)?;
    let targets = batch.target_mask.sum_all()?.to_scalar::<f32>()?;
    let pilot = if targets > 0.0 {
        (squared.mul(&batch.target_mask)?.sum_all()? / f64::from(targets))?
    } else {
        squared.sum_all()?.zeros_like()?
    };
    let total = (&action + (&pilot * lambda)?)?;

    let predicted = decision.logits.argmax(D::Minus1)?.to_vec1::<u32>()?;
    let labels = batch.labels.to_vec1::<u32>()?;
    let correct = predicted
        .iter()
        .zip(&labels)
        .filter(|(p, l)| p == l)
        .count();
    Ok(Losses {
        action: f64::from(action.to_scalar::<f32>()?),
        pilot: f64::from(pilot.to_scalar::<f32>()?),
        total,
        correct,
        count: labels.len(),
    })
}
