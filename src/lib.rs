//! lift: a GPU-compute engine for humanoid reinforcement learning (the LIFT pipeline) on wgpu.
//!
//! Layers, each using only those below it (DESIGN.md): `ft` → `wm`, `rl` → `envs`, `nn` → `sim` →
//! `robot`, with `gpu` under `envs` and `sim`.

pub mod bench;
pub mod envs;
pub mod export;
pub mod ft;
pub mod fuzz;
pub mod gpu;
pub mod io;
pub mod logs;
pub mod nn;
pub mod plot;
pub mod render;
pub mod rl;
pub mod robot;
pub mod sim;
pub mod sweep;
pub mod wm;

use gpu::layout::{GpuStruct, KernelInfo, StructLayout};

/// Every Rust struct that has a WGSL twin, for the naga layout test.
pub fn mirrored_structs() -> Vec<StructLayout> {
    vec![
        sim::kernels::IntegrateQuatParams::layout(),
        sim::kernels::SimParams::layout(),
        sim::BodyParams::layout(),
        sim::DofParams::layout(),
        sim::ContactParams::layout(),
        envs::joystick::TaskParams::layout(),
        envs::joystick::FrameParams::layout(),
        envs::joystick::JointParams::layout(),
        envs::pendulum::PendulumParams::layout(),
        wm::gpu::WmParams::layout(),
        render::CameraUniform::layout(),
    ]
}

/// Every kernel's shader, entry point and host-side workgroup size, for the naga layout test.
pub fn kernels() -> Vec<KernelInfo> {
    let mut k = vec![sim::kernels::IntegrateQuat::info(), sim::kernels::StepPhysics::info()];
    k.extend(envs::joystick::JoystickKernels::infos());
    k.push(envs::pendulum::PendulumEnv::info());
    k.extend(wm::gpu::WmGpu::infos());
    k.push(ft::judge::Judge::info());
    k
}
