//! Why the Zenoh link could not be started.

use crate::keyfile::KeyFileError;
use crate::store::StoreError;

/// Why a vehicle's Zenoh link could not be started.
#[derive(Debug, thiserror::Error)]
pub enum ShellError {
    /// The fleet key (or the rotation's previous key) could not be loaded.
    #[error(transparent)]
    Key(#[from] KeyFileError),
    /// The link's configuration does not make a Zenoh session.
    #[error("link config: {0}")]
    Config(String),
    /// The outbox folder could not be made.
    #[error("outbox folder {}: {source}", path.display())]
    OutboxDir {
        /// The folder.
        path: std::path::PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The durable store could not be opened.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The Zenoh session could not be opened or its publishers and subscriber declared.
    #[error("zenoh: {0}")]
    Session(String),
}
