//! `gaitgap dataset collect` and PilotLoop's rollouts: an evaluation whose policy records what it sees, then the
//! recordings written as a dataset folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use nalgebra::Point2;

use super::collector::{Driver, RecordingFactory, Sink};
use super::error::DatasetError;
use super::record::EpisodeEntry;
use super::shard::{DatasetIndex, DatasetWriter, FORMAT};
use crate::campaign::{resolve_scene, Progress};
use crate::control::ExecutionMode;
use crate::eval::{evaluate, EvalConfig, EvalSummary};
use crate::paths::ProjectPaths;
use crate::policy::PolicyKind;
use crate::robot::CameraConfig;

/// What to record.
#[derive(Clone, Debug)]
pub struct CollectConfig {
    /// Folder of the split's scenes: every episode's scene must resolve inside it (keeps splits apart).
    pub scenes: Option<PathBuf>,
    /// Episode file.
    pub episodes: PathBuf,
    /// Dataset folder to write (the evaluation's own run folder goes to `<out>/run`).
    pub out: PathBuf,
    /// Robot whose camera renders (default `h1`).
    pub robot: String,
    /// How actions are executed (default flash).
    pub exec: ExecutionMode,
    /// Side of the square frames [px] (default 64).
    pub image_size: u32,
    /// Horizontal field of view [deg] (default 90).
    pub hfov_deg: f64,
    /// Record each frame's depth too, as depth codes (default false; a rollout records it when its model reads
    /// depth).
    pub depth: bool,
    /// Who drives (default the oracle).
    pub driver: Driver,
    /// Only the first N episodes (default all).
    pub limit: Option<usize>,
    /// Parallel sims (default 1).
    pub workers: usize,
    /// Action cap per episode (default 500).
    pub max_actions: usize,
    /// Keep only episodes the driver finished inside the success radius (default true for the oracle: a failed
    /// expert demonstration teaches the wrong thing; false for rollouts, whose recoveries are the point).
    pub successes_only: bool,
}

impl CollectConfig {
    /// Oracle demonstrations of `episodes` into `out` with the defaults above.
    pub fn new(episodes: PathBuf, out: PathBuf) -> CollectConfig {
        CollectConfig {
            scenes: None,
            episodes,
            out,
            robot: "h1".into(),
            exec: ExecutionMode::Flash,
            image_size: 64,
            hfov_deg: 90.0,
            depth: false,
            driver: Driver::Oracle,
            limit: None,
            workers: 1,
            max_actions: 500,
            successes_only: true,
        }
    }
}

/// A finished recording.
#[derive(Debug)]
pub struct Collected {
    /// `dataset.json` as written.
    pub index: DatasetIndex,
    /// The driver's evaluation (its metrics are the driver's own score on these episodes).
    pub eval: EvalSummary,
}

/// Each episode's reference path (x, y) by id: PilotLoop's takeover rule measures the distance to it.
pub fn reference_paths(
    episodes: &Path,
) -> Result<BTreeMap<String, Vec<Point2<f64>>>, DatasetError> {
    let loaded = crate::episodes::load(episodes).map_err(|e| DatasetError::Invalid {
        path: episodes.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(loaded
        .episodes
        .iter()
        .map(|e| {
            let path = e
                .reference_path()
                .iter()
                .map(|p| Point2::new(p.x, p.y))
                .collect();
            (e.id().to_string(), path)
        })
        .collect())
}

fn check_scenes(
    paths: &ProjectPaths,
    config: &CollectConfig,
    loaded: &crate::episodes::LoadedEpisodes,
) -> Result<(), DatasetError> {
    let Some(dir) = &config.scenes else {
        return Ok(());
    };
    let canonical = dir.canonicalize().map_err(|source| DatasetError::Io {
        path: dir.clone(),
        source,
    })?;
    let episodes_dir = config
        .episodes
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    for episode in &loaded.episodes {
        let scene = resolve_scene(episode.scene_id(), dir, &episodes_dir)
            .or_else(|_| resolve_scene(episode.scene_id(), &paths.scenes_dir(), &episodes_dir))
            .map_err(|e| DatasetError::Collect(e.to_string()))?;
        let inside = scene
            .canonicalize()
            .is_ok_and(|s| s.starts_with(&canonical));
        if !inside {
            return Err(DatasetError::Collect(format!(
                "episode {}: its scene {} is not in --scenes {}; a split's episodes must all come from its \
                 own scenes",
                episode.id(),
                scene.display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

/// Runs the driver on the episodes and writes what it saw as a dataset in `config.out`.
pub fn collect(
    paths: &ProjectPaths,
    config: &CollectConfig,
    on_progress: &mut dyn FnMut(&Progress),
) -> Result<Collected, DatasetError> {
    let loaded = crate::episodes::load(&config.episodes).map_err(|e| DatasetError::Invalid {
        path: config.episodes.clone(),
        message: e.to_string(),
    })?;
    check_scenes(paths, config, &loaded)?;
    let instructions: BTreeMap<&str, String> = loaded
        .episodes
        .iter()
        .map(|e| (e.id(), e.instruction_text().to_string()))
        .collect();
    let camera = CameraConfig {
        width: config.image_size,
        height: config.image_size,
        hfov_deg: config.hfov_deg,
        ..CameraConfig::default()
    };
    if let Driver::Takeover { model, .. } = &config.driver {
        let seen = model.camera();
        if model.net().config().depth && !config.depth {
            return Err(DatasetError::Collect(
                "the rolled-out model reads depth; record its rollouts with depth".into(),
            ));
        }
        if (seen.width, seen.hfov_deg) != (config.image_size, config.hfov_deg) {
            return Err(DatasetError::Collect(format!(
                "the rolled-out model sees {} px at {}°; record its rollouts with the same camera, not {} px at {}°",
                seen.width, seen.hfov_deg, config.image_size, config.hfov_deg
            )));
        }
    }
    camera
        .validate()
        .map_err(|e| DatasetError::Collect(format!("--image-size / --hfov: {e}")))?;
    let index = DatasetIndex {
        format: FORMAT.into(),
        image_size: config.image_size,
        hfov_deg: config.hfov_deg,
        robot: config.robot.clone(),
        exec: config.exec.as_str().to_string(),
        episodes_file: config.episodes.to_string_lossy().into_owned(),
        driver: match &config.driver {
            Driver::Oracle => "oracle".into(),
            Driver::Takeover { .. } => "latentpilot+takeover".into(),
        },
        decisions: 0,
        depth: config.depth,
        pilot_width: match &config.driver {
            Driver::Oracle => 0,
            Driver::Takeover { model, .. } => model.net().config().d_model,
        },
        episodes: Vec::new(),
    };
    // Refuses an existing dataset before anything runs.
    let mut writer = DatasetWriter::create(&config.out, index)?;
    let sink: Sink = Arc::new(Mutex::new(BTreeMap::new()));
    let factory = RecordingFactory::new(
        config.driver.clone(),
        camera,
        config.depth,
        Arc::clone(&sink),
    );
    let eval_config = EvalConfig {
        policy: PolicyKind::Oracle,
        factory: Some(Arc::new(factory)),
        limit: config.limit,
        max_actions: config.max_actions,
        workers: config.workers.max(1),
        ..EvalConfig::new(
            &config.robot,
            config.exec,
            config.episodes.clone(),
            config.out.join("run"),
        )
    };
    let eval = evaluate(paths, &eval_config, on_progress)?;
    let records = crate::campaign::run_dir::read_resume_log(&config.out.join("run"))
        .map_err(|e| DatasetError::Collect(format!("reading the collection run's results: {e}")))?;
    let mut buffers = std::mem::take(
        &mut *sink
            .lock()
            .map_err(|_| DatasetError::Collect("the recording sink was poisoned".into()))?,
    );
    let mut sorted: Vec<_> = records.iter().collect();
    sorted.sort_by_key(|r| r.episode_index);
    for record in sorted {
        let finished = &record.episode;
        let Some(metrics) = finished.metrics() else {
            continue; // An error: its recording may be partial.
        };
        let success = metrics.vln_ce.success;
        if config.successes_only && !success {
            continue;
        }
        let Some(buffer) = buffers.remove(&finished.episode_id) else {
            // Kept from an earlier run into the same folder: its frames are not in memory.
            continue;
        };
        if buffer.decisions.is_empty() {
            continue;
        }
        let episode = EpisodeEntry {
            episode_id: finished.episode_id.clone(),
            scene_id: finished.scene_id.clone(),
            instruction: instructions
                .get(finished.episode_id.as_str())
                .cloned()
                .unwrap_or_default(),
            shard: String::new(),
            first_row: 0,
            decisions: 0,
            success,
        };
        writer.add_episode(episode, buffer.decisions)?;
    }
    let index = writer.finish()?;
    if index.episodes.is_empty() {
        return Err(DatasetError::Collect(format!(
            "no episode was recorded (see {}/run/episodes.csv for why)",
            config.out.display()
        )));
    }
    Ok(Collected { index, eval })
}
