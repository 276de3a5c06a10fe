//! Host sides of the simulator's WGSL kernels (one `x.rs` per `shaders/sim/x.wgsl`).

mod integrate_quat;
mod step_physics;

pub use integrate_quat::{IntegrateQuat, IntegrateQuatParams};
pub use step_physics::{SimParams, StepPhysics};
