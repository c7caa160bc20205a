//! Reading a recording back: every record in file order, chunk CRCs checked.

use std::collections::BTreeMap;

use mcap::records::Record;

use crate::error::{RecordError, Result};

/// One channel of a recording.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ChannelSummary {
    /// The channel id.
    pub id: u16,
    /// Its topic.
    pub topic: String,
    /// Its schema's name (`nav_msgs/msg/Odometry`, `ferrobot.TaskStatus`).
    pub schema: String,
    /// The schema's encoding (`ros2msg`, `jsonschema`).
    pub schema_encoding: String,
    /// The messages' encoding (`cdr`, `json`).
    pub message_encoding: String,
    /// How many messages it has.
    pub messages: u64,
}

/// One message of a recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordedMessage {
    /// The channel's topic.
    pub topic: String,
    /// Sequence number on the channel (from 1).
    pub sequence: u32,
    /// Log time (ns since the task started).
    pub log_time_ns: u64,
    /// The payload (CDR or JSON).
    pub data: Vec<u8>,
}

/// A whole recording, read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// The header's profile (`ros2`).
    pub profile: String,
    /// The header's library (`ferrobot-record 0.1.0`).
    pub library: String,
    /// Channels in id order.
    pub channels: Vec<ChannelSummary>,
    /// Schema texts by schema name.
    pub schemas: BTreeMap<String, String>,
    /// Metadata records by name (`ferrobot`, `ferrobot.outcome`).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Every message, in file order.
    pub messages: Vec<RecordedMessage>,
}

impl Recording {
    /// Messages on `topic`.
    pub fn count(&self, topic: &str) -> u64 {
        self.channels.iter().filter(|c| c.topic == topic).map(|c| c.messages).sum()
    }

    /// Log time of the last message (ns): the recording's duration.
    pub fn duration_ns(&self) -> u64 {
        self.messages.iter().map(|m| m.log_time_ns).max().unwrap_or(0)
    }

    /// The messages on `topic`, in order.
    pub fn on<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a RecordedMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic == topic)
    }
}

/// Reads a recording: header, schemas, channels, messages and metadata, in file order. A file
/// that is cut short, corrupt or not MCAP is an error that says so and at which record.
pub fn read_recording(bytes: &[u8]) -> Result<Recording> {
    let records = mcap::read::ChunkFlattener::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
        .map_err(|e| RecordError::Read { reason: reason(&e), record: 0 })?;
    let mut recording = Recording::default();
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut topics: BTreeMap<u16, usize> = BTreeMap::new();
    let mut footer = false;
    for (index, record) in records.enumerate() {
        let record = record.map_err(|e| RecordError::Read { reason: reason(&e), record: index })?;
        let bad = |reason: String| RecordError::Read { reason, record: index };
        match record {
            Record::Header(header) => {
                recording.profile = header.profile;
                recording.library = header.library;
            }
            Record::Schema { header, data } => {
                let text = String::from_utf8_lossy(&data).into_owned();
                recording.schemas.insert(header.name.clone(), text);
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(channel) => {
                if topics.contains_key(&channel.id) {
                    continue;
                }
                let (schema, schema_encoding) = schemas.get(&channel.schema_id).cloned().ok_or_else(|| {
                    bad(format!(
                        "channel {} names schema {}, which comes nowhere before it",
                        channel.topic, channel.schema_id
                    ))
                })?;
                topics.insert(channel.id, recording.channels.len());
                recording.channels.push(ChannelSummary {
                    id: channel.id,
                    topic: channel.topic,
                    schema,
                    schema_encoding,
                    message_encoding: channel.message_encoding,
                    messages: 0,
                });
            }
            Record::Message { header, data } => {
                let &slot = topics.get(&header.channel_id).ok_or_else(|| {
                    bad(format!("a message on channel {}, which comes nowhere before it", header.channel_id))
                })?;
                let channel = &mut recording.channels[slot];
                channel.messages += 1;
                recording.messages.push(RecordedMessage {
                    topic: channel.topic.clone(),
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    data: data.into_owned(),
                });
            }
            Record::Metadata(metadata) => {
                recording.metadata.insert(metadata.name, metadata.metadata);
            }
            Record::Footer(_) => footer = true,
            _ => {}
        }
    }
    if !footer {
        return Err(RecordError::Read {
            reason: "the file ends before its footer".into(),
            record: recording.messages.len(),
        });
    }
    Ok(recording)
}

/// The mcap crate's error in words a user can act on.
fn reason(error: &mcap::McapError) -> String {
    match error {
        mcap::McapError::BadMagic => "not an MCAP file: it does not start and end with the MCAP magic bytes".into(),
        mcap::McapError::UnexpectedEof => "the file ends in the middle of a record".into(),
        other => format!("not a valid MCAP file: {other}"),
    }
}

/// Where two recordings first differ, as JSON (`null` when they are the same): the header,
/// schemas, channels, metadata or the first message that is not the same.
pub fn first_difference(a: &Recording, b: &Recording) -> Option<serde_json::Value> {
    use serde_json::json;
    if (a.profile.as_str(), a.library.as_str()) != (b.profile.as_str(), b.library.as_str()) {
        return Some(json!({"what": "header", "recorded": a.library, "rerun": b.library}));
    }
    if a.channels.iter().map(|c| (&c.topic, &c.schema)).ne(b.channels.iter().map(|c| (&c.topic, &c.schema))) {
        return Some(json!({"what": "channels"}));
    }
    if a.schemas != b.schemas {
        return Some(json!({"what": "schemas"}));
    }
    for (index, (x, y)) in a.messages.iter().zip(&b.messages).enumerate() {
        if x != y {
            let text = |m: &RecordedMessage| match std::str::from_utf8(&m.data) {
                Ok(s) if m.data.first() == Some(&b'{') => json!(s),
                _ => json!(format!("{} bytes", m.data.len())),
            };
            return Some(json!({
                "what": "message",
                "index": index,
                "recorded": {"topic": x.topic, "sequence": x.sequence, "log_time_ns": x.log_time_ns, "data": text(x)},
                "rerun": {"topic": y.topic, "sequence": y.sequence, "log_time_ns": y.log_time_ns, "data": text(y)},
            }));
        }
    }
    if a.messages.len() != b.messages.len() {
        return Some(json!({"what": "message count", "recorded": a.messages.len(), "rerun": b.messages.len()}));
    }
    for name in a.metadata.keys().chain(b.metadata.keys()) {
        if a.metadata.get(name) != b.metadata.get(name) {
            return Some(
                json!({"what": "metadata", "name": name, "recorded": a.metadata.get(name), "rerun": b.metadata.get(name)}),
            );
        }
    }
    None
}
