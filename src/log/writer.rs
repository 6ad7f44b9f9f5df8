//! The writer thread: takes [`Command`]s from a bounded channel, encodes them, and writes them into one
//! zstd-chunked MCAP file. All encoding (JPEG, protobuf, CDR) and compression happens here, off the
//! control loop.
//!
//! The file is written straight to the `File`, with no user-space buffer, so every closed chunk is in the
//! OS as soon as it is written and survives a killed process; only the open chunk is lost.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Seek, Write};
use std::path::Path;
use std::sync::{Arc, Mutex};

use crossbeam_channel::{Receiver, Sender};
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use nalgebra::{Isometry3, Point3};

use super::config::{ImageEncoding, LogConfig};
use super::{foxglove_msgs, ros2, CameraFrame, EventLevel, LogError};

/// One piece of work for the writer thread.
pub(super) enum Command {
    Camera {
        t_ns: u64,
        frame: CameraFrame,
    },
    Transforms {
        t_ns: u64,
        world_from_base: Isometry3<f64>,
        base_from_camera: Isometry3<f64>,
    },
    JointStates {
        t_ns: u64,
        names: Vec<String>,
        position: Vec<f64>,
        velocity: Vec<f64>,
        effort: Vec<f64>,
    },
    Event {
        t_ns: u64,
        level: EventLevel,
        name: String,
        text: String,
    },
    Points {
        t_ns: u64,
        topic: Topic,
        points: Vec<Point3<f64>>,
    },
    /// Close the open chunk and answer on `done` once it is written.
    Flush {
        done: Sender<()>,
    },
    /// Write the `metrics` metadata record (if any), finish the file, and stop.
    Finish {
        metrics: Option<BTreeMap<String, String>>,
    },
}

/// The channels of an episode log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Topic {
    Rgb,
    Depth,
    Calibration,
    Tf,
    Pose,
    JointStates,
    Events,
    ReferencePath,
    Trajectory,
    Goal,
}

impl Topic {
    pub(super) const ALL: [Topic; 10] = [
        Topic::Rgb,
        Topic::Depth,
        Topic::Calibration,
        Topic::Tf,
        Topic::Pose,
        Topic::JointStates,
        Topic::Events,
        Topic::ReferencePath,
        Topic::Trajectory,
        Topic::Goal,
    ];

    /// The MCAP topic (and Rerun entity path).
    pub(super) fn name(self) -> &'static str {
        match self {
            Topic::Rgb => "/camera/rgb",
            Topic::Depth => "/camera/depth",
            Topic::Calibration => "/camera/calibration",
            Topic::Tf => "/tf",
            Topic::Pose => "/robot/pose",
            Topic::JointStates => "/joint_states",
            Topic::Events => "/events",
            Topic::ReferencePath => "/reference_path",
            Topic::Trajectory => "/trajectory",
            Topic::Goal => "/goal",
        }
    }
}

/// Schema name, schema encoding, schema data and message encoding of a topic.
struct ChannelSpec {
    schema_name: String,
    schema_encoding: String,
    schema_data: Vec<u8>,
    message_encoding: String,
}

fn protobuf_spec<T: Encode>(topic: Topic) -> Result<ChannelSpec, LogError> {
    let schema = T::get_schema().ok_or(LogError::Encode {
        topic: topic.name(),
        message: "the foxglove type has no schema".to_string(),
    })?;
    Ok(ChannelSpec {
        schema_name: schema.name,
        schema_encoding: schema.encoding,
        schema_data: schema.data.into_owned(),
        message_encoding: T::get_message_encoding(),
    })
}

fn ros2_spec(name: &str, definition: String) -> ChannelSpec {
    ChannelSpec {
        schema_name: name.to_string(),
        schema_encoding: ros2::SCHEMA_ENCODING.to_string(),
        schema_data: definition.into_bytes(),
        message_encoding: ros2::MESSAGE_ENCODING.to_string(),
    }
}

fn channel_spec(topic: Topic, image_encoding: ImageEncoding) -> Result<ChannelSpec, LogError> {
    use foxglove::messages as fg;
    match topic {
        Topic::Rgb => match image_encoding {
            ImageEncoding::Jpeg => protobuf_spec::<fg::CompressedImage>(topic),
            ImageEncoding::Raw => protobuf_spec::<fg::RawImage>(topic),
        },
        Topic::Depth => Ok(ros2_spec(ros2::IMAGE_SCHEMA_NAME, ros2::image_schema())),
        Topic::Calibration => protobuf_spec::<fg::CameraCalibration>(topic),
        Topic::Tf => protobuf_spec::<fg::FrameTransforms>(topic),
        Topic::Pose => protobuf_spec::<fg::PoseInFrame>(topic),
        Topic::JointStates => Ok(ros2_spec(
            ros2::JOINT_STATE_SCHEMA_NAME,
            ros2::joint_state_schema(),
        )),
        Topic::Events => protobuf_spec::<fg::Log>(topic),
        Topic::ReferencePath | Topic::Trajectory | Topic::Goal => {
            protobuf_spec::<fg::PointCloud>(topic)
        }
    }
}

/// A registered channel and what was written on it.
#[derive(Clone, Copy, Debug)]
struct ChannelState {
    channel_id: u16,
    sequence: u32,
    messages: u64,
}

/// What the thread wrote, returned when it finishes.
#[derive(Clone, Debug, Default)]
pub(super) struct WriterStats {
    pub(super) messages: u64,
    pub(super) per_topic: BTreeMap<String, u64>,
}

/// An output that can be made durable once the file is finished.
pub(super) trait Output: Write + Seek + Send + 'static {
    /// Makes what was written durable (`fsync` for a file).
    fn sync(&mut self) -> std::io::Result<()>;
}

impl Output for File {
    fn sync(&mut self) -> std::io::Result<()> {
        self.sync_all()
    }
}

/// The MCAP writer and its registered channels. Created on the caller's thread (so that a bad path fails
/// at once), then moved to the writer thread.
pub(super) struct McapSink<W: Output> {
    mcap: mcap::Writer<W>,
    channels: Vec<(Topic, ChannelState)>,
    jpeg_quality: u8,
    image_encoding: ImageEncoding,
    max_chunk_duration_ns: u64,
    /// Log time of the first message since the last forced flush.
    chunk_started_ns: Option<u64>,
}

impl McapSink<File> {
    /// Creates `path` (truncating it), writes the header, every schema and channel, and `metadata`.
    pub(super) fn create(
        path: &Path,
        config: &LogConfig,
        metadata: &[Metadata],
    ) -> Result<McapSink<File>, LogError> {
        let file = File::create(path).map_err(|source| LogError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        McapSink::new(file, config, metadata)
    }
}

impl<W: Output> McapSink<W> {
    /// Writes the header, every schema and channel, and `metadata` to `output`.
    pub(super) fn new(
        output: W,
        config: &LogConfig,
        metadata: &[Metadata],
    ) -> Result<McapSink<W>, LogError> {
        let mcap = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(config.zstd_level)
            .chunk_size(Some(config.chunk_size))
            .library(format!("gaitgap {}", env!("CARGO_PKG_VERSION")))
            .create(output)
            .map_err(|source| LogError::Mcap {
                context: "writing the header",
                source,
            })?;
        let mut sink = McapSink {
            mcap,
            channels: Vec::with_capacity(Topic::ALL.len()),
            jpeg_quality: config.jpeg_quality,
            image_encoding: config.image_encoding,
            max_chunk_duration_ns: if config.max_chunk_duration_s > 0.0 {
                (config.max_chunk_duration_s * 1e9) as u64
            } else {
                0
            },
            chunk_started_ns: None,
        };
        for topic in Topic::ALL {
            let spec = channel_spec(topic, config.image_encoding)?;
            let schema_id = sink
                .mcap
                .add_schema(&spec.schema_name, &spec.schema_encoding, &spec.schema_data)
                .map_err(|source| LogError::Mcap {
                    context: "adding a schema",
                    source,
                })?;
            let channel_id = sink
                .mcap
                .add_channel(
                    schema_id,
                    topic.name(),
                    &spec.message_encoding,
                    &BTreeMap::new(),
                )
                .map_err(|source| LogError::Mcap {
                    context: "adding a channel",
                    source,
                })?;
            sink.channels.push((
                topic,
                ChannelState {
                    channel_id,
                    sequence: 0,
                    messages: 0,
                },
            ));
        }
        for record in metadata {
            sink.write_metadata(record)?;
        }
        // Header, schemas, channels and metadata reach the file before the first message.
        sink.mcap.flush().map_err(|source| LogError::Mcap {
            context: "flushing",
            source,
        })?;
        Ok(sink)
    }

    fn write_metadata(&mut self, record: &Metadata) -> Result<(), LogError> {
        self.mcap
            .write_metadata(record)
            .map_err(|source| LogError::Mcap {
                context: "writing a metadata record",
                source,
            })
    }

    fn write(&mut self, topic: Topic, t_ns: u64, data: &[u8]) -> Result<(), LogError> {
        // `channels` is in `Topic::ALL` order, which is declaration order.
        let Some((_, state)) = self.channels.get_mut(topic as usize) else {
            return Err(LogError::Encode {
                topic: topic.name(),
                message: "channel not registered".to_string(),
            });
        };
        let header = MessageHeader {
            channel_id: state.channel_id,
            sequence: state.sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        state.sequence = state.sequence.wrapping_add(1);
        state.messages += 1;
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|source| LogError::Mcap {
                context: "writing a message",
                source,
            })?;
        let started = *self.chunk_started_ns.get_or_insert(t_ns);
        if self.max_chunk_duration_ns > 0
            && t_ns.saturating_sub(started) >= self.max_chunk_duration_ns
        {
            self.flush()?;
        }
        Ok(())
    }

    fn write_protobuf<M: prost::Message>(
        &mut self,
        topic: Topic,
        t_ns: u64,
        message: &M,
    ) -> Result<(), LogError> {
        self.write(topic, t_ns, &message.encode_to_vec())
    }

    fn flush(&mut self) -> Result<(), LogError> {
        self.chunk_started_ns = None;
        self.mcap.flush().map_err(|source| LogError::Mcap {
            context: "closing a chunk",
            source,
        })
    }

    fn handle(&mut self, command: Command) -> Result<(), LogError> {
        match command {
            Command::Camera { t_ns, frame } => {
                let CameraFrame {
                    width,
                    height,
                    rgb,
                    depth_m,
                    fx,
                    fy,
                    cx,
                    cy,
                } = frame;
                match self.image_encoding {
                    ImageEncoding::Jpeg => {
                        let jpeg =
                            foxglove_msgs::encode_jpeg(width, height, &rgb, self.jpeg_quality)
                                .map_err(|message| LogError::Encode {
                                    topic: Topic::Rgb.name(),
                                    message,
                                })?;
                        self.write_protobuf(
                            Topic::Rgb,
                            t_ns,
                            &foxglove_msgs::compressed_image(t_ns, jpeg),
                        )?;
                    }
                    ImageEncoding::Raw => {
                        let image = foxglove_msgs::raw_image(t_ns, width, height, rgb);
                        self.write_protobuf(Topic::Rgb, t_ns, &image)?;
                    }
                }
                let depth = ros2::encode_depth_image(
                    t_ns,
                    foxglove_msgs::CAMERA_FRAME,
                    width,
                    height,
                    &depth_m,
                );
                self.write(Topic::Depth, t_ns, &depth)?;
                let calibration = foxglove_msgs::calibration(t_ns, width, height, fx, fy, cx, cy);
                self.write_protobuf(Topic::Calibration, t_ns, &calibration)
            }
            Command::Transforms {
                t_ns,
                world_from_base,
                base_from_camera,
            } => {
                let tf = foxglove_msgs::transforms(t_ns, &world_from_base, &base_from_camera);
                self.write_protobuf(Topic::Tf, t_ns, &tf)?;
                self.write_protobuf(
                    Topic::Pose,
                    t_ns,
                    &foxglove_msgs::base_pose(t_ns, &world_from_base),
                )
            }
            Command::JointStates {
                t_ns,
                names,
                position,
                velocity,
                effort,
            } => {
                let payload = ros2::encode_joint_state(t_ns, &names, &position, &velocity, &effort);
                self.write(Topic::JointStates, t_ns, &payload)
            }
            Command::Event {
                t_ns,
                level,
                name,
                text,
            } => self.write_protobuf(
                Topic::Events,
                t_ns,
                &foxglove_msgs::event_log(t_ns, level, name, text),
            ),
            Command::Points {
                t_ns,
                topic,
                points,
            } => self.write_protobuf(topic, t_ns, &foxglove_msgs::point_cloud(t_ns, &points)),
            Command::Flush { done } => {
                self.flush()?;
                // The caller may have stopped waiting; nothing to do then.
                let _ = done.send(());
                Ok(())
            }
            // Handled by `run`.
            Command::Finish { .. } => Ok(()),
        }
    }

    /// Writes `metrics`, the summary and the footer, and syncs the file.
    fn finish(
        mut self,
        metrics: Option<BTreeMap<String, String>>,
    ) -> Result<WriterStats, LogError> {
        if let Some(metrics) = metrics {
            self.write_metadata(&Metadata {
                name: "metrics".to_string(),
                metadata: metrics,
            })?;
        }
        self.mcap.finish().map_err(|source| LogError::Mcap {
            context: "finishing the file",
            source,
        })?;
        let mut output = self.mcap.into_inner();
        output.sync().map_err(|source| LogError::Io {
            context: "syncing the file",
            source,
        })?;
        let mut stats = WriterStats::default();
        for (topic, state) in &self.channels {
            stats.messages += state.messages;
            stats
                .per_topic
                .insert(topic.name().to_string(), state.messages);
        }
        Ok(stats)
    }

    /// The thread body: handles commands until `Finish` or until every sender is gone (then it finishes
    /// without metrics). On the first error it records it in `failure` and stops, which closes the channel so
    /// that the next send reports it.
    pub(super) fn run(
        mut self,
        commands: Receiver<Command>,
        failure: Arc<Mutex<Option<WriterFailure>>>,
    ) -> Result<WriterStats, LogError> {
        let result = loop {
            match commands.recv() {
                Ok(Command::Finish { metrics }) => break self.finish(metrics),
                Ok(command) => {
                    if let Err(e) = self.handle(command) {
                        break Err(e);
                    }
                }
                Err(_disconnected) => break self.finish(None),
            }
        };
        if let Err(e) = &result {
            if let Ok(mut slot) = failure.lock() {
                slot.get_or_insert_with(|| WriterFailure {
                    text: error_chain(e),
                    storage_fault: e.storage_fault(),
                });
            }
        }
        result
    }
}

/// The writer thread's first error, kept for the calls made after it stopped.
#[derive(Clone, Debug)]
pub(super) struct WriterFailure {
    /// The error and its causes, as text.
    pub text: String,
    /// Its storage fault, if it was one (typed, so the run can stop on it).
    pub storage_fault: Option<std::io::ErrorKind>,
}

/// `error: cause: cause…`, so that the reason a later call reports names the OS error.
pub fn error_chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let cause_text = cause.to_string();
        if !text.contains(&cause_text) {
            text.push_str(": ");
            text.push_str(&cause_text);
        }
        source = cause.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_order_matches_declaration_order() {
        for (i, topic) in Topic::ALL.into_iter().enumerate() {
            assert_eq!(topic as usize, i, "{}", topic.name());
        }
    }

    #[test]
    fn every_schema_is_present_and_protobuf_ones_are_descriptor_sets() {
        for encoding in [ImageEncoding::Jpeg, ImageEncoding::Raw] {
            for topic in Topic::ALL {
                let spec = channel_spec(topic, encoding).unwrap();
                assert!(!spec.schema_data.is_empty(), "{}", topic.name());
                if spec.schema_encoding == "protobuf" {
                    let set = <prost_types::FileDescriptorSet as prost::Message>::decode(
                        spec.schema_data.as_slice(),
                    )
                    .unwrap();
                    let name = spec.schema_name.trim_start_matches("foxglove.");
                    let defines = set
                        .file
                        .iter()
                        .any(|f| f.message_type.iter().any(|m| m.name() == name));
                    assert!(
                        defines,
                        "{}: {} not in its descriptor set",
                        topic.name(),
                        spec.schema_name
                    );
                }
            }
        }
    }
}
