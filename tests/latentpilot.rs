//! LatentPilot end to end with the real sim: record oracle demonstrations in flash, train a smoke model with the
//! committed recipe's code path, evaluate it in-process, and resume a training interrupted by SIGINT to the same
//! weights.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgap-lp-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn gaitgap(args: &[&str]) -> std::process::Output {
    Command::new(common::gaitgap_bin())
        .args(args)
        .output()
        .expect("gaitgap runs")
}

fn text(output: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// Two demo episodes recorded once (32 px frames) for every test here.
fn dataset() -> &'static Path {
    static DATA: OnceLock<PathBuf> = OnceLock::new();
    DATA.get_or_init(|| {
        let out = scratch("data").join("train");
        collect(&out, "2", &[]);
        out
    })
}

/// Records the first `limit` demo episodes at 32 px into `out`, with `extra` arguments.
fn collect(out: &Path, limit: &str, extra: &[&str]) {
    let episodes = common::demo_episodes();
    let mut args = vec![
        "dataset",
        "collect",
        "--episodes",
        episodes.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--limit",
        limit,
        "--image-size",
        "32",
        "--workers",
        "1",
    ];
    args.extend(extra);
    let output = gaitgap(&args);
    assert!(output.status.success(), "{}", text(&output));
}

/// `gaitgap eval` of the first demo episode in flash with `models` (one `--model` each), at most `max_actions`.
fn eval_flash(models: &[&Path], out: &Path, max_actions: &str) -> std::process::Output {
    let episodes = common::demo_episodes();
    let mut args = vec![
        "eval",
        "--robot",
        "h1",
        "--exec",
        "flash",
        "--policy",
        "latentpilot",
        "--episodes",
        episodes.to_str().expect("utf-8"),
        "--limit",
        "1",
        "--max-actions",
        max_actions,
        "--workers",
        "1",
        "--out",
        out.to_str().expect("utf-8"),
    ];
    for model in models {
        args.extend(["--model", model.to_str().expect("utf-8")]);
    }
    gaitgap(&args)
}

fn write_recipe(dir: &Path, epochs: usize, eval: bool) -> PathBuf {
    write_recipe_with(dir, epochs, eval, "")
}

/// The smoke recipe with the decision index, an action history and its dropout, shifted frames and a cosine
/// learning rate: a resumed run must repeat the dropout's coin flips, the shifts and the rates too.
fn write_recipe_with_memory(dir: &Path, epochs: usize) -> PathBuf {
    write_recipe_full(
        dir,
        epochs,
        false,
        "history_dropout = 0.5\nshift = 3\nlr_decay = \"cosine\"\n",
        "step_buckets = 8\naction_history = 3\n",
        "",
    )
}

fn write_recipe_with(dir: &Path, epochs: usize, eval: bool, extra: &str) -> PathBuf {
    write_recipe_full(dir, epochs, eval, "", "", extra)
}

fn write_recipe_full(
    dir: &Path,
    epochs: usize,
    eval: bool,
    top: &str,
    model: &str,
    extra: &str,
) -> PathBuf {
    let mut recipe = format!(
        // Mirroring on: its coin flips are part of what a resumed run must repeat.
        "seed = 5\ntrain = [\"{}\"]\nout = \"run\"\nepochs = {epochs}\nwindows_per_batch = 4\nwindow = 8\n\
         mirror = true\n{top}\
         [model]\nd_model = 32\nlayers = 1\nheads = 4\nconv_channels = [8, 16, 16]\nmax_instruction_tokens = 24\n\
         {model}",
        dataset().display()
    );
    if eval {
        recipe.push_str(&format!(
            "[eval]\nepisodes = \"{}\"\nlimit = 1\n",
            common::demo_episodes().display()
        ));
    }
    recipe.push_str(extra);
    let path = dir.join("recipe.toml");
    std::fs::write(&path, recipe).expect("recipe");
    path
}

#[test]
fn recorded_decisions_match_the_oracle_run_and_a_smoke_model_trains_and_drives() {
    let data = dataset();
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data.join("dataset.json")).expect("index"))
            .expect("json");
    let episodes = index["episodes"].as_array().expect("episodes");
    assert_eq!(episodes.len(), 2, "{index}");
    // One recorded decision per action the oracle took (its STOP included), in every episode.
    let records = common::job_records(&data.join("run"));
    for (entry, record) in episodes.iter().zip(&records) {
        assert_eq!(entry["episode_id"], record.episode.episode_id.as_str());
        assert_eq!(
            entry["decisions"].as_u64(),
            Some(record.episode.actions as u64)
        );
        assert!(entry["instruction"].as_str().is_some_and(|t| !t.is_empty()));
    }
    assert_eq!(index["image_size"], 32);

    let dir = scratch("smoke");
    let recipe = write_recipe(&dir, 2, true);
    let output = gaitgap(&["train", "--config", recipe.to_str().expect("utf-8")]);
    assert!(output.status.success(), "{}", text(&output));
    let model = dir.join("run").join("model.safetensors");
    assert!(model.is_file() && dir.join("run").join("model.json").is_file());
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("run").join("report.json")).expect("report"),
    )
    .expect("json");
    assert_eq!(report[0]["eval"]["episodes"], 1, "{report}");
    let log = std::fs::read_to_string(dir.join("run").join("train_log.jsonl")).expect("log");
    assert_eq!(log.lines().count(), 2, "one line per epoch: {log}");

    // The trained model drives the H1 in flash through `gaitgap eval`; its digest names it in campaign.json.
    let out = dir.join("eval");
    let output = eval_flash(&[&model], &out, "60");
    assert!(output.status.success(), "{}", text(&output));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("results"))
            .expect("json");
    assert!(
        results["policy_time"]["decisions"].as_u64() > Some(0),
        "{results}"
    );
    let identity = std::fs::read_to_string(out.join("campaign.json")).expect("campaign.json");
    assert!(identity.contains("sha256"), "{identity}");

    // `--model` twice is an ensemble; two copies of one model agree on every decision, so the episode is the same.
    let twice = dir.join("eval-twice");
    let output = eval_flash(&[&model, &model], &twice, "60");
    assert!(output.status.success(), "{}", text(&output));
    let identity = std::fs::read_to_string(twice.join("campaign.json")).expect("campaign.json");
    assert!(identity.contains("ensemble"), "{identity}");
    let actions = |dir: &Path| -> Vec<String> {
        common::job_records(dir)
            .iter()
            .map(|r| format!("{} {:?}", r.episode.actions, r.episode.agent_path))
            .collect()
    };
    assert_eq!(actions(&twice), actions(&out));
}

#[test]
fn bad_model_arguments_are_refused_with_what_to_do() {
    let episodes = common::demo_episodes();
    let episodes = episodes.to_str().expect("utf-8");
    let dir = scratch("bad");
    let out = dir.join("out");
    let base = [
        "eval",
        "--robot",
        "h1",
        "--exec",
        "flash",
        "--episodes",
        episodes,
        "--out",
    ];
    let mut without_model: Vec<&str> = base.to_vec();
    without_model.extend([out.to_str().expect("utf-8"), "--policy", "latentpilot"]);
    let output = gaitgap(&without_model);
    assert!(!output.status.success());
    assert!(text(&output).contains("needs --model"), "{}", text(&output));

    let missing = dir.join("missing.safetensors");
    let mut missing_model = without_model.clone();
    missing_model.extend(["--model", missing.to_str().expect("utf-8")]);
    let output = gaitgap(&missing_model);
    assert!(!output.status.success());
    assert!(
        text(&output).contains("missing.safetensors: No such file"),
        "{}",
        text(&output)
    );

    // A shift of half the frame or more is refused, naming the data's frame size.
    let shifted = scratch("shift-refused");
    for shift in ["40", "2147483648"] {
        let recipe = write_recipe_full(&shifted, 1, false, &format!("shift = {shift}\n"), "", "");
        let message = training_refused(&recipe);
        assert!(
            message.contains("`shift`") && message.contains("frames of 32 px"),
            "{shift}: {message}"
        );
    }

    // A recipe naming a folder that holds no dataset says so, and how to make one.
    let recipe = dir.join("recipe.toml");
    std::fs::write(
        &recipe,
        format!("train = [\"{}\"]\nout = \"run\"\n", dir.display()),
    )
    .expect("recipe");
    let message = training_refused(&recipe);
    assert!(
        message.contains("dataset.json") && message.contains("gaitgap dataset collect"),
        "{message}"
    );
}

/// What `gaitgap train --config recipe` says when it refuses the recipe (it must fail).
fn training_refused(recipe: &Path) -> String {
    let output = gaitgap(&["train", "--config", recipe.to_str().expect("utf-8")]);
    assert!(!output.status.success(), "trained: {}", text(&output));
    text(&output)
}

#[test]
fn a_depth_model_is_recorded_trained_and_driven_end_to_end() {
    // The RGB-only smoke data cannot train a model that reads depth: refused, naming the folder and the fix.
    let refused = scratch("depth-refused");
    let recipe = write_recipe_full(&refused, 1, false, "", "depth = true\n", "");
    let message = training_refused(&recipe);
    assert!(
        message.contains("collect --depth") && message.contains(&*dataset().to_string_lossy()),
        "{message}"
    );

    let dir = scratch("depth");
    let data = dir.join("data");
    collect(&data, "1", &["--depth"]);
    let index = std::fs::read_to_string(data.join("dataset.json")).expect("index");
    assert!(index.contains("\"depth\": true"), "{index}");
    let recipe = format!(
        "seed = 5\ntrain = [\"{}\"]\nout = \"run\"\nepochs = 1\nwindows_per_batch = 4\nwindow = 8\n\
         [model]\nd_model = 32\nlayers = 1\nheads = 4\nconv_channels = [8, 16, 16]\nmax_instruction_tokens = 24\n\
         depth = true\n",
        data.display()
    );
    std::fs::write(dir.join("recipe.toml"), recipe).expect("recipe");
    let output = gaitgap(&[
        "train",
        "--config",
        dir.join("recipe.toml").to_str().expect("utf-8"),
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let model = dir.join("run").join("model.safetensors");
    let config = std::fs::read_to_string(dir.join("run").join("model.json")).expect("model.json");
    assert!(config.contains("\"depth\": true"), "{config}");
    // Driven in flash: the policy asks for depth, and the live frames' depth reaches it.
    let out = dir.join("eval");
    let output = eval_flash(&[&model], &out, "30");
    assert!(output.status.success(), "{}", text(&output));
    let records = common::job_records(&out);
    assert!(
        records.len() == 1 && records[0].episode.actions > 0,
        "the episode did not run: {}",
        text(&output)
    );
    assert!(
        matches!(
            records[0].episode.outcome,
            gaitgap::campaign::EpisodeOutcome::Ran(_)
        ),
        "{:?}",
        records[0].episode.outcome
    );
}

#[test]
fn a_training_interrupted_by_sigint_resumes_to_bit_identical_weights() {
    let straight = scratch("straight");
    let recipe = write_recipe_with_memory(&straight, 3);
    let output = gaitgap(&["train", "--config", recipe.to_str().expect("utf-8")]);
    assert!(output.status.success(), "{}", text(&output));

    let resumed = scratch("resumed");
    let recipe = write_recipe_with_memory(&resumed, 3);
    let mut child = Command::new(common::gaitgap_bin())
        .args(["train", "--config", recipe.to_str().expect("utf-8")])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    // SIGINT as soon as the first epoch is saved: the second is cut short.
    let state = resumed.join("run").join("state.json");
    let deadline = Instant::now() + Duration::from_secs(300);
    while !std::fs::read_to_string(&state).is_ok_and(|s| s.contains("\"epochs_done\": 1")) {
        assert!(Instant::now() < deadline, "the first epoch never finished");
        assert!(
            child.try_wait().expect("wait").is_none(),
            "training ended before its first checkpoint"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().expect("wait");
    let stopped_early = status.code() == Some(130);
    let saved = std::fs::read_to_string(&state).expect("state");
    if stopped_early {
        assert!(!resumed.join("run").join("model.safetensors").exists());
        assert!(
            saved.contains("\"epochs_done\": 1") || saved.contains("\"epochs_done\": 2"),
            "{saved}"
        );
    }
    let output = gaitgap(&["train", "--config", recipe.to_str().expect("utf-8")]);
    assert!(output.status.success(), "{}", text(&output));
    let a = std::fs::read(straight.join("run").join("model.safetensors")).expect("straight model");
    let b = std::fs::read(resumed.join("run").join("model.safetensors")).expect("resumed model");
    assert!(
        a == b,
        "the resumed run's weights differ from the uninterrupted run's"
    );
    assert!(
        stopped_early,
        "the run finished before SIGINT reached it ({status}); resume was not exercised"
    );
}

#[test]
fn a_pilotloop_round_rolls_out_with_takeover_aggregates_and_fine_tunes() {
    let dir = scratch("loop");
    let extra = format!(
        "[pilotloop]\nepisodes = \"{}\"\nlimit = 2\nepochs = 1\ntakeover_m = 1.0\n",
        common::demo_episodes().display()
    );
    let recipe = write_recipe_with(&dir, 1, true, &extra);
    let output = gaitgap(&[
        "train",
        "--config",
        recipe.to_str().expect("utf-8"),
        "--pilotloop",
        "1",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let run = dir.join("run");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("report.json")).expect("report"))
            .expect("json");
    let round = &report[1];
    assert_eq!(round["stage"], 1, "{report}");
    let rollouts = &round["rollouts"];
    assert_eq!(rollouts["episodes"], 2, "{report}");
    // The round trains on the bootstrap data and its rollouts together.
    let bootstrap = report[0]["decisions"].as_u64().expect("decisions");
    assert_eq!(
        round["decisions"].as_u64(),
        Some(bootstrap + rollouts["decisions"].as_u64().expect("rollout decisions"))
    );
    // A barely trained policy strays: the expert takes over some of the decisions, not all.
    let share = rollouts["takeover_share"].as_f64().expect("share");
    assert!(share > 0.0 && share < 1.0, "takeover share {share}");
    let index: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.join("round_1").join("data").join("dataset.json"))
            .expect("index"),
    )
    .expect("json");
    assert_eq!(index["driver"], "latentpilot+takeover");
    assert_eq!(index["pilot_width"], 32);
    assert!(run.join("round_1").join("pilot_pca.png").is_file());
    assert!(run.join("pilotloop.png").is_file());
    assert!(
        rollouts["pilot_spread"]["tokens"].as_u64() > Some(0),
        "{report}"
    );
}
