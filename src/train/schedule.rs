//! The learning rate over a stage's AdamW steps.
//!
//! With a constant rate the weights a stage ends on are one sample of a noisy walk: the committed recipe's three
//! seeds ended 9–21 % apart in SR at the same validation accuracy. Half a cosine from the stage's rate down to
//! zero over its steps ends the walk in a settled place (the schedule of most imitation-learning recipes). The
//! rate is a function of the step alone, so a resumed run repeats it exactly and nothing is checkpointed.

use serde::{Deserialize, Serialize};

/// How the learning rate moves over a stage's epochs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LrDecay {
    /// The stage's rate at every step (the bootstrap's `optimizer.lr`, a round's `pilotloop.lr`).
    #[default]
    Constant,
    /// `lr · (1 + cos(π · k / n)) / 2` at step k of the stage's n (0-based): the full rate at the first step,
    /// falling to near zero at the last.
    Cosine,
}

impl LrDecay {
    /// True for the default (kept out of a run's configuration hash).
    pub fn is_constant(&self) -> bool {
        *self == LrDecay::Constant
    }

    /// The rate of step `step` (0-based) of a stage of `steps` steps whose rate is `lr`.
    pub fn rate(&self, lr: f64, step: usize, steps: usize) -> f64 {
        match self {
            LrDecay::Constant => lr,
            LrDecay::Cosine => {
                let progress = step as f64 / steps.max(1) as f64;
                lr * 0.5 * (1.0 + (std::f64::consts::PI * progress.min(1.0)).cos())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_keeps_the_rate_and_cosine_falls_from_it_to_near_zero_monotonically() {
        assert_eq!(LrDecay::Constant.rate(1e-3, 7, 10), 1e-3);
        let cosine: Vec<f64> = (0..100)
            .map(|k| LrDecay::Cosine.rate(1e-3, k, 100))
            .collect();
        assert_eq!(cosine[0], 1e-3);
        assert!((cosine[50] - 0.5e-3).abs() < 1e-12, "{}", cosine[50]);
        assert!(cosine[99] > 0.0 && cosine[99] < 1e-6, "{}", cosine[99]);
        assert!(cosine.windows(2).all(|w| w[1] < w[0]));
        // Past the end (never reached by a stage) it stays at zero rather than rising again.
        assert!(LrDecay::Cosine.rate(1e-3, 150, 100).abs() < 1e-18);
    }
}
