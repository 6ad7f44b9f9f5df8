//! A sweep's output folder:
//!
//! - `sweep.json`: the configuration (a folder holds one sweep; another configuration is refused),
//! - `cells/<cell_id>/episodes.jsonl`: the resume log, one finished episode per line, appended and flushed as each
//!   ends, written by one thread only (the coordinator), so parallel workers never interleave lines,
//! - `cells.csv`: one row per cell, SR/FR/StR/OS with 95 % Wilson intervals and NE/SPL/nDTW with 95 % t intervals,
//!   only numbers that the configuration determines (no timings), so two runs of one configuration give the same file,
//! - `results.json`: configuration, versions, every metric of both variants per cell ([`Aggregate`]), and this run's
//!   timings.
//!
//! Results never depend on worker count or order: episodes are sorted by (episode index, seed) before aggregating.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::grid::Cell;
use crate::eval::{FinishedEpisode, ResultsError};
use crate::metrics::{Aggregate, EpisodeMetrics, Interval, MeanSummary, RateSummary};

/// One finished episode of one cell with one seed: a line of the resume log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepEpisode {
    /// The cell.
    pub cell_id: String,
    /// Index of the episode in its file.
    pub episode_index: usize,
    /// Noise seed.
    pub seed: u64,
    /// Runs it took: 1, or 2 when the first sim died and the episode was retried on a fresh one.
    pub attempts: u32,
    /// Why it was retried (the first attempt's error), if it was.
    #[serde(default)]
    pub retried_because: Option<String>,
    /// The episode's row and metrics.
    pub episode: FinishedEpisode,
}

impl SweepEpisode {
    /// Key of the resume log: (cell, episode id, seed).
    pub fn key(&self) -> (String, String, u64) {
        (
            self.cell_id.clone(),
            self.episode.row.episode_id.clone(),
            self.seed,
        )
    }
}

/// One cell's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellSummary {
    /// Cell id.
    pub id: String,
    /// Robot.
    pub robot: String,
    /// Swept values by parameter name.
    pub values: BTreeMap<String, f64>,
    /// Episodes × seeds finished.
    pub runs: usize,
    /// Of which ended as `error`.
    pub errors: usize,
    /// Of which needed a retry on a fresh sim.
    pub retried: usize,
    /// Every metric of both variants, with 95 % intervals.
    pub aggregate: Aggregate,
}

/// The output folder of one sweep.
#[derive(Debug)]
pub struct SweepDir {
    dir: PathBuf,
    finished: Vec<SweepEpisode>,
    logs: BTreeMap<String, File>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResultsError + '_ {
    move |source| ResultsError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ResultsError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Reads a resume log, dropping a torn last line (a run killed mid-write); any other bad line is an error.
fn read_log(path: &Path) -> Result<Vec<SweepEpisode>, ResultsError> {
    let file = File::open(path).map_err(io(path))?;
    let lines: Vec<String> = BufReader::new(file)
        .lines()
        .collect::<Result<_, _>>()
        .map_err(io(path))?;
    let last = lines.iter().rposition(|l| !l.trim().is_empty());
    let mut episodes = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<SweepEpisode>(line) {
            Ok(episode) => episodes.push(episode),
            Err(_) if Some(i) == last => {}
            Err(e) => {
                return Err(ResultsError::Corrupt {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message: e.to_string(),
                })
            }
        }
    }
    Ok(episodes)
}

impl SweepDir {
    /// Opens (or creates) `dir` for the sweep whose configuration is `identity`, loading the episodes finished there.
    pub fn open(
        dir: &Path,
        identity: &serde_json::Value,
        cells: &[Cell],
    ) -> Result<SweepDir, ResultsError> {
        std::fs::create_dir_all(dir.join("cells")).map_err(io(dir))?;
        let config_path = dir.join("sweep.json");
        if config_path.exists() {
            let text = std::fs::read_to_string(&config_path).map_err(io(&config_path))?;
            let existing: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| ResultsError::Corrupt {
                    path: config_path.clone(),
                    line: e.line(),
                    message: e.to_string(),
                })?;
            if existing != *identity {
                let difference = crate::eval::results::first_difference(&existing, identity);
                return Err(ResultsError::OtherConfiguration {
                    dir: dir.to_path_buf(),
                    difference,
                });
            }
        } else {
            let text = serde_json::to_string_pretty(identity).unwrap_or_default() + "\n";
            write_atomically(&config_path, text.as_bytes())?;
        }
        let mut finished = Vec::new();
        let mut logs = BTreeMap::new();
        for cell in cells {
            let cell_dir = dir.join("cells").join(&cell.id);
            std::fs::create_dir_all(&cell_dir).map_err(io(&cell_dir))?;
            let path = cell_dir.join("episodes.jsonl");
            let mut kept = if path.exists() {
                read_log(&path)?
            } else {
                Vec::new()
            };
            kept.retain(|e| e.cell_id == cell.id);
            // Rewrite without a torn line before appending to it.
            let mut text = String::new();
            for e in &kept {
                text.push_str(&serde_json::to_string(e).unwrap_or_default());
                text.push('\n');
            }
            write_atomically(&path, text.as_bytes())?;
            let log = OpenOptions::new()
                .append(true)
                .open(&path)
                .map_err(io(&path))?;
            logs.insert(cell.id.clone(), log);
            finished.extend(kept);
        }
        Ok(SweepDir {
            dir: dir.to_path_buf(),
            finished,
            logs,
        })
    }

    /// Keys (cell, episode id, seed) already finished.
    pub fn finished_keys(&self) -> BTreeSet<(String, String, u64)> {
        self.finished.iter().map(SweepEpisode::key).collect()
    }

    /// Every finished episode.
    pub fn finished(&self) -> &[SweepEpisode] {
        &self.finished
    }

    /// Records a finished episode durably (appended and flushed before this returns).
    pub fn record(&mut self, episode: SweepEpisode) -> Result<(), ResultsError> {
        let path = self
            .dir
            .join("cells")
            .join(&episode.cell_id)
            .join("episodes.jsonl");
        let log = match self.logs.get_mut(&episode.cell_id) {
            Some(log) => log,
            None => {
                return Err(ResultsError::Corrupt {
                    path,
                    line: 0,
                    message: format!("no cell `{}` in this sweep", episode.cell_id),
                })
            }
        };
        let mut line = serde_json::to_string(&episode).unwrap_or_default();
        line.push('\n');
        log.write_all(line.as_bytes()).map_err(io(&path))?;
        log.sync_data().map_err(io(&path))?;
        self.finished.push(episode);
        Ok(())
    }

    /// Aggregates every cell over the episodes in `wanted` (ids) and the configured seeds.
    pub fn summarise(
        &self,
        cells: &[Cell],
        wanted: &BTreeSet<String>,
        seeds: &[u64],
    ) -> Vec<CellSummary> {
        cells
            .iter()
            .map(|cell| {
                let mut episodes: Vec<&SweepEpisode> = self
                    .finished
                    .iter()
                    .filter(|e| {
                        e.cell_id == cell.id
                            && wanted.contains(&e.episode.row.episode_id)
                            && seeds.contains(&e.seed)
                    })
                    .collect();
                episodes.sort_by_key(|e| (e.episode_index, e.seed));
                let metrics: Vec<EpisodeMetrics> =
                    episodes.iter().map(|e| e.episode.metrics.clone()).collect();
                CellSummary {
                    id: cell.id.clone(),
                    robot: cell.robot.clone(),
                    values: cell.values.clone(),
                    runs: episodes.len(),
                    errors: episodes
                        .iter()
                        .filter(|e| e.episode.row.termination == "error")
                        .count(),
                    retried: episodes.iter().filter(|e| e.attempts > 1).count(),
                    aggregate: Aggregate::from_episodes(&metrics),
                }
            })
            .collect()
    }

    /// Writes `cells.csv` and `results.json` (`summary` plus the cells).
    pub fn write_reports(
        &self,
        parameters: &[String],
        cells: &[CellSummary],
        summary: &serde_json::Value,
    ) -> Result<(), ResultsError> {
        let csv_path = self.dir.join("cells.csv");
        write_atomically(&csv_path, cells_csv(parameters, cells).as_bytes())?;
        let mut results = summary.clone();
        if let Some(object) = results.as_object_mut() {
            object.insert(
                "cells".into(),
                serde_json::to_value(cells).unwrap_or_default(),
            );
        }
        let path = self.dir.join("results.json");
        let text = serde_json::to_string_pretty(&results).unwrap_or_default() + "\n";
        write_atomically(&path, text.as_bytes())
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

fn rate(r: &RateSummary) -> [String; 3] {
    [r.rate, r.ci95.low, r.ci95.high].map(|v| format!("{v:.4}"))
}

fn mean(m: &MeanSummary) -> [String; 3] {
    let (low, high) = m
        .ci95
        .map(|Interval { low, high }| (format!("{low:.4}"), format!("{high:.4}")))
        .unwrap_or_default();
    [format!("{:.4}", m.mean), low, high]
}

/// `cells.csv`: identification, counts, then each metric with its 95 % interval (`_low`, `_high`).
pub fn cells_csv(parameters: &[String], cells: &[CellSummary]) -> String {
    let metrics = [
        "sr",
        "fr",
        "str",
        "os",
        "ne_m",
        "spl",
        "ndtw",
        "vlnce_sr",
        "vlnce_spl",
        "vlnce_ne_m",
    ];
    let mut header = vec!["cell_id".to_string(), "robot".to_string()];
    header.extend(parameters.iter().cloned());
    header.extend(["runs", "errors", "retried"].map(String::from));
    for m in metrics {
        header.extend([m.to_string(), format!("{m}_low"), format!("{m}_high")]);
    }
    let mut text = header.join(",") + "\n";
    for c in cells {
        let a = &c.aggregate;
        let mut row = vec![c.id.clone(), c.robot.clone()];
        row.extend(
            parameters
                .iter()
                .map(|p| c.values.get(p).map(|v| v.to_string()).unwrap_or_default()),
        );
        row.extend([c.runs, c.errors, c.retried].map(|v| v.to_string()));
        for cols in [
            rate(&a.vln_pe.sr),
            rate(&a.fall_rate),
            rate(&a.stuck_rate),
            rate(&a.vln_pe.os),
            mean(&a.vln_pe.ne_m),
            mean(&a.vln_pe.spl),
            mean(&a.vln_pe.ndtw),
            rate(&a.vln_ce.sr),
            mean(&a.vln_ce.spl),
            mean(&a.vln_ce.ne_m),
        ] {
            row.extend(cols);
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}
