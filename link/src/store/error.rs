//! The store's errors.

use std::path::PathBuf;

use crate::delivery::ComposeError;

/// Why the durable store failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StoreError {
    /// The database could not be opened or created.
    #[error("link store {}: {reason}", path.display())]
    Open {
        /// The database file.
        path: PathBuf,
        /// What redb said.
        reason: String,
    },
    /// A read or a commit failed.
    #[error("link store: {0}")]
    Database(String),
    /// A stored entry does not parse as a sealed frame.
    #[error("link store holds an unreadable outbox entry: {0}")]
    Corrupt(String),
    /// An earlier commit failed: the store refuses further writes, so that no stream gets a
    /// gap, until it is reopened (with a new boot epoch).
    #[error("link store refuses writes after a failed commit; reopen it")]
    Failed,
    /// The store's writer has stopped.
    #[error("link store closed")]
    Closed,
}

impl StoreError {
    pub(super) fn db(e: impl std::fmt::Display) -> StoreError {
        StoreError::Database(e.to_string())
    }
}

/// Why a message was not queued.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SendError {
    /// The outbox's disk quota is full even after evicting what may be evicted (expired and
    /// latest-only entries); the message was not queued. A critical condition for a
    /// never-drop stream.
    #[error("outbox quota full: {used} of {limit} bytes used, {needed} more needed")]
    QuotaFull {
        /// Bytes held.
        used: u64,
        /// The quota.
        limit: u64,
        /// The refused message's sealed size.
        needed: u64,
    },
    /// The message could not be framed or sealed.
    #[error(transparent)]
    Compose(#[from] ComposeError),
    /// The store cannot take writes.
    #[error(transparent)]
    Store(#[from] StoreError),
}
