//! The recorder's settings: the `[recorder]` section of a vehicle file.

use std::path::PathBuf;

use glide_params::{Validate, Validator};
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
    /// Each live core that can show its state (the UGV's, but an isolated planner; a UAV's
    /// geolocation) records it this often, seconds of the vehicle's clock, so that a replay
    /// of a rotated file may start there (0: never).
    pub keyframe_every_s: f64,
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
            keyframe_every_s: 10.0,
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

impl Validate for RecorderConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("dir", !self.dir.as_os_str().is_empty(), "the recording directory is empty");
        v.check("max_file_bytes", self.max_file_bytes > 0, "a file must hold at least one byte");
        v.positive("max_file_age_s", self.max_file_age_s);
        v.check("quota_bytes", self.quota_bytes > 0, "the quota must be at least one byte");
        v.range("chunk_interval_s", self.chunk_interval_s, 0.001, 60.0);
        v.check("chunk_bytes", self.chunk_bytes > 0, "a chunk must hold at least one byte");
        v.check("core_queue", self.core_queue > 0, "the core-input queue must hold at least one message");
        v.check("view_queue", self.view_queue > 0, "the view queue must hold at least one message");
        v.positive("camera_hz", self.camera_hz);
        v.check("camera_width_px", self.camera_width_px > 0, "the camera view must be at least one pixel wide");
        v.positive("grid_hz", self.grid_hz);
        v.range("keyframe_every_s", self.keyframe_every_s, 0.0, 3600.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_bad_values_are_named() {
        let mut v = Validator::new();
        RecorderConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let bad = RecorderConfig { chunk_interval_s: 0.0, core_queue: 0, camera_hz: f64::NAN, ..Default::default() };
        let mut v = Validator::new();
        bad.validate(&mut v);
        let keys: Vec<String> = v.into_problems().into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["chunk_interval_s", "core_queue", "camera_hz"]);
    }
}
