//! Episode logs: one MCAP file per episode, written on its own thread, laid out so that Rerun (and
//! Foxglove) show every channel without setup.
//!
//! | topic | schema | encoding |
//! |---|---|---|
//! | `/camera/rgb` | `foxglove.CompressedImage` (`jpeg`) or `foxglove.RawImage` (`rgb8`) | protobuf |
//! | `/camera/depth` | `sensor_msgs/msg/Image`, `32FC1` [m] (Rerun: `DepthImage`) | cdr |
//! | `/camera/calibration` | `foxglove.CameraCalibration` | protobuf |
//! | `/tf` | `foxglove.FrameTransforms`: `world` → `base` → `camera` | protobuf |
//! | `/robot/pose` | `foxglove.PoseInFrame` in `world` | protobuf |
//! | `/joint_states` | `sensor_msgs/msg/JointState` | cdr |
//! | `/events` | `foxglove.Log` | protobuf |
//! | `/reference_path`, `/trajectory`, `/goal` | `foxglove.PointCloud` in `world` (`f32` x, y, z) | protobuf |
//!
//! Metadata records: `episode` (the [`EpisodeLogMeta`] fields, `extra` merged in), `gaitgap` (version,
//! log config), and `metrics` (written by [`EpisodeLog::finish`]).
//!
//! **Time.** Log time = publish time = header stamps = sim time in nanoseconds from the episode start.
//! Nothing here reads a wall clock, so Rerun shows a duration timeline.
//!
//! **Threading.** Every call sends a command over a bounded crossbeam channel
//! ([`LogConfig::channel_capacity`]) and returns; the writer thread does the JPEG, protobuf and CDR encoding
//! and the zstd compression. When the queue is full a call blocks until the writer takes one command
//! (backpressure instead of dropping data), so the control loop waits only if the writer falls behind
//! for longer than the queue absorbs.
//!
//! **Crash safety.** The file is written at its final name from the start (no `.partial` rename), as
//! zstd chunks of about [`LogConfig::chunk_size`] bytes, closed also after
//! [`LogConfig::max_chunk_duration_s`] of sim time, straight to the `File`. A killed run therefore leaves
//! every finished episode's file complete and the running one with every closed chunk intact but no
//! summary or footer. [`recover_file`] (`gaitgap log recover`) rewrites its intact chunks into a complete file;
//! Rerun reads it as it is with `--recover`; [`check::scan_partial`] counts what is recoverable.
//!
//! **Camera frame.** `base_from_camera` must be the optical frame (x right, y down, z forward). A MuJoCo
//! camera looks along its −z with y up; `gaitgap::robot::camera::mujoco_camera_from_optical` converts.
//!
//! Dependency rule: `log` imports only std, nalgebra, serde and its writing crates; nothing of the rest of
//! gaitgap, so any stage can log.

pub mod bench;
pub mod bounded_read;
pub mod cdr;
pub mod check;
pub mod config;
pub mod foxglove_msgs;
pub mod recover;
pub mod ros2;
pub mod schedule;
mod writer;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use crossbeam_channel::Sender;
use mcap::records::Metadata;
use nalgebra::{Isometry3, Point3};

pub use bench::{measure_caller_cost, CallerCost};
pub use check::{validate_file, FileReport, PartialScan, TopicReport};
pub use config::{ImageEncoding, LogConfig};
pub use recover::{recover_bytes, recover_file, Recovered};

pub use writer::error_chain;
use writer::{Command, McapSink, Topic, WriterFailure, WriterStats};

/// An episode-log failure.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The log file could not be created.
    #[error("cannot create the episode log {path}: {source}")]
    Create {
        /// File.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
    /// The log configuration is out of range.
    #[error("invalid log configuration: {0}")]
    Config(#[from] crate::config_check::ConfigError),
    /// The MCAP writer or reader failed.
    #[error("MCAP error while {context}: {source}")]
    Mcap {
        /// What was being done.
        context: &'static str,
        /// The mcap crate's error.
        source: mcap::McapError,
    },
    /// An I/O operation other than creating the file failed.
    #[error("I/O error while {context}: {source}")]
    Io {
        /// What was being done.
        context: &'static str,
        /// OS error.
        source: std::io::Error,
    },
    /// A message could not be encoded.
    #[error("cannot encode a message for {topic}: {message}")]
    Encode {
        /// Topic.
        topic: &'static str,
        /// Why.
        message: String,
    },
    /// A camera frame's buffers do not match its size.
    #[error("camera frame {width}×{height}: {message}")]
    BadFrame {
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// What does not match.
        message: String,
    },
    /// Joint-state vectors disagree in length.
    #[error("joint states: {names} names but {position} positions, {velocity} velocities, {effort} efforts")]
    JointLengths {
        /// Names.
        names: usize,
        /// Positions.
        position: usize,
        /// Velocities.
        velocity: usize,
        /// Efforts.
        effort: usize,
    },
    /// The writer thread stopped on an error; later calls report it.
    #[error("the episode log writer stopped: {reason}")]
    WriterStopped {
        /// The writer's error.
        reason: String,
        /// The OS error kind when the writer stopped on a full or read-only file system (see [`crate::storage`]).
        storage_fault: Option<std::io::ErrorKind>,
    },
    /// The writer thread could not be started.
    #[error("cannot start the episode log writer thread: {0}")]
    Spawn(std::io::Error),
    /// The writer thread panicked.
    #[error("the episode log writer thread panicked")]
    WriterPanicked,
    /// A file failed validation.
    #[error("{path}: {message}")]
    Invalid {
        /// File.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl LogError {
    /// The full, over-quota or read-only file system behind this error, if that is what it is: such a fault stops
    /// the run instead of failing one episode (see [`crate::storage`]).
    pub fn storage_fault(&self) -> Option<std::io::ErrorKind> {
        match self {
            LogError::WriterStopped { storage_fault, .. } => *storage_fault,
            other => crate::storage::storage_fault_in(other),
        }
    }
}

/// What identifies an episode; written as the `episode` metadata record.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeLogMeta {
    /// Episode id.
    pub episode_id: String,
    /// Scene id.
    pub scene_id: String,
    /// Robot name.
    pub robot: String,
    /// Execution mode.
    pub exec: String,
    /// Policy name.
    pub policy: String,
    /// Seed of the run.
    pub seed: u64,
    /// The instruction text.
    pub instruction: String,
    /// More fields; one with the name of a field above is overridden by it.
    pub extra: BTreeMap<String, String>,
}

impl EpisodeLogMeta {
    fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut fields = self.extra.clone();
        for (key, value) in [
            ("episode_id", self.episode_id.clone()),
            ("scene_id", self.scene_id.clone()),
            ("robot", self.robot.clone()),
            ("exec", self.exec.clone()),
            ("policy", self.policy.clone()),
            ("seed", self.seed.to_string()),
            ("instruction", self.instruction.clone()),
        ] {
            fields.insert(key.to_string(), value);
        }
        fields
    }
}

/// One rendered camera frame. Moved to the writer thread without copying.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraFrame {
    /// Columns [px].
    pub width: u32,
    /// Rows [px].
    pub height: u32,
    /// RGB8, row-major, top row first, 3 bytes per pixel.
    pub rgb: Vec<u8>,
    /// Depth along the optical axis [m], row-major, top row first.
    pub depth_m: Vec<f32>,
    /// Focal length in x [px].
    pub fx: f64,
    /// Focal length in y [px].
    pub fy: f64,
    /// Principal point x [px].
    pub cx: f64,
    /// Principal point y [px].
    pub cy: f64,
}

/// Severity of an `/events` entry (`foxglove.Log` levels).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventLevel {
    /// Debug.
    Debug,
    /// Info: actions, commands.
    Info,
    /// Warning: stuck, near-fall.
    Warning,
    /// Error: fall, failed episode.
    Error,
    /// Fatal: the sim died.
    Fatal,
}

/// What a finished log holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogSummary {
    /// The file.
    pub path: PathBuf,
    /// Messages written.
    pub messages: u64,
    /// File size [bytes].
    pub bytes: u64,
    /// Messages per topic (every topic, zeros included).
    pub per_topic: BTreeMap<String, u64>,
}

/// Writes one episode's MCAP file on a background thread. Call [`EpisodeLog::finish`]; dropping it instead
/// still finishes the file (without metrics) and prints any error to stderr.
#[derive(Debug)]
pub struct EpisodeLog {
    path: PathBuf,
    commands: Option<Sender<Command>>,
    thread: Option<JoinHandle<Result<WriterStats, LogError>>>,
    /// The writer's first error, as text, for the calls after it stopped.
    failure: Arc<Mutex<Option<WriterFailure>>>,
    /// When the next joint state is due (`None`: every call, `joint_state_rate_hz` ≤ 0).
    joint_schedule: Option<schedule::Every>,
}

impl EpisodeLog {
    /// Creates `path` (truncating an existing file) and starts the writer thread. The file is written at
    /// this name from the start, so a killed run leaves a recoverable file here.
    pub fn create(
        path: &Path,
        meta: &EpisodeLogMeta,
        config: &LogConfig,
    ) -> Result<EpisodeLog, LogError> {
        config.validate().map_err(LogError::Config)?;
        let mut gaitgap = BTreeMap::new();
        gaitgap.insert("version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        gaitgap.insert(
            "time".to_string(),
            "sim time [ns] from the episode start".to_string(),
        );
        gaitgap.insert(
            "log_config".to_string(),
            serde_json::to_string(config).unwrap_or_else(|e| format!("unserializable: {e}")),
        );
        let metadata = [
            Metadata {
                name: "episode".to_string(),
                metadata: meta.to_metadata(),
            },
            Metadata {
                name: "gaitgap".to_string(),
                metadata: gaitgap,
            },
        ];
        let sink = McapSink::create(path, config, &metadata)?;
        EpisodeLog::start(path, sink, config)
    }

    /// Starts the writer thread on a prepared sink.
    fn start<W: writer::Output>(
        path: &Path,
        sink: McapSink<W>,
        config: &LogConfig,
    ) -> Result<EpisodeLog, LogError> {
        let (commands, receiver) = crossbeam_channel::bounded(config.channel_capacity);
        let failure = Arc::new(Mutex::new(None));
        let thread_failure = Arc::clone(&failure);
        let thread = std::thread::Builder::new()
            .name("mcap-writer".to_string())
            .spawn(move || sink.run(receiver, thread_failure))
            .map_err(LogError::Spawn)?;
        Ok(EpisodeLog {
            path: path.to_path_buf(),
            commands: Some(commands),
            thread: Some(thread),
            failure,
            joint_schedule: match config.joint_state_interval_ns() {
                0 => None,
                interval => Some(schedule::Every::interval_ns(interval)),
            },
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn send(&self, command: Command) -> Result<(), LogError> {
        let sent = match &self.commands {
            Some(commands) => commands.send(command).is_ok(),
            None => false,
        };
        if sent {
            return Ok(());
        }
        Err(self.stopped())
    }

    /// The error later calls report once the writer thread stopped: its first error, if it had one.
    fn stopped(&self) -> LogError {
        let failure = self.failure.lock().ok().and_then(|slot| slot.clone());
        LogError::WriterStopped {
            storage_fault: failure.as_ref().and_then(|f| f.storage_fault),
            reason: failure.map_or_else(|| "the writer thread has exited".to_string(), |f| f.text),
        }
    }

    /// `/camera/rgb`, `/camera/depth` and `/camera/calibration` at sim time `t_ns`, all in frame `camera`.
    pub fn camera(&self, t_ns: u64, frame: CameraFrame) -> Result<(), LogError> {
        let pixels = frame.width as usize * frame.height as usize;
        let bad = |message: String| LogError::BadFrame {
            width: frame.width,
            height: frame.height,
            message,
        };
        if frame.rgb.len() != pixels * 3 {
            return Err(bad(format!(
                "{} RGB bytes, expected {}",
                frame.rgb.len(),
                pixels * 3
            )));
        }
        if frame.depth_m.len() != pixels {
            return Err(bad(format!(
                "{} depth values, expected {pixels}",
                frame.depth_m.len()
            )));
        }
        self.send(Command::Camera { t_ns, frame })
    }

    /// `/tf` (world → base, base → camera) and `/robot/pose` (the base in `world`) at sim time `t_ns`.
    /// `base_from_camera` is the optical camera frame (`robot::camera::CameraMount` computes it).
    pub fn transforms(
        &self,
        t_ns: u64,
        world_from_base: Isometry3<f64>,
        base_from_camera: Isometry3<f64>,
    ) -> Result<(), LogError> {
        self.send(Command::Transforms {
            t_ns,
            world_from_base,
            base_from_camera,
        })
    }

    /// Whether a joint state is due at `t_ns` under [`LogConfig::joint_state_rate_hz`]; a `true` answer
    /// schedules the next one. Call once per tick, then [`EpisodeLog::joint_states`] when it says so.
    /// Ticks up to 1 % of the interval early still count, so a 50 Hz loop logs every tick at 50 Hz.
    pub fn should_log_joints(&mut self, t_ns: u64) -> bool {
        self.joint_schedule
            .as_mut()
            .is_none_or(|every| every.due(t_ns))
    }

    /// `/joint_states`: per named joint, position [rad], velocity [rad/s] and effort [N·m]. Logs every
    /// call; rate-limit with [`EpisodeLog::should_log_joints`]. `velocity` and `effort` may be empty.
    pub fn joint_states(
        &self,
        t_ns: u64,
        names: &[String],
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> Result<(), LogError> {
        let fits = |v: &[f64]| v.is_empty() || v.len() == names.len();
        if position.len() != names.len() || !fits(velocity) || !fits(effort) {
            return Err(LogError::JointLengths {
                names: names.len(),
                position: position.len(),
                velocity: velocity.len(),
                effort: effort.len(),
            });
        }
        self.send(Command::JointStates {
            t_ns,
            names: names.to_vec(),
            position: position.to_vec(),
            velocity: velocity.to_vec(),
            effort: effort.to_vec(),
        })
    }

    /// `/events`: a discrete action, velocity command, fall, stuck or termination. `name` is the source
    /// (`executor`, `safety`, `evaluator`), `text` the message.
    pub fn event(
        &self,
        t_ns: u64,
        level: EventLevel,
        name: &str,
        text: &str,
    ) -> Result<(), LogError> {
        self.send(Command::Event {
            t_ns,
            level,
            name: name.to_string(),
            text: text.to_string(),
        })
    }

    /// `/reference_path`: the episode's reference path in `world` [m].
    pub fn reference_path(&self, t_ns: u64, points: &[Point3<f64>]) -> Result<(), LogError> {
        self.send(Command::Points {
            t_ns,
            topic: Topic::ReferencePath,
            points: points.to_vec(),
        })
    }

    /// `/trajectory`: the base path so far in `world` [m] (each message holds the whole path).
    pub fn trajectory(&self, t_ns: u64, points: &[Point3<f64>]) -> Result<(), LogError> {
        self.send(Command::Points {
            t_ns,
            topic: Topic::Trajectory,
            points: points.to_vec(),
        })
    }

    /// `/goal`: the goal position in `world` [m], as a one-point point cloud.
    pub fn goal(&self, t_ns: u64, goal: Point3<f64>) -> Result<(), LogError> {
        self.send(Command::Points {
            t_ns,
            topic: Topic::Goal,
            points: vec![goal],
        })
    }

    /// Closes the open chunk and waits until everything sent before is in the file (a checkpoint: a
    /// kill after it loses nothing sent before it).
    pub fn flush(&self) -> Result<(), LogError> {
        let (done, answer) = crossbeam_channel::bounded(1);
        self.send(Command::Flush { done })?;
        answer.recv().map_err(|_| self.stopped())
    }

    /// Writes the `metrics` metadata record, the summary and the footer, waits for the writer thread, and
    /// returns what was written or the writer's first error.
    pub fn finish(
        mut self,
        final_metrics: &BTreeMap<String, String>,
    ) -> Result<LogSummary, LogError> {
        self.stop(Some(final_metrics.clone()))
    }

    fn stop(&mut self, metrics: Option<BTreeMap<String, String>>) -> Result<LogSummary, LogError> {
        if let Some(commands) = self.commands.take() {
            // A failed send means the thread already stopped; its error comes from the join below.
            let _ = commands.send(Command::Finish { metrics });
        }
        let stats = match self.thread.take() {
            Some(thread) => thread.join().map_err(|_| LogError::WriterPanicked)??,
            None => {
                return Err(LogError::WriterStopped {
                    reason: "already finished".to_string(),
                    storage_fault: None,
                })
            }
        };
        let bytes = std::fs::metadata(&self.path)
            .map_err(|source| LogError::Io {
                context: "reading the log's size",
                source,
            })?
            .len();
        Ok(LogSummary {
            path: self.path.clone(),
            messages: stats.messages,
            bytes,
            per_topic: stats.per_topic,
        })
    }
}

impl Drop for EpisodeLog {
    fn drop(&mut self) {
        if self.thread.is_some() {
            if let Err(e) = self.stop(None) {
                eprintln!(
                    "gaitgap: episode log {} dropped without finish(): {e}",
                    self.path.display()
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, Seek, SeekFrom, Write};

    /// An in-memory output that fails every write once `limit` bytes have been written.
    struct FailingOutput {
        inner: Cursor<Vec<u8>>,
        limit: u64,
        /// The kind of the error writes fail with.
        kind: std::io::ErrorKind,
    }

    impl Write for FailingOutput {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.inner.position() + buf.len() as u64 > self.limit {
                return Err(std::io::Error::new(self.kind, "disk full (test)"));
            }
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FailingOutput {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    impl writer::Output for FailingOutput {
        fn sync(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// A log in memory, small chunks, whose output fails with `kind` once `limit` bytes are written.
    fn failing_log(limit: u64, kind: std::io::ErrorKind) -> EpisodeLog {
        let config = LogConfig {
            chunk_size: 1024,
            channel_capacity: 4,
            ..LogConfig::default()
        };
        let output = FailingOutput {
            inner: Cursor::new(Vec::new()),
            limit,
            kind,
        };
        let sink = McapSink::new(output, &config, &[]).unwrap();
        EpisodeLog::start(Path::new("memory.mcap"), sink, &config).unwrap()
    }

    #[test]
    fn a_dead_writer_is_reported_by_later_calls_and_by_finish() {
        let log = failing_log(64 * 1024, std::io::ErrorKind::Other);
        let names = vec!["a".to_string()];
        let noise: Vec<f64> = (0..1000)
            .map(|i| ((i * 7919) % 1000) as f64 * 1e-3)
            .collect();
        let mut first_error = None;
        for tick in 0..10_000u64 {
            let q = [noise[(tick % 1000) as usize]];
            if let Err(e) = log.joint_states(tick * 1_000_000, &names, &q, &q, &q) {
                first_error = Some(e);
                break;
            }
        }
        let error = first_error.expect("the writer runs out of space and later calls say so");
        assert!(
            matches!(&error, LogError::WriterStopped { reason, .. } if reason.contains("disk full")),
            "{error}"
        );
        let finished = log.finish(&BTreeMap::new());
        assert!(
            matches!(finished, Err(LogError::Mcap { .. })),
            "{finished:?}"
        );
    }

    /// An injected writer failure: the file system fills up (ENOSPC) or turns read-only (EROFS) mid-episode. The
    /// error says so by type, in every call after it and in `finish`, so the run can stop instead of going on.
    #[test]
    fn a_full_or_read_only_file_system_is_a_typed_storage_fault() {
        for kind in [
            std::io::ErrorKind::StorageFull,
            std::io::ErrorKind::ReadOnlyFilesystem,
        ] {
            let log = failing_log(16 * 1024, kind);
            let names = vec!["a".to_string()];
            let error = (0..100_000u64)
                .find_map(|tick| {
                    let q = [(tick % 997) as f64 * 1e-3];
                    log.joint_states(tick * 1_000_000, &names, &q, &q, &q).err()
                })
                .expect("the writer fails");
            assert_eq!(error.storage_fault(), Some(kind), "{error}");
            let finished = log.finish(&BTreeMap::new()).unwrap_err();
            assert_eq!(finished.storage_fault(), Some(kind), "{finished}");
        }
        let other = LogError::Io {
            context: "syncing",
            source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
        };
        assert_eq!(other.storage_fault(), None);
    }
}
