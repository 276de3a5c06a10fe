//! Tasks on the device: the LIFT T1 12-DoF joystick tasks (pretraining and finetune variants,
//! flat and rough), batched as `VecEnv` over the simulator. docs/tasks.md.

pub mod batch;
pub mod joystick;
pub mod joystick_include;
pub mod layout;
pub mod parity;
pub mod pendulum;
pub mod reference;
pub mod rng;
pub mod soak;
pub mod task;
mod vec_env;
mod vec_env_batch;

pub use batch::{BatchEnv, EnvSnapshot, StepRows, StepTensors, columns, host_tensor};
pub use task::{
    CommandMode, GeomShape, PLAYGROUND_TERMS, PlaygroundConfig, REWARD_TERMS, SensorGeom, TASKS, TaskConfig,
    Termination, TerrainKind, Variant,
};
pub use vec_env::{EnvStep, VecEnv};
pub use vec_env_batch::on_sim_device;

/// Errors of task setup and use; each names the task, field, file or flag at fault.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Model(#[from] crate::robot::ModelError),
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
}
