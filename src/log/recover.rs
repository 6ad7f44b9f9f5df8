//! Restoring the log of a killed run: every message of every intact chunk (CRC-checked) and every metadata record
//! before the damage, rewritten into a new, complete file (summary, indexes, footer) that validates.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use mcap::records::{MessageHeader, Record};
use mcap::{Compression, WriteOptions};

use super::bounded_read::{BoundedMessages, BoundedRecords};
use super::LogError;

/// What a recovery kept.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recovered {
    /// Messages copied.
    pub messages: u64,
    /// Messages copied per topic.
    pub per_topic: BTreeMap<String, u64>,
    /// Metadata records copied.
    pub metadata: Vec<String>,
    /// Where the readable part ended (`None`: the source was intact).
    pub damage: Option<String>,
}

fn mcap_error(context: &'static str) -> impl FnOnce(mcap::McapError) -> LogError {
    move |source| LogError::Mcap { context, source }
}

/// Copies what is readable of `source` into a new file `target` (which must differ from `source`).
pub fn recover_file(source: &Path, target: &Path) -> Result<Recovered, LogError> {
    if source == target {
        return Err(LogError::Invalid {
            path: target.to_path_buf(),
            message: "the recovered file must be written to another path".to_string(),
        });
    }
    let bytes = std::fs::read(source).map_err(|e| LogError::Io {
        context: "reading the file to recover",
        source: e,
    })?;
    recover_bytes(source, &bytes, target)
}

/// [`recover_file`] of the bytes of `source` (named in messages), written to `target`.
pub fn recover_bytes(source: &Path, bytes: &[u8], target: &Path) -> Result<Recovered, LogError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogError::Invalid {
            path: source.to_path_buf(),
            message: "not an MCAP file: it does not start with the MCAP magic".to_string(),
        });
    }
    let file = File::create(target).map_err(|e| LogError::Create {
        path: target.to_path_buf(),
        source: e,
    })?;
    let mut writer = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .library(format!("gaitgap {} (recovered)", env!("CARGO_PKG_VERSION")))
        .create(BufWriter::new(file))
        .map_err(mcap_error("writing the header"))?;
    let mut recovered = Recovered {
        messages: 0,
        per_topic: BTreeMap::new(),
        metadata: Vec::new(),
        damage: None,
    };
    // Metadata records come first in a gaitgap log (episode, gaitgap) and last (metrics, absent after a kill).
    for record in BoundedRecords::top_level(bytes, true) {
        match record {
            Ok(Record::Metadata(metadata)) => {
                writer
                    .write_metadata(&metadata)
                    .map_err(mcap_error("copying a metadata record"))?;
                recovered.metadata.push(metadata.name);
            }
            Ok(Record::DataEnd(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    let mut channel_ids: BTreeMap<u16, u16> = BTreeMap::new();
    for message in BoundedMessages::new(bytes) {
        let message = match message {
            Ok(message) => message,
            Err(e) => {
                recovered.damage = Some(e.to_string());
                break;
            }
        };
        let channel = &message.channel;
        let channel_id = match channel_ids.get(&channel.id) {
            Some(&id) => id,
            None => {
                let schema_id = match &channel.schema {
                    Some(schema) => writer
                        .add_schema(&schema.name, &schema.encoding, &schema.data)
                        .map_err(mcap_error("copying a schema"))?,
                    None => 0,
                };
                let id = writer
                    .add_channel(
                        schema_id,
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                    )
                    .map_err(mcap_error("copying a channel"))?;
                channel_ids.insert(channel.id, id);
                id
            }
        };
        writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    sequence: message.sequence,
                    log_time: message.log_time,
                    publish_time: message.publish_time,
                },
                &message.data,
            )
            .map_err(mcap_error("copying a message"))?;
        recovered.messages += 1;
        *recovered
            .per_topic
            .entry(channel.topic.clone())
            .or_default() += 1;
    }
    writer
        .finish()
        .map_err(mcap_error("finishing the recovered file"))?;
    Ok(recovered)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{validate_file, EpisodeLog, EpisodeLogMeta, EventLevel, LogConfig};
    use nalgebra::Isometry3;

    /// A finished log of `ticks` transforms and an event every `event_every` ticks, in chunks of `chunk_size`.
    fn write_log(path: &Path, chunk_size: u64, ticks: u64, event_every: u64) {
        let config = LogConfig {
            chunk_size,
            ..LogConfig::default()
        };
        let log = EpisodeLog::create(path, &EpisodeLogMeta::default(), &config).unwrap();
        for tick in 0..ticks {
            let t_ns = tick * 2_000_000;
            log.transforms(t_ns, Isometry3::identity(), Isometry3::identity())
                .unwrap();
            if tick % event_every == 0 {
                log.event(t_ns, EventLevel::Info, "test", "tick").unwrap();
            }
        }
        log.finish(&BTreeMap::new()).unwrap();
    }

    #[test]
    fn a_truncated_log_is_restored_to_a_file_that_validates() {
        let dir = std::env::temp_dir().join(format!("gaitgap-recover-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let whole = dir.join("whole.mcap");
        write_log(&whole, 4096, 2000, 100);
        let full = validate_file(&whole).unwrap();
        // A kill mid-write: the file ends part-way through a chunk, with no summary or footer.
        let bytes = std::fs::read(&whole).unwrap();
        let cut = dir.join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
        assert!(validate_file(&cut).is_err());
        let fixed = dir.join("fixed.mcap");
        let recovered = recover_file(&cut, &fixed).unwrap();
        assert!(recovered.damage.is_some());
        assert!(recovered.metadata.contains(&"episode".to_string()));
        let report = validate_file(&fixed).unwrap();
        assert_eq!(report.messages, recovered.messages);
        assert!(
            recovered.messages > full.messages / 2 && recovered.messages < full.messages,
            "{} of {}",
            recovered.messages,
            full.messages
        );
        assert_eq!(
            report.topics["/tf"].schema_name,
            full.topics["/tf"].schema_name
        );
        assert!(recover_file(&cut, &cut).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    mod hostile {
        use std::sync::OnceLock;

        use proptest::prelude::*;

        use super::*;
        use crate::hostile_input::{apply_bytes, byte_edits, cases};

        /// A small finished log (a few chunks, metadata first and last), made once.
        fn sample() -> &'static [u8] {
            static SAMPLE: OnceLock<Vec<u8>> = OnceLock::new();
            SAMPLE.get_or_init(|| {
                let dir = std::env::temp_dir()
                    .join(format!("gaitgap-hostile-mcap-{}", std::process::id()));
                std::fs::create_dir_all(&dir).unwrap();
                let path = dir.join("sample.mcap");
                write_log(&path, 1024, 200, 50);
                let bytes = std::fs::read(&path).unwrap();
                std::fs::remove_dir_all(&dir).unwrap();
                bytes
            })
        }

        proptest! {
            #![proptest_config(cases())]

            /// Any damage gives a recovered file that validates and holds what the recovery counted, or an error.
            #[test]
            fn damaged_logs_recover_to_valid_files_or_fail_cleanly(edits in byte_edits()) {
                let damaged = apply_bytes(sample(), &edits);
                let dir = std::env::temp_dir();
                let target = dir.join(format!("gaitgap-hostile-recovered-{}.mcap", std::process::id()));
                // Reading the damaged file itself, strictly and leniently, must not fail other than typed.
                let damaged_path = dir.join(format!("gaitgap-hostile-damaged-{}.mcap", std::process::id()));
                std::fs::write(&damaged_path, &damaged).unwrap();
                let _ = validate_file(&damaged_path);
                prop_assert!(crate::log::check::scan_partial(&damaged_path).is_ok());
                let _ = std::fs::remove_file(&damaged_path);
                if let Ok(recovered) = recover_bytes(Path::new("damaged.mcap"), &damaged, &target) {
                    let report = validate_file(&target);
                    prop_assert!(report.is_ok(), "{:?}", report.err());
                    prop_assert_eq!(report.unwrap().messages, recovered.messages);
                }
                let _ = std::fs::remove_file(&target);
            }
        }
    }
}
