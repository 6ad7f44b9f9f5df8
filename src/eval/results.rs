//! An evaluation's output folder: `config.json` (what was run), `episodes.jsonl` (one finished episode per line,
//! appended and flushed as each ends — the resume log), `episodes.csv` (the same, one row per episode) and
//! `results.json` (configuration, versions, aggregate metrics of both variants, timings).
//!
//! Re-running into the same folder keeps every finished episode; a folder holding another configuration is refused.

use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::metrics::{Aggregate, EpisodeMetrics};

/// A results-folder failure.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// A file in the folder is not what gaitgap wrote.
    #[error("{path}: line {line}: {message}; move the folder away to start afresh")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The folder holds results of another configuration.
    #[error("{dir} holds results of another configuration ({difference}); use another --out or delete it")]
    OtherConfiguration {
        /// The folder.
        dir: PathBuf,
        /// First differing key.
        difference: String,
    },
}

/// The first top-level key whose value differs between two configurations, as "`key` was OLD, now NEW".
pub fn first_difference(old: &serde_json::Value, new: &serde_json::Value) -> String {
    old.as_object()
        .and_then(|o| {
            o.iter()
                .find(|(k, v)| new.get(k.as_str()) != Some(v))
                .map(|(k, v)| {
                    format!(
                        "`{k}` was {v}, now {}",
                        new.get(k.as_str()).cloned().unwrap_or_default()
                    )
                })
        })
        .unwrap_or_else(|| "configuration".into())
}

/// What defines an evaluation; a folder holds results of exactly one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Robot.
    pub robot: String,
    /// Execution mode.
    pub exec: String,
    /// Policy.
    pub policy: String,
    /// Episode file (as given).
    pub episodes: String,
    /// Seed of random policies and noise.
    pub seed: u64,
    /// Success radius [m].
    pub success_distance_m: f64,
    /// Action cap.
    pub max_actions: usize,
}

/// One finished episode, as a CSV row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Episode id.
    pub episode_id: String,
    /// Trajectory id.
    pub trajectory_id: String,
    /// Scene id.
    pub scene_id: String,
    /// `stop`, `max_steps`, `fall`, `stuck` or `error`.
    pub termination: String,
    /// The termination with its measured values (or the error text).
    pub termination_detail: String,
    /// Actions taken.
    pub actions: usize,
    /// Control ticks simulated.
    pub control_ticks: usize,
    /// Sim time [s].
    pub sim_time_s: f64,
    /// Wall time [s].
    pub wall_time_s: f64,
    /// MuJoCo version the sim reported (empty if the sim never started).
    #[serde(default)]
    pub mujoco_version: String,
}

/// A finished episode: its row and its metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinishedEpisode {
    /// Identification and timings.
    pub row: EpisodeRow,
    /// Both metric variants.
    pub metrics: EpisodeMetrics,
}

/// The results folder of one evaluation.
#[derive(Debug)]
pub struct ResultsDir {
    dir: PathBuf,
    finished: Vec<FinishedEpisode>,
    log: File,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResultsError + '_ {
    move |source| ResultsError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl ResultsDir {
    /// Opens (or creates) `dir` for `config`, loading the episodes already finished there.
    pub fn open(dir: &Path, config: &RunConfig) -> Result<ResultsDir, ResultsError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let config_path = dir.join("config.json");
        if config_path.exists() {
            let text = std::fs::read_to_string(&config_path).map_err(io(&config_path))?;
            let existing: RunConfig =
                serde_json::from_str(&text).map_err(|e| ResultsError::Corrupt {
                    path: config_path.clone(),
                    line: e.line(),
                    message: e.to_string(),
                })?;
            if existing != *config {
                let old = serde_json::to_value(&existing).unwrap_or_default();
                let new = serde_json::to_value(config).unwrap_or_default();
                let difference = first_difference(&old, &new);
                return Err(ResultsError::OtherConfiguration {
                    dir: dir.to_path_buf(),
                    difference,
                });
            }
        } else {
            let text = serde_json::to_string_pretty(config).unwrap_or_default();
            std::fs::write(&config_path, text + "\n").map_err(io(&config_path))?;
        }
        let log_path = dir.join("episodes.jsonl");
        let mut finished = Vec::new();
        if log_path.exists() {
            let file = File::open(&log_path).map_err(io(&log_path))?;
            for (i, line) in BufReader::new(file).lines().enumerate() {
                let line = line.map_err(io(&log_path))?;
                if line.trim().is_empty() {
                    continue;
                }
                match serde_json::from_str::<FinishedEpisode>(&line) {
                    Ok(episode) => finished.push(episode),
                    // A run killed mid-write leaves a partial last line: that episode simply runs again.
                    Err(_) if line_is_last(&log_path, i) => {}
                    Err(e) => {
                        return Err(ResultsError::Corrupt {
                            path: log_path.clone(),
                            line: i + 1,
                            message: e.to_string(),
                        })
                    }
                }
            }
        }
        let log = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(io(&log_path))?;
        let mut results = ResultsDir {
            dir: dir.to_path_buf(),
            finished,
            log,
        };
        // Rewrite the log without a torn last line.
        results.rewrite_log()?;
        Ok(results)
    }

    fn rewrite_log(&mut self) -> Result<(), ResultsError> {
        let path = self.dir.join("episodes.jsonl");
        let tmp = self.dir.join("episodes.jsonl.tmp");
        let mut text = String::new();
        for episode in &self.finished {
            text.push_str(&serde_json::to_string(episode).unwrap_or_default());
            text.push('\n');
        }
        std::fs::write(&tmp, text).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))?;
        self.log = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io(&path))?;
        Ok(())
    }

    /// Ids of the episodes already finished.
    pub fn finished_ids(&self) -> BTreeSet<String> {
        self.finished
            .iter()
            .map(|e| e.row.episode_id.clone())
            .collect()
    }

    /// Finished episodes, in the order they finished.
    pub fn finished(&self) -> &[FinishedEpisode] {
        &self.finished
    }

    /// Records a finished episode durably (appended and flushed before this returns).
    pub fn record(&mut self, episode: FinishedEpisode) -> Result<(), ResultsError> {
        let path = self.dir.join("episodes.jsonl");
        let mut line = serde_json::to_string(&episode).unwrap_or_default();
        line.push('\n');
        self.log.write_all(line.as_bytes()).map_err(io(&path))?;
        self.log.sync_data().map_err(io(&path))?;
        self.finished.push(episode);
        Ok(())
    }

    /// Writes `episodes.csv` (sorted by episode id order of `order`) and `results.json`.
    pub fn write_reports(
        &self,
        order: &[String],
        summary: &serde_json::Value,
    ) -> Result<Aggregate, ResultsError> {
        let mut episodes: Vec<&FinishedEpisode> = self.finished.iter().collect();
        let rank = |id: &str| order.iter().position(|o| o == id).unwrap_or(usize::MAX);
        episodes.sort_by_key(|e| rank(&e.row.episode_id));
        let csv_path = self.dir.join("episodes.csv");
        let mut csv = String::from(CSV_HEADER);
        csv.push('\n');
        for e in &episodes {
            csv.push_str(&csv_row(e));
            csv.push('\n');
        }
        write_atomically(&csv_path, csv.as_bytes())?;
        let metrics: Vec<EpisodeMetrics> = episodes.iter().map(|e| e.metrics.clone()).collect();
        let aggregate = Aggregate::from_episodes(&metrics);
        let mut results = summary.clone();
        if let Some(object) = results.as_object_mut() {
            object.insert(
                "aggregate".into(),
                serde_json::to_value(&aggregate).unwrap_or_default(),
            );
        }
        let results_path = self.dir.join("results.json");
        let text = serde_json::to_string_pretty(&results).unwrap_or_default() + "\n";
        write_atomically(&results_path, text.as_bytes())?;
        Ok(aggregate)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

fn line_is_last(path: &Path, index: usize) -> bool {
    std::fs::read_to_string(path)
        .map(|t| t.lines().filter(|l| !l.trim().is_empty()).count() == index + 1)
        .unwrap_or(false)
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ResultsError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Columns of `episodes.csv`. `vlnce_*` are the VLN-CE / habitat definitions, `vlnpe_*` VLN-PE's.
pub const CSV_HEADER: &str = "episode_id,trajectory_id,scene_id,termination,termination_detail,actions,control_ticks,\
vlnce_ne_m,vlnce_success,vlnce_oracle_success,vlnce_spl,vlnce_ndtw,vlnce_sdtw,vlnce_tl_m,\
vlnpe_ne_m,vlnpe_success,vlnpe_oracle_success,vlnpe_spl,vlnpe_ndtw,vlnpe_tl_m,fall,stuck,sim_time_s,wall_time_s";

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn csv_row(e: &FinishedEpisode) -> String {
    let ce = &e.metrics.vln_ce;
    let pe = &e.metrics.vln_pe;
    let r = &e.row;
    let b = |v: bool| if v { "1" } else { "0" };
    [
        csv_field(&r.episode_id),
        csv_field(&r.trajectory_id),
        csv_field(&r.scene_id),
        r.termination.clone(),
        csv_field(&r.termination_detail),
        r.actions.to_string(),
        r.control_ticks.to_string(),
        ce.ne_m.map(|v| format!("{v:.4}")).unwrap_or_default(),
        b(ce.success).into(),
        b(ce.oracle_success).into(),
        format!("{:.4}", ce.spl),
        format!("{:.4}", ce.ndtw),
        format!("{:.4}", ce.sdtw),
        format!("{:.4}", ce.tl_m),
        format!("{:.4}", pe.ne_m),
        b(pe.success).into(),
        b(pe.oracle_success).into(),
        format!("{:.4}", pe.spl),
        format!("{:.4}", pe.ndtw),
        format!("{:.4}", pe.tl_m),
        b(r.termination == "fall").into(),
        b(r.termination == "stuck").into(),
        format!("{:.3}", r.sim_time_s),
        format!("{:.3}", r.wall_time_s),
    ]
    .join(",")
}
