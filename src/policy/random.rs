//! The random baseline: FORWARD, TURN_LEFT, TURN_RIGHT uniformly, STOP with a small probability, seeded per
//! episode so a run is reproducible.

use super::{EpisodeContext, Observation, Policy, PolicyError};
use crate::control::DiscreteAction;

/// Uniformly random movement actions.
#[derive(Clone, Debug)]
pub struct RandomPolicy {
    seed: u64,
    /// Probability of STOP at each decision (default 0.02: about 50 actions on average, R2R's typical length).
    stop_probability: f64,
    state: u64,
}

impl RandomPolicy {
    /// A policy whose episode `i` uses the stream of `seed` and `i`.
    pub fn new(seed: u64, stop_probability: f64) -> RandomPolicy {
        RandomPolicy {
            seed,
            stop_probability: stop_probability.clamp(0.0, 1.0),
            state: seed,
        }
    }

    /// SplitMix64: a fixed algorithm, so results never depend on a crate's version.
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Policy for RandomPolicy {
    fn name(&self) -> &str {
        "random"
    }

    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError> {
        self.state = self.seed ^ (episode.index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        Ok(())
    }

    fn act(&mut self, _observation: &Observation) -> Result<Vec<DiscreteAction>, PolicyError> {
        if self.uniform() < self.stop_probability {
            return Ok(vec![DiscreteAction::Stop]);
        }
        let action = match self.next_u64() % 3 {
            0 => DiscreteAction::Forward,
            1 => DiscreteAction::TurnLeft,
            _ => DiscreteAction::TurnRight,
        };
        Ok(vec![action])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Pose2;
    use nalgebra::Point3;

    fn context(index: usize) -> EpisodeContext {
        EpisodeContext {
            episode_id: index.to_string(),
            instruction: String::new(),
            goal: Point3::origin(),
            index,
        }
    }

    fn actions(policy: &mut RandomPolicy, index: usize) -> Vec<DiscreteAction> {
        policy.reset(&context(index)).expect("reset");
        let observation = Observation {
            pose: Pose2::default(),
            step: 0,
            time_s: 0.0,
        };
        (0..200)
            .flat_map(|_| policy.act(&observation).expect("act"))
            .collect()
    }

    #[test]
    fn reproducible_per_episode_and_different_across_episodes() {
        let mut policy = RandomPolicy::new(7, 0.02);
        let a = actions(&mut policy, 3);
        assert_eq!(a, actions(&mut policy, 3));
        assert_ne!(a, actions(&mut policy, 4));
        let forwards = a.iter().filter(|&&x| x == DiscreteAction::Forward).count();
        assert!((40..100).contains(&forwards), "{forwards} of 200");
    }
}
