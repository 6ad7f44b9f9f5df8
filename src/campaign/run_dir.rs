//! A campaign's run directory: `campaign.json` (what was run: a folder holds one configuration), `episodes.jsonl`
//! (the resume log, one finished job per line, appended and flushed as each ends by the one coordinator thread, so
//! parallel workers never interleave lines) and the reports, each written atomically (a temporary file renamed
//! over the old one), so a run killed at any point leaves either the old or the new file, never half of one.
//!
//! Re-running into the same folder keeps every finished job; a folder holding another configuration is refused.

use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use super::job::{JobKey, JobRecord};

/// The identity file.
pub const IDENTITY_FILE: &str = "campaign.json";
/// The resume log.
pub const RESUME_LOG: &str = "episodes.jsonl";

/// A run-directory failure.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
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
    /// Another process has the folder open (a run into the same --out that has not ended).
    #[error("{dir} is being written by another gaitgap process; wait for it to end, or use another --out")]
    Busy {
        /// The folder.
        dir: PathBuf,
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

/// The lock file of a run directory (held by the process writing it).
pub const LOCK_FILE: &str = ".lock";

/// Takes the exclusive lock of `dir` (released when the returned file is closed, also when the process dies).
pub(super) fn lock_dir(dir: &Path) -> Result<File, RunDirError> {
    let path = dir.join(LOCK_FILE);
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io(&path))?;
    // std's advisory lock (flock on Linux), so no unsafe is needed outside the bridge.
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(RunDirError::Busy {
            dir: dir.to_path_buf(),
        }),
        Err(std::fs::TryLockError::Error(source)) => Err(RunDirError::Io { path, source }),
    }
}

/// The first key whose value differs between two configurations, as "`key` was OLD, now NEW" (nested keys joined
/// with `.`).
pub fn first_difference(old: &serde_json::Value, new: &serde_json::Value) -> String {
    fn walk(prefix: &str, old: &serde_json::Value, new: &serde_json::Value) -> Option<String> {
        match (old, new) {
            (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
                let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
                keys.into_iter().find_map(|key| {
                    let path = if prefix.is_empty() {
                        key.clone()
                    } else {
                        format!("{prefix}.{key}")
                    };
                    let null = serde_json::Value::Null;
                    walk(
                        &path,
                        a.get(key).unwrap_or(&null),
                        b.get(key).unwrap_or(&null),
                    )
                })
            }
            (a, b) if a == b => None,
            (a, b) => Some(format!("`{prefix}` was {a}, now {b}")),
        }
    }
    walk("", old, new).unwrap_or_else(|| "configuration".into())
}

/// An I/O failure on `path`.
pub(super) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), RunDirError> {
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let mut file = File::create(&tmp).map_err(io(&tmp))?;
    file.write_all(bytes).map_err(io(&tmp))?;
    file.sync_data().map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// The run directory of one campaign.
#[derive(Debug)]
pub struct RunDir {
    dir: PathBuf,
    finished: Vec<JobRecord>,
    log: File,
    /// Held while open: one process writes a run directory at a time.
    _lock: File,
}

impl RunDir {
    /// Opens (or creates) `dir` for the campaign whose configuration is `identity`, loading the jobs finished there.
    pub fn open(dir: &Path, identity: &serde_json::Value) -> Result<RunDir, RunDirError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let lock = lock_dir(dir)?;
        let identity_path = dir.join(IDENTITY_FILE);
        if identity_path.exists() {
            let existing = read_identity(dir)?;
            if existing != *identity {
                return Err(RunDirError::OtherConfiguration {
                    dir: dir.to_path_buf(),
                    difference: first_difference(&existing, identity),
                });
            }
        } else {
            let text = serde_json::to_string_pretty(identity).unwrap_or_default() + "\n";
            write_atomically(&identity_path, text.as_bytes())?;
        }
        let log_path = dir.join(RESUME_LOG);
        let finished = if log_path.exists() {
            read_log(&log_path)?
        } else {
            Vec::new()
        };
        // Rewrite the log without a torn last line before appending to it.
        let log = rewrite_log(&log_path, &finished)?;
        Ok(RunDir {
            dir: dir.to_path_buf(),
            finished,
            log,
            _lock: lock,
        })
    }

    /// Keys of the jobs already finished.
    pub fn finished_keys(&self) -> BTreeSet<JobKey> {
        self.finished.iter().map(JobRecord::key).collect()
    }

    /// Every finished job, in the order they finished.
    pub fn finished(&self) -> &[JobRecord] {
        &self.finished
    }

    /// Records a finished job durably (appended and flushed to disk before this returns).
    pub fn record(&mut self, record: JobRecord) -> Result<(), RunDirError> {
        let path = self.dir.join(RESUME_LOG);
        let mut line = serde_json::to_string(&record).unwrap_or_default();
        line.push('\n');
        self.log.write_all(line.as_bytes()).map_err(io(&path))?;
        self.log.sync_data().map_err(io(&path))?;
        self.finished.push(record);
        Ok(())
    }

    /// Replaces the resume log by `records` (atomically; a merge writes the union of its shards' logs).
    pub fn replace_log(&mut self, records: Vec<JobRecord>) -> Result<(), RunDirError> {
        self.log = rewrite_log(&self.dir.join(RESUME_LOG), &records)?;
        self.finished = records;
        Ok(())
    }

    /// Writes `bytes` as `name` in the folder, atomically (creating sub-folders of `name`).
    pub fn write_report(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, RunDirError> {
        write_report(&self.dir, name, bytes)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Writes `records` as the resume log at `path` (atomically) and opens it for appending.
fn rewrite_log(path: &Path, records: &[JobRecord]) -> Result<File, RunDirError> {
    let mut text = String::new();
    for record in records {
        text.push_str(&serde_json::to_string(record).unwrap_or_default());
        text.push('\n');
    }
    write_atomically(path, text.as_bytes())?;
    OpenOptions::new().append(true).open(path).map_err(io(path))
}

/// Writes `bytes` as `name` in `dir`, atomically (creating sub-folders of `name`).
pub fn write_report(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, RunDirError> {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    write_atomically(&path, bytes)?;
    Ok(path)
}

/// The identity (`campaign.json`) of the run directory `dir`, read without changing anything there.
pub fn read_identity(dir: &Path) -> Result<serde_json::Value, RunDirError> {
    let path = dir.join(IDENTITY_FILE);
    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
    serde_json::from_str(&text).map_err(|e| RunDirError::Corrupt {
        path: path.clone(),
        line: e.line(),
        message: e.to_string(),
    })
}

/// The finished jobs of the run directory `dir` (its resume log, a torn last line dropped), read without changing
/// anything there; none if it has no log yet.
pub fn read_resume_log(dir: &Path) -> Result<Vec<JobRecord>, RunDirError> {
    let path = dir.join(RESUME_LOG);
    if !path.exists() {
        return Ok(Vec::new());
    }
    read_log(&path)
}

/// Reads a resume log, dropping a torn last line (a run killed mid-write); any other bad line is an error.
fn read_log(path: &Path) -> Result<Vec<JobRecord>, RunDirError> {
    let file = File::open(path).map_err(io(path))?;
    let lines: Vec<String> = BufReader::new(file)
        .lines()
        .collect::<Result<_, _>>()
        .map_err(io(path))?;
    let last = lines.iter().rposition(|l| !l.trim().is_empty());
    let mut records = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<JobRecord>(line) {
            Ok(record) => records.push(record),
            Err(_) if Some(i) == last => {}
            Err(e) => {
                return Err(RunDirError::Corrupt {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message: e.to_string(),
                })
            }
        }
    }
    Ok(records)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn first_difference_names_nested_keys() {
        let old = serde_json::json!({"robot": "h1", "metrics": {"success_distance_m": 3.0}});
        let new = serde_json::json!({"robot": "h1", "metrics": {"success_distance_m": 2.0}});
        assert_eq!(
            first_difference(&old, &new),
            "`metrics.success_distance_m` was 3.0, now 2.0"
        );
        let new =
            serde_json::json!({"robot": "h1", "metrics": {"success_distance_m": 3.0}, "seed": 1});
        assert_eq!(first_difference(&old, &new), "`seed` was null, now 1");
    }

    #[test]
    fn atomic_writes_leave_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("gaitgap-rundir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("results.json");
        write_atomically(&path, b"one").unwrap();
        write_atomically(&path, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names, ["results.json"]);
    }

    #[test]
    fn another_configuration_is_refused_and_a_torn_line_dropped() {
        let dir = std::env::temp_dir().join(format!("gaitgap-rundir-id-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let identity = serde_json::json!({"robot": "h1"});
        RunDir::open(&dir, &identity).unwrap();
        let err = RunDir::open(&dir, &serde_json::json!({"robot": "go2"})).unwrap_err();
        assert!(
            err.to_string().contains("`robot` was \"h1\", now \"go2\""),
            "{err}"
        );
        std::fs::write(dir.join(RESUME_LOG), "{\"cell_id\": \"h1\", \"episo").unwrap();
        let reopened = RunDir::open(&dir, &identity).unwrap();
        assert!(reopened.finished().is_empty());
        assert_eq!(std::fs::read_to_string(dir.join(RESUME_LOG)).unwrap(), "");
        // One writer at a time: a second open while the first is held is refused, and allowed once it closes.
        let err = RunDir::open(&dir, &identity).unwrap_err();
        assert!(matches!(err, RunDirError::Busy { .. }), "{err}");
        drop(reopened);
        std::fs::write(dir.join(RESUME_LOG), "garbage\n{}\n").unwrap();
        let err = RunDir::open(&dir, &identity).unwrap_err();
        assert!(err.to_string().contains("line 1"), "{err}");
    }

    fn record(id: u64) -> JobRecord {
        use crate::episode::{EpisodeFailure, FailureKind};
        let at = nalgebra::Point3::new(0.0, 0.0, 0.0);
        let episode = crate::episodes::Episode::new_generated(
            id,
            id,
            "flat",
            at,
            0.0,
            at,
            3.0,
            vec![at, at],
            "stay",
            vec![0],
            0.0,
        )
        .unwrap();
        JobRecord {
            cell_id: "h1".into(),
            episode_index: id as usize,
            seed: 0,
            attempts: 1,
            retried_because: None,
            episode: super::super::job::FinishedEpisode::failed(
                &episode,
                EpisodeFailure::new(FailureKind::Refused, "test"),
            ),
        }
    }

    /// A full disk under the resume log (`/dev/full`: every write fails with ENOSPC): the error names the log and
    /// says why, and what was recorded before stays, for a resumed run to keep.
    #[test]
    fn a_full_disk_under_the_resume_log_names_it_and_keeps_what_was_recorded() {
        let Ok(full) = OpenOptions::new().write(true).open("/dev/full") else {
            return; // no /dev/full on this system
        };
        let dir = std::env::temp_dir().join(format!("gaitgap-rundir-full-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let identity = serde_json::json!({"robot": "h1"});
        let mut run = RunDir::open(&dir, &identity).unwrap();
        run.record(record(1)).unwrap();
        run.log = full;
        let err = run.record(record(2)).unwrap_err();
        match &err {
            RunDirError::Io { path, source } => {
                assert_eq!(path, &dir.join(RESUME_LOG));
                assert_eq!(source.kind(), std::io::ErrorKind::StorageFull);
            }
            other => panic!("expected an I/O error, got {other}"),
        }
        assert!(err.to_string().contains("episodes.jsonl"), "{err}");
        drop(run);
        let reopened = RunDir::open(&dir, &identity).unwrap();
        assert_eq!(reopened.finished(), &[record(1)]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
