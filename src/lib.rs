//! lift: a GPU-compute engine for humanoid reinforcement learning (the LIFT pipeline) on wgpu.
//!
//! Layers, each using only those below it (DESIGN.md): `sim` → `robot`, with `gpu` under `sim`.

pub mod bench;
pub mod gpu;
pub mod robot;
pub mod sim;

use gpu::layout::{GpuStruct, KernelInfo, StructLayout};

/// Every Rust struct that has a WGSL twin, for the naga layout test.
pub fn mirrored_structs() -> Vec<StructLayout> {
    vec![
        sim::kernels::IntegrateQuatParams::layout(),
        sim::kernels::SimParams::layout(),
        sim::BodyParams::layout(),
        sim::DofParams::layout(),
        sim::ContactParams::layout(),
    ]
}

/// Every kernel's shader, entry point and host-side workgroup size, for the naga layout test.
pub fn kernels() -> Vec<KernelInfo> {
    vec![sim::kernels::IntegrateQuat::info(), sim::kernels::StepPhysics::info()]
}
