//! A worker's sim reused across episodes (reset to a fresh sim's state) gives exactly what a new sim per episode
//! gives: the same records bit for bit (every pose of the agent path, every metric, tick and action count) on the
//! H1 and the Go2 in closed loop, and the same camera frames in the logs. Only the number of sims started differs.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gaitgap::campaign::FinishedEpisode;
use gaitgap::control::ExecutionMode;
use gaitgap::eval::{evaluate, EvalConfig};
use gaitgap::recorder::RecordConfig;
use gaitgap::robot::{CameraConfig, CameraPreset};
use mcap::read::{MessageStream, Options};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-reuse-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

struct Run {
    /// The finished episodes in file order, wall and policy times cleared (they are timings).
    episodes: Vec<FinishedEpisode>,
    sims_started: u64,
}

fn run(config: EvalConfig) -> Run {
    let out = config.out.clone();
    evaluate(&common::paths(), &config, &mut |_| {}).expect("evaluate");
    let episodes = common::job_records(&out)
        .into_iter()
        .map(|r| FinishedEpisode {
            wall_time_s: 0.0,
            policy_ms_per_action: Vec::new(),
            policy_wall_s: 0.0,
            ..r.episode
        })
        .collect();
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("results.json is JSON");
    Run {
        episodes,
        sims_started: results["this_run"]["sims_started"]
            .as_u64()
            .expect("this_run.sims_started"),
    }
}

fn config(
    robot: &str,
    mode: ExecutionMode,
    out: &Path,
    limit: usize,
    max_actions: usize,
) -> EvalConfig {
    EvalConfig {
        limit: Some(limit),
        max_actions,
        ..EvalConfig::new(robot, mode, common::demo_episodes(), out.to_path_buf())
    }
}

/// Fresh sims, then reused ones, for the first `limit` demo episodes (all in `house_0` for `limit` ≤ 5).
fn fresh_and_reused(
    robot: &str,
    mode: ExecutionMode,
    limit: usize,
    max_actions: usize,
) -> (Run, Run) {
    let fresh = run(EvalConfig {
        reuse_sims: false,
        ..config(
            robot,
            mode,
            &scratch(&format!("{robot}-fresh")),
            limit,
            max_actions,
        )
    });
    let reused = run(config(
        robot,
        mode,
        &scratch(&format!("{robot}-reused")),
        limit,
        max_actions,
    ));
    (fresh, reused)
}

fn assert_same_episodes(robot: &str, fresh: &Run, reused: &Run) {
    assert_eq!(fresh.episodes.len(), reused.episodes.len());
    for (a, b) in fresh.episodes.iter().zip(&reused.episodes) {
        assert!(a.failure().is_none(), "{robot}: {a:?}");
        assert!(a.actions > 1 && a.control_ticks > 0, "{robot}: {a:?}");
        assert_eq!(
            a, b,
            "{robot}: episode {} differs on a reused sim",
            a.episode_id
        );
    }
}

#[test]
fn h1_and_go2_closed_loop_episodes_on_a_reused_sim_are_bit_identical_to_fresh_ones() {
    for robot in ["h1", "go2"] {
        let (fresh, reused) = fresh_and_reused(robot, ExecutionMode::ClosedLoop, 3, 24);
        assert_same_episodes(robot, &fresh, &reused);
        assert_eq!(
            fresh.sims_started, 3,
            "{robot}: one sim per episode without reuse"
        );
        assert_eq!(
            reused.sims_started, 1,
            "{robot}: one worker, one scene: one sim"
        );
    }
}

/// Every camera message of a log: topic → payloads in log order.
fn camera_payloads(path: &Path) -> BTreeMap<String, Vec<Vec<u8>>> {
    let bytes = std::fs::read(path).expect("read the log");
    let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for message in
        MessageStream::new_with_options(&bytes, Options::ValidateChunkCrcs.into()).expect("stream")
    {
        let message = message.expect("a message with a valid chunk CRC");
        if message.channel.topic.starts_with("/camera") {
            out.entry(message.channel.topic.clone())
                .or_default()
                .push(message.data.to_vec());
        }
    }
    out
}

#[test]
fn a_reused_sim_renders_the_same_frames_and_a_new_scene_gets_a_new_sim() {
    // Episodes 1–5 of the demo are in house_0, the 6th in house_1: the worker switches sims once.
    let logged = |out: &Path, reuse_sims: bool| EvalConfig {
        reuse_sims,
        record: Some(RecordConfig {
            camera: Some(CameraConfig::preset(CameraPreset::R2rCe)),
            ..RecordConfig::default()
        }),
        ..config("h1", ExecutionMode::Flash, out, 6, 8)
    };
    let (fresh_dir, reused_dir) = (scratch("flash-fresh"), scratch("flash-reused"));
    let fresh = run(logged(&fresh_dir, false));
    let reused = run(logged(&reused_dir, true));
    assert_same_episodes("h1 flash", &fresh, &reused);
    assert_eq!(fresh.sims_started, 6);
    assert_eq!(
        reused.sims_started, 2,
        "one sim for house_0, one for house_1"
    );
    for episode in &fresh.episodes {
        let name = format!("episode_{}.mcap", episode.episode_id);
        let a = camera_payloads(&fresh_dir.join("mcap").join(&name));
        let b = camera_payloads(&reused_dir.join("mcap").join(&name));
        let frames: usize = a.values().map(Vec::len).sum();
        // One RGB and one depth image (and calibration) per decision, at least.
        assert!(
            frames >= 2 * episode.actions,
            "{name}: {frames} camera messages for {} actions",
            episode.actions
        );
        assert!(a == b, "{name}: the camera frames differ on a reused sim");
    }
}
