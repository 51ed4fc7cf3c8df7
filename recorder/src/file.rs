//! One open MCAP file of a recording: its writer, its channels, the age of its open chunk.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use mcap::records::{MessageHeader, Metadata};
use mcap::{WriteOptions, Writer};

use crate::channel::ChannelSpec;
use crate::config::{ChunkCompression, RecorderConfig};
use crate::error::RecordError;
use crate::metadata::FileMetadata;
use crate::sink::FileSink;

/// An MCAP file being written.
pub(crate) struct McapFile {
    path: PathBuf,
    writer: Writer<FileSink>,
    written: Arc<AtomicU64>,
    /// MCAP channel id and next sequence number, per recorder channel (registered lazily).
    channels: Vec<Option<(u16, u32)>>,
    /// Log time of the first message of the file.
    pub(crate) first_ns: u64,
    /// Log time of the first message of the open chunk, if one is open.
    chunk_since_ns: Option<u64>,
    /// Messages written.
    pub(crate) messages: u64,
}

impl std::fmt::Debug for McapFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapFile").field("path", &self.path).field("messages", &self.messages).finish_non_exhaustive()
    }
}

impl McapFile {
    /// Create `path` and write its header and `metadata`; the first message is at `first_ns`.
    pub(crate) fn create(
        path: &Path,
        cfg: &RecorderConfig,
        metadata: &FileMetadata,
        first_ns: u64,
    ) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io { path: path.to_owned(), source })?;
        let written = Arc::new(AtomicU64::new(0));
        let sink = FileSink::new(file, written.clone(), cfg.sync_chunks);
        let compression = match cfg.compression {
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::None => None,
        };
        // Chunks are buffered and written whole when they close, so a killed process leaves
        // a file that ends after its last closed chunk (at worst with a partial record
        // readers stop at), never a chunk header promising data that is not there.
        let options = WriteOptions::new()
            .compression(compression)
            .compression_threads(0)
            .chunk_size(Some(cfg.chunk_bytes.max(1 << 10)))
            .disable_seeking(true)
            .profile("")
            .library(format!("glide-recorder {}", crate::build::VERSION));
        let mcap = |source| RecordError::Mcap { path: path.to_owned(), source };
        let mut writer = options.create(sink).map_err(mcap)?;
        for (name, map) in metadata.records() {
            writer.write_metadata(&Metadata { name: name.clone(), metadata: map.clone() }).map_err(mcap)?;
        }
        writer.flush().map_err(mcap)?;
        Ok(Self {
            path: path.to_owned(),
            writer,
            written,
            channels: Vec::new(),
            first_ns,
            chunk_since_ns: None,
            messages: 0,
        })
    }

    /// The file's path.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Bytes that reached the file so far.
    pub(crate) fn bytes(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }

    fn mcap_err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap { path: self.path.clone(), source }
    }

    /// Write one message of recorder channel `index` (`spec`) at `log_time_ns`.
    pub(crate) fn write(
        &mut self,
        index: usize,
        spec: &ChannelSpec,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        if self.channels.len() <= index {
            self.channels.resize(index + 1, None);
        }
        let (id, sequence) = match self.channels[index] {
            Some(c) => c,
            None => {
                let schema_id = match &spec.schema {
                    Some(s) => self.writer.add_schema(&s.name, &s.encoding, &s.data).map_err(|e| self.mcap_err(e))?,
                    None => 0,
                };
                let id = self
                    .writer
                    .add_channel(schema_id, &spec.topic, &spec.message_encoding, &BTreeMap::new())
                    .map_err(|e| self.mcap_err(e))?;
                (id, 0)
            }
        };
        self.channels[index] = Some((id, sequence.wrapping_add(1)));
        let header = MessageHeader { channel_id: id, sequence, log_time: log_time_ns, publish_time: log_time_ns };
        self.writer.write_to_known_channel(&header, data).map_err(|e| self.mcap_err(e))?;
        self.chunk_since_ns.get_or_insert(log_time_ns);
        self.messages += 1;
        Ok(())
    }

    /// Whether the open chunk is at least `interval_ns` old at `now_ns`.
    pub(crate) fn chunk_due(&self, now_ns: u64, interval_ns: u64) -> bool {
        self.chunk_since_ns.is_some_and(|since| now_ns.saturating_sub(since) >= interval_ns)
    }

    /// Close the open chunk (written whole, then flushed and, if configured, synced).
    pub(crate) fn close_chunk(&mut self) -> Result<(), RecordError> {
        self.chunk_since_ns = None;
        self.writer.flush().map_err(|e| self.mcap_err(e))
    }

    /// Write a metadata record now (closes the open chunk).
    pub(crate) fn metadata(&mut self, name: &str, map: BTreeMap<String, String>) -> Result<(), RecordError> {
        self.chunk_since_ns = None;
        self.writer.write_metadata(&Metadata { name: name.to_owned(), metadata: map }).map_err(|e| self.mcap_err(e))?;
        self.writer.flush().map_err(|e| self.mcap_err(e))
    }

    /// Close the last chunk, write the summary and the footer.
    pub(crate) fn finish(mut self) -> Result<PathBuf, RecordError> {
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        let mut sink = self.writer.into_inner();
        std::io::Write::flush(&mut sink).map_err(|source| RecordError::Io { path: self.path.clone(), source })?;
        Ok(self.path)
    }
}
