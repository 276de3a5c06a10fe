//! Host side of `shaders/envs/joystick.wgsl` (every joystick task: the T1 low-dim pretraining
//! and finetune variants and Playground's T1/G1), one file per concern, each using only those
//! above it in this list:
//! - `abi`: the numbers the kernel and the host share (bits, roles, task-state slots);
//! - `params`: the uniform and per-joint / per-frame twins and how a task fills them;
//! - `frames`: the task's sensor frames in kernel slot order;
//! - `include`: the task-specific generated include (constants, kinematics, sensor pairs);
//! - here: the two kernels (`pre_step`, `post_step`) with their bind groups over one
//!   `VecEnv`'s buffers.

mod abi;
mod frames;
pub mod include;
mod params;

pub use abi::*;
pub use frames::{FrameSet, frames, touch_groups};
pub use params::{FrameParams, JointParams, TaskParams, joint_params, task_params};

use crate::gpu::layout::KernelInfo;
use crate::gpu::shader::{compose_with, raw};
use crate::gpu::{Binding, ComputeKernel, GpuBuffer, GpuContext, workgroups_for};
use crate::robot::RobotModel;
use crate::sim::codegen::Topology;
use crate::sim::{ModelSizes, Simulator};

use super::EnvError;
use super::task::TaskConfig;
use include::task_include;

/// The device buffers of one `VecEnv` that the task kernels bind (besides the simulator's).
pub struct TaskBuffers<'a> {
    pub frames: &'a GpuBuffer<FrameParams>,
    pub joints: &'a GpuBuffer<JointParams>,
    pub task: &'a GpuBuffer<f32>,
    pub actions: &'a GpuBuffer<f32>,
    pub cur: &'a GpuBuffer<f32>,
    pub next: &'a GpuBuffer<f32>,
    pub rdone: &'a GpuBuffer<f32>,
    pub terms: &'a GpuBuffer<f32>,
    pub scales: &'a GpuBuffer<f32>,
}

/// `pre_step` and `post_step` with their bind groups (built once).
pub struct JoystickKernels {
    pre: ComputeKernel,
    post: ComputeKernel,
    pre_group: wgpu::BindGroup,
    post_group: wgpu::BindGroup,
    num_envs: usize,
}

impl JoystickKernels {
    pub const WORKGROUP_SIZE: u32 = 64;
    pub const SHADER: &'static str = "envs/joystick.wgsl";
    /// The include replaced by the task's generated constants, kinematics and variant files
    /// (`include::task_include`).
    pub const GENERATED: &'static str = "envs/task_generated.wgsl";

    pub fn infos() -> Vec<KernelInfo> {
        ["pre_step", "post_step"]
            .into_iter()
            .map(|entry| KernelInfo {
                shader: Self::SHADER,
                entry,
                workgroup_size: [Self::WORKGROUP_SIZE, 1, 1],
            })
            .collect()
    }

    /// The kernel source for a model (its sizes and topology), its task and its sensor frames.
    pub fn source(
        sizes: &ModelSizes,
        topology: &Topology,
        config: &TaskConfig,
        set: &FrameSet,
    ) -> Result<String, EnvError> {
        let consts = sizes.wgsl();
        let include = task_include(topology, config, set, sizes.nu)?;
        Ok(compose_with(Self::SHADER, &|p| match p {
            "sim/model_sizes.wgsl" => Some(consts.clone()),
            Self::GENERATED => Some(include.clone()),
            _ => raw(p).map(str::to_string),
        })?)
    }

    /// The kernel source of `config` on `model`, on the CPU (`lift sim wgsl --task`).
    pub fn source_for(model: &RobotModel, config: &TaskConfig) -> Result<String, EnvError> {
        config.validate()?;
        let set = frames(model, config)?;
        Self::source(&ModelSizes::of(model), &Topology::of(model), config, &set)
    }

    pub fn new(
        ctx: &GpuContext,
        sim: &Simulator,
        config: &TaskConfig,
        set: &FrameSet,
        params_buf: &wgpu::Buffer,
        b: &TaskBuffers<'_>,
    ) -> Result<Self, EnvError> {
        let source = Self::source(&sim.buffers.sizes, &sim.buffers.topology, config, set)?;
        use Binding::{ReadOnly as R, ReadWrite as W, Uniform as U};
        let layout = [U, R, R, R, R, W, W, W, W, W, R, W, W, W, W, R];
        let pre = ComputeKernel::from_source(ctx, Self::SHADER, &source, "pre_step", &layout)?;
        let post = ComputeKernel::from_source(ctx, Self::SHADER, &source, "post_step", &layout)?;
        let st = &sim.state;
        let buffers = [
            params_buf,
            sim.buffers.bodies.raw(),
            b.frames.raw(),
            b.joints.raw(),
            sim.kernel.terrain_buffer().raw(),
            st.state.raw(),
            st.ctrl.raw(),
            st.env_params.raw(),
            st.aux.raw(),
            b.task.raw(),
            b.actions.raw(),
            b.cur.raw(),
            b.next.raw(),
            b.rdone.raw(),
            b.terms.raw(),
            b.scales.raw(),
        ];
        let pre_group = pre.bind_group(ctx, &buffers)?;
        let post_group = post.bind_group(ctx, &buffers)?;
        Ok(Self { pre, post, pre_group, post_group, num_envs: st.num_envs })
    }

    pub fn encode_pre(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.pre.dispatch(pass, &self.pre_group, workgroups_for(self.num_envs, Self::WORKGROUP_SIZE));
    }

    pub fn encode_post(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.post.dispatch(pass, &self.post_group, workgroups_for(self.num_envs, Self::WORKGROUP_SIZE));
    }
}
