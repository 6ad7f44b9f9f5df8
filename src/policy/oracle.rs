//! The oracle: like Habitat's `ShortestPathFollower`, it emits the discrete action that follows the shortest path
//! to the goal — but re-planned from the robot's *measured* pose at every decision, so it recovers when the body
//! drifts, slips or is pushed.
//!
//! Each decision: plan a line-of-sight-simplified shortest path on the navigation grid from the measured position
//! to the goal; STOP if the remaining geodesic distance is below `stop_distance_m`; otherwise aim at the first
//! waypoint at least `lookahead_m` away (or at the last one before it that is in sight, so it never aims across a
//! corner of the path) and TURN toward it if it is more than half a turn off the heading, else go FORWARD. It never undoes its previous turn by less than a whole turn: the measured position sways a few
//! centimetres with every step of a walking body, which moves the bearing to a waypoint 0.3 m ahead by several
//! degrees, and a bearing near the half-turn threshold then flips TURN_LEFT / TURN_RIGHT for ever (an H1 episode
//! was declared stuck after 12.5 s of this). Going FORWARD with an error of under one turn is what the follower
//! would do had the earlier turn landed a little short.
//!
//! A walking body ([`OracleConfig::for_exec`]) aims by pure pursuit instead: at the point `pursuit_m` along the
//! path past where the body projects onto it, pulled back along the path while the line to it would cut a corner
//! of the path or leave the free cells, but never to less than [`PURSUIT_MIN_M`]. Aimed at from a few centimetres,
//! a path corner's bearing (or that of the first cell off the inflated margin) is set by where the last step's sway
//! put the body, and it swung 30–60° between decisions: H1 episodes turned left and right on the spot until the
//! stuck rule ended them. A point some way along the path moves continuously with the body. Flash keeps the
//! waypoint rule: its pose is exact, and its paths are the ground truth and the datasets' expert labels.

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::{EpisodeContext, Observation, Policy, PolicyError};
use crate::control::{DiscreteAction, ExecutionMode};
use crate::math::{closest_on_segment, distance_to_segment, wrap_angle};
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
    /// Pure pursuit: aim at the point this far along the path ahead of the body's projection onto it [m] (default
    /// 0.0: off, aim at waypoints as above; [`OracleConfig::for_exec`] sets [`WALKING_PURSUIT_M`] for a walking
    /// body).
    pub pursuit_m: f64,
}

impl Default for OracleConfig {
    fn default() -> Self {
        OracleConfig {
            stop_distance_m: 0.3,
            lookahead_m: 0.3,
            turn_deg: 15.0,
            pursuit_m: 0.0,
        }
    }
}

/// [`OracleConfig::pursuit_m`] for a body that walks [m]: at 0.5 m, the few centimetres a step sways the body move
/// the bearing by less than half a turn.
pub const WALKING_PURSUIT_M: f64 = 0.5;

/// How far along the path (from its start) the body's projection onto it is looked for [m]: the path starts where
/// the body stands, or at the free cell nearest to it, and a later stretch passing close by must not capture it.
const PROJECTION_WINDOW_M: f64 = 1.0;

/// Step by which a pursuit point is pulled back along the path [m].
const PULL_BACK_STEP_M: f64 = 0.05;

/// How far the line to the pursuit point may cut a corner of the path [m]: the path keeps the body's footprint
/// plus the navigation margin (0.05 m by default) clear of obstacles, so the line keeps at least the footprint
/// clear. Without it, a body walking 10 cm off the path's centre line aimed past a door frame's corner and fell.
const PURSUIT_CORNER_CUT_M: f64 = 0.05;

/// The pursuit point is never pulled back closer than this along the path [m]. At the edge of a one-cell-wide
/// strip of free space only points a few centimetres away are in sight on the grid, and an aim that close flips
/// with the sway as the waypoint rule's did.
const PURSUIT_MIN_M: f64 = 0.25;

impl OracleConfig {
    /// The oracle for an execution mode. In flash the pose is exact, and the oracle is the ideal follower whose
    /// paths are the VLN-CE ground truth and the expert labels of the datasets, so it aims at waypoints as they
    /// were made with. A walking body's measured pose sways by centimetres from one decision to the next, so it
    /// aims by pure pursuit ([`WALKING_PURSUIT_M`]).
    pub fn for_exec(exec: ExecutionMode) -> OracleConfig {
        match exec {
            ExecutionMode::Flash => OracleConfig::default(),
            ExecutionMode::ClosedLoop | ExecutionMode::Vlnpe => OracleConfig {
                pursuit_m: WALKING_PURSUIT_M,
                ..OracleConfig::default()
            },
        }
    }
}

/// The shortest-path follower.
#[derive(Clone, Debug)]
pub struct OraclePolicy {
    planner: GridPlanner,
    config: OracleConfig,
    goal: Point2<f64>,
    /// The action emitted at the previous decision of this episode.
    last_action: Option<DiscreteAction>,
}

impl OraclePolicy {
    /// An oracle on `planner`'s grid.
    pub fn new(planner: GridPlanner, config: OracleConfig) -> OraclePolicy {
        OraclePolicy {
            planner,
            config,
            goal: Point2::origin(),
            last_action: None,
        }
    }

    /// The action for a heading error `error` [rad] (positive: the target is to the left).
    fn action_for(&self, error: f64) -> DiscreteAction {
        let turn = self.config.turn_deg.to_radians();
        let wanted = if error > 0.5 * turn {
            DiscreteAction::TurnLeft
        } else if error < -0.5 * turn {
            DiscreteAction::TurnRight
        } else {
            DiscreteAction::Forward
        };
        let undoes_last_turn = matches!(
            (self.last_action, wanted),
            (Some(DiscreteAction::TurnLeft), DiscreteAction::TurnRight)
                | (Some(DiscreteAction::TurnRight), DiscreteAction::TurnLeft)
        );
        if undoes_last_turn && error.abs() < turn {
            DiscreteAction::Forward
        } else {
            wanted
        }
    }

    /// The waypoint rule: the first waypoint at least `lookahead_m` from `here`, or the last one before it in sight.
    fn waypoint_target(&self, here: Point2<f64>, waypoints: &[Point2<f64>]) -> Point2<f64> {
        let lookahead = waypoints
            .iter()
            .skip(1)
            .position(|w| (*w - here).norm() >= self.config.lookahead_m)
            .map_or(waypoints.len().saturating_sub(1), |i| i + 1);
        // Aim at the farthest of the waypoints up to the lookahead one that is in sight: a lookahead point past a
        // corner of the path is aimed at across the corner, and a body 7° off that line clips the obstacle the
        // path goes around (a collision-checked flash move then stalls against it).
        (1..=lookahead)
            .rev()
            .filter_map(|i| waypoints.get(i))
            .find(|w| self.planner.line_of_sight(here, **w))
            .or(waypoints.get(1))
            .copied()
            .unwrap_or(self.goal)
    }

    /// Pure pursuit: the point `pursuit_m` along the path past the body's projection onto it, pulled back
    /// [`PULL_BACK_STEP_M`] at a time while the straight line to it cuts a corner of the path by more than
    /// [`PURSUIT_CORNER_CUT_M`] (measured from the projection) or leaves the free cells seen from `here` (where the
    /// path starts), but never to less than [`PURSUIT_MIN_M`] past the projection.
    fn pursuit_target(
        &self,
        here: Point2<f64>,
        measured: Point2<f64>,
        waypoints: &[Point2<f64>],
    ) -> Point2<f64> {
        let mut projected_arc_m = 0.0;
        let mut nearest_m = f64::INFINITY;
        let mut arc_m = 0.0;
        // Arc length at which each waypoint lies.
        let mut corner_arcs_m = Vec::with_capacity(waypoints.len());
        corner_arcs_m.push(0.0);
        for segment in waypoints.windows(2) {
            let (a, b) = (segment[0], segment[1]);
            let length_m = (b - a).norm();
            if arc_m <= PROJECTION_WINDOW_M {
                let (t, closest) = closest_on_segment(measured, a, b);
                let distance_m = (measured - closest).norm();
                if distance_m < nearest_m {
                    nearest_m = distance_m;
                    projected_arc_m = arc_m + t * length_m;
                }
            }
            arc_m += length_m;
            corner_arcs_m.push(arc_m);
        }
        let Some(on_path) = point_along(waypoints, projected_arc_m) else {
            return self.goal;
        };
        let mut aim_arc_m = projected_arc_m + self.config.pursuit_m;
        loop {
            let Some(aim) = point_along(waypoints, aim_arc_m) else {
                return self.goal;
            };
            let cut_m = waypoints
                .iter()
                .zip(&corner_arcs_m)
                .filter(|(_, &at_m)| at_m > projected_arc_m && at_m < aim_arc_m)
                .map(|(corner, _)| distance_to_segment(*corner, on_path, aim))
                .fold(0.0, f64::max);
            let clear = cut_m <= PURSUIT_CORNER_CUT_M && self.planner.line_of_sight(here, aim);
            if clear || aim_arc_m <= projected_arc_m + PURSUIT_MIN_M {
                return aim;
            }
            aim_arc_m -= PULL_BACK_STEP_M;
        }
    }

    fn failed(message: String) -> PolicyError {
        PolicyError::Failed {
            policy: "oracle".into(),
            message,
        }
    }
}

/// The point `arc_m` along the polyline `waypoints` (its end beyond it); `None` for an empty polyline.
fn point_along(waypoints: &[Point2<f64>], arc_m: f64) -> Option<Point2<f64>> {
    let mut left_m = arc_m.max(0.0);
    for segment in waypoints.windows(2) {
        let (a, b) = (segment[0], segment[1]);
        let length_m = (b - a).norm();
        if left_m <= length_m && length_m > 0.0 {
            return Some(a + (b - a) * (left_m / length_m));
        }
        left_m -= length_m;
    }
    waypoints.last().copied()
}

impl Policy for OraclePolicy {
    fn name(&self) -> &str {
        "oracle"
    }

    fn reset(&mut self, episode: &EpisodeContext) -> Result<(), PolicyError> {
        self.goal = Point2::new(episode.goal.x, episode.goal.y);
        self.last_action = None;
        Ok(())
    }

    fn act(&mut self, observation: &Observation<'_>) -> Result<Vec<DiscreteAction>, PolicyError> {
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
        let target = if self.config.pursuit_m > 0.0 {
            self.pursuit_target(here, measured, &path.waypoints)
        } else {
            self.waypoint_target(here, &path.waypoints)
        };
        let bearing = (target.y - measured.y).atan2(target.x - measured.x);
        let error = wrap_angle(bearing - observation.pose.yaw);
        let action = self.action_for(error);
        self.last_action = Some(action);
        Ok(vec![action])
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::control::Pose2;
    use crate::nav::{CellState, OccupancyGrid};
    use nalgebra::Point3;

    /// An open 6 m × 2 m room of 0.1 m cells, goal 5 m along +x from a start at (0.5, 1.0).
    fn oracle_in_open_room() -> OraclePolicy {
        let (w, h) = (60, 20);
        let grid = OccupancyGrid {
            origin_xy: Point2::new(0.0, 0.0),
            resolution_m: 0.1,
            width: w,
            height: h,
            cells: vec![CellState::Free; w * h],
        };
        let mut oracle = OraclePolicy::new(GridPlanner::new(grid), OracleConfig::default());
        oracle
            .reset(&EpisodeContext {
                episode_id: "t".into(),
                instruction: String::new(),
                goal: Point3::new(5.5, 1.0, 0.0),
                index: 0,
            })
            .unwrap();
        oracle
    }

    fn decide(oracle: &mut OraclePolicy, yaw_deg: f64) -> DiscreteAction {
        let observation = Observation {
            pose: Pose2 {
                x: 0.5,
                y: 1.0,
                yaw: yaw_deg.to_radians(),
            },
            step: 0,
            time_s: 0.0,
            camera: None,
        };
        oracle.act(&observation).unwrap()[0]
    }

    #[test]
    fn turns_toward_the_goal_and_goes_forward_when_within_half_a_turn() {
        let mut oracle = oracle_in_open_room();
        assert_eq!(decide(&mut oracle, 30.0), DiscreteAction::TurnRight);
        let mut oracle = oracle_in_open_room();
        assert_eq!(decide(&mut oracle, -30.0), DiscreteAction::TurnLeft);
        let mut oracle = oracle_in_open_room();
        assert_eq!(decide(&mut oracle, 7.0), DiscreteAction::Forward);
    }

    /// After a left turn that overshot by 8° (more than half a turn, less than a whole one) it goes forward
    /// instead of turning back; a whole turn or more off, it does turn back.
    #[test]
    fn never_undoes_its_last_turn_by_less_than_a_whole_turn() {
        let mut oracle = oracle_in_open_room();
        assert_eq!(decide(&mut oracle, -10.0), DiscreteAction::TurnLeft);
        assert_eq!(decide(&mut oracle, 8.0), DiscreteAction::Forward);
        // The forward in between clears the memory: now the same error is turned away.
        assert_eq!(decide(&mut oracle, 8.0), DiscreteAction::TurnRight);
        let mut oracle = oracle_in_open_room();
        assert_eq!(decide(&mut oracle, -10.0), DiscreteAction::TurnLeft);
        assert_eq!(decide(&mut oracle, 20.0), DiscreteAction::TurnRight);
        // A new episode forgets the last action.
        let mut oracle = oracle_in_open_room();
        assert_eq!(decide(&mut oracle, 10.0), DiscreteAction::TurnRight);
        oracle
            .reset(&EpisodeContext {
                episode_id: "u".into(),
                instruction: String::new(),
                goal: Point3::new(5.5, 1.0, 0.0),
                index: 1,
            })
            .unwrap();
        assert_eq!(decide(&mut oracle, -10.0), DiscreteAction::TurnLeft);
    }

    /// An L-shaped corridor of 0.05 m cells, 0.4 m wide: along +x from x = 0 to 3 m (y 0.8–1.2 m), then along +y
    /// from y = 0.8 to 4 m (x 2.6–3.0 m); an oracle in it with the goal at the top of the second leg.
    fn oracle_in_l_corridor(config: OracleConfig) -> OraclePolicy {
        let (w, h) = (80, 100);
        let resolution_m = 0.05;
        let mut cells = vec![CellState::Inflated; w * h];
        for iy in 0..h {
            for ix in 0..w {
                let (x, y) = (
                    (ix as f64 + 0.5) * resolution_m,
                    (iy as f64 + 0.5) * resolution_m,
                );
                let first_leg = x < 3.0 && (0.8..1.2).contains(&y);
                let second_leg = (2.6..3.0).contains(&x) && (0.8..4.0).contains(&y);
                if first_leg || second_leg {
                    cells[iy * w + ix] = CellState::Free;
                }
            }
        }
        let grid = OccupancyGrid {
            origin_xy: Point2::new(0.0, 0.0),
            resolution_m,
            width: w,
            height: h,
            cells,
        };
        let mut oracle = OraclePolicy::new(GridPlanner::new(grid), config);
        oracle
            .reset(&EpisodeContext {
                episode_id: "l".into(),
                instruction: String::new(),
                goal: Point3::new(2.8, 3.7, 0.0),
                index: 0,
            })
            .unwrap();
        oracle
    }

    /// Decisions of `oracle` for a body that starts at `start` facing +x and moves as a walking one does: a FORWARD
    /// goes 0.25 m along the heading (less if that would leave the free cells), a TURN turns by a whole turn, and
    /// after every action the body has swayed by up to 3 cm (a fixed cycle of offsets). The number of decisions until
    /// it is round the corner (y > 1.6 m), or `None` if it is not after `limit`.
    fn decisions_to_round_the_corner(
        mut oracle: OraclePolicy,
        start: Point2<f64>,
        limit: usize,
    ) -> Option<usize> {
        let sway = [
            (0.03, -0.02),
            (-0.02, 0.03),
            (0.01, 0.02),
            (-0.03, -0.01),
            (0.02, 0.0),
            (0.0, -0.03),
        ];
        let (mut at, mut yaw) = (start, 0.0_f64);
        for step in 0..limit {
            if at.y > 1.6 {
                return Some(step);
            }
            let observation = Observation {
                pose: Pose2 {
                    x: at.x,
                    y: at.y,
                    yaw,
                },
                step,
                time_s: 0.0,
                camera: None,
            };
            let action = oracle.act(&observation).unwrap()[0];
            let free = |p: Point2<f64>| oracle.planner.grid().is_free(p);
            match action {
                DiscreteAction::Forward => {
                    let heading = nalgebra::Vector2::new(yaw.cos(), yaw.sin());
                    let reach = (1..=25)
                        .rev()
                        .map(|cm| at + heading * (f64::from(cm) / 100.0))
                        .find(|p| free(*p));
                    at = reach.unwrap_or(at);
                }
                DiscreteAction::TurnLeft => yaw += 15f64.to_radians(),
                DiscreteAction::TurnRight => yaw -= 15f64.to_radians(),
                DiscreteAction::Stop => return None,
            }
            let (dx, dy) = sway[step % sway.len()];
            let swayed = at + nalgebra::Vector2::new(dx, dy);
            if free(swayed) {
                at = swayed;
            }
        }
        None
    }

    /// A swaying body walked by pure pursuit gets round a corner of a 0.4 m corridor, from the middle and from
    /// either side of it, in as few decisions as the waypoint rule (the recorded H1 poses where the waypoint rule
    /// dithered are replayed in `tests/oracle_pursuit.rs`).
    #[test]
    fn pursuit_gets_a_swaying_body_round_a_corner() {
        for start in [
            Point2::new(2.0, 1.0),
            Point2::new(2.3, 1.1),
            Point2::new(2.45, 0.9),
        ] {
            let waypoint_rule = decisions_to_round_the_corner(
                oracle_in_l_corridor(OracleConfig::default()),
                start,
                40,
            )
            .unwrap();
            let pursuit = decisions_to_round_the_corner(
                oracle_in_l_corridor(OracleConfig::for_exec(ExecutionMode::ClosedLoop)),
                start,
                40,
            );
            assert!(
                pursuit.is_some_and(|n| n <= waypoint_rule),
                "from {start:?}: pursuit {pursuit:?} decisions, the waypoint rule {waypoint_rule}"
            );
        }
    }

    /// From anywhere on the approach to the L's corner, the line from the body to the pursuit point enters the
    /// blocked quadrant inside the corner (x < 2.6 m, y > 1.2 m) by at most the allowed cut, and the point is at
    /// least the minimum distance ahead.
    #[test]
    fn pursuit_never_cuts_the_corner_by_more_than_the_margin() {
        let oracle = oracle_in_l_corridor(OracleConfig::for_exec(ExecutionMode::ClosedLoop));
        for i in 0..=40 {
            let measured = Point2::new(1.6 + 0.03 * f64::from(i), 0.86 + 0.05 * f64::from(i % 6));
            let path = oracle
                .planner
                .smooth_path(measured, oracle.goal)
                .unwrap()
                .unwrap();
            let aim = oracle.pursuit_target(measured, measured, &path.waypoints);
            for k in 0..=100 {
                let p = measured + (aim - measured) * (f64::from(k) / 100.0);
                let depth_m = (2.6 - p.x).min(p.y - 1.2);
                assert!(
                    depth_m <= PURSUIT_CORNER_CUT_M + 1e-9,
                    "from {measured:?}: the line to {aim:?} enters the corner by {depth_m:.3} m"
                );
            }
            assert!(
                (aim - measured).norm() >= PURSUIT_MIN_M / 2f64.sqrt() - 1e-9,
                "from {measured:?}: aim {aim:?} closer than the minimum"
            );
        }
    }

    #[test]
    fn flash_keeps_the_waypoint_rule_and_walking_bodies_pursue() {
        assert_eq!(
            OracleConfig::for_exec(ExecutionMode::Flash),
            OracleConfig::default()
        );
        for exec in [ExecutionMode::ClosedLoop, ExecutionMode::Vlnpe] {
            assert_eq!(OracleConfig::for_exec(exec).pursuit_m, WALKING_PURSUIT_M);
        }
    }

    #[test]
    fn points_along_a_polyline_by_arc_length() {
        let polyline = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 2.0),
        ];
        assert_eq!(point_along(&polyline, 0.5), Some(Point2::new(0.5, 0.0)));
        assert_eq!(point_along(&polyline, 2.0), Some(Point2::new(1.0, 1.0)));
        assert_eq!(point_along(&polyline, 9.0), Some(Point2::new(1.0, 2.0)));
        assert_eq!(point_along(&polyline, -1.0), Some(Point2::new(0.0, 0.0)));
        assert_eq!(point_along(&[], 1.0), None);
    }
}
