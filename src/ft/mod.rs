//! Finetuning (LIFT stage 3, docs/finetune.md): a pretrained policy adapts to a target environment,
//! collecting data there only with its deterministic policy while all exploration happens inside
//! the world model (Algorithm 1), and the baselines the paper compares with.
//!
//! - `config`: every number of the loop (`FinetuneConfig`, the paper's by default) and the
//!   methods (`Method`);
//! - `buffer`: the env buffer of real transitions (host, FIFO);
//! - `bridge`: the data bridge to a robot (batches in, policies out, through a directory);
//! - `collect`: deterministic (or, for the SAC baseline, stochastic) collection in one target
//!   env, reset when done;
//! - `rollout`: imagination rollouts of the world model with the stochastic actor, rewards and
//!   terminations from the task's own code (`Imagine`);
//! - `run`: Algorithm 1 and the SAC baseline, per epoch;
//! - `lifecycle`: a finetuning run as a directory: its `config.json` (`FtRunConfig`), a new
//!   run's checks, resume, and the epoch loop with its checkpoints, metrics and bridge;
//! - `store`: the per-epoch checkpoint (learner, model, the whole env buffer) for resuming;
//! - `pendulum`: the CI-sized system: the pendulum as a robot (known physics from its URDF),
//!   targets that change its mass, length and joint friction;
//! - `target`: humanoid finetuning targets as files (a named change of a task and its simulator);
//! - `humanoid`: what a humanoid task adds (the world model's known physics of the source task,
//!   the σ-noise map of the world-model row onto the actor row);
//! - `judge`: the target task kernel's own reward, termination and observation of imagined
//!   transitions.
//!
//! `lift bench rollout` (imagined transitions per second) is `qa::rollout`.

pub mod bridge;
pub mod buffer;
pub mod collect;
pub mod config;
pub mod drift;
pub mod humanoid;
pub mod judge;
pub mod lifecycle;
pub mod pendulum;
pub mod rollout;
pub mod run;
pub mod store;
pub mod target;

pub use buffer::{EnvBuffer, RealRow};
pub use config::{FinetuneConfig, Method};
pub use rollout::{Imagine, Judged, RolloutStats, rollout};
pub use run::{EpochReport, Finetuner, PhaseSeconds, Resume, fresh_model, start_learner};

/// Errors of finetuning; each names the file, field or run at fault.
#[derive(Debug, thiserror::Error)]
pub enum FtError {
    #[error("{0}")]
    Config(String),
    /// A setting of a run request at fault, by its field's name (`policy`, `wm`, `target`,
    /// `speed`, `config`, `epochs`, `bridge`).
    #[error(transparent)]
    Field(#[from] crate::io::FieldError),
    #[error(transparent)]
    RunFiles(#[from] crate::io::RunFileError),
    #[error(transparent)]
    Env(#[from] crate::envs::EnvError),
    #[error(transparent)]
    Rl(#[from] crate::rl::RlError),
    #[error(transparent)]
    Wm(#[from] crate::wm::WmError),
    #[error("tensor read: {0:?}")]
    TensorRead(burn::tensor::DataError),
}

impl From<burn::tensor::DataError> for FtError {
    fn from(e: burn::tensor::DataError) -> Self {
        Self::TensorRead(e)
    }
}
