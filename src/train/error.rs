//! Errors of training.

use std::path::PathBuf;

/// A training failure.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The training configuration is invalid.
    #[error("{}: {message}", path.display())]
    Config {
        /// The configuration file.
        path: PathBuf,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// The model or a tensor operation failed.
    #[error(transparent)]
    Model(#[from] crate::policy::latentpilot::LatentPilotError),
    /// The training data could not be read or recorded.
    #[error(transparent)]
    Data(#[from] crate::dataset::DatasetError),
    /// An evaluation of the model failed.
    #[error(transparent)]
    Eval(#[from] crate::campaign::CampaignError),
    /// Ctrl-C or SIGTERM: the last finished epoch is saved; running the same command again resumes from it.
    #[error("interrupted; the last finished epoch is saved in {}: run the same command again to resume", out.display())]
    Interrupted {
        /// The run's folder.
        out: PathBuf,
    },
    /// The loss stopped being a number (a learning rate too high, or broken data).
    #[error("the loss became {loss} at epoch {epoch}, step {step}; lower optimizer.lr")]
    Diverged {
        /// Epoch.
        epoch: usize,
        /// Step in the epoch.
        step: usize,
        /// The loss.
        loss: f64,
    },
}

impl From<candle_core::Error> for TrainError {
    fn from(e: candle_core::Error) -> TrainError {
        TrainError::Model(e.into())
    }
}
