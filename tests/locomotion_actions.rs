//! Discrete VLN actions executed physically (closed loop) and the fall/stuck detectors, end to end through the
//! real sim, for both robots: the acceptance table of the locomotion issue. Each case is a library scenario
//! (`gaitgap::scenario`), the same code `gaitgap act` and `gaitgap walk` run.

mod common;

use gaitgap::control::{DiscreteAction, ExecutionMode, VelocityCommand};
use gaitgap::safety::Termination;
use gaitgap::scenario::{ActPlan, ActReport, Scenario, WalkPlan};

fn in_scene(robot: &str, scene: &str) -> Scenario {
    Scenario {
        scene: scene.to_string(),
        ..Scenario::new(robot)
    }
}

/// Runs `actions` in `mode` on flat ground; every action must end on its own, without a fall, stuck event or
/// timeout.
fn run_actions(robot: &str, mode: ExecutionMode, actions: &[DiscreteAction]) -> ActReport {
    let report = Scenario::new(robot)
        .act(&common::paths(), &ActPlan::new(actions.to_vec(), mode))
        .unwrap_or_else(|e| panic!("{robot}: {e}"));
    for (run, action) in report.runs.iter().zip(actions) {
        assert!(
            run.termination.is_none(),
            "{action} ended in {:?}",
            run.termination
        );
        let outcome = run.outcome.expect("outcome");
        assert!(!outcome.timed_out, "{action} timed out: {outcome:?}");
    }
    assert_eq!(report.runs.len(), actions.len(), "{report:?}");
    report
}

fn one_turn_left(robot: &str, tolerance_deg: f64) {
    let report = run_actions(
        robot,
        ExecutionMode::ClosedLoop,
        &[DiscreteAction::TurnLeft],
    );
    let turned = report.yaw_deg;
    assert!(
        (turned - 15.0).abs() <= tolerance_deg,
        "{robot} turned {turned:.2}°"
    );
}

fn forty_forward_then_24_left(robot: &str, max_error_m: f64) {
    let mut actions = vec![DiscreteAction::Forward; 40];
    actions.extend([DiscreteAction::TurnLeft; 24]);
    let report = run_actions(robot, ExecutionMode::ClosedLoop, &actions);
    let error = report.position_error_m;
    assert!(
        error < max_error_m,
        "{robot}: final position error {error:.3} m"
    );
    let turned = report.yaw_deg;
    assert!((turned - 360.0).abs() < 5.0, "{robot} turned {turned:.1}°");
    assert!(report.outcome.termination.is_none());
}

fn walking_into_a_wall_is_stuck(robot: &str) {
    let forward = VelocityCommand {
        vx: 0.5,
        ..VelocityCommand::ZERO
    };
    let report = in_scene(robot, "wall")
        .walk(&common::paths(), &WalkPlan::new(forward, 15.0))
        .unwrap_or_else(|e| panic!("{robot}: {e}"));
    match &report.outcome.termination {
        Some(Termination::Stuck(event)) => {
            assert!(event.displacement_m < 0.2, "{event:?}");
            assert!(report.end.x < 1.0, "walked through the wall");
        }
        other => panic!("{robot} into a wall for 15 s: expected stuck, got {other:?}"),
    }
}

#[test]
fn go2_one_turn_left_is_15_degrees_within_2() {
    one_turn_left("go2", 2.0);
}

#[test]
fn go2_40_forward_then_24_left_without_falling() {
    forty_forward_then_24_left("go2", 0.3);
}

#[test]
fn go2_walking_into_a_wall_is_stuck_not_fallen() {
    walking_into_a_wall_is_stuck("go2");
}

#[test]
fn h1_one_turn_left_is_15_degrees_within_3() {
    one_turn_left("h1", 3.0);
}

#[test]
fn h1_40_forward_then_24_left_without_falling() {
    forty_forward_then_24_left("h1", 0.5);
}

/// The turn-in-place row of the README: every turn ends on its own (no timeout, no stuck event), the turns add up
/// to a whole revolution and the robot stays where it stood.
#[test]
fn h1_24_turn_left_in_place_is_360_degrees_without_drifting() {
    let report = run_actions(
        "h1",
        ExecutionMode::ClosedLoop,
        &[DiscreteAction::TurnLeft; 24],
    );
    assert!(report.outcome.termination.is_none());
    let turned = report.yaw_deg;
    assert!((turned - 360.0).abs() <= 5.0, "turned {turned:.1}°");
    let drift = report.distance_m;
    assert!(drift <= 0.10, "drifted {drift:.3} m");
    eprintln!(
        "24 TURN_LEFT: {turned:.1}°, drift {drift:.3} m, {:.2} s per turn",
        report.timing.sim_seconds / 24.0
    );
}

#[test]
fn h1_walking_into_a_wall_is_stuck_not_fallen() {
    walking_into_a_wall_is_stuck("h1");
}

#[test]
fn flash_moves_exactly_and_vlnpe_under_executes() {
    let actions = [
        DiscreteAction::Forward,
        DiscreteAction::Forward,
        DiscreteAction::TurnLeft,
        DiscreteAction::Forward,
    ];
    let flash = run_actions("go2", ExecutionMode::Flash, &actions);
    assert!(
        (flash.final_x_m - flash.ideal_x_m).abs() < 1e-9
            && (flash.final_y_m - flash.ideal_y_m).abs() < 1e-9,
        "{flash:?}"
    );
    assert!(flash.yaw_error_deg.to_radians().abs() < 1e-9);
    // VLN-PE timing: 0.25 s of 1 m/s from a trot that cannot reach 1 m/s in a quarter second.
    let vlnpe = run_actions("go2", ExecutionMode::Vlnpe, &[DiscreteAction::Forward; 4]);
    let moved = vlnpe.distance_m;
    assert!(
        moved > 0.2 && moved < 0.95,
        "vlnpe moved {moved:.3} m for 4 × 0.25 m"
    );
}

/// VLN-PE holds each command 0.25 s. The H1's control tick is 4 ms (62.5 ticks per action), so the last tick of
/// each action is one 2 ms physics step: three actions take exactly 0.75 s of sim time, not 3 × 0.252 s.
#[test]
fn vlnpe_holds_each_action_exactly_a_quarter_second_on_both_robots() {
    let actions = [
        DiscreteAction::Forward,
        DiscreteAction::Forward,
        DiscreteAction::TurnLeft,
    ];
    for robot in ["h1", "go2"] {
        let report = run_actions(robot, ExecutionMode::Vlnpe, &actions);
        assert!(
            (report.timing.sim_seconds - 0.75).abs() < 1e-9,
            "{robot}: {} s for three actions",
            report.timing.sim_seconds
        );
    }
}
