//! The recorder's settings: the `[recorder]` section of a vehicle file.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChunkCompression {
    /// zstd at its default level (single-threaded).
    #[default]
    Zstd,
    /// Uncompressed chunks.
    None,
}

/// The recorder's settings; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecorderConfig {
    /// Record at all.
    pub enabled: bool,
    /// The recording directory (created when missing); the quota covers every `.mcap` file
    /// in it.
    pub dir: PathBuf,
    /// A file is closed and the next one started once it reaches this size, bytes.
    pub max_file_bytes: u64,
    /// ... or once its first message is this old, seconds of log time.
    pub max_file_age_s: f64,
    /// The directory's `.mcap` files may take this much, bytes: the oldest are removed first,
    /// never the file being written; when that is not enough, views stop (an alarm).
    pub quota_bytes: u64,
    /// A chunk is closed at the latest this long after its first message, seconds (a crash
    /// loses at most this much).
    pub chunk_interval_s: f64,
    /// ... or once it holds this many uncompressed bytes.
    pub chunk_bytes: u64,
    /// Chunk compression.
    pub compression: ChunkCompression,
    /// `fsync` each closed chunk, so that a power cut loses at most the open chunk too.
    pub sync_chunks: bool,
    /// Core inputs queued for the writer at most; one more marks the file not replayable.
    pub core_queue: usize,
    /// Views queued for the writer at most; more are dropped (counted).
    pub view_queue: usize,
    /// Camera views per second at most.
    pub camera_hz: f64,
    /// Camera views are downsampled to this width, pixels.
    pub camera_width_px: u32,
    /// The planning window as a grid view, per second at most.
    pub grid_hz: f64,
}

impl Default for RecorderConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            dir: PathBuf::from("recordings"),
            max_file_bytes: 512 << 20,
            max_file_age_s: 600.0,
            quota_bytes: 16 << 30,
            chunk_interval_s: 1.0,
            chunk_bytes: 4 << 20,
            compression: ChunkCompression::Zstd,
            sync_chunks: true,
            core_queue: 16_384,
            view_queue: 1_024,
            camera_hz: 2.0,
            camera_width_px: 640,
            grid_hz: 1.0,
        }
    }
}

impl RecorderConfig {
    /// The chunk interval, nanoseconds (at least 1 ms).
    pub(crate) fn chunk_interval_ns(&self) -> u64 {
        (self.chunk_interval_s.max(1e-3) * 1e9) as u64
    }

    /// The file age limit, nanoseconds.
    pub(crate) fn max_file_age_ns(&self) -> u64 {
        (self.max_file_age_s.max(1e-3) * 1e9) as u64
    }
}
