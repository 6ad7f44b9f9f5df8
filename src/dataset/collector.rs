//! The policies that record training data while they drive: the oracle alone (imitation data), or a learned
//! LatentPilot with the oracle taking over when the agent strays (a PilotLoop rollout). Both record, at every
//! decision, the frame, the pose, the oracle's action and the executed one.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use nalgebra::Point2;

use super::record::DecisionRecord;
use crate::control::DiscreteAction;
use crate::math::distance_to_segment;
use crate::nav::GridPlanner;
use crate::policy::latentpilot::{action_index, depth_codes, LatentPilotModel, LatentPilotPolicy};
use crate::policy::{
    EpisodeContext, Observation, OracleConfig, OraclePolicy, Policy, PolicyError, PolicyFactory,
    SensorRequest,
};
use crate::robot::CameraConfig;

/// Who drives while data is recorded.
#[derive(Clone, Debug)]
pub enum Driver {
    /// The oracle alone.
    Oracle,
    /// The learned policy, the oracle taking over at every decision where the agent is farther than
    /// `takeover_m` from the episode's reference path.
    Takeover {
        /// The policy rolled out.
        model: Arc<LatentPilotModel>,
        /// Distance from the reference path beyond which the oracle drives [m].
        takeover_m: f64,
        /// Each episode's reference path (x, y), by episode id.
        reference_paths: Arc<BTreeMap<String, Vec<Point2<f64>>>>,
    },
}

/// One episode's recording so far.
#[derive(Clone, Debug, Default)]
pub struct EpisodeBuffer {
    /// The decisions, in order.
    pub decisions: Vec<DecisionRecord>,
}

/// Where recordings go: by episode id; an episode that starts again (a retry) starts an empty buffer.
pub type Sink = Arc<Mutex<BTreeMap<String, EpisodeBuffer>>>;

/// Builds a recording policy per episode.
#[derive(Clone, Debug)]
pub struct RecordingFactory {
    driver: Driver,
    sensors: SensorRequest,
    sink: Sink,
}

impl RecordingFactory {
    /// Records frames from `camera` (with their depth codes when `depth`) while `driver` drives, into `sink`.
    pub fn new(driver: Driver, camera: CameraConfig, depth: bool, sink: Sink) -> RecordingFactory {
        RecordingFactory {
            driver,
            sensors: SensorRequest {
                camera,
                rgb: true,
                depth,
            },
            sink,
        }
    }
}

impl PolicyFactory for RecordingFactory {
    fn name(&self) -> &str {
        match self.driver {
            Driver::Oracle => "oracle",
            Driver::Takeover { .. } => "latentpilot+takeover",
        }
    }

    fn identity(&self) -> serde_json::Value {
        serde_json::json!({ "recording": self.name(), "camera": self.sensors.camera })
    }

    fn build(&self, planner: &GridPlanner, _seed: u64) -> Result<Box<dyn Policy>, PolicyError> {
        Ok(Box::new(RecordingPolicy {
            oracle: OraclePolicy::new(planner.clone(), OracleConfig::default()),
            learned: match &self.driver {
                Driver::Oracle => None,
                Driver::Takeover { model, .. } => Some(LatentPilotPolicy::new(Arc::clone(model))),
            },
            driver: self.driver.clone(),
            sensors: self.sensors.clone(),
            sink: Arc::clone(&self.sink),
            episode_id: String::new(),
            reference_path: Vec::new(),
        }))
    }
}

struct RecordingPolicy {
    oracle: OraclePolicy,
    learned: Option<LatentPilotPolicy>,
    driver: Driver,
    sensors: SensorRequest,
    sink: Sink,
    episode_id: String,
    reference_path: Vec<Point2<f64>>,
}

fn failed(message: String) -> PolicyError {
    PolicyError::Failed {
        policy: "recorder".into(),
        message,
    }
}

/// Distance from `p` to the polyline `path` [m] (infinite for an empty path).
pub fn distance_to_path(p: Point2<f64>, path: &[Point2<f64>]) -> f64 {
    match path {
        [] => f64::INFINITY,
        [only] => (p - only).norm(),
        _ => path
            .windows(2)
            .map(|w| distance_to_segment(p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min),
    }
}

impl Policy for RecordingPolicy {
    fn name(&self) -> &str {
        match self.driver {
            Driver::Oracle => "oracle",
            Driver::Takeover { .. } => "latentpilot+takeover",
        }
    }

    fn sensors(&self) -> Option<&SensorRequest> {
        Some(&self.sensors)
    }

    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError> {
        self.oracle.reset(episode)?;
        if let Some(learned) = &mut self.learned {
            learned.reset(episode)?;
        }
        if let Driver::Takeover {
            reference_paths, ..
        } = &self.driver
        {
            self.reference_path = reference_paths
                .get(&episode.episode_id)
                .cloned()
                .ok_or_else(|| {
                    failed(format!(
                        "episode {} has no reference path",
                        episode.episode_id
                    ))
                })?;
        }
        self.episode_id.clone_from(&episode.episode_id);
        self.sink
            .lock()
            .map_err(|_| failed("the recording sink was poisoned by a panic".into()))?
            .insert(episode.episode_id.clone(), EpisodeBuffer::default());
        Ok(())
    }

    fn act(&mut self, observation: &Observation<'_>) -> Result<Vec<DiscreteAction>, PolicyError> {
        let frame = observation
            .camera
            .ok_or_else(|| failed("no camera frame to record".into()))?;
        let expert = *self
            .oracle
            .act(observation)?
            .first()
            .ok_or_else(|| failed("the oracle returned no action".into()))?;
        let (executed, expert_drove, pilot) = match (&mut self.learned, &self.driver) {
            (Some(learned), Driver::Takeover { takeover_m, .. }) => {
                // The learned policy decides at every step, so its PilotCache follows the whole episode.
                let own = *learned
                    .act(observation)?
                    .first()
                    .ok_or_else(|| failed("the learned policy returned no action".into()))?;
                let pilot = learned
                    .cache()
                    .read()
                    .flatten_all()
                    .and_then(|t| t.to_vec1::<f32>())
                    .map_err(|e| failed(format!("reading the Pilot Token: {e}")))?;
                let here = Point2::new(observation.pose.x, observation.pose.y);
                if distance_to_path(here, &self.reference_path) > *takeover_m {
                    learned.executed(expert);
                    (expert, true, pilot)
                } else {
                    (own, false, pilot)
                }
            }
            _ => (expert, true, Vec::new()),
        };
        let record = DecisionRecord {
            step: observation.step as u32,
            pose: [
                observation.pose.x as f32,
                observation.pose.y as f32,
                observation.pose.yaw as f32,
            ],
            expert: action_index(expert) as u8,
            executed: action_index(executed) as u8,
            expert_drove,
            rgb: frame.rgb.clone(),
            depth: if self.sensors.depth {
                depth_codes(&frame.depth_m)
            } else {
                Vec::new()
            },
            pilot,
        };
        self.sink
            .lock()
            .map_err(|_| failed("the recording sink was poisoned by a panic".into()))?
            .entry(self.episode_id.clone())
            .or_default()
            .decisions
            .push(record);
        Ok(vec![executed])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_a_polyline_is_to_its_nearest_segment() {
        let path = [
            Point2::new(0.0, 0.0),
            Point2::new(4.0, 0.0),
            Point2::new(4.0, 4.0),
        ];
        assert!((distance_to_path(Point2::new(2.0, 1.5), &path) - 1.5).abs() < 1e-12);
        assert!((distance_to_path(Point2::new(5.0, 2.0), &path) - 1.0).abs() < 1e-12);
        assert!((distance_to_path(Point2::new(-3.0, -4.0), &path) - 5.0).abs() < 1e-12);
        assert!(distance_to_path(Point2::new(0.0, 0.0), &[]).is_infinite());
    }
}
