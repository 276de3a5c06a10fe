//! The batched simulator: the robot model packed for the GPU, N envs of structure-of-arrays
//! state, the fused step kernel, terrain, and the CPU f64 reference stepper (the kernel's oracle).

pub mod codegen;
mod config;
pub mod kernels;
mod model;
pub mod reference;
mod simulator;
mod state;
mod terrain;

pub use config::SimConfig;
pub use model::{BodyParams, ContactParams, DofParams, ModelBuffers, ModelSizes};
pub use reference::ReferenceSim;
pub use simulator::{SimError, Simulator};
pub use state::{EnvOutputs, EnvParams, SimState};
pub use terrain::Terrain;
