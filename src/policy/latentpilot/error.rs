//! Errors of the LatentPilot model, its files and its training data.

use std::path::PathBuf;

/// A LatentPilot failure.
#[derive(Debug, thiserror::Error)]
pub enum LatentPilotError {
    /// A tensor operation failed (a shape mismatch is a bug in the model code; the message says which op).
    #[error("tensor operation failed: {0}")]
    Tensor(#[from] candle_core::Error),
    /// A model or checkpoint file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A model configuration is invalid or does not match the weights beside it.
    #[error("{}: {message}", path.display())]
    Config {
        /// The configuration (or weights) file.
        path: PathBuf,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// Input that the model cannot take (a frame of the wrong size, …).
    #[error("{0}")]
    Input(String),
}

/// Result of this module.
pub type LatentPilotResult<T> = Result<T, LatentPilotError>;
