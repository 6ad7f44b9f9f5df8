//! The noise model of a robustness sweep: physical parameters the sim applies when it loads the model, signal noise
//! applied in Rust to what the gait controller reads and sends, and random pushes of the base.
//!
//! Every episode's noise is drawn from `Rng::for_stream(seed ^ term, episode_index)`, one stream per term, so it does
//! not depend on which worker runs the episode or when, and two cells of a sweep that differ only in one parameter see
//! the same draws for every other term (common random numbers: their difference is the parameter's effect, not luck).
//!
//! Dependency rule: imports `rng` and `robot` only; `session` and `walker` import this.

pub mod config;
pub mod physical;
pub mod pushes;
pub mod signal;

pub use config::{
    NoiseConfig, NoiseConfigError, PhysicalNoiseConfig, PushConfig, PushDirection,
    SignalNoiseConfig,
};
pub use physical::PhysicalParams;
pub use pushes::PushSchedule;
pub use signal::{LatencyQueue, SignalNoise};

use crate::robot::{JointCommand, RobotConfig, RobotState};

/// Stream offsets of the noise terms (xored into the seed).
const STREAM_PHYSICAL: u64 = 0x5048_5953_0000_0001;
const STREAM_SIGNAL: u64 = 0x5349_474e_0000_0002;
const STREAM_PUSHES: u64 = 0x5055_5348_0000_0003;

/// One episode's noise: what the sim applies at load, and the per-tick state of the Rust-side terms.
#[derive(Clone, Debug)]
pub struct EpisodeNoise {
    /// Sent to the sim in the launch request (None: the model as it is).
    pub physical: Option<PhysicalParams>,
    signal: Option<SignalNoise>,
    pushes: Option<PushSchedule>,
}

impl EpisodeNoise {
    /// Draws episode `episode_index`'s noise for `robot` from `config` and `seed`.
    pub fn sample(
        config: &NoiseConfig,
        seed: u64,
        episode_index: u32,
        robot: &RobotConfig,
    ) -> Result<EpisodeNoise, NoiseConfigError> {
        config.validate()?;
        let physical = PhysicalParams::sample(
            &config.physical,
            &mut crate::rng::Rng::for_stream(seed ^ STREAM_PHYSICAL, episode_index),
            robot,
        )?;
        let signal = (config.signal != SignalNoiseConfig::default()).then(|| {
            SignalNoise::new(
                &config.signal,
                crate::rng::Rng::for_stream(seed ^ STREAM_SIGNAL, episode_index),
            )
        });
        let pushes = (config.pushes.magnitude_m_s > 0.0).then(|| {
            PushSchedule::new(
                &config.pushes,
                crate::rng::Rng::for_stream(seed ^ STREAM_PUSHES, episode_index),
            )
        });
        Ok(EpisodeNoise {
            physical: (!physical.is_nominal()).then_some(physical),
            signal,
            pushes,
        })
    }

    /// The state the gait controller sees: `truth` itself without signal noise, else a noisy copy.
    pub fn observe<'a>(&'a mut self, truth: &'a RobotState) -> &'a RobotState {
        match self.signal.as_mut() {
            Some(signal) => signal.observe(truth),
            None => truth,
        }
    }

    /// The command the sim receives for `computed`: delayed by the latency, with torque noise.
    pub fn command<'a>(&'a mut self, computed: &'a JointCommand) -> &'a JointCommand {
        match self.signal.as_mut() {
            Some(signal) => signal.command(computed),
            None => computed,
        }
    }

    /// Starts the push clock (after the warm-up: nobody is pushed while standing up).
    pub fn start_pushes(&mut self, sim_time_s: f64) {
        if let Some(pushes) = self.pushes.as_mut() {
            pushes.start(sim_time_s);
        }
    }

    /// The base velocity change due now, if a push is due [m/s, world frame].
    pub fn push_due(&mut self, truth: &RobotState) -> Option<[f64; 2]> {
        self.pushes.as_mut()?.due(truth.time, truth.base_yaw())
    }

    /// Pushes applied so far.
    pub fn pushes_applied(&self) -> usize {
        self.pushes.as_ref().map_or(0, PushSchedule::applied)
    }
}
