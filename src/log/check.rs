//! Reading an episode log back: strict validation of a finished file, and a lenient scan of a file whose
//! writer was killed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::read::Summary;
use mcap::records::Record;

use super::bounded_read::{BoundedMessages, BoundedRecords};
use super::LogError;

/// One topic of a checked file.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TopicReport {
    /// Schema name, e.g. `foxglove.CompressedImage`, `sensor_msgs/msg/Image`.
    pub schema_name: String,
    /// Schema encoding: `protobuf`, `ros2msg`.
    pub schema_encoding: String,
    /// Message encoding: `protobuf`, `cdr`.
    pub message_encoding: String,
    /// Messages read.
    pub messages: u64,
}

/// What a valid file holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileReport {
    /// The file.
    pub path: PathBuf,
    /// Messages read (equal to the summary's statistics).
    pub messages: u64,
    /// Every channel by topic, zero-message ones included.
    pub topics: BTreeMap<String, TopicReport>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

fn read(path: &Path) -> Result<Vec<u8>, LogError> {
    std::fs::read(path).map_err(|source| LogError::Io {
        context: "reading an MCAP file",
        source,
    })
}

fn invalid(path: &Path, message: String) -> LogError {
    LogError::Invalid {
        path: path.to_path_buf(),
        message,
    }
}

/// Reads every message of a finished file with chunk CRCs checked, and checks that the summary is present
/// and that its statistics (total and per channel) match what was read.
pub fn validate_file(path: &Path) -> Result<FileReport, LogError> {
    let bytes = read(path)?;
    // Every top-level record (the summary's among them) is length-checked before mcap's summary reader parses
    // any of them.
    for record in BoundedRecords::top_level(&bytes, false) {
        record.map_err(|e| invalid(path, format!("unreadable record: {e}")))?;
    }
    let summary = Summary::read(&bytes)
        .map_err(|e| invalid(path, format!("unreadable summary: {e}")))?
        .ok_or_else(|| invalid(path, "no summary section (unfinished file?)".to_string()))?;
    let mut topics = BTreeMap::new();
    for channel in summary.channels.values() {
        let (schema_name, schema_encoding) = match &channel.schema {
            Some(schema) => (schema.name.clone(), schema.encoding.clone()),
            None => (String::new(), String::new()),
        };
        topics.insert(
            channel.topic.clone(),
            TopicReport {
                schema_name,
                schema_encoding,
                message_encoding: channel.message_encoding.clone(),
                messages: 0,
            },
        );
    }
    let mut per_channel: BTreeMap<u16, u64> = BTreeMap::new();
    let mut messages = 0u64;
    for message in BoundedMessages::new(&bytes) {
        let message =
            message.map_err(|e| invalid(path, format!("after {messages} messages: {e}")))?;
        messages += 1;
        *per_channel.entry(message.channel.id).or_default() += 1;
        topics
            .entry(message.channel.topic.clone())
            .or_default()
            .messages += 1;
    }
    if let Some(stats) = &summary.stats {
        if stats.message_count != messages {
            return Err(invalid(
                path,
                format!(
                    "statistics say {} messages, read {messages}",
                    stats.message_count
                ),
            ));
        }
        for (channel_id, &count) in &stats.channel_message_counts {
            let read_count = per_channel.get(channel_id).copied().unwrap_or(0);
            if read_count != count {
                return Err(invalid(
                    path,
                    format!(
                        "channel {channel_id}: statistics say {count} messages, read {read_count}"
                    ),
                ));
            }
        }
    }
    let mut metadata = BTreeMap::new();
    for index in &summary.metadata_indexes {
        let record = mcap::read::metadata(&bytes, index)
            .map_err(|e| invalid(path, format!("metadata: {e}")))?;
        metadata.insert(record.name, record.metadata);
    }
    Ok(FileReport {
        path: path.to_path_buf(),
        messages,
        topics,
        metadata,
    })
}

/// What a lenient read of a possibly truncated file found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartialScan {
    /// Messages readable (CRC-checked) before the first damaged record.
    pub messages: u64,
    /// Those messages by topic.
    pub per_topic: BTreeMap<String, u64>,
    /// Names of the metadata records readable before the damage.
    pub metadata: Vec<String>,
    /// The first error, `None` for an intact file.
    pub error: Option<String>,
}

/// Counts what a killed writer left: every message up to the first damaged or missing record, with chunk
/// CRCs checked. An intact file scans with `error == None`. This does not repair the file; run
/// [`recover_file`](super::recover_file) for that.
pub fn scan_partial(path: &Path) -> Result<PartialScan, LogError> {
    let bytes = read(path)?;
    let mut scan = PartialScan {
        messages: 0,
        per_topic: BTreeMap::new(),
        metadata: Vec::new(),
        error: None,
    };
    for message in BoundedMessages::new(&bytes) {
        match message {
            Ok(message) => {
                scan.messages += 1;
                *scan
                    .per_topic
                    .entry(message.channel.topic.clone())
                    .or_default() += 1;
            }
            Err(e) => {
                scan.error = Some(e.to_string());
                break;
            }
        }
    }
    for record in BoundedRecords::top_level(&bytes, true) {
        match record {
            Ok(Record::Metadata(m)) => scan.metadata.push(m.name),
            Ok(Record::DataEnd(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    Ok(scan)
}
