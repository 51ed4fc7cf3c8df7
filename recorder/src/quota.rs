//! The disk quota over the recording directory: the oldest `.mcap` files go first, never the
//! one being written.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::error::RecordError;

/// What enforcing the quota found and did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct QuotaPass {
    /// The directory's `.mcap` bytes after removals.
    pub(crate) used_bytes: u64,
    /// Files removed.
    pub(crate) removed: Vec<PathBuf>,
}

/// Remove the oldest `.mcap` files of `dir` (by modification time, then name), except
/// `current`, until they take at most `quota_bytes`. A file that cannot be removed stays
/// and counts.
pub(crate) fn enforce(dir: &Path, quota_bytes: u64, current: Option<&Path>) -> Result<QuotaPass, RecordError> {
    let io = |source| RecordError::Io { path: dir.to_owned(), source };
    let mut files: Vec<(SystemTime, PathBuf, u64)> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let Ok(entry) = entry else { continue };
        let path = entry.path();
        if path.extension().is_none_or(|e| e != "mcap") {
            continue;
        }
        let Ok(meta) = entry.metadata() else { continue };
        if meta.is_file() {
            files.push((meta.modified().unwrap_or(SystemTime::UNIX_EPOCH), path, meta.len()));
        }
    }
    files.sort();
    let mut pass = QuotaPass { used_bytes: files.iter().map(|f| f.2).sum(), removed: Vec::new() };
    for (_, path, len) in files {
        if pass.used_bytes <= quota_bytes {
            break;
        }
        if current.is_some_and(|c| c == path) {
            continue;
        }
        if std::fs::remove_file(&path).is_ok() {
            pass.used_bytes -= len;
            pass.removed.push(path);
        }
    }
    Ok(pass)
}
