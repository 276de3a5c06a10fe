//! `RlError`: what can go wrong in training, evaluation, checkpoints and run directories;
//! each variant keeps its cause as `source` and names the file or field at fault.

use std::path::PathBuf;

use crate::envs::EnvError;

use super::checkpoint::CheckpointError;
use super::overrides::OverrideError;
use super::run::RunError;

#[derive(Debug, thiserror::Error)]
pub enum RlError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Overrides(#[from] OverrideError),
    #[error("transition log {}: {source}", path.display())]
    TransitionLog {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A training setting that does not fit the state it meets (the env count of an exact
    /// checkpoint, a saved replay the n-step returns cannot use).
    #[error("{0}")]
    Training(String),
    /// A setting of a request at fault, by its field's name (`task`, `preset`, `config`,
    /// `envs`, `resume`, `out`, `log_transitions`, …).
    #[error(transparent)]
    Field(#[from] crate::io::FieldError),
    #[error("reading a tensor back to the host: {0}")]
    TensorRead(#[from] burn::tensor::DataError),
}
