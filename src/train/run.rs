//! A whole training run: the imitation bootstrap (stage 0), then PilotLoop rounds (stage k: roll the stage k−1
//! model out on the training scenes with expert takeover, aggregate, fine-tune), each stage's model saved and
//! evaluated closed-loop on unseen scenes.
//!
//! Resumable: after every epoch the weights, AdamW's moments and `state.json` are written; a run started again
//! with the same configuration continues from the last finished epoch (a different configuration is refused).
//! Deterministic for a seed: initial weights and batch orders come from it, rollouts and evaluations are.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::adamw::AdamW;
use super::batch::TrainingSet;
use super::config::{LabelSource, TrainConfig};
use super::error::TrainError;
use super::fit::{run_epoch, score, EpochStats, FitSettings, StepReport};
use crate::control::ExecutionMode;
use crate::dataset::{collect, reference_paths, CollectConfig, Dataset, Driver};
use crate::eval::{evaluate, EvalConfig};
use crate::paths::ProjectPaths;
use crate::policy::latentpilot::{
    vocabulary, LatentPilotFactory, LatentPilotModel, LatentPilotNet, ModelConfig, Tokenizer,
};
use crate::policy::PolicyKind;

/// A stage's closed-loop result on the evaluation episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageEval {
    /// Episodes evaluated.
    pub episodes: usize,
    /// Success rate [%] and its 95 % interval.
    pub sr: f64,
    /// SR's 95 % interval [%].
    pub sr_ci95: [f64; 2],
    /// SPL [%].
    pub spl: f64,
    /// SPL's 95 % interval [%] (none for fewer than two episodes).
    pub spl_ci95: Option<[f64; 2]>,
    /// Navigation error [m].
    pub ne_m: f64,
    /// Median policy time per action [ms].
    pub ms_per_action: f64,
    /// The evaluation's run folder.
    pub run: PathBuf,
}

/// A PilotLoop round's rollouts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutStats {
    /// Episodes recorded.
    pub episodes: usize,
    /// Decisions recorded.
    pub decisions: usize,
    /// Share of decisions the expert drove (takeovers).
    pub takeover_share: f64,
    /// Share of decisions where the policy's own action differed from the expert's.
    pub disagreement: f64,
    /// SR [%] of the rollouts themselves (with takeovers).
    pub sr: f64,
    /// The PCA of the rolled-out policy's Pilot Tokens (`round_k/pilot_pca.png`), if it could be drawn.
    pub pilot_spread: Option<super::plots::PilotSpread>,
}

/// One finished stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageResult {
    /// 0 bootstrap, k PilotLoop round k.
    pub stage: usize,
    /// Decisions trained on (the aggregated buffer).
    pub decisions: usize,
    /// Last epoch's training loss and accuracy.
    pub train_action_loss: f64,
    /// Last epoch's L_pil.
    pub train_pilot_loss: f64,
    /// Last epoch's accuracy.
    pub train_accuracy: f64,
    /// Validation accuracy of the argmax action against the expert (if a validation set is given).
    pub val_accuracy: Option<f64>,
    /// Validation L_act.
    pub val_action_loss: Option<f64>,
    /// The rollouts that made this stage's new data (rounds only).
    pub rollouts: Option<RolloutStats>,
    /// Closed-loop result on the evaluation episodes.
    pub eval: Option<StageEval>,
    /// The stage's model.
    pub model: PathBuf,
    /// Wall time of the stage [s] (epochs, rollouts, evaluation).
    pub wall_s: f64,
}

/// `state.json`: what is finished.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct RunState {
    config_sha256: String,
    /// Finished stages.
    stages: Vec<StageResult>,
    /// Epochs finished of the stage in progress.
    epochs_done: usize,
    /// AdamW steps taken (restored with the moments).
    adam_steps: u64,
}

/// The whole run's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct TrainReport {
    /// Every stage, in order.
    pub stages: Vec<StageResult>,
    /// The final model (`out/model.safetensors`).
    pub model: PathBuf,
    /// Scalar parameters.
    pub parameters: usize,
    /// Wall time of this invocation [s].
    pub wall_s: f64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), TrainError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| TrainError::Config {
        path: path.to_path_buf(),
        message: format!("not serialisable: {e}"),
    })?;
    crate::campaign::run_dir::write_atomically(path, (text + "\n").as_bytes()).map_err(|e| {
        TrainError::Config {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    })
}

fn append_log(out: &Path, line: &serde_json::Value) -> Result<(), TrainError> {
    use std::io::Write;
    let path = out.join("train_log.jsonl");
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(io(&path))?;
    writeln!(file, "{line}").map_err(io(&path))
}

/// The training data of stage `stage`: the bootstrap sets, then the rollouts of rounds 1..=stage.
fn stage_data(
    config: &TrainConfig,
    out: &Path,
    stage: usize,
    tokenizer: &Tokenizer,
) -> Result<TrainingSet, TrainError> {
    let mut data = Dataset::default();
    let mut labels = Vec::new();
    let loop_labels = config
        .pilotloop
        .as_ref()
        .map_or(LabelSource::Expert, |p| p.labels);
    let mut add = |dir: &Path, source: LabelSource| -> Result<(), TrainError> {
        let part = open_dataset(dir, config)?;
        labels.extend(match source {
            LabelSource::Expert => part.expert.iter().copied(),
            LabelSource::Executed => part.executed.iter().copied(),
        });
        data.append(&part)?;
        Ok(())
    };
    for dir in &config.train {
        add(dir, config.labels)?;
    }
    for round in 1..=stage {
        add(&round_data_dir(out, round), loop_labels)?;
    }
    Ok(TrainingSet::with_labels(data, tokenizer, labels))
}

fn round_data_dir(out: &Path, round: usize) -> PathBuf {
    out.join(format!("round_{round}")).join("data")
}

fn stage_model_path(out: &Path, stage: usize) -> PathBuf {
    out.join(format!("model_stage{stage}.safetensors"))
}

/// The dataset folder `dir`, refused when the recipe's model reads depth and the folder has none.
fn open_dataset(dir: &Path, config: &TrainConfig) -> Result<Dataset, TrainError> {
    let data = Dataset::open(dir)?;
    if config.model.depth && !data.has_depth {
        return Err(TrainError::Config {
            path: dir.to_path_buf(),
            message: "recorded without depth, and the recipe's model reads it (`depth = true` in [model]): \
                      record the data again with `gaitgap dataset collect --depth`"
                .into(),
        });
    }
    // In u64: twice a hostile u32 would wrap in u32 and pass.
    if 2 * u64::from(config.shift) >= u64::from(data.image_size) {
        return Err(TrainError::Config {
            path: dir.to_path_buf(),
            message: format!(
                "frames of {} px, and the recipe shifts them by up to {} px (`shift`): keep `shift` under half \
                 the image size",
                data.image_size, config.shift
            ),
        });
    }
    Ok(data)
}

/// The vocabulary and image size from the bootstrap data.
fn model_config(config: &TrainConfig) -> Result<ModelConfig, TrainError> {
    let mut texts = Vec::new();
    let mut image: Option<(u32, f64)> = None;
    for dir in &config.train {
        let data = open_dataset(dir, config)?;
        match image {
            Some((size, _)) if size != data.image_size => {
                return Err(TrainError::Config {
                    path: dir.clone(),
                    message: format!(
                        "frames of {} px, the other training folders have {size} px",
                        data.image_size
                    ),
                })
            }
            _ => image = Some((data.image_size, data.hfov_deg)),
        }

        texts.extend(data.episodes.into_iter().map(|e| e.instruction));
    }
    let (image_size, hfov_deg) = image.unwrap_or((64, 90.0));
    let shape = &config.model;
    Ok(ModelConfig {
        image_size,
        hfov_deg,
        d_model: shape.d_model,
        layers: shape.layers,
        heads: shape.heads,
        mlp_ratio: shape.mlp_ratio,
        conv_channels: shape.conv_channels,
        max_instruction_tokens: shape.max_instruction_tokens,
        previous_action: shape.previous_action,
        step_buckets: shape.step_buckets,
        action_history: shape.action_history,
        pilot_feedback: shape.pilot_feedback,
        depth: shape.depth,
        vocab: vocabulary(&texts),
    })
}

/// The checkpoint after `adam_steps` steps: weights and AdamW's moments. Named by the step count, so the files
/// `state.json` points at are never the ones being written (a crash between the two writes loses nothing).
fn checkpoint_paths(out: &Path, adam_steps: u64) -> (PathBuf, PathBuf) {
    (
        out.join(format!("checkpoint-{adam_steps}.safetensors")),
        out.join(format!("checkpoint-{adam_steps}-adam.safetensors")),
    )
}

fn save_checkpoint(net: &LatentPilotNet, adam: &AdamW, out: &Path) -> Result<(), TrainError> {
    let (weights, moments) = checkpoint_paths(out, adam.steps());
    net.params().save(&weights)?;
    candle_core::safetensors::save(&adam.state(), &moments)?;
    Ok(())
}

/// Removes the checkpoints other than the one after `keep` steps.
fn remove_old_checkpoints(out: &Path, keep: u64) -> Result<(), TrainError> {
    let (weights, moments) = checkpoint_paths(out, keep);
    for entry in std::fs::read_dir(out).map_err(io(out))?.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with("checkpoint-") && path != weights && path != moments {
            std::fs::remove_file(&path).map_err(io(&path))?;
        }
    }
    Ok(())
}

fn evaluate_stage(
    paths: &ProjectPaths,
    config: &TrainConfig,
    model_path: &Path,
    out: &Path,
    stage: usize,
    workers: usize,
) -> Result<Option<StageEval>, TrainError> {
    let Some(spec) = &config.eval else {
        return Ok(None);
    };
    let model = Arc::new(LatentPilotModel::load(model_path)?);
    let run = out.join("eval").join(format!("stage_{stage}"));
    let eval_config = EvalConfig {
        policy: PolicyKind::Latentpilot,
        factory: Some(Arc::new(LatentPilotFactory::new(model))),
        limit: spec.limit,
        workers,
        ..EvalConfig::new(
            &spec.robot,
            ExecutionMode::Flash,
            spec.episodes.clone(),
            run.clone(),
        )
    };
    let summary = evaluate(paths, &eval_config, &mut |_| {})?;
    let ce = &summary.aggregate.vln_ce;
    Ok(Some(StageEval {
        episodes: summary.aggregate.episodes,
        sr: 100.0 * ce.sr.rate,
        sr_ci95: [100.0 * ce.sr.ci95.low, 100.0 * ce.sr.ci95.high],
        spl: 100.0 * ce.spl.mean,
        spl_ci95: ce.spl.ci95.map(|i| [100.0 * i.low, 100.0 * i.high]),
        ne_m: ce.ne_m.mean,
        ms_per_action: summary.results.policy_time.median_ms_per_action,
        run,
    }))
}

/// Runs (or resumes) the training described by `config` with `rounds` PilotLoop rounds.
pub fn run(
    paths: &ProjectPaths,
    config: &TrainConfig,
    rounds: usize,
    on_step: &mut dyn FnMut(&StepReport),
) -> Result<TrainReport, TrainError> {
    let started = Instant::now();
    if rounds > 0 && config.pilotloop.is_none() {
        return Err(TrainError::Config {
            path: config.out.clone(),
            message: "--pilotloop needs a [pilotloop] table in the configuration".into(),
        });
    }
    let out = &config.out;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let config_json = serde_json::to_string(config).map_err(|e| TrainError::Config {
        path: out.clone(),
        message: e.to_string(),
    })?;
    let config_sha256 = crate::scenegen::sha256_hex(config_json.as_bytes());
    let state_path = out.join("state.json");
    let mut state: RunState = match std::fs::read_to_string(&state_path) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| TrainError::Config {
            path: state_path.clone(),
            message: format!("unreadable training state ({e}); delete the folder to start again"),
        })?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => RunState {
            config_sha256: config_sha256.clone(),
            ..RunState::default()
        },
        Err(e) => return Err(io(&state_path)(e)),
    };
    if state.config_sha256 != config_sha256 {
        return Err(TrainError::Config {
            path: state_path,
            message: "this folder holds a run of a different configuration; give a new `out` (or delete the \
                      folder) to train this one"
                .into(),
        });
    }
    let model_config = model_config(config)?;
    let tokenizer = Tokenizer::new(&model_config.vocab, model_config.max_instruction_tokens);
    let net = LatentPilotNet::new(model_config, config.seed)?;
    let mut adam = AdamW::new(net.params().vars(), config.optimizer)?;
    let (weights, moments) = checkpoint_paths(out, state.adam_steps);
    if state.adam_steps > 0 {
        net.params().load(&weights)?;
        let tensors = candle_core::safetensors::load(&moments, &candle_core::Device::Cpu)?;
        adam.restore(&tensors, state.adam_steps, &moments)?;
    }
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let val = match &config.val {
        Some(dir) => Some(TrainingSet::new(
            open_dataset(dir, config)?,
            &tokenizer,
            LabelSource::Expert,
        )),
        None => None,
    };
    for stage in 0..=rounds {
        if stage < state.stages.len() {
            continue;
        }
        let stage_started = Instant::now();
        let mut rollouts = None;
        // The stage's epochs and learning rate: the bootstrap's, or a round's fine-tuning after its rollouts.
        let (epochs, stage_lr) = match (stage, &config.pilotloop) {
            (0, _) | (_, None) => (config.epochs, config.optimizer.lr),
            (_, Some(loop_config)) => {
                let data_dir = round_data_dir(out, stage);
                if !data_dir.join("dataset.json").is_file() {
                    // A rollout cut short left a partial folder: record it again from the start.
                    if data_dir.exists() {
                        std::fs::remove_dir_all(&data_dir).map_err(io(&data_dir))?;
                    }
                    let previous =
                        Arc::new(LatentPilotModel::load(&stage_model_path(out, stage - 1))?);
                    let camera = previous.camera();
                    let collect_config = CollectConfig {
                        image_size: camera.width,
                        hfov_deg: camera.hfov_deg,
                        depth: previous.net().config().depth,
                        scenes: loop_config.scenes.clone(),
                        driver: Driver::Takeover {
                            model: previous,
                            takeover_m: loop_config.takeover_m,
                            reference_paths: Arc::new(reference_paths(&loop_config.episodes)?),
                        },
                        limit: loop_config.limit,
                        max_actions: loop_config.max_actions,
                        workers,
                        successes_only: false,
                        ..CollectConfig::new(loop_config.episodes.clone(), data_dir.clone())
                    };
                    collect(paths, &collect_config, &mut |_| {})?;
                }
                let data = Dataset::open(&data_dir)?;
                let rows = data.rows().max(1) as f64;
                let taken = data.expert_drove.iter().filter(|&&d| d).count();
                let own_differs = data
                    .expert
                    .iter()
                    .zip(&data.executed)
                    .zip(&data.expert_drove)
                    .filter(|((e, x), drove)| !**drove && e != x)
                    .count();
                let successes = data.episodes.iter().filter(|e| e.success).count();
                let pca_path = out.join(format!("round_{stage}")).join("pilot_pca.png");
                let title = format!(
                    "Pilot Tokens, round {stage} rollouts of the stage {} model",
                    stage - 1
                );
                let pilot_spread = super::plots::pilot_pca(
                    &pca_path,
                    &data.pilot,
                    data.pilot_width,
                    &data.executed,
                    &title,
                )
                .ok();
                rollouts = Some(RolloutStats {
                    pilot_spread,
                    episodes: data.episodes.len(),
                    decisions: data.rows(),
                    takeover_share: taken as f64 / rows,
                    disagreement: own_differs as f64 / rows,
                    sr: 100.0 * successes as f64 / data.episodes.len().max(1) as f64,
                });
                (loop_config.epochs, loop_config.lr)
            }
        };
        adam.set_lr(stage_lr);
        let set = stage_data(config, out, stage, &tokenizer)?;
        let fit = FitSettings {
            out: out.clone(),
            seed: config.seed,
            stage: stage as u32,
            windows_per_batch: config.windows_per_batch,
            window: config.window,
            lambda: config.lambda,
            stop_weight: config.stop_weight,
            mirror: config.mirror,
            history_dropout: config.history_dropout,
            shift: config.shift,
            slot: config.slot,
            lr: stage_lr,
            lr_decay: config.lr_decay,
            epochs,
        };
        let mut last: Option<EpochStats> = None;
        for epoch in state.epochs_done..epochs {
            let stage_name = if stage == 0 {
                "bootstrap".to_string()
            } else {
                format!("round {stage}")
            };
            let stats = run_epoch(
                &net,
                &mut adam,
                &set,
                &fit,
                epoch,
                &mut |step, steps, a, p, s| {
                    on_step(&StepReport {
                        stage: stage_name.clone(),
                        epoch,
                        epochs,
                        step,
                        steps,
                        action_loss: a,
                        pilot_loss: p,
                        elapsed_s: s,
                    })
                },
            )?;
            let val_stats = match &val {
                Some(val) => Some(score(&net, val, &fit)?),
                None => None,
            };
            append_log(
                out,
                &serde_json::json!({
                    "stage": stage, "epoch": epoch, "decisions": set.rows(), "train": stats,
                    "val": val_stats, "adam_steps": adam.steps(),
                }),
            )?;
            save_checkpoint(&net, &adam, out)?;
            state.epochs_done = epoch + 1;
            state.adam_steps = adam.steps();
            write_json(&state_path, &state)?;
            remove_old_checkpoints(out, state.adam_steps)?;
            last = Some(stats);
        }
        let model_path = stage_model_path(out, stage);
        net.save(&model_path)?;
        let val_stats = match &val {
            Some(val) => Some(score(&net, val, &fit)?),
            None => None,
        };
        let eval = evaluate_stage(paths, config, &model_path, out, stage, workers)?;
        let last = match last {
            Some(last) => last,
            None => score(&net, &set, &fit)?,
        };
        state.stages.push(StageResult {
            stage,
            decisions: set.rows(),
            train_action_loss: last.action_loss,
            train_pilot_loss: last.pilot_loss,
            train_accuracy: last.accuracy,
            val_accuracy: val_stats.as_ref().map(|v| v.accuracy),
            val_action_loss: val_stats.as_ref().map(|v| v.action_loss),
            rollouts,
            eval,
            model: model_path,
            wall_s: stage_started.elapsed().as_secs_f64(),
        });
        state.epochs_done = 0;
        write_json(&state_path, &state)?;
    }
    let final_model = out.join("model.safetensors");
    let last_stage = state.stages.len().min(rounds + 1).saturating_sub(1);
    let source = stage_model_path(out, last_stage);
    std::fs::copy(&source, &final_model).map_err(io(&final_model))?;
    let config_source = crate::policy::latentpilot::model::config_path(&source);
    let config_target = crate::policy::latentpilot::model::config_path(&final_model);
    std::fs::copy(&config_source, &config_target).map_err(io(&config_target))?;
    let stages: Vec<StageResult> = state.stages.iter().take(rounds + 1).cloned().collect();
    write_json(&out.join("report.json"), &stages)?;
    if stages.len() > 1 && stages.iter().all(|s| s.eval.is_some()) {
        let curve = out.join("pilotloop.png");
        super::plots::pilotloop_curve(&curve, &stages).map_err(|e| TrainError::Config {
            path: curve.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(TrainReport {
        stages,
        model: final_model,
        parameters: net.params().count(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}
