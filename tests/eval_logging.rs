//! End-to-end episode logs: `evaluate` with logging on the built-in episodes writes one MCAP file per episode whose
//! every channel decodes (chunk CRCs checked) and whose message counts follow from the episode: one camera frame
//! per policy decision, joint states at the log rate over the episode's sim time, an event per action, and a fall
//! in the log when the robot fell.

mod common;

use std::path::{Path, PathBuf};

use foxglove::messages::{log, Log};
use gaitgap::campaign::{FinishedEpisode, JobRecord};
use gaitgap::control::ExecutionMode;
use gaitgap::eval::{evaluate, EvalConfig};
use gaitgap::log::validate_file;
use gaitgap::recorder::RecordConfig;
use gaitgap::robot::{CameraConfig, CameraPreset};
use mcap::read::{MessageStream, Options};
use prost::Message as _;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-log-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn logged_eval(
    robot: &str,
    mode: ExecutionMode,
    out: &Path,
    max_actions: usize,
) -> Vec<FinishedEpisode> {
    logged_eval_of(robot, mode, out, max_actions, 1)
}

/// [`logged_eval`] on the first `episodes` built-in episodes.
fn logged_eval_of(
    robot: &str,
    mode: ExecutionMode,
    out: &Path,
    max_actions: usize,
    episodes: usize,
) -> Vec<FinishedEpisode> {
    let config = EvalConfig {
        limit: Some(episodes),
        max_actions,
        record: Some(RecordConfig {
            camera: Some(CameraConfig::preset(CameraPreset::R2rCe)),
            ..RecordConfig::default()
        }),
        ..EvalConfig::new(robot, mode, common::demo_episodes(), out.to_path_buf())
    };
    evaluate(&common::paths(), &config, &mut |_| {}).expect("evaluate");
    let text = std::fs::read_to_string(out.join("episodes.jsonl")).expect("episodes.jsonl");
    text.lines()
        .map(|line| {
            serde_json::from_str::<JobRecord>(line)
                .expect("a resume-log line")
                .episode
        })
        .collect()
}

fn events(path: &Path) -> Vec<Log> {
    let bytes = std::fs::read(path).expect("read");
    MessageStream::new_with_options(&bytes, Options::ValidateChunkCrcs.into())
        .expect("stream")
        .map(|m| m.expect("message with a valid chunk CRC"))
        .filter(|m| m.channel.topic == "/events")
        .map(|m| Log::decode(&m.data[..]).expect("foxglove.Log"))
        .collect()
}

#[test]
fn an_h1_episode_log_has_every_channel_with_counts_that_follow_from_the_episode() {
    let out = scratch("h1");
    let rows = logged_eval("h1", ExecutionMode::ClosedLoop, &out, 12);
    let row = &rows[0];
    assert_eq!(row.termination().as_str(), "max_steps", "{row:?}");
    let file = out
        .join("mcap")
        .join(format!("episode_{}.mcap", row.episode_id));
    let report = validate_file(&file).expect("a finished, valid file");
    let count = |topic: &str| report.topics.get(topic).map_or(0, |t| t.messages);
    // One frame per policy decision: 12 executed actions, then the decision that hit the cap.
    let decisions = row.actions as u64 + 1;
    for topic in ["/camera/rgb", "/camera/depth", "/camera/calibration"] {
        assert_eq!(count(topic), decisions, "{topic}");
    }
    // Joint states at 50 Hz of sim time over the episode (the first at t = 0 s).
    let expected_joints = (row.sim_time_s * 50.0).floor() as u64 + 1;
    let joints = count("/joint_states");
    assert!(
        joints.abs_diff(expected_joints) <= 2,
        "{joints} joint states for {:.2} s of sim time (expected {expected_joints})",
        row.sim_time_s
    );
    assert!(count("/tf") >= joints && count("/robot/pose") >= joints);
    assert_eq!(count("/reference_path"), 1);
    assert_eq!(count("/goal"), 1);
    let expected_paths = (row.sim_time_s * 2.0).floor() as u64 + 2;
    assert!(
        count("/trajectory").abs_diff(expected_paths) <= 2,
        "{} trajectory messages for {:.2} s",
        count("/trajectory"),
        row.sim_time_s
    );
    let schemas: Vec<(&str, &str)> = report
        .topics
        .iter()
        .map(|(topic, t)| (topic.as_str(), t.schema_name.as_str()))
        .collect();
    assert!(schemas.contains(&("/camera/depth", "sensor_msgs/msg/Image")));
    assert!(schemas.contains(&("/joint_states", "sensor_msgs/msg/JointState")));
    assert!(schemas.contains(&("/camera/rgb", "foxglove.CompressedImage")));
    let events = events(&file);
    let actions = events
        .iter()
        .filter(|e| e.name == "policy" && e.message.starts_with("action "))
        .count();
    assert_eq!(actions, row.actions);
    let last = events.last().expect("events");
    assert!(
        last.message.contains("episode ended: max_steps"),
        "{}",
        last.message
    );
    assert_eq!(report.metadata["episode"]["episode_id"], row.episode_id);
    assert_eq!(report.metadata["episode"]["robot"], "h1");
    assert_eq!(report.metadata["metrics"]["termination"], "max_steps");
    assert!(report.metadata["metrics"].contains_key("vln_pe.ne_m"));
    assert_eq!(
        report.metadata["gaitgap"]["version"],
        env!("CARGO_PKG_VERSION")
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// VLN-PE's open-loop timing topples the Go2 in 17 of the 20 built-in episodes: the log of the
/// first of the first three that falls must show the fall where the detector fired, as an error-level event,
/// before the episode's end. Which episodes fall moves with every gait change (the H1's first stopped falling
/// when its stepper learned to track lateral commands), so the test takes the first fall rather than a fixed one.
#[test]
fn a_fall_is_an_error_event_in_the_log_at_the_detectors_time() {
    let out = scratch("fall");
    let rows = logged_eval_of("go2", ExecutionMode::Vlnpe, &out, 500, 3);
    let row = rows
        .iter()
        .find(|row| row.termination().as_str() == "fall")
        .unwrap_or_else(|| {
            panic!("none of the first three Go2 episodes fell in VLN-PE execution: {rows:?}")
        });
    let file = out
        .join("mcap")
        .join(format!("episode_{}.mcap", row.episode_id));
    let events = events(&file);
    let fall = events
        .iter()
        .find(|e| e.name == "safety")
        .expect("a safety event");
    assert_eq!(fall.level, log::Level::Error as i32);
    assert!(fall.message.contains("fall"), "{}", fall.message);
    let end = events.last().expect("end event");
    assert_eq!(end.level, log::Level::Error as i32);
    assert!(end.message.contains("episode ended: fall"));
    let _ = std::fs::remove_dir_all(&out);
}
