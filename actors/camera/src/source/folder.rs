//! The folder replay as a [`FrameSource`]: paced on CLOCK_MONOTONIC, each frame stamped
//! when its file is read.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::clock::monotonic_ns;
use crate::folder::{FolderReplay, ImageFileError, Pace, Pacer};
use crate::source::{FrameInfo, FrameSource, Next, SourceError};
use crate::FolderConfig;

/// A folder of images replayed at a fixed rate.
#[derive(Debug)]
pub struct FolderSource {
    replay: FolderReplay,
    pacer: Pacer,
    looping: bool,
    /// Files already reported unreadable at WARN (a looping replay says it once a file).
    warned: HashSet<PathBuf>,
}

impl FolderSource {
    /// Open the folder `cfg` names; images larger than `max_frame_bytes` as RGB8 are skipped.
    pub fn open(cfg: &FolderConfig, max_frame_bytes: usize) -> Result<Self, SourceError> {
        let replay = FolderReplay::open(&cfg.path, cfg.looping, max_frame_bytes)
            .map_err(|e| SourceError::Unavailable(e.to_string()))?;
        Ok(Self { replay, pacer: Pacer::new(cfg.period_ns()), looping: cfg.looping, warned: HashSet::new() })
    }
}

impl FrameSource for FolderSource {
    fn describe(&self) -> String {
        format!(
            "folder {} ({} images) at {} Hz{}",
            self.replay.dir().display(),
            self.replay.files().len(),
            1e9 / self.pacer.period_ns() as f64,
            if self.looping { ", looping" } else { "" }
        )
    }

    fn next_frame(&mut self, wait: Duration) -> Result<Next, SourceError> {
        if let Pace::Wait(ns) = self.pacer.next_due(monotonic_ns()) {
            std::thread::park_timeout(Duration::from_nanos(ns).min(wait));
            return Ok(Next::Idle);
        }
        let mut skipped = 0;
        let warned = &mut self.warned;
        let mut on_skip = |path: &Path, e: &ImageFileError| {
            skipped += 1;
            if warned.contains(path) {
                tracing::debug!(file = %path.display(), error = %e, "image skipped");
            } else {
                tracing::warn!(file = %path.display(), error = %e, "image skipped");
                warned.insert(path.to_owned());
            }
        };
        let image = match self.replay.next_image(&mut on_skip) {
            Ok(Some(image)) => image,
            Ok(None) => return Ok(Next::End),
            Err(e) => return Err(SourceError::Unavailable(e.to_string())),
        };
        Ok(Next::Frame(FrameInfo {
            width: image.width,
            height: image.height,
            capture_time_ns: monotonic_ns(),
            skipped,
        }))
    }

    fn write_frame(&mut self, dst: &mut [u8], stride: usize) -> Result<(), SourceError> {
        self.replay.write_rgb8(dst, stride).map(|_| ()).map_err(|e| SourceError::Frame(e.to_string()))
    }
}
