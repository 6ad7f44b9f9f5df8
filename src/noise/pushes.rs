//! Random pushes: a seeded Poisson process in sim time, each push a horizontal change of the base velocity applied
//! through `Session::push`, lateral to the heading (left or right) or in any direction.

use super::config::{PushConfig, PushDirection};
use crate::rng::Rng;

/// The push schedule of one episode, drawn lazily from its own stream (so it does not depend on episode length).
#[derive(Clone, Debug)]
pub struct PushSchedule {
    config: PushConfig,
    rng: Rng,
    /// Sim time the clock started [s]; None before the warm-up ends.
    start_s: Option<f64>,
    /// Time of the next push since the start [s].
    next_s: f64,
    applied: usize,
}

impl PushSchedule {
    /// The schedule of `config`, drawn from `rng`.
    pub fn new(config: &PushConfig, mut rng: Rng) -> PushSchedule {
        let first = exponential(&mut rng, config.rate_hz);
        PushSchedule {
            config: config.clone(),
            rng,
            start_s: None,
            next_s: first,
            applied: 0,
        }
    }

    /// Starts the clock at `sim_time_s`.
    pub fn start(&mut self, sim_time_s: f64) {
        self.start_s = Some(sim_time_s);
    }

    /// Pushes applied so far.
    pub fn applied(&self) -> usize {
        self.applied
    }

    /// The velocity change due at `sim_time_s` for a base heading `yaw` [m/s, world frame], at most one per call.
    pub fn due(&mut self, sim_time_s: f64, yaw: f64) -> Option<[f64; 2]> {
        let start = self.start_s?;
        if sim_time_s - start < self.next_s {
            return None;
        }
        // Draw the side/angle and the next interval for every push, in this order, whatever the direction mode.
        let u = self.rng.unit();
        self.next_s += exponential(&mut self.rng, self.config.rate_hz);
        let angle = match self.config.direction {
            PushDirection::Lateral => {
                yaw + if u < 0.5 {
                    std::f64::consts::FRAC_PI_2
                } else {
                    -std::f64::consts::FRAC_PI_2
                }
            }
            PushDirection::Any => std::f64::consts::TAU * u,
        };
        self.applied += 1;
        let m = self.config.magnitude_m_s;
        Some([m * angle.cos(), m * angle.sin()])
    }
}

/// An exponential interval with rate `rate_hz` [s].
fn exponential(rng: &mut Rng, rate_hz: f64) -> f64 {
    -(1.0 - rng.unit()).ln() / rate_hz
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule(seed: u64) -> Vec<(f64, [f64; 2])> {
        let config = PushConfig {
            magnitude_m_s: 0.5,
            rate_hz: 0.5,
            direction: PushDirection::Lateral,
        };
        let mut s = PushSchedule::new(&config, Rng::for_stream(seed, 0));
        assert_eq!(s.due(100.0, 0.0), None, "nothing before the clock starts");
        s.start(1.0);
        (0..100_000)
            .filter_map(|k| {
                let t = 1.0 + k as f64 * 0.002;
                s.due(t, 0.3).map(|v| (t, v))
            })
            .collect()
    }

    #[test]
    fn pushes_are_seeded_lateral_and_at_the_rate() {
        let a = schedule(1);
        assert_eq!(a, schedule(1));
        assert_ne!(a, schedule(2));
        // 200 s at 0.5 Hz: about 100 pushes (Poisson, sd 10).
        assert!((70..130).contains(&a.len()), "{}", a.len());
        for (_, v) in &a {
            assert!((v[0].hypot(v[1]) - 0.5).abs() < 1e-12);
            // Perpendicular to the heading 0.3 rad.
            assert!((v[0] * 0.3f64.cos() + v[1] * 0.3f64.sin()).abs() < 1e-12);
        }
    }
}
