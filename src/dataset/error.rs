//! Errors of recording and reading training data.

use std::path::PathBuf;

/// A dataset failure.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A dataset folder or shard is not what this version writes.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// Recording needs something the run did not give (no episodes recorded, …).
    #[error("{0}")]
    Collect(String),
    /// The collection run failed.
    #[error(transparent)]
    Campaign(#[from] crate::campaign::CampaignError),
}
