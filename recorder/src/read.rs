//! Reading a recording back, tolerantly: a file cut short (a crash, a power cut) reads up to
//! its last complete chunk.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;

use crate::error::ReadError;

/// A channel as the file declares it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadChannel {
    /// The topic.
    pub topic: String,
    /// The message encoding.
    pub message_encoding: String,
    /// The schema's name (empty without one).
    pub schema_name: String,
    /// The schema's encoding (empty without one).
    pub schema_encoding: String,
}

/// One message, in file order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadMessage {
    /// Index into [`Recording::channels`].
    pub channel: usize,
    /// Log time, nanoseconds.
    pub log_time_ns: u64,
    /// The payload.
    pub data: Vec<u8>,
}

/// What a recording holds, in file order.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The channels, in order of appearance.
    pub channels: Vec<ReadChannel>,
    /// The metadata records, in order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// The messages, in file order.
    pub messages: Vec<ReadMessage>,
    /// Why reading stopped before the file's end, when it did (a file cut short).
    pub truncated: Option<String>,
}

impl Recording {
    /// The index of the channel of `topic`.
    pub fn channel(&self, topic: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.topic == topic)
    }

    /// The messages of `topic`, in file order.
    pub fn messages_of<'a>(&'a self, topic: &str) -> impl Iterator<Item = &'a ReadMessage> + 'a {
        let ch = self.channel(topic);
        self.messages.iter().filter(move |m| Some(m.channel) == ch)
    }

    /// The first metadata record named `name`.
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata.iter().find(|(n, _)| n == name).map(|(_, m)| m)
    }
}

/// Read `path` whole; see [`read_bytes`].
pub fn read_file(path: &Path) -> Result<Recording, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_owned(), source })?;
    read_bytes(&bytes, path)
}

/// Read an MCAP file's bytes (`path` only names it in errors). Chunk CRCs are checked; the
/// first record that is cut short or fails its check ends the reading and is reported in
/// [`Recording::truncated`], with everything before it kept.
pub fn read_bytes(bytes: &[u8], path: &Path) -> Result<Recording, ReadError> {
    let not_mcap = |source| ReadError::NotMcap { path: PathBuf::from(path), source };
    let reader = ChunkFlattener::new_with_options(bytes, Options::IgnoreEndMagic | Options::ValidateChunkCrcs)
        .map_err(not_mcap)?;
    let mut out = Recording::default();
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut channels: BTreeMap<u16, usize> = BTreeMap::new();
    for (i, record) in reader.enumerate() {
        let record = match record {
            Ok(r) => r,
            Err(e) if i == 0 => return Err(not_mcap(e)),
            Err(e) => {
                out.truncated = Some(e.to_string());
                break;
            }
        };
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) => {
                if channels.contains_key(&c.id) {
                    continue;
                }
                let (schema_name, schema_encoding) = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.insert(c.id, out.channels.len());
                out.channels.push(ReadChannel {
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    schema_name,
                    schema_encoding,
                });
            }
            Record::Message { header, data } => {
                if let Some(&channel) = channels.get(&header.channel_id) {
                    out.messages.push(ReadMessage { channel, log_time_ns: header.log_time, data: data.into_owned() });
                }
            }
            Record::Metadata(m) => out.metadata.push((m.name, m.metadata)),
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    Ok(out)
}
