//! A VLN model server as a policy: each decision posts the rendered frame (JPEG RGB, and for InternNav a 16-bit
//! depth PNG) with `{"reset", "idx", "instruction", "episode_id"}` and executes the chunk of actions it answers.
//! `docs/remote-policies.md` gives the protocols and the fault rules.
//!
//! Faults are never a silent STOP: a request that times out, gets an HTTP error, a body that is not JSON or an
//! unknown action code is retried `retries` times with doubling backoff, then the episode ends as a `policy`
//! error whose message names the server and what came back.

pub mod client;
pub mod config;
pub mod encode;
pub mod error;
pub mod protocol;
pub mod servers;

use std::sync::Arc;
use std::time::Duration;

pub use client::{RequestMeta, ServerClient};
pub use config::RemoteConfig;
pub use error::RemoteError;
pub use protocol::RemoteProtocol;
pub use servers::{ServerLease, ServerPool};

use super::{EpisodeContext, Observation, Policy, PolicyError, SensorRequest};
use crate::control::DiscreteAction;

/// One episode's client of a leased server.
#[derive(Debug)]
pub struct RemotePolicy {
    lease: ServerLease,
    config: RemoteConfig,
    sensors: SensorRequest,
    name: String,
    episode_id: String,
    instruction: String,
    /// Requests sent in this episode (the next one's `idx`; the first carries `reset: true`).
    requests: usize,
    /// Keeps the depth PNG's sample buffer from one decision to the next.
    depth_encoder: encode::DepthPngEncoder,
}

impl RemotePolicy {
    /// A policy on a server leased from `pool` (held until the policy is dropped).
    pub fn new(pool: &Arc<ServerPool>) -> RemotePolicy {
        let config = pool.config().clone();
        RemotePolicy {
            lease: pool.lease(),
            sensors: SensorRequest {
                camera: config.camera.clone(),
                rgb: true,
                depth: config.protocol.sends_depth(),
            },
            name: config.protocol.as_str().to_string(),
            config,
            episode_id: String::new(),
            instruction: String::new(),
            requests: 0,
            depth_encoder: encode::DepthPngEncoder::default(),
        }
    }

    fn failed(&self, message: String) -> PolicyError {
        PolicyError::Failed {
            policy: self.name.clone(),
            message,
        }
    }
}

impl Policy for RemotePolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn sensors(&self) -> Option<&SensorRequest> {
        Some(&self.sensors)
    }

    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError> {
        // Nothing is sent now: the real servers reset on the `reset` flag of the episode's first request.
        self.episode_id.clone_from(&episode.episode_id);
        self.instruction.clone_from(&episode.instruction);
        self.requests = 0;
        Ok(())
    }

    fn act(&mut self, observation: &Observation<'_>) -> Result<Vec<DiscreteAction>, PolicyError> {
        let client = self
            .lease
            .client()
            .ok_or_else(|| self.failed("no server was leased".into()))?;
        let url = client.url().to_string();
        let frame = observation
            .camera
            .ok_or_else(|| self.failed(RemoteError::NoFrame.to_string()))?;
        let k = frame.intrinsics;
        let jpeg = encode::jpeg(&frame.rgb, k.width, k.height, self.config.jpeg_quality).map_err(
            |message| {
                self.failed(
                    RemoteError::Encode {
                        url: url.clone(),
                        what: "JPEG",
                        message,
                    }
                    .to_string(),
                )
            },
        )?;
        let depth = if self.config.protocol.sends_depth() {
            let encoded = self.depth_encoder.encode(&frame.depth_m, k.width, k.height);
            Some(encoded.map_err(|message| {
                self.failed(
                    RemoteError::Encode {
                        url: url.clone(),
                        what: "depth PNG",
                        message,
                    }
                    .to_string(),
                )
            })?)
        } else {
            None
        };
        let meta = RequestMeta {
            reset: self.requests == 0,
            idx: self.requests,
            instruction: &self.instruction,
            episode_id: &self.episode_id,
        };
        let attempts = self.config.retries + 1;
        let mut last = None;
        for attempt in 0..attempts {
            if attempt > 0 {
                let wait = self.config.backoff_s * f64::from(1u32 << (attempt - 1).min(16));
                std::thread::sleep(Duration::from_secs_f64(wait));
            }
            match client.decide(&meta, &jpeg, depth.as_deref()) {
                Ok(chunk) => {
                    self.requests += 1;
                    return Ok(chunk);
                }
                Err(e) => last = Some(e),
            }
        }
        let message = last.map_or_else(|| "no request was sent".to_string(), |e| e.to_string());
        Err(self.failed(format!(
            "request {} of episode {} failed {attempts} time(s) (--policy-retries {}): {message}",
            self.requests, self.episode_id, self.config.retries
        )))
    }
}
