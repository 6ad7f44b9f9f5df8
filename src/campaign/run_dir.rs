//! A campaign's run directory: `campaign.json` (what was run: a folder holds one configuration), `episodes.jsonl`
//! (the resume log, one finished job per line, appended and flushed as each ends by the one coordinator thread, so
//! parallel workers never interleave lines) and the reports, each written atomically (a temporary file renamed
//! over the old one), so a run killed at any point leaves either the old or the new file, never half of one.
//!
//! Re-running into the same folder keeps every finished job; a folder holding another configuration is refused.
//!
//! A run holds only an index of its resume log in memory (each finished job's key and where its line lies), not the
//! records: a record carries the episode's whole path (about 8 kB), so 100,000 of them would hold over a gigabyte.
//! The reports read the records back from the log, one at a time.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::os::unix::fs::FileExt;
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
    write_atomically_with(path, |out, tmp| out.write_all(bytes).map_err(io(tmp)))
}

/// Writes `path` through a temporary file in the same folder and a rename, `fill` writing the contents (given the
/// temporary file's path, to name in its errors): a large report streams to disk instead of being built in memory.
/// On an error the temporary file is removed and `path` is left as it was.
pub fn write_atomically_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>, &Path) -> Result<(), RunDirError>,
) -> Result<(), RunDirError> {
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let written = File::create(&tmp).map_err(io(&tmp)).and_then(|file| {
        let mut out = BufWriter::new(file);
        fill(&mut out, &tmp)?;
        let file = out.into_inner().map_err(|e| io(&tmp)(e.into_error()))?;
        file.sync_data().map_err(io(&tmp))
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Where a finished job's line lies in the resume log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct LogSpan {
    /// Byte offset of the line.
    offset: u64,
    /// Bytes of the line, newline excluded.
    len: usize,
    /// 1-based line number, for errors.
    line: usize,
}

/// The run directory of one campaign.
#[derive(Debug)]
pub struct RunDir {
    dir: PathBuf,
    /// Where each finished job's line lies in the log.
    index: IndexedLog,
    /// The log, opened to read and to append.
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
        let (log, index) = open_log(&log_path)?;
        Ok(RunDir {
            dir: dir.to_path_buf(),
            index,
            log,
            _lock: lock,
        })
    }

    /// Keys of the jobs already finished.
    pub fn finished_keys(&self) -> BTreeSet<JobKey> {
        self.index.spans.keys().cloned().collect()
    }

    /// Finished jobs recorded in the folder (lines of the resume log).
    pub fn finished_count(&self) -> usize {
        self.index.records
    }

    /// The finished job `key` (its last record), read back from the resume log; `None` if it has not finished.
    pub fn finished_job(&self, key: &JobKey) -> Result<Option<JobRecord>, RunDirError> {
        let Some(span) = self.index.spans.get(key) else {
            return Ok(None);
        };
        let path = self.dir.join(RESUME_LOG);
        let mut line = vec![0; span.len];
        self.log
            .read_exact_at(&mut line, span.offset)
            .map_err(io(&path))?;
        serde_json::from_slice(&line)
            .map(Some)
            .map_err(|e| RunDirError::Corrupt {
                path,
                line: span.line,
                message: format!("changed while this run had the folder open ({e})"),
            })
    }

    /// Records a finished job durably (appended and flushed to disk before this returns).
    pub fn record(&mut self, record: JobRecord) -> Result<(), RunDirError> {
        let path = self.dir.join(RESUME_LOG);
        let mut line = serde_json::to_string(&record).unwrap_or_default();
        let span = LogSpan {
            offset: self.index.len,
            len: line.len(),
            line: self.index.lines + 1,
        };
        line.push('\n');
        self.log.write_all(line.as_bytes()).map_err(io(&path))?;
        self.log.sync_data().map_err(io(&path))?;
        self.index.spans.insert(record.key(), span);
        self.index.records += 1;
        self.index.len += line.len() as u64;
        self.index.lines += 1;
        Ok(())
    }

    /// Replaces the resume log by `records` (atomically; a merge writes the union of its shards' logs).
    pub fn replace_log(&mut self, records: Vec<JobRecord>) -> Result<(), RunDirError> {
        let path = self.dir.join(RESUME_LOG);
        write_atomically_with(&path, |out, tmp| {
            for record in &records {
                serde_json::to_writer(&mut *out, record)
                    .map_err(|e| io(tmp)(std::io::Error::from(e)))?;
                out.write_all(b"\n").map_err(io(tmp))?;
            }
            Ok(())
        })?;
        drop(records);
        (self.log, self.index) = open_log(&path)?;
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
    let mut records = Vec::new();
    visit_log(&file, path, |record, _| records.push(record))?;
    Ok(records)
}

/// The index of a resume log.
#[derive(Debug)]
struct IndexedLog {
    /// Each finished job's (last) line.
    spans: BTreeMap<JobKey, LogSpan>,
    /// Records (a job run twice into the folder counts twice).
    records: usize,
    /// Lines, blank ones included: the next line's number is one more.
    lines: usize,
    /// Bytes: where the next line goes.
    len: u64,
}

/// Opens (creating) the resume log at `path` to read and append, repaired and indexed by [`index_log`].
fn open_log(path: &Path) -> Result<(File, IndexedLog), RunDirError> {
    let log = OpenOptions::new()
        .create(true)
        .read(true)
        .append(true)
        .open(path)
        .map_err(io(path))?;
    let index = index_log(&log, path)?;
    Ok((log, index))
}

/// Indexes the resume log `file` (open to read and append): each job's last line. A torn last line (a run killed
/// mid-write) is cut off and a last line without its newline gets one, so appending continues a well-formed log.
fn index_log(file: &File, path: &Path) -> Result<IndexedLog, RunDirError> {
    let mut spans = BTreeMap::new();
    let mut records = 0;
    let end = visit_log(file, path, |record, span| {
        spans.insert(record.key(), span);
        records += 1;
    })?;
    let mut len = end.good_len;
    if end.good_len < end.file_len {
        file.set_len(end.good_len).map_err(io(path))?;
    } else if end.missing_newline {
        let mut append: &File = file;
        append.write_all(b"\n").map_err(io(path))?;
        len += 1;
    }
    if len != end.file_len {
        file.sync_data().map_err(io(path))?;
    }
    Ok(IndexedLog {
        spans,
        records,
        lines: end.good_lines,
        len,
    })
}

/// Where a resume log's good part ends.
struct LogEnd {
    /// Bytes up to the end of the last good line (its newline included, if it has one).
    good_len: u64,
    /// Lines up to there, blank ones included.
    good_lines: usize,
    /// Bytes in the file.
    file_len: u64,
    /// Whether the last good line lacks its newline.
    missing_newline: bool,
}

/// Calls `each` with every record of the resume log `file` and its line's span, in order; a bad line is an error
/// unless it is the last non-blank one (a torn write), which ends the good part.
fn visit_log(
    file: &File,
    path: &Path,
    mut each: impl FnMut(JobRecord, LogSpan),
) -> Result<LogEnd, RunDirError> {
    let mut reader = BufReader::new(file);
    let mut line = Vec::new();
    let (mut offset, mut number) = (0u64, 0usize);
    let mut end = LogEnd {
        good_len: 0,
        good_lines: 0,
        file_len: 0,
        missing_newline: false,
    };
    // A line that did not parse: fatal if any non-blank line follows it.
    let mut torn: Option<(usize, String)> = None;
    loop {
        line.clear();
        let read = reader.read_until(b'\n', &mut line).map_err(io(path))?;
        if read == 0 {
            break;
        }
        number += 1;
        let has_newline = line.last() == Some(&b'\n');
        let text = if has_newline {
            &line[..line.len() - 1]
        } else {
            &line[..]
        };
        let blank = text.iter().all(u8::is_ascii_whitespace);
        if !blank {
            if let Some((line, message)) = torn.take() {
                return Err(RunDirError::Corrupt {
                    path: path.to_path_buf(),
                    line,
                    message,
                });
            }
            match serde_json::from_slice::<JobRecord>(text) {
                Ok(record) => {
                    each(
                        record,
                        LogSpan {
                            offset,
                            len: text.len(),
                            line: number,
                        },
                    );
                    end.missing_newline = !has_newline;
                }
                Err(e) => torn = Some((number, e.to_string())),
            }
        }
        offset += read as u64;
        if torn.is_none() {
            end.good_len = offset;
            end.good_lines = number;
        }
    }
    end.file_len = offset;
    Ok(end)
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
        assert_eq!(reopened.finished_count(), 0);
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

    /// The run holds only the index: every record reads back from the log as it was recorded, before and after a
    /// reopen, the later of two records of one job wins, and a log whose last line lacks its newline or is torn
    /// is repaired so appending continues it.
    #[test]
    fn records_read_back_from_the_log_and_a_damaged_end_is_repaired() {
        let dir = std::env::temp_dir().join(format!("gaitgap-rundir-index-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let identity = serde_json::json!({"robot": "h1"});
        let mut run = RunDir::open(&dir, &identity).unwrap();
        for id in 1..=3 {
            run.record(record(id)).unwrap();
        }
        let mut again = record(2);
        again.attempts = 2;
        run.record(again.clone()).unwrap();
        assert_eq!(run.finished_count(), 4);
        assert_eq!(
            run.finished_job(&record(2).key()).unwrap(),
            Some(again.clone())
        );
        assert_eq!(run.finished_job(&record(9).key()).unwrap(), None);
        drop(run);
        let log = dir.join(RESUME_LOG);
        let text = std::fs::read_to_string(&log).unwrap();
        // No newline after the last record, and a blank line in the middle.
        let damaged = text.trim_end().replacen('\n', "\n\n", 1);
        std::fs::write(&log, &damaged).unwrap();
        let mut run = RunDir::open(&dir, &identity).unwrap();
        assert_eq!(run.finished_count(), 4);
        run.record(record(4)).unwrap();
        for (id, expected) in [
            (1, record(1)),
            (2, again.clone()),
            (3, record(3)),
            (4, record(4)),
        ] {
            assert_eq!(run.finished_job(&record(id).key()).unwrap(), Some(expected));
        }
        drop(run);
        // A torn write after good lines is cut off; the lines before it stay.
        let mut text = std::fs::read_to_string(&log).unwrap();
        let good = text.clone();
        text.push_str("{\"cell_id\": \"h1\", \"epi");
        std::fs::write(&log, &text).unwrap();
        let mut run = RunDir::open(&dir, &identity).unwrap();
        assert_eq!(std::fs::read_to_string(&log).unwrap(), good);
        run.record(record(5)).unwrap();
        assert_eq!(run.finished_job(&record(5).key()).unwrap(), Some(record(5)));
        assert_eq!(run.finished_job(&record(4).key()).unwrap(), Some(record(4)));
        assert_eq!(run.finished_keys().len(), 5);
        drop(run);
        // A bad line followed by a good one is corruption, named by its line.
        let lines: Vec<&str> = good.lines().collect();
        std::fs::write(&log, format!("{}\nnot json\n{}\n", lines[0], lines[2])).unwrap();
        let err = RunDir::open(&dir, &identity).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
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
        assert_eq!(reopened.finished_count(), 1);
        assert_eq!(
            reopened.finished_job(&record(1).key()).unwrap(),
            Some(record(1))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
