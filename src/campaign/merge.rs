//! Merging shards: the run directories of `--shard K/N` runs of one configuration back into the run directory a
//! single run of it writes.
//!
//! The shards must be parts of one identical configuration (their `campaign.json`s equal but for the part) and
//! together hold each job of the campaign exactly once: a job in no shard, in two, or in none of the campaign's
//! jobs is named, with the shard it belongs to and how to finish it. The merged folder's resume log is the union
//! of the shards' logs in report order, and its reports are written by [`write_reports`] over the whole job list,
//! the code an unsharded run writes them with, so `episodes.csv`, `cells.csv`, the predictions and `results.json`
//! are the bytes an unsharded run writes (timings apart: the episodes' wall times, and `this_run`, which for a
//! merge sums the shards' and takes the longest shard's wall time). Episode logs (`mcap/`) are copied over.
//!
//! The merged folder is an ordinary run directory: running the unsharded command into it finds nothing to do.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::episode_set::EpisodeSet;
use super::job::{JobKey, JobRecord};
use super::job_list::{all_jobs, shard_indices};
use super::reports::write_reports;
use super::run_dir::{
    first_difference, io, lock_dir, read_identity, read_resume_log, RunDir, RunDirError,
    IDENTITY_FILE,
};
use super::runner::CampaignRun;
use super::shard::{Shard, ShardMarker, SHARD_KEY};
use super::spec::Campaign;
use super::summary::ThisRun;
use super::CampaignError;
use crate::paths::ProjectPaths;

/// Jobs named in full in a message before "… and N more".
const NAMED: usize = 5;

/// Why shards cannot be merged (nothing is written then).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No directory was given.
    #[error("merge needs at least one shard directory")]
    NoShards,
    /// A directory is not a run directory, or its files are not what gaitgap wrote.
    #[error("{dir} is not a readable run directory ({source}); give the --out folders of `--shard K/N` runs")]
    NotARunDir {
        /// The directory.
        dir: PathBuf,
        /// What failed.
        source: RunDirError,
    },
    /// A run directory that is not a shard.
    #[error("{dir} is not a shard: its {IDENTITY_FILE} has no `shard` key ({problem}); merge takes the --out folders of `--shard K/N` runs")]
    NotAShard {
        /// The directory.
        dir: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// Two shards of different configurations (or cut differently).
    #[error("{dir} is not a part of the same run as {first}: {difference}; merge only shards of one configuration")]
    OtherConfiguration {
        /// The shard that differs.
        dir: PathBuf,
        /// The first shard given.
        first: PathBuf,
        /// The first difference.
        difference: String,
    },
    /// One part given twice.
    #[error("shard {shard} is given twice: {first} and {second}; give each part once")]
    ShardTwice {
        /// The part.
        shard: Shard,
        /// One directory.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// The shards do not hold each job exactly once.
    #[error("the shards do not cover each job exactly once:\n{0}")]
    Coverage(String),
    /// The output folder is one of the shards, or holds other results.
    #[error("--out {out}: {problem}")]
    Out {
        /// The output folder.
        out: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// The campaign could not be prepared or its reports written.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
}

impl From<RunDirError> for MergeError {
    fn from(e: RunDirError) -> MergeError {
        MergeError::Campaign(e.into())
    }
}

/// A shard's run directory as merge reads it: its configuration (the identity without `shard`) and its part.
#[derive(Clone, Debug)]
pub struct ShardDir {
    /// The folder.
    pub dir: PathBuf,
    /// The campaign's configuration.
    pub config: serde_json::Value,
    /// Which part it is, of what.
    pub marker: ShardMarker,
}

impl ShardDir {
    /// Reads `dir`'s identity (nothing in `dir` changes).
    pub fn read(dir: &Path) -> Result<ShardDir, MergeError> {
        let identity = read_identity(dir).map_err(|source| MergeError::NotARunDir {
            dir: dir.to_path_buf(),
            source,
        })?;
        let not_a_shard = |problem: String| MergeError::NotAShard {
            dir: dir.to_path_buf(),
            problem,
        };
        let mut config = identity;
        let marker = config
            .as_object_mut()
            .and_then(|o| o.remove(SHARD_KEY))
            .ok_or_else(|| not_a_shard("it is the folder of an unsharded run".into()))?;
        let marker: ShardMarker =
            serde_json::from_value(marker).map_err(|e| not_a_shard(e.to_string()))?;
        Ok(ShardDir {
            dir: dir.to_path_buf(),
            config,
            marker,
        })
    }
}

fn describe(key: &JobKey) -> String {
    format!("(cell `{}`, episode `{}`, seed {})", key.0, key.1, key.2)
}

fn list(keys: &[String]) -> String {
    let mut text = keys
        .iter()
        .take(NAMED)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if keys.len() > NAMED {
        let _ = write!(text, " … and {} more", keys.len() - NAMED);
    }
    text
}

/// Checks that `shards` are the parts of one configuration, each part once, and returns the part count.
fn check_parts(shards: &[ShardDir]) -> Result<usize, MergeError> {
    let first = shards.first().ok_or(MergeError::NoShards)?;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for shard in shards {
        let mismatch = |difference: String| MergeError::OtherConfiguration {
            dir: shard.dir.clone(),
            first: first.dir.clone(),
            difference,
        };
        if shard.config != first.config {
            return Err(mismatch(first_difference(&first.config, &shard.config)));
        }
        let (a, b) = (&first.marker, &shard.marker);
        if (a.count, a.of, a.limit, &a.partition) != (b.count, b.of, b.limit, &b.partition) {
            let of = |m: &ShardMarker| {
                let part = serde_json::json!({
                    "count": m.count, "of": m.of, "limit": m.limit, "partition": m.partition
                });
                serde_json::json!({ SHARD_KEY: part })
            };
            return Err(mismatch(first_difference(&of(a), &of(b))));
        }
        if let Some(earlier) = seen.insert(b.index, &shard.dir) {
            return Err(MergeError::ShardTwice {
                shard: b.shard(),
                first: earlier.to_path_buf(),
                second: shard.dir.clone(),
            });
        }
    }
    Ok(first.marker.count)
}

/// The union of the shards' logs, or every missing, doubled and foreign job named.
fn union_of(
    shards: &[ShardDir],
    wanted: &[(JobKey, usize)],
    count: usize,
) -> Result<BTreeMap<JobKey, JobRecord>, MergeError> {
    let part = |index: usize| Shard { index, count };
    let wanted_shard: BTreeMap<&JobKey, usize> = wanted.iter().map(|(k, s)| (k, *s)).collect();
    let mut union: BTreeMap<JobKey, (JobRecord, usize)> = BTreeMap::new();
    let (mut doubled, mut foreign) = (Vec::new(), Vec::new());
    for shard in shards {
        let index = shard.marker.index;
        for record in read_resume_log(&shard.dir).map_err(|source| MergeError::NotARunDir {
            dir: shard.dir.clone(),
            source,
        })? {
            let key = record.key();
            if !wanted_shard.contains_key(&key) {
                foreign.push(format!("{} in shard {}", describe(&key), part(index)));
            } else if let Some((_, other)) = union.get(&key) {
                doubled.push(format!(
                    "{} in shard {} and in shard {}",
                    describe(&key),
                    part(*other),
                    part(index)
                ));
            } else {
                union.insert(key, (record, index));
            }
        }
    }
    let dirs: BTreeMap<usize, &Path> = shards
        .iter()
        .map(|s| (s.marker.index, s.dir.as_path()))
        .collect();
    let mut missing: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    for (key, shard) in wanted {
        if !union.contains_key(key) {
            missing.entry(*shard).or_default().push(describe(key));
        }
    }
    if doubled.is_empty() && foreign.is_empty() && missing.is_empty() {
        return Ok(union.into_iter().map(|(k, (r, _))| (k, r)).collect());
    }
    let mut message = String::new();
    for (shard, keys) in &missing {
        let here = match dirs.get(shard) {
            Some(dir) => format!(
                "shard {} ({}) lacks {} job(s): {}; finish it by re-running its command with `--shard {} --out {}` (it resumes)",
                part(*shard),
                dir.display(),
                keys.len(),
                list(keys),
                part(*shard),
                dir.display()
            ),
            None => format!(
                "shard {} was not given: its {} job(s) are missing ({}); run it with `--shard {}` and give its folder too",
                part(*shard),
                keys.len(),
                list(keys),
                part(*shard)
            ),
        };
        let _ = writeln!(message, "- missing: {here}");
    }
    if !doubled.is_empty() {
        let _ = writeln!(
            message,
            "- doubled: {} job(s) are in more than one shard: {}",
            doubled.len(),
            list(&doubled)
        );
    }
    if !foreign.is_empty() {
        let _ = writeln!(
            message,
            "- not jobs of this campaign: {} job(s): {}",
            foreign.len(),
            list(&foreign)
        );
    }
    Err(MergeError::Coverage(message.trim_end().to_string()))
}

/// The merged `this_run`: the shards' runs summed, the longest shard's wall time (they run side by side).
fn merged_timings(shards: &[ShardDir]) -> ThisRun {
    let mut total = ThisRun {
        jobs_run: 0,
        jobs_kept: 0,
        jobs_retried: 0,
        sims_started: 0,
        workers: 0,
        wall_time_s: 0.0,
        episodes_per_minute: 0.0,
        real_time_factor: 0.0,
    };
    let mut sim_time_s = 0.0;
    for shard in shards {
        let this_run = std::fs::read_to_string(shard.dir.join("results.json"))
            .ok()
            .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
            .and_then(|v| serde_json::from_value::<ThisRun>(v.get("this_run")?.clone()).ok());
        if let Some(t) = this_run {
            total.jobs_run += t.jobs_run;
            total.jobs_kept += t.jobs_kept;
            total.jobs_retried += t.jobs_retried;
            total.sims_started += t.sims_started;
            total.workers += t.workers;
            total.wall_time_s = total.wall_time_s.max(t.wall_time_s);
            sim_time_s += t.real_time_factor * t.wall_time_s;
        }
    }
    if total.wall_time_s > 0.0 {
        total.episodes_per_minute = 60.0 * total.jobs_run as f64 / total.wall_time_s;
        total.real_time_factor = sim_time_s / total.wall_time_s;
    }
    total
}

/// Copies the files under `from` into `to`, keeping the relative paths.
fn copy_tree(from: &Path, to: &Path) -> Result<(), RunDirError> {
    std::fs::create_dir_all(to).map_err(io(to))?;
    for entry in std::fs::read_dir(from).map_err(io(from))? {
        let entry = entry.map_err(io(from))?;
        let (source, target) = (entry.path(), to.join(entry.file_name()));
        if entry.file_type().map_err(io(&source))?.is_dir() {
            copy_tree(&source, &target)?;
        } else {
            std::fs::copy(&source, &target).map_err(io(&target))?;
        }
    }
    Ok(())
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Merges `shards` into `campaign.out`. `campaign` is the unsharded campaign the shards are parts of (built from
/// their configuration by the command that made them; see [`ShardDir::config`]).
pub fn merge(
    paths: &ProjectPaths,
    campaign: &Campaign,
    shards: &[ShardDir],
) -> Result<CampaignRun, MergeError> {
    let count = check_parts(shards)?;
    let first = &shards[0];
    let out = &campaign.out;
    if campaign.shard.is_some()
        || campaign.identity != first.config
        || campaign.kind != first.marker.of
        || campaign.limit != first.marker.limit
    {
        return Err(MergeError::Campaign(CampaignError::Invalid {
            key: "campaign".into(),
            message: "the campaign to merge into is not the unsharded campaign of the shards"
                .into(),
        }));
    }
    if let Some(shard) = shards.iter().find(|s| same_dir(&s.dir, out)) {
        return Err(MergeError::Out {
            out: out.clone(),
            problem: format!("is shard {}; merge into a new folder", shard.marker.shard()),
        });
    }
    // A shard whose run has not ended is not merged: its log may still grow. Held until the merge is written.
    let _shard_locks = shards
        .iter()
        .map(|s| lock_dir(&s.dir))
        .collect::<Result<Vec<_>, _>>()?;
    let set = EpisodeSet::load(
        paths,
        &campaign.episodes_file,
        campaign.limit,
        &BTreeMap::new(),
        false,
    )?;
    let jobs = all_jobs(campaign, &set);
    let of = shard_indices(campaign, &set, &jobs, count);
    let wanted: Vec<(JobKey, usize)> = jobs.iter().map(|j| j.key.clone()).zip(of).collect();
    let mut union = union_of(shards, &wanted, count)?;
    let mut dir = RunDir::open(out, &campaign.run_identity()?)?;
    for key in dir.finished_keys() {
        let held = dir.finished_job(&key)?;
        if held.is_none() || union.get(&key) == held.as_ref() {
            continue;
        }
        return Err(MergeError::Out {
            out: out.clone(),
            problem: format!(
                "already holds results that are not the shards' ({} among them); merge into a new folder",
                describe(&key)
            ),
        });
    }
    let records: Vec<JobRecord> = jobs
        .iter()
        .filter_map(|job| union.remove(&job.key))
        .collect();
    dir.replace_log(records)?;
    for shard in shards {
        let logs = shard.dir.join("mcap");
        if logs.is_dir() {
            copy_tree(&logs, &out.join("mcap"))?;
        }
    }
    let summary = write_reports(campaign, &set, out, &jobs, &dir, merged_timings(shards))?;
    Ok(CampaignRun {
        summary,
        out: out.clone(),
    })
}
