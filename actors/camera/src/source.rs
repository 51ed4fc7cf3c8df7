//! Where frames come from: a [`FrameSource`] announces each frame's size and capture time,
//! then writes its pixels, converted to RGB8, into the destination it is handed (the
//! shared-memory loan). Sources block: each runs on a thread of its own, never on a tokio
//! worker.

mod folder;
#[cfg(feature = "v4l2")]
mod v4l2;

use std::time::Duration;

pub use folder::FolderSource;
#[cfg(feature = "v4l2")]
pub use v4l2::V4l2Source;

use crate::{CameraSourceConfig, SourceKind};

/// A frame a source has ready.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameInfo {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Time of exposure, nanoseconds of CLOCK_MONOTONIC.
    pub capture_time_ns: u64,
    /// Frames the source lost or passed over since the previous one (frames a driver
    /// dropped, files that could not be read).
    pub skipped: u64,
}

/// What a source has after a wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// A frame, to be written by [`FrameSource::write_frame`].
    Frame(FrameInfo),
    /// Nothing yet: ask again.
    Idle,
    /// The source has no more frames (a replay that does not loop).
    End,
}

/// Why a source has no frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SourceError {
    /// The source cannot be opened, or is gone (device unplugged, folder empty): the actor
    /// raises its alarm and opens it again later.
    #[error("{0}")]
    Unavailable(String),
    /// This one frame cannot be delivered; the next may.
    #[error("{0}")]
    Frame(String),
}

/// A camera: frames announced, then converted into a destination.
pub trait FrameSource: Send {
    /// What this source is, for `glide status` and the logs.
    fn describe(&self) -> String;

    /// Wait at most `wait` (blocking the thread) for the next frame. A source that sleeps
    /// parks the thread, so that unparking it ends the wait early.
    fn next_frame(&mut self, wait: Duration) -> Result<Next, SourceError>;

    /// Write the frame [`FrameSource::next_frame`] announced into `dst` as RGB8 rows of
    /// `stride` bytes (`dst` holds `stride × height` bytes).
    fn write_frame(&mut self, dst: &mut [u8], stride: usize) -> Result<(), SourceError>;
}

/// Open the source `cfg` names; frames larger than `max_frame_bytes` as RGB8 are refused
/// (a folder's images) or make the source unavailable (a camera's size).
pub fn open(cfg: &CameraSourceConfig, max_frame_bytes: usize) -> Result<Box<dyn FrameSource>, SourceError> {
    match cfg.kind {
        SourceKind::External => {
            Err(SourceError::Unavailable("kind = \"external\": another process publishes the frames".into()))
        }
        SourceKind::Folder => Ok(Box::new(FolderSource::open(&cfg.folder, max_frame_bytes)?)),
        #[cfg(feature = "v4l2")]
        SourceKind::V4l2 => Ok(Box::new(V4l2Source::open(&cfg.v4l2, max_frame_bytes)?)),
        #[cfg(not(feature = "v4l2"))]
        SourceKind::V4l2 => Err(SourceError::Unavailable(
            "this glide was built without V4L2 support: build it with `--features v4l2`".into(),
        )),
    }
}
