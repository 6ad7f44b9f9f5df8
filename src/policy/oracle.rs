//! The oracle: like Habitat's `ShortestPathFollower`, it emits the discrete action that follows the shortest path
//! to the goal — but re-planned from the robot's *measured* pose at every decision, so it recovers when the body
//! drifts, slips or is pushed.
//!
//! Each decision: plan a line-of-sight-simplified shortest path on the navigation grid from the measured position
//! to the goal; STOP if the remaining geodesic distance is below `stop_distance_m`; otherwise aim at the first
//! waypoint at least `lookahead_m` away and TURN toward it if it is more than half a turn off the heading, else go
//! FORWARD.

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::{EpisodeContext, Observation, Policy, PolicyError};
use crate::control::DiscreteAction;
use crate::math::wrap_angle;
use crate::nav::GridPlanner;

/// How far the oracle looks for a free cell when the measured position is inside the inflated margin [m].
const SNAP_RADIUS_M: f64 = 1.0;

/// Oracle settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OracleConfig {
    /// STOP when the geodesic distance to the goal is below this [m] (default 0.3).
    pub stop_distance_m: f64,
    /// Aim at the first waypoint at least this far away [m] (default 0.3).
    pub lookahead_m: f64,
    /// Size of one TURN [deg] (default 15; must match the executor's).
    pub turn_deg: f64,
}

impl Default for OracleConfig {
    fn default() -> Self {
        OracleConfig {
            stop_distance_m: 0.3,
            lookahead_m: 0.3,
            turn_deg: 15.0,
        }
    }
}

/// The shortest-path follower.
#[derive(Clone, Debug)]
pub struct OraclePolicy {
    planner: GridPlanner,
    config: OracleConfig,
    goal: Point2<f64>,
}

impl OraclePolicy {
    /// An oracle on `planner`'s grid.
    pub fn new(planner: GridPlanner, config: OracleConfig) -> OraclePolicy {
        OraclePolicy {
            planner,
            config,
            goal: Point2::origin(),
        }
    }

    fn failed(message: String) -> PolicyError {
        PolicyError::Failed {
            policy: "oracle".into(),
            message,
        }
    }
}

impl Policy for OraclePolicy {
    fn name(&self) -> &str {
        "oracle"
    }

    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError> {
        self.goal = Point2::new(episode.goal.x, episode.goal.y);
        Ok(())
    }

    fn act(&mut self, observation: &Observation) -> Result<Vec<DiscreteAction>, PolicyError> {
        let measured = Point2::new(observation.pose.x, observation.pose.y);
        // A body brushing a wall stands inside the inflated margin: plan from the nearest free cell.
        let here = if self.planner.grid().is_free(measured) {
            measured
        } else {
            self.planner
                .grid()
                .nearest_free(measured, SNAP_RADIUS_M)
                .unwrap_or(measured)
        };
        let path = self.planner.smooth_path(here, self.goal).map_err(|e| {
            Self::failed(format!("no path from ({:.2}, {:.2}): {e}", here.x, here.y))
        })?;
        // Unreachable from here (the body was pushed somewhere closed off): nothing better to do than stop.
        let Some(path) = path else {
            return Ok(vec![DiscreteAction::Stop]);
        };
        if path.length_m < self.config.stop_distance_m {
            return Ok(vec![DiscreteAction::Stop]);
        }
        let target = path
            .waypoints
            .iter()
            .skip(1)
            .find(|w| (*w - here).norm() >= self.config.lookahead_m)
            .or(path.waypoints.last())
            .copied()
            .unwrap_or(self.goal);
        let bearing = (target.y - measured.y).atan2(target.x - measured.x);
        let error = wrap_angle(bearing - observation.pose.yaw);
        let half_turn = 0.5 * self.config.turn_deg.to_radians();
        let action = if error > half_turn {
            DiscreteAction::TurnLeft
        } else if error < -half_turn {
            DiscreteAction::TurnRight
        } else {
            DiscreteAction::Forward
        };
        Ok(vec![action])
    }
}
