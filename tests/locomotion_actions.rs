//! Discrete VLN actions executed physically (closed loop) and the fall/stuck detectors, end to end through the
//! real sim, for both robots: the acceptance table of the locomotion issue.

mod common;

use gaitgap::control::{DiscreteAction, ExecutionMode, Pose2, VelocityCommand};
use gaitgap::math::wrap_angle;
use gaitgap::safety::Termination;
use gaitgap::walker::{Walker, WalkerOptions};

fn walker(robot: &str, scene: &str, mode: ExecutionMode) -> Walker {
    let mut options = WalkerOptions::new(robot);
    options.session.scene = scene.to_string();
    options.mode = mode;
    Walker::start(&common::paths(), &options).unwrap_or_else(|e| panic!("starting {robot}: {e}"))
}

/// Runs `actions`; returns the heading turned (unwrapped, deg), the final pose and the ideal pose.
fn run_actions(walker: &mut Walker, actions: &[DiscreteAction]) -> (f64, Pose2, Pose2) {
    let start = Pose2::of_base(walker.state());
    let mut ideal = start;
    let mut turned = 0.0;
    let mut last = start.yaw;
    for &action in actions {
        let run = walker.act(action).expect("act");
        assert!(
            run.termination.is_none(),
            "{action} ended in {:?}",
            run.termination
        );
        let outcome = run.outcome.expect("outcome");
        assert!(!outcome.timed_out, "{action} timed out: {outcome:?}");
        let (forward, turn) = action.displacement(&walker.action_sizes());
        ideal = ideal.moved(forward, turn);
        let now = Pose2::of_base(walker.state());
        turned += wrap_angle(now.yaw - last);
        last = now.yaw;
    }
    (turned.to_degrees(), Pose2::of_base(walker.state()), ideal)
}

fn one_turn_left(robot: &str, tolerance_deg: f64) {
    let mut w = walker(robot, "flat", ExecutionMode::ClosedLoop);
    let (turned, _, _) = run_actions(&mut w, &[DiscreteAction::TurnLeft]);
    assert!(
        (turned - 15.0).abs() <= tolerance_deg,
        "{robot} turned {turned:.2}°"
    );
    w.close().expect("close");
}

fn forty_forward_then_24_left(robot: &str, max_error_m: f64) {
    let mut w = walker(robot, "flat", ExecutionMode::ClosedLoop);
    let mut actions = vec![DiscreteAction::Forward; 40];
    actions.extend([DiscreteAction::TurnLeft; 24]);
    let (turned, end, ideal) = run_actions(&mut w, &actions);
    let error = (end.x - ideal.x).hypot(end.y - ideal.y);
    assert!(
        error < max_error_m,
        "{robot}: final position error {error:.3} m"
    );
    assert!((turned - 360.0).abs() < 5.0, "{robot} turned {turned:.1}°");
    assert!(w.termination().is_none());
    w.close().expect("close");
}

fn walking_into_a_wall_is_stuck(robot: &str) {
    let mut w = walker(robot, "wall", ExecutionMode::ClosedLoop);
    let t0 = w.state().time;
    let forward = VelocityCommand {
        vx: 0.5,
        ..VelocityCommand::ZERO
    };
    let mut termination = None;
    while w.state().time - t0 < 15.0 {
        termination = w.tick(forward, true).expect("tick");
        if termination.is_some() {
            break;
        }
    }
    match termination {
        Some(Termination::Stuck(event)) => {
            assert!(event.displacement_m < 0.2, "{event:?}");
            assert!(w.state().base_pos().x < 1.0, "walked through the wall");
        }
        other => panic!("{robot} into a wall for 15 s: expected stuck, got {other:?}"),
    }
    w.close().expect("close");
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
    let mut flash = walker("go2", "flat", ExecutionMode::Flash);
    let (_, end, ideal) = run_actions(&mut flash, &actions);
    assert!(
        (end.x - ideal.x).abs() < 1e-9 && (end.y - ideal.y).abs() < 1e-9,
        "{end:?} vs {ideal:?}"
    );
    assert!(wrap_angle(end.yaw - ideal.yaw).abs() < 1e-9);
    flash.close().expect("close");
    // VLN-PE timing: 0.25 s of 1 m/s from a trot that cannot reach 1 m/s in a quarter second.
    let mut vlnpe = walker("go2", "flat", ExecutionMode::Vlnpe);
    let start = Pose2::of_base(vlnpe.state());
    let (_, end, _) = run_actions(&mut vlnpe, &[DiscreteAction::Forward; 4]);
    let moved = (end.x - start.x).hypot(end.y - start.y);
    assert!(
        moved > 0.2 && moved < 0.95,
        "vlnpe moved {moved:.3} m for 4 × 0.25 m"
    );
    vlnpe.close().expect("close");
}
