//! End-to-end evaluation: the built-in episodes with the oracle, resume, determinism, and bad input that fails per
//! episode with a message naming the file, the episode and the field.

mod common;

use std::path::{Path, PathBuf};

use gaitgap::campaign::JobRecord;
use gaitgap::control::ExecutionMode;
use gaitgap::episode::FailureKind;
use gaitgap::episodes::{load, load_beside, save, save_ground_truth, Episode};
use gaitgap::eval::{evaluate, EvalConfig, EvalSummary};
use gaitgap::nav::FlashCollision;
use gaitgap::policy::PolicyKind;
use gaitgap::scenegen::SceneLabels;
use nalgebra::Point3;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-eval-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn config(
    robot: &str,
    mode: ExecutionMode,
    episodes: &Path,
    out: &Path,
    limit: Option<usize>,
) -> EvalConfig {
    EvalConfig {
        limit,
        ..EvalConfig::new(robot, mode, episodes.to_path_buf(), out.to_path_buf())
    }
}

fn run(config: &EvalConfig) -> EvalSummary {
    evaluate(&common::paths(), config, &mut |_| {}).unwrap_or_else(|e| panic!("evaluate: {e}"))
}

/// episodes.csv without the wall-time column (the last one).
fn csv_without_timings(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("episodes.csv"))
        .expect("episodes.csv")
        .lines()
        .map(|line| {
            line.rsplit_once(',')
                .map_or(line, |(head, _)| head)
                .to_string()
        })
        .collect()
}

#[test]
fn oracle_in_flash_succeeds_on_every_builtin_episode() {
    let out = scratch("flash");
    let summary = run(&config(
        "h1",
        ExecutionMode::Flash,
        &common::demo_episodes(),
        &out,
        None,
    ));
    let a = &summary.aggregate;
    assert_eq!(a.episodes, 20);
    assert_eq!(
        a.vln_ce.sr.rate, 1.0,
        "VLN-CE SR {:?}, terminations {:?}",
        a.vln_ce.sr, a.terminations
    );
    assert_eq!(a.terminations.stop, 20);
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("json");
    assert_eq!(results["config"]["exec"], "flash");
    assert_eq!(results["versions"]["mujoco"], "4.0.1");
    assert!(results["cells"][0]["aggregate"]["vln_pe"]["sr"]["rate"]
        .as_f64()
        .is_some());
    // The built-in file has its ground truth beside it, the ideal follower the flash oracle is: nDTW 1.
    assert_eq!(results["ndtw_reference"], "ground_truth_locations");
    assert!(
        a.vln_ce.ndtw.mean > 0.9999,
        "VLN-CE nDTW {:?}",
        a.vln_ce.ndtw
    );
    assert_eq!(results["settings"]["flash_collision"], "slide");
    assert_eq!(results["settings"]["fall_check"], "tick");
}

/// The oracle walking closed-loop on every built-in episode (two pairs in parallel) reaches VLN-CE SR
/// `min_sr` with a fall rate of at most `max_fr`.
fn assert_oracle_targets(robot: &str, min_sr: f64, max_fr: f64) {
    let out = scratch(robot);
    let summary = run(&EvalConfig {
        workers: 2,
        ..config(
            robot,
            ExecutionMode::ClosedLoop,
            &common::demo_episodes(),
            &out,
            None,
        )
    });
    let a = &summary.aggregate;
    assert!(
        a.vln_ce.sr.rate >= min_sr,
        "{robot} SR {:?}; terminations {:?}",
        a.vln_ce.sr,
        a.terminations
    );
    assert!(a.fall_rate.rate <= max_fr, "{robot} FR {:?}", a.fall_rate);
}

#[test]
fn go2_closed_loop_oracle_meets_the_success_and_fall_targets() {
    assert_oracle_targets("go2", 0.95, 0.02);
}

#[test]
fn h1_closed_loop_oracle_meets_the_success_and_fall_targets() {
    assert_oracle_targets("h1", 0.85, 0.10);
}

#[test]
fn rerunning_resumes_and_the_same_command_gives_the_same_csv() {
    let (a, b) = (scratch("det-a"), scratch("det-b"));
    let first = run(&config(
        "go2",
        ExecutionMode::ClosedLoop,
        &common::demo_episodes(),
        &a,
        Some(2),
    ));
    assert_eq!((first.run_now, first.resumed), (2, 0));
    let again = run(&config(
        "go2",
        ExecutionMode::ClosedLoop,
        &common::demo_episodes(),
        &a,
        Some(2),
    ));
    assert_eq!(
        (again.run_now, again.resumed),
        (0, 2),
        "a finished run does no work"
    );
    // Two pairs in parallel give the same rows (in the same order) as one.
    run(&EvalConfig {
        workers: 2,
        ..config(
            "go2",
            ExecutionMode::ClosedLoop,
            &common::demo_episodes(),
            &b,
            Some(2),
        )
    });
    assert_eq!(csv_without_timings(&a), csv_without_timings(&b));
    // Extending the limit runs only the missing episode.
    let more = run(&config(
        "go2",
        ExecutionMode::ClosedLoop,
        &common::demo_episodes(),
        &a,
        Some(3),
    ));
    assert_eq!((more.run_now, more.resumed), (1, 2));
    // Another configuration into the same folder is refused.
    let err = evaluate(
        &common::paths(),
        &config(
            "h1",
            ExecutionMode::ClosedLoop,
            &common::demo_episodes(),
            &a,
            Some(2),
        ),
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("another configuration") && err.contains("robot"),
        "{err}"
    );
}

#[test]
fn matterport_episodes_fail_per_episode_with_scene_not_found() {
    let out = scratch("mp3d");
    let file = common::paths()
        .root
        .join("tests/data/episodes/vlnce_sample.json");
    let summary = run(&config("go2", ExecutionMode::Flash, &file, &out, None));
    assert_eq!(summary.aggregate.episodes, 0, "no episode ran");
    assert!(summary.errors.total > 0);
    assert_eq!(
        summary.errors.by_kind.get(&FailureKind::Scene),
        Some(&summary.errors.total)
    );
    let csv = std::fs::read_to_string(out.join("episodes.csv")).expect("csv");
    assert!(
        csv.contains("scene not found: `mp3d/2azQ1b91cZZ/2azQ1b91cZZ.glb`"),
        "{csv}"
    );
    assert!(
        csv.contains("scenes/2azQ1b91cZZ/scene.xml"),
        "says where it looked: {csv}"
    );
}

#[test]
fn infeasible_episodes_are_refused_one_by_one_and_the_others_run() {
    let dir = scratch("bad");
    let loaded = load(common::demo_episodes()).expect("built-in episodes");
    let good = &loaded.episodes[0];
    let rebuild = |start: Point3<f64>, goal: Point3<f64>, id: u64| {
        Episode::new_generated(
            id,
            id,
            good.scene_id(),
            start,
            0.0,
            goal,
            3.0,
            vec![start, goal],
            "walk",
            vec![0],
            5.0,
        )
        .expect("episode")
    };
    // The outer walls' outer faces are the labelled bounds; 5 cm inside them is the middle of a 10 cm wall.
    let labels =
        SceneLabels::load(common::paths().scenes_dir().join(good.scene_id())).expect("labels");
    let (min, max) = (labels.bounds.min_xy, labels.bounds.max_xy);
    let in_wall = Point3::new(min[0] + 0.05, 0.5 * (min[1] + max[1]), 0.0);
    let inside_wall = rebuild(in_wall, good.goal_position(), 901);
    let unreachable = rebuild(good.start_position(), Point3::new(-100.0, -100.0, 0.0), 902);
    let file = dir.join("bad.json");
    save(
        &file,
        &[good.clone(), inside_wall, unreachable],
        loaded.vocab.as_ref(),
    )
    .expect("save");
    let summary = run(&config(
        "go2",
        ExecutionMode::Flash,
        &file,
        &dir.join("out"),
        None,
    ));
    assert_eq!(
        summary.aggregate.terminations.stop, 1,
        "{:?}",
        summary.aggregate.terminations
    );
    assert_eq!(summary.errors.total, 2);
    assert_eq!(summary.errors.by_kind.get(&FailureKind::Refused), Some(&2));
    let csv = std::fs::read_to_string(dir.join("out/episodes.csv")).expect("csv");
    assert!(
        csv.contains("bad.json: episode #1 (id 901): field `start_position`"),
        "{csv}"
    );
    assert!(
        csv.contains("bad.json: episode #2 (id 902): field `goals[0].position`"),
        "{csv}"
    );
}

/// The first three built-in episodes followed by the Matterport ones of `vlnce_sample.json` (ids + 1000): a split
/// where some scenes are not on disk. The built-in ground truth of the three goes beside it, so they are scored
/// exactly as in the built-in file (episodes whose scene is missing need none).
fn mixed_episode_file(dir: &Path) -> PathBuf {
    let loaded = load(common::demo_episodes()).expect("built-in episodes");
    let truth = load_beside(common::demo_episodes())
        .expect("built-in ground truth")
        .expect("the built-in file has a ground truth");
    let first_three = loaded.episodes[..3].iter().map(|e| {
        let path = truth
            .get(e.id())
            .expect("every built-in episode has a ground truth");
        (e.id(), path)
    });
    save_ground_truth(dir.join("mixed_gt.json.gz"), first_three).expect("write ground truth");
    let mut episodes: Vec<serde_json::Value> = loaded.episodes[..3]
        .iter()
        .map(|e| serde_json::to_value(e.record()).expect("record"))
        .collect();
    let sample = common::paths()
        .root
        .join("tests/data/episodes/vlnce_sample.json");
    let sample: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sample).expect("sample")).expect("json");
    for episode in sample["episodes"].as_array().expect("episodes") {
        let mut episode = episode.clone();
        let id = episode["episode_id"].as_u64().expect("int id");
        episode["episode_id"] = serde_json::json!(id + 1000);
        episodes.push(episode);
    }
    let file = dir.join("mixed.json");
    let text = serde_json::json!({ "episodes": episodes }).to_string();
    std::fs::write(&file, text).expect("write");
    file
}

#[test]
fn unresolvable_episodes_enter_no_mean_are_counted_by_kind_and_fail_a_strict_run() {
    let dir = scratch("mixed");
    let file = mixed_episode_file(&dir);
    let mixed = run(&config(
        "h1",
        ExecutionMode::Flash,
        &file,
        &dir.join("mixed"),
        None,
    ));
    let only_good = run(&config(
        "h1",
        ExecutionMode::Flash,
        &common::demo_episodes(),
        &dir.join("good"),
        Some(3),
    ));
    // The means are over the three episodes that ran, exactly as if the others were not in the file.
    assert_eq!(mixed.aggregate.episodes, 3);
    assert_eq!(mixed.aggregate, only_good.aggregate);
    assert!(mixed.aggregate.vln_pe.ne_m.mean > 0.0);
    let scene_errors = mixed.errors.by_kind.get(&FailureKind::Scene).copied();
    assert!(scene_errors.unwrap_or(0) >= 3, "{:?}", mixed.errors);
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("mixed/results.json")).expect("results.json"),
    )
    .expect("json");
    assert_eq!(
        results["errors"]["by_kind"]["scene"].as_u64(),
        scene_errors.map(|n| n as u64)
    );
    assert_eq!(results["cells"][0]["ran"], 3);
    // An error row has its kind and no metrics.
    let csv = std::fs::read_to_string(dir.join("mixed/episodes.csv")).expect("csv");
    let error_row = csv
        .lines()
        .find(|l| l.contains(",1001,"))
        .expect("the first Matterport episode's row");
    assert!(
        error_row.contains(",error,") && error_row.contains(",scene,"),
        "{error_row}"
    );
    assert!(error_row.contains(",,,,,"), "no metrics: {error_row}");
    // The command line prints the warning, and --strict fails the run (the results are written either way).
    let out = dir.join("cli");
    let status = |strict: bool| {
        let mut command = std::process::Command::new(common::gaitgap_bin());
        command.args(["eval", "--robot", "h1", "--exec", "flash", "--episodes"]);
        command
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .arg("--workers")
            .arg("1");
        if strict {
            command.arg("--strict");
        }
        command.output().expect("gaitgap runs")
    };
    let lenient = status(false);
    let stdout = String::from_utf8_lossy(&lenient.stdout);
    assert!(lenient.status.success(), "{stdout}");
    assert!(
        stdout.contains("warning:")
            && stdout.contains("scene")
            && stdout.contains("over the 3 that ran"),
        "{stdout}"
    );
    let strict = status(true);
    assert!(!strict.status.success());
    assert!(
        String::from_utf8_lossy(&strict.stderr).contains("--strict"),
        "{}",
        String::from_utf8_lossy(&strict.stderr)
    );
    assert!(out.join("results.json").exists());
}

/// One episode in `scenes/wall` (a wall across x = 1.0 … 1.1 m, y ∈ [−2, 2]): start at the origin facing it, goal
/// behind it (reachable around the wall).
fn wall_episode_file(dir: &Path) -> PathBuf {
    let start = Point3::new(0.0, 0.0, 0.0);
    let goal = Point3::new(3.0, 0.0, 0.0);
    let episode = Episode::new_generated(
        1,
        1,
        "wall",
        start,
        0.0,
        goal,
        3.0,
        vec![start, goal],
        "walk through the wall",
        vec![0],
        7.0,
    )
    .expect("episode");
    let file = dir.join("wall.json");
    save(&file, &[episode], None).expect("save");
    file
}

#[test]
fn forward_in_flash_no_longer_walks_through_walls() {
    let dir = scratch("flash-wall");
    let file = wall_episode_file(&dir);
    let final_x = |collision: FlashCollision| {
        let out = dir.join(collision.as_str());
        let summary = run(&EvalConfig {
            policy: PolicyKind::Forward,
            max_actions: 16,
            flash_collision: collision,
            ..config("h1", ExecutionMode::Flash, &file, &out, None)
        });
        assert_eq!(summary.aggregate.episodes, 1, "{:?}", summary.errors);
        let text = std::fs::read_to_string(out.join("episodes.jsonl")).expect("log");
        let record: JobRecord =
            serde_json::from_str(text.lines().next().expect("a line")).expect("record");
        record.episode.agent_path.last().expect("a path").x_m
    };
    // The H1's footprint (0.30 m) keeps its centre 0.30 m before the wall's near face at x = 1.0: sliding stops it
    // at the last free cell; cancelling keeps it where the first FORWARD that would have crossed began.
    let x = final_x(FlashCollision::Slide);
    assert!((0.65..=0.70 + 1e-9).contains(&x), "slide: x = {x}");
    let x = final_x(FlashCollision::Cancel);
    assert!(x <= 0.70 && x + 0.25 > 0.70, "cancel: x = {x}");
    // Without the check 16 FORWARDs teleport 4 m, through the wall.
    let x = final_x(FlashCollision::None);
    assert!((x - 4.0).abs() < 0.05, "x = {x}");
}
