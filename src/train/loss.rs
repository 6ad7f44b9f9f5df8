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

use candle_core::{Device, Tensor, D};

use super::batch::{Batch, Window};
use crate::policy::latentpilot::{
    Decision, LatentPilotError, LatentPilotNet, LatentPilotResult, Past,
};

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

/// Forward pass and losses of `batch`, the slot holding each decision's privileged input (`slot_source`).
pub fn losses(net: &LatentPilotNet, batch: &Batch, lambda: f64) -> LatentPilotResult<Losses> {
    let visual = net.encode(&batch.frames)?;
    let pooled = LatentPilotNet::pool(&visual)?.detach();
    let own = visual.index_select(&batch.own_frame, 0)?;
    let slot_source = Tensor::cat(&[&pooled, net.placeholder()], 0)?;
    let slot = slot_source.index_select(&batch.slot_source, 0)?;
    let decision = net.decide(&batch.tokens, &own, &slot, &batch.past)?;
    objective(&decision, &pooled, batch, lambda)
}

/// What a recurrent forward pass produced (see [`recurrent_losses`]).
#[derive(Debug)]
pub struct Recurrent {
    /// The losses.
    pub losses: Losses,
    /// Each decision's logits and z_t, in the batch's row order.
    pub decision: Decision,
    /// The z_t of each window's last decision, detached, in `windows` order: what the stream's next window
    /// reads at its first decision.
    pub last_pilot: Vec<Tensor>,
}

/// Forward pass and losses of `batch` (made of `windows`, in order) with the slot holding the model's own
/// z_{t−1}, as at inference: the decisions of each window run one after another, the first reading z_0 at an
/// episode's start and `carried[w]` (the stream's previous window's last z_t) elsewhere, each later one the
/// z_t of the decision before it, through which the gradient flows. All windows advance together, one
/// decision per pass.
pub fn recurrent_losses(
    net: &LatentPilotNet,
    batch: &Batch,
    windows: &[Window],
    carried: &[Option<Tensor>],
    lambda: f64,
) -> LatentPilotResult<Recurrent> {
    if carried.len() != windows.len() {
        return Err(LatentPilotError::Input(format!(
            "{} carried Pilot Tokens for {} windows",
            carried.len(),
            windows.len()
        )));
    }
    let visual = net.encode(&batch.frames)?;
    let pooled = LatentPilotNet::pool(&visual)?.detach();
    let own = visual.index_select(&batch.own_frame, 0)?;
    let first_row: Vec<usize> = windows
        .iter()
        .scan(0, |row, w| {
            let first = *row;
            *row += w.len;
            Some(first)
        })
        .collect();
    let longest = windows.iter().map(|w| w.len).max().unwrap_or(0);
    let mut previous: Vec<Option<Tensor>> = vec![None; windows.len()];
    let mut order: Vec<u32> = Vec::with_capacity(batch.labels.dim(0)?);
    let (mut logits, mut pilots) = (Vec::new(), Vec::new());
    for k in 0..longest {
        let active: Vec<usize> = (0..windows.len()).filter(|&w| windows[w].len > k).collect();
        let rows: Vec<u32> = active.iter().map(|&w| (first_row[w] + k) as u32).collect();
        let slots = active
            .iter()
            .map(|&w| match (&previous[w], &carried[w]) {
                (Some(z), _) => Ok(z.clone()),
                (None, Some(z)) if windows[w].start > 0 => Ok(z.unsqueeze(0)?),
                (None, None) if windows[w].start > 0 => Err(LatentPilotError::Input(format!(
                    "window from decision {} of episode {} has no carried Pilot Token",
                    windows[w].start, windows[w].episode
                ))),
                _ => Ok(net.placeholder().clone()),
            })
            .collect::<LatentPilotResult<Vec<Tensor>>>()?;
        let index = Tensor::from_vec(rows.clone(), rows.len(), &Device::Cpu)?;
        let past = Past {
            actions: batch.past.actions.index_select(&index, 0)?,
            steps: batch.past.steps.index_select(&index, 0)?,
        };
        let decision = net.decide(
            &batch.tokens.index_select(&index, 0)?,
            &own.index_select(&index, 0)?,
            &Tensor::cat(&slots, 0)?,
            &past,
        )?;
        for (i, &w) in active.iter().enumerate() {
            previous[w] = Some(decision.pilot.narrow(0, i, 1)?);
        }
        order.extend(rows);
        logits.push(decision.logits);
        pilots.push(decision.pilot);
    }
    // Back from pass order to row order.
    let mut inverse = vec![0u32; order.len()];
    for (position, &row) in order.iter().enumerate() {
        inverse[row as usize] = position as u32;
    }
    let inverse = Tensor::from_vec(inverse, order.len(), &Device::Cpu)?;
    let decision = Decision {
        logits: Tensor::cat(&logits, 0)?.index_select(&inverse, 0)?,
        pilot: Tensor::cat(&pilots, 0)?.index_select(&inverse, 0)?,
    };
    let last_pilot = previous
        .into_iter()
        .zip(windows)
        .map(|(z, w)| match z {
            Some(z) => Ok(z.squeeze(0)?.detach()),
            None => Err(LatentPilotError::Input(format!(
                "window from decision {} of episode {} has no decisions",
                w.start, w.episode
            ))),
        })
        .collect::<LatentPilotResult<Vec<Tensor>>>()?;
    Ok(Recurrent {
        losses: objective(&decision, &pooled, batch, lambda)?,
        decision,
        last_pilot,
    })
}

/// L_act + λ·L_pil of `decision` (row order of `batch`), the targets read from the batch's `pooled` frames.
fn objective(
    decision: &Decision,
    pooled: &Tensor,
    batch: &Batch,
    lambda: f64,
) -> LatentPilotResult<Losses> {
    let log_p = candle_nn::ops::log_softmax(&decision.logits, D::Minus1)?;
    let picked = log_p.gather(&batch.labels.unsqueeze(1)?, 1)?.squeeze(1)?;
    let weight_sum = batch.weights.sum_all()?;
    let action = (picked.mul(&batch.weights)?.sum_all()?.neg()? / weight_sum)?;

    let target = pooled.index_select(&batch.target_frame, 0)?;
    let squared = (&decision.pilot - target)?.sqr()?.mean(1)?;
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
