//! The recorder: messages in (log time, channel, bytes), chunked MCAP files out, rotated by
//! size and age under a disk quota.
//!
//! It does the file IO and nothing else: no threads, no clocks. Time is the log time the
//! caller gives (UTC nanoseconds on a vehicle, simulated time from a fixed epoch in the
//! simulator); [`Recorder::tick`] closes a chunk that has been open a chunk interval when no
//! message comes to do it. [`crate::queue`] puts it behind a bounded queue and a thread.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::channel::{ChannelId, ChannelKind, ChannelSpec};
use crate::config::RecorderConfig;
use crate::error::RecordError;
use crate::file::McapFile;
use crate::metadata::{FileMetadata, NOT_REPLAYABLE};
use crate::quota;

/// A condition the operator should see (`glide status` shows it as an alarm).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Alarm {
    /// The directory's recordings exceed the quota even with every older file removed:
    /// views are not written until they fit again (core inputs still are).
    QuotaExceeded {
        /// Bytes the directory's `.mcap` files take.
        used_bytes: u64,
        /// The quota, bytes.
        quota_bytes: u64,
    },
    /// Core inputs were lost (the live queue overflowed): the current file is marked not
    /// replayable.
    CoreInputsLost {
        /// How many, since the recorder started.
        lost: u64,
    },
    /// A write failed; the recorder keeps trying with the next message.
    WriteFailed(String),
}

/// What a [`Recorder::write`] did with a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Written {
    /// It is in the open chunk.
    Recorded,
    /// A view not written while the quota cannot be met (counted).
    Dropped,
}

/// Counters over the recorder's life.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecorderStats {
    /// Messages written.
    pub messages: u64,
    /// Bytes of message data written (before compression).
    pub message_bytes: u64,
    /// Files finished (rotated away or closed).
    pub files_finished: u64,
    /// Files removed for the quota.
    pub files_removed: u64,
    /// Views not written (quota, or dropped by the queue under load).
    pub views_dropped: u64,
    /// Core inputs lost by the queue.
    pub core_inputs_lost: u64,
}

/// Where files go: one fixed file, or a rotating set in a directory.
#[derive(Debug, Clone)]
enum Target {
    /// One file, never rotated (`glide sim --mcap FILE`).
    Fixed(PathBuf),
    /// `<dir>/<prefix>-<UTC>-<n>.mcap`, rotated and under the quota.
    Rotating { prefix: String, next: u32 },
}

/// The recorder (see the module docs).
#[derive(Debug)]
pub struct Recorder {
    cfg: RecorderConfig,
    target: Target,
    metadata: FileMetadata,
    channels: Vec<ChannelSpec>,
    /// The latest message of each latched channel, by channel index.
    latched: BTreeMap<usize, Vec<u8>>,
    file: Option<McapFile>,
    /// The file's not-replayable mark is written.
    marked: bool,
    quota_exceeded: Option<(u64, u64)>,
    last_error: Option<String>,
    stats: RecorderStats,
}

impl Recorder {
    /// A rotating recorder of files named after `prefix` (the vehicle's name) in `cfg.dir`
    /// (created when missing), each starting with `metadata`.
    pub fn rotating(cfg: RecorderConfig, prefix: &str, metadata: FileMetadata) -> Result<Self, RecordError> {
        std::fs::create_dir_all(&cfg.dir).map_err(|source| RecordError::Io { path: cfg.dir.clone(), source })?;
        Ok(Self::with_target(cfg, Target::Rotating { prefix: prefix.to_owned(), next: 1 }, metadata))
    }

    /// A recorder of exactly one file at `path`, with no rotation and no quota.
    pub fn single_file(path: &Path, mut cfg: RecorderConfig, metadata: FileMetadata) -> Result<Self, RecordError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| RecordError::Io { path: dir.to_owned(), source })?;
        }
        cfg.max_file_bytes = u64::MAX;
        cfg.max_file_age_s = f64::INFINITY;
        cfg.quota_bytes = u64::MAX;
        Ok(Self::with_target(cfg, Target::Fixed(path.to_owned()), metadata))
    }

    fn with_target(cfg: RecorderConfig, target: Target, metadata: FileMetadata) -> Self {
        Self {
            cfg,
            target,
            metadata,
            channels: Vec::new(),
            latched: BTreeMap::new(),
            file: None,
            marked: false,
            quota_exceeded: None,
            last_error: None,
            stats: RecorderStats::default(),
        }
    }

    /// Register a channel (it is written into each file before its first message there; a
    /// latched one's latest message starts each later file, at the file's first log time).
    pub fn channel(&mut self, spec: ChannelSpec) -> ChannelId {
        self.channels.push(spec);
        ChannelId(self.channels.len() - 1)
    }

    /// The channel registered as `id`.
    pub fn spec(&self, id: ChannelId) -> Option<&ChannelSpec> {
        self.channels.get(id.0)
    }

    /// The settings.
    pub fn config(&self) -> &RecorderConfig {
        &self.cfg
    }

    /// Write `data` on `channel` at `log_time_ns` (UTC nanoseconds). Rotates first when the
    /// file is full or old; closes the chunk when it has been open a chunk interval. A view
    /// is not written while the quota cannot be met.
    pub fn write(&mut self, log_time_ns: u64, channel: ChannelId, data: &[u8]) -> Result<Written, RecordError> {
        let spec = self.channels.get(channel.0).ok_or(RecordError::UnknownChannel(channel.0))?;
        if spec.kind == ChannelKind::View && self.quota_exceeded.is_some() {
            self.stats.views_dropped += 1;
            return Ok(Written::Dropped);
        }
        let result = self.write_inner(log_time_ns, channel.0, data);
        self.note(result).map(|()| Written::Recorded)
    }

    fn write_inner(&mut self, log_time_ns: u64, index: usize, data: &[u8]) -> Result<(), RecordError> {
        self.rotate_if_due(log_time_ns)?;
        if self.file.is_none() {
            self.open(log_time_ns)?;
        }
        let Some(file) = &mut self.file else { return Err(RecordError::Closed) };
        file.write(index, &self.channels[index], log_time_ns, data)?;
        self.stats.messages += 1;
        self.stats.message_bytes += data.len() as u64;
        if self.channels[index].latched {
            self.latched.insert(index, data.to_vec());
        }
        if file.chunk_due(log_time_ns, self.cfg.chunk_interval_ns()) {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Close the open chunk if it has been open a chunk interval at `now_ns` (call about
    /// every quarter interval when messages may stop).
    pub fn tick(&mut self, now_ns: u64) -> Result<(), RecordError> {
        let due = self.file.as_ref().is_some_and(|f| f.chunk_due(now_ns, self.cfg.chunk_interval_ns()));
        if due {
            let result = self.close_chunk();
            return self.note(result);
        }
        Ok(())
    }

    /// Core inputs were lost `lost` at a time (the queue overflowed): mark the current file
    /// not replayable (once per file) and raise [`Alarm::CoreInputsLost`].
    pub fn core_inputs_lost(&mut self, log_time_ns: u64, lost: u64) -> Result<(), RecordError> {
        self.stats.core_inputs_lost += lost;
        if self.marked {
            return Ok(());
        }
        let result = (|| {
            if self.file.is_none() {
                self.open(log_time_ns)?;
            }
            let Some(file) = &mut self.file else { return Err(RecordError::Closed) };
            let map = BTreeMap::from([
                ("lost_core_inputs".to_owned(), lost.to_string()),
                ("at_log_time_ns".to_owned(), log_time_ns.to_string()),
                ("reason".to_owned(), "the recorder's core-input queue overflowed".to_owned()),
            ]);
            file.metadata(NOT_REPLAYABLE, map)
        })();
        self.marked = result.is_ok();
        self.note(result)
    }

    /// Views dropped outside the recorder (by the queue), to count them.
    pub fn views_dropped(&mut self, n: u64) {
        self.stats.views_dropped += n;
    }

    /// The alarms now raised.
    pub fn alarms(&self) -> Vec<Alarm> {
        let mut alarms = Vec::new();
        if let Some((used_bytes, quota_bytes)) = self.quota_exceeded {
            alarms.push(Alarm::QuotaExceeded { used_bytes, quota_bytes });
        }
        if self.stats.core_inputs_lost > 0 {
            alarms.push(Alarm::CoreInputsLost { lost: self.stats.core_inputs_lost });
        }
        if let Some(e) = &self.last_error {
            alarms.push(Alarm::WriteFailed(e.clone()));
        }
        alarms
    }

    /// The counters.
    pub fn stats(&self) -> &RecorderStats {
        &self.stats
    }

    /// The file being written, if one is open.
    pub fn current_file(&self) -> Option<&Path> {
        self.file.as_ref().map(McapFile::path)
    }

    /// Finish the open file (summary and footer): it then reads like any complete MCAP.
    pub fn finish(&mut self) -> Result<Option<PathBuf>, RecordError> {
        match self.file.take() {
            Some(f) => {
                self.stats.files_finished += 1;
                f.finish().map(Some)
            }
            None => Ok(None),
        }
    }

    /// Keep the latest error as an alarm; a success clears it.
    fn note(&mut self, result: Result<(), RecordError>) -> Result<(), RecordError> {
        match &result {
            Ok(()) => self.last_error = None,
            Err(e) => self.last_error = Some(e.to_string()),
        }
        result
    }

    fn rotate_if_due(&mut self, log_time_ns: u64) -> Result<(), RecordError> {
        let Some(file) = &self.file else { return Ok(()) };
        let full = file.bytes() >= self.cfg.max_file_bytes;
        let old = log_time_ns.saturating_sub(file.first_ns) >= self.cfg.max_file_age_ns();
        if (full || old) && file.messages > 0 {
            self.finish()?;
            self.open(log_time_ns)?;
        }
        Ok(())
    }

    fn open(&mut self, log_time_ns: u64) -> Result<(), RecordError> {
        let path = match &mut self.target {
            Target::Fixed(p) => p.clone(),
            Target::Rotating { prefix, next } => {
                *next += 1;
                self.cfg.dir.join(crate::naming::file_name(prefix, log_time_ns, *next - 1))
            }
        };
        let mut file = McapFile::create(&path, &self.cfg, &self.metadata, log_time_ns)?;
        for (&index, data) in &self.latched {
            file.write(index, &self.channels[index], log_time_ns, data)?;
            self.stats.messages += 1;
            self.stats.message_bytes += data.len() as u64;
        }
        self.marked = false;
        self.file = Some(file);
        self.enforce_quota()
    }

    fn close_chunk(&mut self) -> Result<(), RecordError> {
        if let Some(f) = &mut self.file {
            f.close_chunk()?;
        }
        self.enforce_quota()
    }

    fn enforce_quota(&mut self) -> Result<(), RecordError> {
        if self.cfg.quota_bytes == u64::MAX || matches!(self.target, Target::Fixed(_)) {
            return Ok(());
        }
        let pass = quota::enforce(&self.cfg.dir, self.cfg.quota_bytes, self.current_file())?;
        self.stats.files_removed += pass.removed.len() as u64;
        self.quota_exceeded =
            (pass.used_bytes > self.cfg.quota_bytes).then_some((pass.used_bytes, self.cfg.quota_bytes));
        Ok(())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
