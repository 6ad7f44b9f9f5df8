//! AdamW (decoupled weight decay), with its moments saved in checkpoints so a resumed run continues exactly.
//! The update is candle-nn's `AdamW` (same defaults); candle-nn keeps its moments private, so they could not be
//! checkpointed.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use candle_core::{backprop::GradStore, Device, Tensor, Var};

use crate::policy::latentpilot::LatentPilotError;

/// AdamW's settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdamWConfig {
    /// Learning rate (default 1e-3).
    pub lr: f64,
    /// First-moment decay (default 0.9).
    pub beta1: f64,
    /// Second-moment decay (default 0.999).
    pub beta2: f64,
    /// Added to the root of the second moment (default 1e-8).
    pub eps: f64,
    /// Decoupled weight decay per unit learning rate (default 0.01).
    pub weight_decay: f64,
}

impl Default for AdamWConfig {
    fn default() -> Self {
        AdamWConfig {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.01,
        }
    }
}

struct Moments {
    var: Var,
    first: Tensor,
    second: Tensor,
}

/// The optimizer over a set of named parameters.
pub struct AdamW {
    config: AdamWConfig,
    params: BTreeMap<String, Moments>,
    step: u64,
}

impl AdamW {
    /// An optimizer for `vars` with zero moments.
    pub fn new(
        vars: &BTreeMap<String, Var>,
        config: AdamWConfig,
    ) -> Result<AdamW, LatentPilotError> {
        let params = vars
            .iter()
            .map(|(name, var)| {
                let zeros = var.as_tensor().zeros_like()?;
                Ok((
                    name.clone(),
                    Moments {
                        var: var.clone(),
                        first: zeros.clone(),
                        second: zeros,
                    },
                ))
            })
            .collect::<Result<_, candle_core::Error>>()?;
        Ok(AdamW {
            config,
            params,
            step: 0,
        })
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The learning rate of the next step.
    pub fn lr(&self) -> f64 {
        self.config.lr
    }

    /// Sets the learning rate (PilotLoop fine-tunes at a lower one; a decaying schedule sets it every step).
    pub fn set_lr(&mut self, lr: f64) {
        self.config.lr = lr;
    }

    /// One update from `grads`. A parameter without a gradient is left as it is (no decay either), so a cut
    /// gradient shows up as an unchanged tensor.
    pub fn step(&mut self, grads: &GradStore) -> Result<(), LatentPilotError> {
        self.step += 1;
        let c = self.config;
        let t = self.step as i32;
        let scale_m = 1.0 / (1.0 - c.beta1.powi(t));
        let scale_v = 1.0 / (1.0 - c.beta2.powi(t));
        for moments in self.params.values_mut() {
            let Some(g) = grads.get(moments.var.as_tensor()) else {
                continue;
            };
            let first = ((&moments.first * c.beta1)? + (g * (1.0 - c.beta1))?)?;
            let second = ((&moments.second * c.beta2)? + (g.sqr()? * (1.0 - c.beta2))?)?;
            let adjusted = ((&first * scale_m)? / (((&second * scale_v)?.sqrt()? + c.eps)?))?;
            let theta =
                ((moments.var.as_tensor() * (1.0 - c.lr * c.weight_decay))? - (adjusted * c.lr)?)?;
            moments.var.set(&theta)?;
            // Detached: a moment that kept its op graph would hold this step's whole backward graph (and, through
            // the previous moment, every earlier step's): ~140 MB a step at the default model size.
            moments.first = first.detach();
            moments.second = second.detach();
        }
        Ok(())
    }

    /// The moments as named tensors (`adam.m.<name>`, `adam.v.<name>`) for a checkpoint.
    pub fn state(&self) -> HashMap<String, Tensor> {
        self.params
            .iter()
            .flat_map(|(name, m)| {
                [
                    (format!("adam.m.{name}"), m.first.clone()),
                    (format!("adam.v.{name}"), m.second.clone()),
                ]
            })
            .collect()
    }

    /// Restores moments written by [`Self::state`] and the step count.
    pub fn restore(
        &mut self,
        tensors: &HashMap<String, Tensor>,
        step: u64,
        origin: &Path,
    ) -> Result<(), LatentPilotError> {
        for (name, m) in &mut self.params {
            let get = |key: String| {
                tensors
                    .get(&key)
                    .filter(|t| t.dims() == m.var.dims())
                    .cloned()
                    .ok_or_else(|| LatentPilotError::Config {
                        path: origin.to_path_buf(),
                        message: format!("checkpoint lacks `{key}` of shape {:?}", m.var.dims()),
                    })
            };
            m.first = get(format!("adam.m.{name}"))?.to_device(&Device::Cpu)?;
            m.second = get(format!("adam.v.{name}"))?.to_device(&Device::Cpu)?;
        }
        self.step = step;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_moves_by_the_learning_rate_and_keeps_no_graph() {
        let var =
            Var::from_tensor(&Tensor::new(&[1.0f32, -2.0], &Device::Cpu).expect("t")).expect("var");
        let vars = BTreeMap::from([("w".to_string(), var.clone())]);
        let config = AdamWConfig {
            weight_decay: 0.0,
            ..AdamWConfig::default()
        };
        let mut adam = AdamW::new(&vars, config).expect("adam");
        for _ in 0..3 {
            let loss = var
                .as_tensor()
                .sqr()
                .and_then(|t| t.sum_all())
                .expect("loss");
            adam.step(&loss.backward().expect("grads")).expect("step");
        }
        // Adam's first steps move each weight by about lr against its gradient's sign.
        let w = var.as_tensor().to_vec1::<f32>().expect("w");
        assert!(
            (w[0] - (1.0 - 3e-3)).abs() < 1e-5 && (w[1] - (-2.0 + 3e-3)).abs() < 1e-5,
            "{w:?}"
        );
        assert!(
            adam.state().values().all(|t| !t.track_op()),
            "a moment keeps its op graph (a leak)"
        );
        assert_eq!(adam.steps(), 3);
    }
}
