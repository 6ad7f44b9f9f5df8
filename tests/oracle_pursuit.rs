//! The oracle's aim for a walking body, on poses an H1 really stood at. Before the oracle aimed by pure pursuit,
//! two H1 episodes of the generated set `gaitgap episodes generate --scenes scenes --per-scene 40 --seed 1234`
//! (numbers 60 and 158) ended `stuck`: the body stood next to a corner of its path or at the edge of the free
//! space, the waypoint aimed at was centimetres away, and with every few centimetres of sway the oracle turned the
//! other way. The poses below are the measured ones of those decisions (from the episodes' `agent_path`), the grids
//! the real ones of the built-in houses, built through the sim package.

use gaitgap::control::{DiscreteAction, ExecutionMode, Pose2};
use gaitgap::nav::{grid_for_scene, GridPlanner};
use gaitgap::paths::ProjectPaths;
use gaitgap::policy::{EpisodeContext, Observation, OracleConfig, OraclePolicy, Policy};
use gaitgap::profile::RobotProfile;
use nalgebra::Point3;

/// Measured (x [m], y [m], yaw [rad]) of the decisions the H1 spent turning back and forth.
struct Dither {
    scene: &'static str,
    goal_xy: (f64, f64),
    poses: &'static [(f64, f64, f64)],
}

/// Episode 60 (house_1), decisions 23–31: at a door frame, stepping in and out of the inflated margin.
// Measured coordinates; one happens to be close to log2(10).
#[allow(clippy::approx_constant)]
const EPISODE_60: Dither = Dither {
    scene: "house_1",
    goal_xy: (3.585, -9.762),
    poses: &[
        (3.3550, -1.1610, -1.7634),
        (3.3071, -1.1608, -1.5310),
        (3.3540, -1.1601, -1.7651),
        (3.3126, -1.1535, -1.5304),
        (3.3531, -1.1544, -1.7607),
        (3.3219, -1.1494, -1.5358),
        (3.3426, -1.1587, -1.2627),
        (3.3436, -1.1651, -1.5069),
        (3.3247, -1.1505, -1.7333),
    ],
};

/// Episode 158 (house_3), decisions 38–48: at the edge of a one-cell-wide strip of free space where the path turns.
const EPISODE_158: Dither = Dither {
    scene: "house_3",
    goal_xy: (0.0, 0.0),
    poses: &[
        (2.7420, 8.7192, 2.0705),
        (2.7246, 8.7333, 2.3058),
        (2.7414, 8.7470, 2.5674),
        (2.7184, 8.7191, 2.8312),
        (2.7177, 8.7361, 2.5863),
        (2.7026, 8.7084, 2.3341),
        (2.7364, 8.7325, 2.0701),
        (2.7195, 8.7290, 2.3123),
        (2.7148, 8.7389, 2.0664),
        (2.7317, 8.7492, 2.3060),
        (2.7474, 8.7523, 2.4968),
    ],
};

/// The turns a fresh oracle with `config` chooses at each pose of `dither` (no memory of an earlier turn, so what
/// is compared is the aim alone): (left, right).
fn turns(dither: &Dither, config: OracleConfig) -> (usize, usize) {
    let paths = ProjectPaths::discover();
    let profile = RobotProfile::load(&paths.robots_dir(), "h1").expect("the H1 profile");
    let grid = grid_for_scene(&paths, &paths.scene(dither.scene), &profile.nav)
        .unwrap_or_else(|e| panic!("the grid of {}: {e}", dither.scene));
    let planner = GridPlanner::new(grid);
    let (mut left, mut right) = (0, 0);
    for (step, &(x, y, yaw)) in dither.poses.iter().enumerate() {
        let mut oracle = OraclePolicy::new(planner.clone(), config);
        oracle
            .reset(&EpisodeContext {
                episode_id: dither.scene.into(),
                instruction: String::new(),
                goal: Point3::new(dither.goal_xy.0, dither.goal_xy.1, 0.0),
                index: 0,
            })
            .expect("reset");
        let observation = Observation {
            pose: Pose2 { x, y, yaw },
            step,
            time_s: 0.0,
            camera: None,
        };
        match oracle.act(&observation).expect("a decision")[0] {
            DiscreteAction::TurnLeft => left += 1,
            DiscreteAction::TurnRight => right += 1,
            DiscreteAction::Forward | DiscreteAction::Stop => {}
        }
    }
    (left, right)
}

#[test]
fn a_walking_oracle_turns_one_way_where_the_waypoint_rule_turned_both() {
    for dither in [EPISODE_60, EPISODE_158] {
        let (left, right) = turns(&dither, OracleConfig::default());
        assert!(
            left >= 2 && right >= 2,
            "{}: the waypoint rule should turn both ways at these poses (the case this replays), got {left} left, \
             {right} right",
            dither.scene
        );
        let (left, right) = turns(&dither, OracleConfig::for_exec(ExecutionMode::ClosedLoop));
        assert!(
            left == 0 || right == 0,
            "{}: pure pursuit turned {left} times left and {right} times right over a few centimetres of sway",
            dither.scene
        );
    }
}
