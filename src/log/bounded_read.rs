//! Reading the messages of an MCAP file whose bytes cannot be trusted (a killed run's log, a file given to
//! `gaitgap log validate`), with every record's length bounded.
//!
//! Two holes in `mcap` 0.26, both found by gaitgap's property tests and fuzzing, both making one corrupt length
//! word reserve that many bytes (and abort the process where the allocation fails):
//!
//! - `MessageStream` sets no record-length limit on the records inside a chunk (a 723 PB request);
//! - `parse_record` reserves a string's stated length before reading it, even where the record is far shorter (a
//!   3.6 GB request from a 5 kB file).
//!
//! [`BoundedRecords`] drives the same sans-io reader with a record-length limit and checks every string's length
//! against its record before parsing; [`BoundedMessages`] links messages to their channels and schemas as
//! `MessageStream` does: chunk CRCs checked, the summary after the data end skipped.

use std::borrow::Cow;
use std::collections::btree_map::Entry;
use std::collections::BTreeMap;
use std::sync::Arc;

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{parse_record, Channel, McapError, McapResult, Message, Schema};

/// The longest record read: far above any gaitgap writes (a 640×480 depth frame is 1.2 MB, a chunk a few MB),
/// and small enough that a corrupt length costs at most this much memory.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// The records of an MCAP file's bytes, each parsed only after its strings are checked to fit in it.
pub struct BoundedRecords<'a> {
    rest: &'a [u8],
    reader: LinearReader,
}

impl<'a> BoundedRecords<'a> {
    /// Every record with chunks unpacked, chunk CRCs checked and records bounded by [`MAX_RECORD_BYTES`].
    pub fn unpacked(bytes: &'a [u8]) -> BoundedRecords<'a> {
        Self::with_options(
            bytes,
            LinearReaderOptions::default()
                .with_validate_chunk_crcs(true)
                .with_record_length_limit(MAX_RECORD_BYTES),
        )
    }

    /// The top-level records (chunks as records, not unpacked), bounded by the file; up to the data end's end
    /// magic or, with `to_data_end`, only up to the data end (a killed writer wrote no end magic).
    pub fn top_level(bytes: &'a [u8], to_data_end: bool) -> BoundedRecords<'a> {
        Self::with_options(
            bytes,
            LinearReaderOptions::default()
                .with_emit_chunks(true)
                .with_skip_end_magic(to_data_end)
                .with_record_length_limit(bytes.len()),
        )
    }

    fn with_options(bytes: &'a [u8], options: LinearReaderOptions) -> BoundedRecords<'a> {
        BoundedRecords {
            rest: bytes,
            reader: LinearReader::new_with_options(options),
        }
    }
}

impl Iterator for BoundedRecords<'_> {
    type Item = McapResult<Record<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.rest.len());
                    self.reader.insert(len).copy_from_slice(&self.rest[..len]);
                    self.reader.notify_read(len);
                    self.rest = &self.rest[len..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    if let Err(len) = strings_fit(opcode, data) {
                        return Some(Err(McapError::RecordTooLarge {
                            opcode,
                            len: u64::from(len),
                        }));
                    }
                    return Some(parse_record(opcode, data).map(Record::into_owned));
                }
                Err(e) => return Some(Err(e)),
            }
        }
        None
    }
}

/// A field of a record, as far as its length checks go.
#[derive(Clone, Copy)]
enum Field {
    /// Fixed-size fields of this many bytes.
    Fixed(usize),
    /// A string: u32 length, then that many bytes.
    Str,
    /// A map of strings to strings: u32 byte length, then string pairs within it.
    StrMap,
    /// A map or array of fixed-size entries: u32 byte length, then the entries.
    Sized,
}

/// The fields of each record type up to its last string (the MCAP specification's layouts).
fn string_fields(opcode: u8) -> &'static [Field] {
    use mcap::records::op;
    use Field::*;
    match opcode {
        op::HEADER => &[Str, Str],
        op::SCHEMA => &[Fixed(2), Str, Str],
        op::CHANNEL => &[Fixed(4), Str, Str, StrMap],
        op::CHUNK => &[Fixed(28), Str],
        op::CHUNK_INDEX => &[Fixed(32), Sized, Fixed(8), Str],
        op::ATTACHMENT => &[Fixed(16), Str, Str],
        op::ATTACHMENT_INDEX => &[Fixed(40), Str, Str],
        op::METADATA => &[Str, StrMap],
        op::METADATA_INDEX => &[Fixed(16), Str],
        _ => &[],
    }
}

/// Whether every string of a record lies inside it; `Err` gives the first stated length that does not fit. Fields
/// cut short by the record's end are left to the parser, which reports them without allocating.
fn strings_fit(opcode: u8, body: &[u8]) -> Result<(), u32> {
    let length_at = |at: usize| -> Option<u32> {
        let bytes = body.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes(bytes.try_into().ok()?))
    };
    // A u32 length at `at`, and where what it measures ends, if that is within `end`.
    let measured = |at: usize, end: usize| -> Result<Option<usize>, u32> {
        let Some(len) = length_at(at) else {
            return Ok(None);
        };
        let start = at + 4;
        match start.checked_add(len as usize) {
            Some(stop) if stop <= end => Ok(Some(stop)),
            _ => Err(len),
        }
    };
    let mut at = 0usize;
    for field in string_fields(opcode) {
        at = match *field {
            Field::Fixed(n) => at + n,
            Field::Str | Field::Sized => match measured(at, body.len())? {
                Some(stop) => stop,
                None => return Ok(()),
            },
            Field::StrMap => {
                let Some(map_end) = measured(at, body.len())? else {
                    return Ok(());
                };
                let mut entry = at + 4;
                while entry < map_end {
                    match measured(entry, map_end)? {
                        Some(stop) => entry = stop,
                        None => break,
                    }
                }
                map_end
            }
        };
    }
    Ok(())
}

/// The messages of `bytes`, in file order; the first error ends the stream.
pub struct BoundedMessages<'a> {
    records: BoundedRecords<'a>,
    schemas: BTreeMap<u16, Arc<Schema<'static>>>,
    channels: BTreeMap<u16, Arc<Channel<'static>>>,
    past_data_end: bool,
    done: bool,
}

impl<'a> BoundedMessages<'a> {
    /// Reads `bytes` with chunk CRCs checked and records bounded by [`MAX_RECORD_BYTES`].
    pub fn new(bytes: &'a [u8]) -> BoundedMessages<'a> {
        BoundedMessages {
            records: BoundedRecords::unpacked(bytes),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            past_data_end: false,
            done: false,
        }
    }

    fn add_channel(&mut self, channel: mcap::records::Channel) -> McapResult<()> {
        let schema = match channel.schema_id {
            0 => None,
            id => Some(
                self.schemas
                    .get(&id)
                    .cloned()
                    .ok_or_else(|| McapError::UnknownSchema(channel.topic.clone(), id))?,
            ),
        };
        let linked = Channel {
            id: channel.id,
            topic: channel.topic,
            schema,
            message_encoding: channel.message_encoding,
            metadata: channel.metadata,
        };
        let topic = linked.topic.clone();
        insert_consistent(&mut self.channels, linked.id, linked, || {
            McapError::ConflictingChannels(topic)
        })
    }

    fn add_schema(
        &mut self,
        header: mcap::records::SchemaHeader,
        data: Cow<[u8]>,
    ) -> McapResult<()> {
        let schema = Schema {
            id: header.id,
            name: header.name,
            encoding: header.encoding,
            data: Cow::Owned(data.into_owned()),
        };
        let name = schema.name.clone();
        insert_consistent(&mut self.schemas, schema.id, schema, || {
            McapError::ConflictingSchemas(name)
        })
    }
}

/// Records `value` under `id`; a record repeated with the same content is accepted (the summary and every chunk
/// repeat them), one with other content is the conflict `conflict` builds.
fn insert_consistent<T: PartialEq>(
    map: &mut BTreeMap<u16, Arc<T>>,
    id: u16,
    value: T,
    conflict: impl FnOnce() -> McapError,
) -> McapResult<()> {
    match map.entry(id) {
        Entry::Occupied(known) if **known.get() != value => Err(conflict()),
        Entry::Occupied(_) => Ok(()),
        Entry::Vacant(slot) => {
            slot.insert(Arc::new(value));
            Ok(())
        }
    }
}

impl Iterator for BoundedMessages<'_> {
    type Item = McapResult<Message<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = loop {
            let record = match self.records.next()? {
                Ok(record) => record,
                Err(e) => break Err(e),
            };
            // The summary repeats schemas and channels; read on to the end magic without re-linking them.
            if self.past_data_end {
                continue;
            }
            let linked = match record {
                Record::Schema { header, data } => self.add_schema(header, data),
                Record::Channel(channel) => self.add_channel(channel),
                Record::Message { header, data } => {
                    break match self.channels.get(&header.channel_id) {
                        Some(channel) => Ok(Message {
                            channel: Arc::clone(channel),
                            sequence: header.sequence,
                            log_time: header.log_time,
                            publish_time: header.publish_time,
                            data: Cow::Owned(data.into_owned()),
                        }),
                        None => Err(McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        )),
                    }
                }
                Record::DataEnd(_) => {
                    self.past_data_end = true;
                    Ok(())
                }
                _ => Ok(()),
            };
            if let Err(e) = linked {
                break Err(e);
            }
        };
        if item.is_err() {
            self.done = true;
        }
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_longer_than_its_record_is_refused_before_parsing() {
        use mcap::records::op;
        // A channel record of 20 bytes whose topic claims 3.6 GB.
        let mut channel = vec![1, 0, 0, 0];
        channel.extend(3_641_860_677u32.to_le_bytes());
        channel.extend([b'x'; 12]);
        assert_eq!(strings_fit(op::CHANNEL, &channel), Err(3_641_860_677));
        // The same record with an honest topic and a metadata map whose inner key runs past the map.
        let mut honest = vec![1, 0, 0, 0];
        honest.extend(1u32.to_le_bytes());
        honest.push(b't');
        honest.extend(0u32.to_le_bytes());
        honest.extend(8u32.to_le_bytes());
        honest.extend(100u32.to_le_bytes());
        honest.extend([b'k'; 4]);
        assert_eq!(strings_fit(op::CHANNEL, &honest), Err(100));
        // Lengths that fit pass; messages have no strings.
        assert_eq!(strings_fit(op::CHANNEL, &honest[..13]), Ok(()));
        assert_eq!(strings_fit(op::MESSAGE, &channel), Ok(()));
    }

    #[test]
    fn the_fuzzers_file_is_read_without_its_3_6_gb_string() {
        // Found by the `mcap_recover` fuzz target: a header record whose string claims 3.6 GB, in a 4.7 kB file.
        let bytes = include_bytes!("../../tests/data/fuzz/mcap_string_length_past_record.mcap");
        let first = BoundedRecords::top_level(bytes, true)
            .find_map(Result::err)
            .expect("the damage is found");
        assert!(matches!(first, McapError::RecordTooLarge { .. }), "{first}");
        assert!(BoundedMessages::new(bytes).any(|m| m.is_err()));
    }
}
