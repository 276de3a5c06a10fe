//! The world model's physics step on the device: the forward and backward kernels generated for
//! the robot's tree and the task's row layout (`sim::codegen::wm_step_wgsl`), run on the shared
//! wgpu device over burn's own tensor buffers (no host copy).

use crate::gpu::layout::KernelInfo;
use crate::gpu::shader::{compose_with, raw};
use crate::gpu::{Binding, ComputeKernel, GpuBuffer, GpuContext, GpuError, workgroups_for};
use crate::sim::codegen::{Topology, WmKernelSpec, WmPass, wm_step_wgsl};
use crate::sim::{BodyParams, ModelBuffers};

use super::RowStep;

/// The kernels' uniform (twin of `WmParams` in `shaders/wm/physics_*.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WmParams {
    pub batch: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}
crate::gpu_struct!(WmParams { batch, _pad0, _pad1, _pad2 });

/// The two compiled kernels, the model buffer and the batch-size uniform.
pub struct WmGpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    forward: ComputeKernel,
    backward: ComputeKernel,
    bodies: GpuBuffer<BodyParams>,
    params: wgpu::Buffer,
}

impl std::fmt::Debug for WmGpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("WmGpu")
    }
}

impl WmGpu {
    pub const WORKGROUP_SIZE: u32 = 64;
    pub const FORWARD: &'static str = "wm/physics_forward.wgsl";
    pub const BACKWARD: &'static str = "wm/physics_backward.wgsl";
    /// The include `source` replaces with the generated `wm_sample()`.
    pub const GENERATED: &'static str = "wm/step_generated.wgsl";

    pub fn infos() -> [KernelInfo; 2] {
        [
            KernelInfo {
                shader: Self::FORWARD,
                entry: "wm_physics_forward",
                workgroup_size: [Self::WORKGROUP_SIZE, 1, 1],
            },
            KernelInfo {
                shader: Self::BACKWARD,
                entry: "wm_physics_backward",
                workgroup_size: [Self::WORKGROUP_SIZE, 1, 1],
            },
        ]
    }

    /// The kernel's numbers: the codec's affine maps and offsets, the PD law, the step.
    pub fn kernel_spec(step: &RowStep) -> WmKernelSpec {
        let c = &step.codec;
        let p = &step.physics;
        let dim = c.dim();
        let a = &c.at;
        let limit: Vec<f64> = (0..c.nu())
            .map(|k| p.pd.torque_limit[k].min(p.pd.motor_range.as_ref().map_or(f64::INFINITY, |m| m[k])))
            .collect();
        let armature = p.model.actuators.iter().map(|a| a.armature).collect();
        WmKernelSpec {
            dim,
            slope: c.slope.clone(),
            zero: c.zero.clone(),
            gravity: a.gravity,
            gyro: a.gyro,
            joint_pos: a.joint_pos,
            joint_vel: a.joint_vel,
            command: a.command,
            clock: a.clock,
            action: a.action,
            quat: a.quat,
            base_vel: a.base_vel,
            height: a.height,
            gait_process: a.gait_process,
            gait_frequency: a.gait_frequency,
            imu_offset: c.imu_offset.to_array(),
            base_xy: c.base_xy,
            ctrl_dt: c.ctrl_dt,
            sim_dt: p.sim_dt,
            substeps: p.substeps,
            gravity_accel: p.gravity,
            default_q: p.pd.default_q.clone(),
            action_scale: p.pd.action_scale,
            kp: p.pd.kp.clone(),
            kd: p.pd.kd.clone(),
            torque_limit: limit,
            armature,
            target_clip: p.pd.clip_target.then(|| p.pd.joint_ranges.clone()),
        }
    }

    /// The composed WGSL of `pass` for `step`.
    pub fn source(step: &RowStep, pass: WmPass) -> Result<String, GpuError> {
        let body = wm_step_wgsl(&Topology::of(&step.physics.model), &Self::kernel_spec(step), pass);
        let shell = match pass {
            WmPass::Forward => Self::FORWARD,
            WmPass::Backward => Self::BACKWARD,
        };
        compose_with(shell, &|p| {
            if p == Self::GENERATED { Some(body.clone()) } else { raw(p).map(str::to_string) }
        })
    }

    pub fn new(ctx: &GpuContext, step: &RowStep) -> Result<Self, GpuError> {
        use Binding::{ReadOnly as R, ReadWrite as W, Uniform as U};
        let forward = ComputeKernel::from_source(
            ctx,
            Self::FORWARD,
            &Self::source(step, WmPass::Forward)?,
            "wm_physics_forward",
            &[U, R, W, W, W, W],
        )?;
        let backward = ComputeKernel::from_source(
            ctx,
            Self::BACKWARD,
            &Self::source(step, WmPass::Backward)?,
            "wm_physics_backward",
            &[U, R, W, W, W, W, W, W, W],
        )?;
        let (bodies, _, _) = ModelBuffers::pack(&step.physics.model);
        let bodies = GpuBuffer::from_slice(ctx, "world-model bodies", &bodies)?;
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("world-model params"),
            size: std::mem::size_of::<WmParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self { device: ctx.device.clone(), queue: ctx.queue.clone(), forward, backward, bodies, params })
    }

    /// Run `pass` over `batch` samples (every tensor binding is read-write: burn pools tensors
    /// in shared buffers, and wgpu refuses a buffer bound read-only and read-write in one
    /// dispatch) with the tensor ranges `tensors` (forward: state, action,
    /// force, out; backward: state, action, force, grad, g_state, g_action, g_force), submitted
    /// on the shared queue.
    pub fn run(&self, pass: WmPass, batch: usize, tensors: &[wgpu::BufferBinding<'_>]) {
        let kernel = match pass {
            WmPass::Forward => &self.forward,
            WmPass::Backward => &self.backward,
        };
        let p = WmParams { batch: batch as u32, _pad0: 0, _pad1: 0, _pad2: 0 };
        self.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: 0, resource: self.params.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: self.bodies.raw().as_entire_binding() },
        ];
        for (i, t) in tensors.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 2 + i as u32,
                resource: wgpu::BindingResource::Buffer(t.clone()),
            });
        }
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("world-model step"),
            layout: &kernel.layout,
            entries: &entries,
        });
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("world-model step") });
        {
            let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("world-model step"),
                timestamp_writes: None,
            });
            kernel.dispatch(&mut p, &group, workgroups_for(batch, Self::WORKGROUP_SIZE));
        }
        self.queue.submit([enc.finish()]);
    }
}
