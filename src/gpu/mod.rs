//! The process's one wgpu device (GPU or the software fallback adapter), typed buffers,
//! compute-pipeline helpers, WGSL composition and the hand-over of the device to burn.
//! Knows wgpu and nothing about robots.

mod buffer;
mod burn_device;
mod context;
pub mod dispatches;
mod kernel;
pub mod layout;
pub mod memory;
pub mod shader;
pub mod transfers;
pub mod tuning;

pub(crate) use buffer::read_buffer;
pub use buffer::{GpuBuffer, uniform_buffer};
pub use burn_device::{
    TrainBackend, TrainBackendChoice, with_cube_buffers, with_tensor_buffer, with_tensor_buffers,
};
pub use context::{AdapterChoice, AdapterSummary, GpuContext, GpuError};
pub use kernel::{Binding, ComputeKernel, validate_wgsl, workgroups_for};
