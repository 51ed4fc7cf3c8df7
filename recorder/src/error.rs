//! What can go wrong writing and reading recordings.

use std::path::PathBuf;

/// Why a recording operation failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file or the recording directory could not be created, written or listed.
    #[error("recording {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP writer refused a record.
    #[error("writing MCAP {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
    /// A message named a channel this recorder never registered.
    #[error("no channel {0} in this recorder")]
    UnknownChannel(usize),
    /// The recorder was closed.
    #[error("the recorder is closed")]
    Closed,
}

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file does not start as an MCAP file.
    #[error("{path} is not an MCAP file: {source}")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
}

/// Why a message could not be encoded or decoded with [`crate::codec`].
#[derive(Debug, thiserror::Error)]
#[error("postcard: {0}")]
pub struct CodecError(#[from] pub postcard::Error);
