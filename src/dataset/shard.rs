//! The dataset folder: `dataset.json` (what was recorded, one entry per episode) and `shard_NNNN.safetensors`
//! (the decisions, column by column), readable by any safetensors reader (`safetensors.numpy.load_file`).
//!
//! A shard's tensors, N decisions each: `rgb` u8 [N, S, S, 3], `step` u32 [N], `pose` f32 [N, 3] (x, y,
//! heading), `expert` u8 [N], `executed` u8 [N], `expert_drove` u8 [N] (0/1), for rollouts `pilot` f32 [N, d], and
//! when recorded with depth `depth` u8 [N, S, S] (depth codes: 4 cm steps, 255 at 10.2 m and beyond).
//! `dataset.json` is written last, atomically: a folder without it is an unfinished recording.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::error::DatasetError;
use super::record::{DecisionRecord, EpisodeEntry};

/// The format tag in `dataset.json`.
pub const FORMAT: &str = "gaitgap-vln-dataset/1";
/// Decisions per shard before a new one starts (≈ 60 MB of 64 px frames).
pub const SHARD_DECISIONS: usize = 5000;

/// `dataset.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetIndex {
    /// [`FORMAT`].
    pub format: String,
    /// Side of the square frames [px].
    pub image_size: u32,
    /// Horizontal field of view of the frames [deg].
    pub hfov_deg: f64,
    /// Robot whose camera rendered them, and how actions were executed.
    pub robot: String,
    /// Execution mode (`flash`, `closed-loop`, `vlnpe`).
    pub exec: String,
    /// Episode file the episodes came from.
    pub episodes_file: String,
    /// Who drove: `oracle` (imitation data) or `latentpilot+takeover` (a PilotLoop rollout).
    pub driver: String,
    /// Total decisions.
    pub decisions: usize,
    /// Frames carry depth codes (a `depth` tensor per shard). Written only when true, so older datasets read
    /// false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub depth: bool,
    /// Width of the recorded Pilot Tokens (0: none recorded).
    pub pilot_width: usize,
    /// Recorded episodes, in episode-file order.
    pub episodes: Vec<EpisodeEntry>,
}

/// Writes a dataset folder.
pub struct DatasetWriter {
    dir: PathBuf,
    index: DatasetIndex,
    pending: Vec<DecisionRecord>,
    shard_number: usize,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DatasetError + '_ {
    move |source| DatasetError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl DatasetWriter {
    /// Starts writing into `dir` (created; a `dataset.json` already there is refused, so nothing is overwritten).
    pub fn create(dir: &Path, index: DatasetIndex) -> Result<DatasetWriter, DatasetError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let existing = dir.join("dataset.json");
        if existing.exists() {
            return Err(DatasetError::Invalid {
                path: existing,
                message: "a dataset is already recorded here; give a new --out folder".into(),
            });
        }
        Ok(DatasetWriter {
            dir: dir.to_path_buf(),
            index,
            pending: Vec::new(),
            shard_number: 0,
        })
    }

    /// Adds one episode's decisions (in order).
    pub fn add_episode(
        &mut self,
        mut entry: EpisodeEntry,
        decisions: Vec<DecisionRecord>,
    ) -> Result<(), DatasetError> {
        let side = self.index.image_size as usize;
        if let Some(bad) = decisions.iter().find(|d| d.rgb.len() != side * side * 3) {
            return Err(DatasetError::Collect(format!(
                "episode {}: a frame of {} bytes, expected {side}x{side}x3",
                entry.episode_id,
                bad.rgb.len()
            )));
        }
        let depth_len = if self.index.depth { side * side } else { 0 };
        if let Some(bad) = decisions.iter().find(|d| d.depth.len() != depth_len) {
            return Err(DatasetError::Collect(format!(
                "episode {}: {} depth codes, expected {depth_len}",
                entry.episode_id,
                bad.depth.len()
            )));
        }
        if let Some(bad) = decisions
            .iter()
            .find(|d| d.pilot.len() != self.index.pilot_width)
        {
            return Err(DatasetError::Collect(format!(
                "episode {}: a Pilot Token of {} values, expected {}",
                entry.episode_id,
                bad.pilot.len(),
                self.index.pilot_width
            )));
        }
        entry.shard = shard_name(self.shard_number);
        entry.first_row = self.pending.len();
        entry.decisions = decisions.len();
        self.index.decisions += decisions.len();
        self.index.episodes.push(entry);
        self.pending.extend(decisions);
        if self.pending.len() >= SHARD_DECISIONS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), DatasetError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let path = self.dir.join(shard_name(self.shard_number));
        let rows = std::mem::take(&mut self.pending);
        write_shard(
            &path,
            &rows,
            self.index.image_size as usize,
            self.index.pilot_width,
            self.index.depth,
        )?;
        self.shard_number += 1;
        Ok(())
    }

    /// Writes the last shard and `dataset.json`; returns the index.
    pub fn finish(mut self) -> Result<DatasetIndex, DatasetError> {
        self.flush()?;
        let path = self.dir.join("dataset.json");
        let text = serde_json::to_string_pretty(&self.index)
            .map_err(|e| DatasetError::Collect(format!("dataset.json not serialisable: {e}")))?;
        crate::campaign::run_dir::write_atomically(&path, text.as_bytes()).map_err(|e| {
            DatasetError::Invalid {
                path: path.clone(),
                message: e.to_string(),
            }
        })?;
        Ok(self.index)
    }
}

fn shard_name(number: usize) -> String {
    format!("shard_{number:04}.safetensors")
}

fn tensor_error(path: &Path) -> impl Fn(candle_core::Error) -> DatasetError + '_ {
    move |e| DatasetError::Invalid {
        path: path.to_path_buf(),
        message: format!("shard tensor: {e}"),
    }
}

fn write_shard(
    path: &Path,
    rows: &[DecisionRecord],
    side: usize,
    pilot_width: usize,
    depth: bool,
) -> Result<(), DatasetError> {
    let n = rows.len();
    let err = tensor_error(path);
    let cpu = &Device::Cpu;
    let rgb: Vec<u8> = rows.iter().flat_map(|r| r.rgb.iter().copied()).collect();
    let mut tensors: HashMap<String, Tensor> = HashMap::new();
    tensors.insert(
        "rgb".into(),
        Tensor::from_vec(rgb, (n, side, side, 3), cpu).map_err(&err)?,
    );
    tensors.insert(
        "step".into(),
        Tensor::from_vec(rows.iter().map(|r| r.step).collect::<Vec<_>>(), n, cpu).map_err(&err)?,
    );
    let pose: Vec<f32> = rows.iter().flat_map(|r| r.pose).collect();
    tensors.insert(
        "pose".into(),
        Tensor::from_vec(pose, (n, 3), cpu).map_err(&err)?,
    );
    for (name, column) in [
        ("expert", rows.iter().map(|r| r.expert).collect::<Vec<u8>>()),
        ("executed", rows.iter().map(|r| r.executed).collect()),
        (
            "expert_drove",
            rows.iter().map(|r| u8::from(r.expert_drove)).collect(),
        ),
    ] {
        tensors.insert(name.into(), Tensor::from_vec(column, n, cpu).map_err(&err)?);
    }
    if depth {
        let codes: Vec<u8> = rows.iter().flat_map(|r| r.depth.iter().copied()).collect();
        tensors.insert(
            "depth".into(),
            Tensor::from_vec(codes, (n, side, side), cpu).map_err(&err)?,
        );
    }
    if pilot_width > 0 {
        let pilot: Vec<f32> = rows.iter().flat_map(|r| r.pilot.iter().copied()).collect();
        tensors.insert(
            "pilot".into(),
            Tensor::from_vec(pilot, (n, pilot_width), cpu).map_err(&err)?,
        );
    }
    // Written beside and renamed: a crash never leaves a half shard under the final name.
    let partial = path.with_extension("safetensors.partial");
    candle_core::safetensors::save(&tensors, &partial).map_err(|e| match e {
        candle_core::Error::Io(source) => DatasetError::Io {
            path: partial.clone(),
            source,
        },
        other => err(other),
    })?;
    std::fs::rename(&partial, path).map_err(io(path))
}

/// A dataset in memory: the decisions of every episode, in rows.
#[derive(Clone, Debug, Default)]
pub struct Dataset {
    /// Side of the square frames [px].
    pub image_size: u32,
    /// Horizontal field of view [deg].
    pub hfov_deg: f64,
    /// Episodes; `first_row` indexes the rows below.
    pub episodes: Vec<EpisodeEntry>,
    /// Frames, image_size² × 3 bytes per row.
    pub rgb: Vec<u8>,
    /// Whether the frames carry depth.
    pub has_depth: bool,
    /// Depth codes, image_size² bytes per row (empty without depth).
    pub depth: Vec<u8>,
    /// Decision number per row.
    pub step: Vec<u32>,
    /// Pose per row.
    pub pose: Vec<[f32; 3]>,
    /// Expert action per row.
    pub expert: Vec<u8>,
    /// Executed action per row.
    pub executed: Vec<u8>,
    /// Whether the expert drove, per row.
    pub expert_drove: Vec<bool>,
    /// Pilot Tokens, `pilot_width` values per row (empty when none were recorded).
    pub pilot: Vec<f32>,
    /// Width of a Pilot Token (0: none).
    pub pilot_width: usize,
}

impl Dataset {
    /// Reads the dataset folder `dir`.
    pub fn open(dir: &Path) -> Result<Dataset, DatasetError> {
        let index_path = dir.join("dataset.json");
        let text = std::fs::read_to_string(&index_path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::NotFound {
                DatasetError::Invalid {
                    path: index_path.clone(),
                    message:
                        "missing: not a dataset folder, or its recording did not finish (record it \
                              again with `gaitgap dataset collect`)"
                            .into(),
                }
            } else {
                DatasetError::Io {
                    path: index_path.clone(),
                    source,
                }
            }
        })?;
        let index: DatasetIndex =
            serde_json::from_str(&text).map_err(|e| DatasetError::Invalid {
                path: index_path.clone(),
                message: format!("not a dataset index: {e}"),
            })?;
        if index.format != FORMAT {
            return Err(DatasetError::Invalid {
                path: index_path,
                message: format!("format `{}`, this version reads `{FORMAT}`", index.format),
            });
        }
        let mut data = Dataset {
            image_size: index.image_size,
            hfov_deg: index.hfov_deg,
            pilot_width: index.pilot_width,
            has_depth: index.depth,
            ..Dataset::default()
        };
        let mut shard_start: HashMap<String, usize> = HashMap::new();
        for entry in &index.episodes {
            if !shard_start.contains_key(&entry.shard) {
                shard_start.insert(entry.shard.clone(), data.step.len());
                data.read_shard(&dir.join(&entry.shard))?;
            }
            let first_row = shard_start[&entry.shard] + entry.first_row;
            if first_row + entry.decisions > data.step.len() {
                return Err(DatasetError::Invalid {
                    path: dir.join(&entry.shard),
                    message: format!(
                        "episode {} needs rows {}..{}, the shard has fewer",
                        entry.episode_id,
                        entry.first_row,
                        entry.first_row + entry.decisions
                    ),
                });
            }
            data.episodes.push(EpisodeEntry {
                first_row,
                ..entry.clone()
            });
        }
        Ok(data)
    }

    fn read_shard(&mut self, path: &Path) -> Result<(), DatasetError> {
        let err = tensor_error(path);
        let tensors = candle_core::safetensors::load(path, &Device::Cpu).map_err(|e| match e {
            candle_core::Error::Io(source) => DatasetError::Io {
                path: path.to_path_buf(),
                source,
            },
            other => err(other),
        })?;
        let get = |name: &str| {
            tensors.get(name).ok_or_else(|| DatasetError::Invalid {
                path: path.to_path_buf(),
                message: format!("no `{name}` tensor"),
            })
        };
        let flat_u8 = |name: &str| -> Result<Vec<u8>, DatasetError> {
            get(name)?
                .flatten_all()
                .and_then(|t| t.to_vec1::<u8>())
                .map_err(&err)
        };
        let rgb = flat_u8("rgb")?;
        let step = get("step")?.to_vec1::<u32>().map_err(&err)?;
        let pose = get("pose")?.to_vec2::<f32>().map_err(&err)?;
        let expert = flat_u8("expert")?;
        let executed = flat_u8("executed")?;
        let drove = flat_u8("expert_drove")?;
        let n = step.len();
        let side = self.image_size as usize;
        if rgb.len() != n * side * side * 3
            || [pose.len(), expert.len(), executed.len(), drove.len()] != [n; 4]
        {
            return Err(DatasetError::Invalid {
                path: path.to_path_buf(),
                message: format!("columns of unequal length or frames not {side}x{side}x3"),
            });
        }
        if self.has_depth {
            let depth = flat_u8("depth")?;
            if depth.len() != n * side * side {
                return Err(DatasetError::Invalid {
                    path: path.to_path_buf(),
                    message: format!("`depth` does not hold one {side}x{side} image per decision"),
                });
            }
            self.depth.extend(depth);
        }
        if self.pilot_width > 0 {
            let pilot = get("pilot")?
                .flatten_all()
                .and_then(|t| t.to_vec1::<f32>())
                .map_err(&err)?;
            if pilot.len() != n * self.pilot_width {
                return Err(DatasetError::Invalid {
                    path: path.to_path_buf(),
                    message: "`pilot` does not hold one token per decision".into(),
                });
            }
            self.pilot.extend(pilot);
        }
        if let Some(bad) = expert.iter().chain(&executed).find(|&&a| a > 3) {
            return Err(DatasetError::Invalid {
                path: path.to_path_buf(),
                message: format!("action code {bad} (codes are 0..=3)"),
            });
        }
        self.rgb.extend(rgb);
        self.step.extend(step);
        self.pose.extend(
            pose.into_iter()
                .map(|p| [p[0], p[1], p.get(2).copied().unwrap_or(0.0)]),
        );
        self.expert.extend(expert);
        self.executed.extend(executed);
        self.expert_drove.extend(drove.into_iter().map(|d| d != 0));
        Ok(())
    }

    /// Rows in all.
    pub fn rows(&self) -> usize {
        self.step.len()
    }

    /// The frame of `row`.
    pub fn frame(&self, row: usize) -> &[u8] {
        let size = (self.image_size as usize).pow(2) * 3;
        &self.rgb[row * size..(row + 1) * size]
    }

    /// The depth codes of `row` (empty without depth).
    pub fn frame_depth(&self, row: usize) -> &[u8] {
        let size = (self.image_size as usize).pow(2);
        self.depth.get(row * size..(row + 1) * size).unwrap_or(&[])
    }

    /// `self` followed by `other` (PilotLoop's aggregated buffer); Pilot Tokens are dropped unless both have
    /// them at the same width.
    pub fn append(&mut self, other: &Dataset) -> Result<(), DatasetError> {
        if self.rows() == 0 && self.episodes.is_empty() {
            *self = other.clone();
            return Ok(());
        }
        if other.image_size != self.image_size {
            return Err(DatasetError::Collect(format!(
                "cannot aggregate frames of {} px with frames of {} px",
                other.image_size, self.image_size
            )));
        }
        if other.has_depth != self.has_depth {
            return Err(DatasetError::Collect(
                "cannot aggregate frames with depth and frames without it".into(),
            ));
        }
        let offset = self.rows();
        self.episodes
            .extend(other.episodes.iter().map(|e| EpisodeEntry {
                first_row: e.first_row + offset,
                ..e.clone()
            }));
        self.rgb.extend_from_slice(&other.rgb);
        self.depth.extend_from_slice(&other.depth);
        self.step.extend_from_slice(&other.step);
        self.pose.extend_from_slice(&other.pose);
        self.expert.extend_from_slice(&other.expert);
        self.executed.extend_from_slice(&other.executed);
        self.expert_drove.extend_from_slice(&other.expert_drove);
        if self.pilot_width == other.pilot_width && self.pilot_width > 0 {
            self.pilot.extend_from_slice(&other.pilot);
        } else {
            self.pilot.clear();
            self.pilot_width = 0;
        }
        Ok(())
    }
}

/// Test data: `episodes` episodes of `decisions` decisions each with random frames and actions (STOP last).
#[cfg(test)]
pub fn synthetic(episodes: usize, decisions: usize, image_size: u32, seed: u64) -> Dataset {
    let mut rng = crate::rng::Rng::from_seed(seed);
    let mut data = Dataset {
        image_size,
        hfov_deg: 90.0,
        ..Dataset::default()
    };
    let frame = (image_size as usize).pow(2) * 3;
    for e in 0..episodes {
        data.episodes.push(EpisodeEntry {
            episode_id: e.to_string(),
            scene_id: "synthetic".into(),
            instruction: format!("walk past the sofa {e} and stop by the bed"),
            shard: String::new(),
            first_row: data.rows(),
            decisions,
            success: true,
        });
        for t in 0..decisions {
            data.rgb.extend((0..frame).map(|_| rng.below(256) as u8));
            data.step.push(t as u32);
            data.pose.push([t as f32, 0.0, 0.0]);
            let action = if t + 1 == decisions {
                0
            } else {
                1 + rng.below(3) as u8
            };
            data.expert.push(action);
            data.executed.push(action);
            data.expert_drove.push(true);
        }
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;

    fn index(depth: bool) -> DatasetIndex {
        DatasetIndex {
            format: FORMAT.into(),
            image_size: 16,
            hfov_deg: 90.0,
            robot: "h1".into(),
            exec: "flash".into(),
            episodes_file: "episodes.json.gz".into(),
            driver: "oracle".into(),
            decisions: 0,
            depth,
            pilot_width: 0,
            episodes: Vec::new(),
        }
    }

    fn decisions(count: usize, depth: bool) -> Vec<DecisionRecord> {
        (0..count)
            .map(|t| DecisionRecord {
                step: t as u32,
                pose: [t as f32, 1.0, 0.5],
                expert: (t % 4) as u8,
                executed: ((t + 1) % 4) as u8,
                expert_drove: t % 2 == 0,
                rgb: (0..16 * 16 * 3).map(|i| (i + t) as u8).collect(),
                depth: if depth {
                    (0..16 * 16).map(|i| (i * 7 + t) as u8).collect()
                } else {
                    Vec::new()
                },
                pilot: Vec::new(),
            })
            .collect()
    }

    fn entry(id: &str) -> EpisodeEntry {
        EpisodeEntry {
            episode_id: id.into(),
            scene_id: "house_0".into(),
            instruction: "stop".into(),
            shard: String::new(),
            first_row: 0,
            decisions: 0,
            success: true,
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gaitgap-shard-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn frames_and_their_depth_codes_read_back_as_written() {
        let dir = scratch("depth");
        let mut writer = DatasetWriter::create(&dir, index(true)).expect("create");
        let written = [decisions(3, true), decisions(2, true)];
        for (i, episode) in written.iter().enumerate() {
            writer
                .add_episode(entry(&i.to_string()), episode.clone())
                .expect("add");
        }
        writer.finish().expect("finish");
        let data = Dataset::open(&dir).expect("open");
        assert!(data.has_depth);
        let rows: Vec<&DecisionRecord> = written.iter().flatten().collect();
        assert_eq!(data.rows(), rows.len());
        for (row, record) in rows.iter().enumerate() {
            assert_eq!(data.frame(row), record.rgb.as_slice());
            assert_eq!(data.frame_depth(row), record.depth.as_slice());
            assert_eq!(data.expert[row], record.expert);
        }
        // A record of the wrong depth size is refused, with the episode named.
        let mut writer = DatasetWriter::create(&scratch("depth-bad"), index(true)).expect("create");
        let message = writer
            .add_episode(entry("7"), decisions(1, false))
            .expect_err("no depth")
            .to_string();
        assert!(
            message.contains("episode 7") && message.contains("depth"),
            "{message}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_dataset_without_depth_keeps_the_earlier_index_and_cannot_be_aggregated_with_one_with_depth(
    ) {
        let dir = scratch("plain");
        let mut writer = DatasetWriter::create(&dir, index(false)).expect("create");
        writer
            .add_episode(entry("0"), decisions(2, false))
            .expect("add");
        writer.finish().expect("finish");
        let text = std::fs::read_to_string(dir.join("dataset.json")).expect("index");
        assert!(!text.contains("depth"), "{text}");
        let mut plain = Dataset::open(&dir).expect("open");
        assert!(!plain.has_depth && plain.frame_depth(0).is_empty());
        let with_depth = Dataset {
            has_depth: true,
            ..plain.clone()
        };
        let message = plain.append(&with_depth).expect_err("mixed").to_string();
        assert!(message.contains("depth"), "{message}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
