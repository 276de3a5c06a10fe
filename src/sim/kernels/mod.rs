//! Host sides of the simulator's WGSL kernels (one `x.rs` per `shaders/sim/x.wgsl`).

mod integrate_quat;

pub use integrate_quat::{IntegrateQuat, IntegrateQuatParams};
