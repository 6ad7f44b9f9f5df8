//! A simulation that blows up (`tests/data/scenes/diverging.xml`: an explicit spring far too stiff for the 2 ms step)
//! ends as a typed `sim_diverged` error: at the bridge, the first state past MuJoCo's bound stops the session; in an
//! evaluation, the episode is recorded and counted as `sim_diverged`, not retried, and the run goes on. Before, MuJoCo
//! reset the model to `qpos0` at time 0 on every step and the run reported the frozen robot as a result.

mod common;

use std::path::{Path, PathBuf};

use gaitgap::bridge::BridgeError;
use gaitgap::control::ExecutionMode;
use gaitgap::episode::FailureKind;
use gaitgap::episodes::{save, Episode};
use gaitgap::eval::{evaluate, EvalConfig};
use gaitgap::session::{Session, SessionError, SessionOptions};
use nalgebra::Point3;

fn diverging_scene() -> PathBuf {
    common::paths().root.join("tests/data/scenes/diverging.xml")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-diverge-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn a_blown_up_state_stops_the_session_as_diverged() {
    let options = SessionOptions {
        scene: diverging_scene().to_string_lossy().into_owned(),
        ..SessionOptions::new("h1")
    };
    let mut session = Session::start(&common::paths(), &options).expect("the model loads");
    let command = session.robot.new_command();
    let mut outcome = Ok(());
    for _ in 0..50 {
        if let Err(e) = session.step(&command) {
            outcome = Err(e);
            break;
        }
    }
    match outcome {
        Err(SessionError::Bridge(BridgeError::Diverged {
            tick, field, value, ..
        })) => {
            assert!(tick <= 3, "noticed at tick {tick}");
            assert!(
                field.starts_with("qpos[") || field.starts_with("qvel["),
                "{field}"
            );
            assert!(!value.is_finite() || value.abs() > 1e10, "{value}");
        }
        other => panic!("expected a diverged simulation, got {other:?}"),
    }
}

/// One episode (id 1) in the diverging world, one (id 2) on the flat floor, both 2 m straight ahead.
fn episode_file(dir: &Path) -> PathBuf {
    std::fs::copy(diverging_scene(), dir.join("diverging.xml")).expect("copy the scene");
    let start = Point3::new(0.0, 0.0, 0.0);
    let goal = Point3::new(2.0, 0.0, 0.0);
    let episode = |id, scene: &str| {
        Episode::new_generated(
            id,
            id,
            scene,
            start,
            0.0,
            goal,
            3.0,
            vec![start, goal],
            "walk ahead",
            vec![0],
            2.0,
        )
        .expect("episode")
    };
    let file = dir.join("episodes.json");
    save(
        &file,
        &[episode(1, "diverging.xml"), episode(2, "flat")],
        None,
    )
    .expect("save");
    file
}

#[test]
fn a_diverged_episode_is_recorded_and_counted_and_the_run_goes_on() {
    let dir = scratch("eval");
    let file = episode_file(&dir);
    let out = dir.join("out");
    let config = EvalConfig {
        max_actions: 2,
        workers: 1,
        ..EvalConfig::new("go2", ExecutionMode::ClosedLoop, file, out.clone())
    };
    let summary =
        evaluate(&common::paths(), &config, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(summary.errors.total, 1, "{:?}", summary.errors);
    assert_eq!(
        summary.errors.by_kind.get(&FailureKind::SimDiverged),
        Some(&1)
    );
    // The diverged episode enters no mean; the other one ran.
    assert_eq!(summary.aggregate.episodes, 1);
    let records = common::job_records(&out);
    let failure = records[0].episode.failure().expect("episode 1 failed");
    assert_eq!(failure.kind, FailureKind::SimDiverged, "{failure}");
    assert!(failure.message.contains("diverged"), "{failure}");
    assert_eq!(records[0].attempts, 1, "a diverged sim is not retried");
    assert!(records[1].episode.failure().is_none(), "{:?}", records[1]);
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("json");
    assert_eq!(results["errors"]["by_kind"]["sim_diverged"], 1);
}
