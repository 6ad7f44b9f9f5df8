//! Reading the messages of an MCAP file whose bytes cannot be trusted (a killed run's log, a file given to
//! `gaitgap log validate`), with every record's length bounded.
//!
//! `mcap`'s own `MessageStream` sets no record-length limit on the records inside a chunk, so one corrupt
//! length word there makes it reserve that many bytes (found by the property tests: a 723 PB request, and the
//! process aborts). This reader drives the same sans-io reader with a limit and links messages to their channels
//! and schemas as `MessageStream` does: chunk CRCs checked, the summary after the data end skipped.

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

/// The messages of `bytes`, in file order; the first error ends the stream.
pub struct BoundedMessages<'a> {
    rest: &'a [u8],
    reader: LinearReader,
    schemas: BTreeMap<u16, Arc<Schema<'static>>>,
    channels: BTreeMap<u16, Arc<Channel<'static>>>,
    past_data_end: bool,
    done: bool,
}

impl<'a> BoundedMessages<'a> {
    /// Reads `bytes` with chunk CRCs checked and records bounded by [`MAX_RECORD_BYTES`] (and by the file for
    /// records outside chunks).
    pub fn new(bytes: &'a [u8]) -> BoundedMessages<'a> {
        BoundedMessages {
            rest: bytes,
            reader: LinearReader::new_with_options(
                LinearReaderOptions::default()
                    .with_validate_chunk_crcs(true)
                    .with_record_length_limit(MAX_RECORD_BYTES),
            ),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            past_data_end: false,
            done: false,
        }
    }

    /// The next record, chunks unpacked.
    fn next_record(&mut self) -> Option<McapResult<Record<'static>>> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.rest.len());
                    self.reader.insert(len).copy_from_slice(&self.rest[..len]);
                    self.reader.notify_read(len);
                    self.rest = &self.rest[len..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    return Some(parse_record(opcode, data).map(Record::into_owned));
                }
                Err(e) => return Some(Err(e)),
            }
        }
        None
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
            let record = match self.next_record()? {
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
