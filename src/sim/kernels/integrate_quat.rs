//! `IntegrateQuat`: batched body-frame quaternion integration (`shaders/sim/integrate_quat.wgsl`).
//! The same exponential-map update the simulator applies to the floating base each substep.

use bytemuck::{Pod, Zeroable};

use crate::gpu::layout::KernelInfo;
use crate::gpu::{Binding, ComputeKernel, GpuBuffer, GpuContext, GpuError, uniform_buffer, workgroups_for};
use crate::gpu_struct;

/// Uniform parameters of one dispatch.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct IntegrateQuatParams {
    pub count: u32,
    pub steps: u32,
    /// Time step (s).
    pub sim_dt: f32,
    pub _pad: u32,
}
gpu_struct!(IntegrateQuatParams { count, steps, sim_dt, _pad });

/// Integrates `count` quaternions (w, x, y, z) in place by their body-frame angular velocities.
pub struct IntegrateQuat {
    kernel: ComputeKernel,
    group: wgpu::BindGroup,
    params: wgpu::Buffer,
    pub quats: GpuBuffer<[f32; 4]>,
    pub omegas: GpuBuffer<[f32; 4]>,
    count: usize,
}

impl IntegrateQuat {
    pub const WORKGROUP_SIZE: u32 = 64;
    pub const SHADER: &'static str = "sim/integrate_quat.wgsl";
    pub const ENTRY: &'static str = "integrate_quat";

    pub fn info() -> KernelInfo {
        KernelInfo { shader: Self::SHADER, entry: Self::ENTRY, workgroup_size: [Self::WORKGROUP_SIZE, 1, 1] }
    }

    /// Build the kernel over fresh buffers holding `quats` and `omegas` (same length).
    pub fn new(ctx: &GpuContext, quats: &[[f32; 4]], omegas: &[[f32; 4]]) -> Result<Self, GpuError> {
        if quats.len() != omegas.len() {
            return Err(GpuError::Buffer {
                label: "integrate_quat omegas".into(),
                what: format!("{} angular velocities for {} quaternions", omegas.len(), quats.len()),
            });
        }
        let kernel = ComputeKernel::new(
            ctx,
            Self::SHADER,
            Self::ENTRY,
            &[Binding::Uniform, Binding::ReadOnly, Binding::ReadWrite],
        )?;
        let quats_buf = GpuBuffer::from_slice(ctx, "integrate_quat quats", quats)?;
        let omegas_buf = GpuBuffer::from_slice(ctx, "integrate_quat omegas", omegas)?;
        let params = uniform_buffer(ctx, "integrate_quat params", &IntegrateQuatParams::zeroed());
        let group = kernel.bind_group(ctx, &[&params, omegas_buf.raw(), quats_buf.raw()])?;
        Ok(Self { kernel, group, params, quats: quats_buf, omegas: omegas_buf, count: quats.len() })
    }

    pub fn len(&self) -> usize {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Set the step count and time step used by the following dispatches.
    pub fn set_params(&self, ctx: &GpuContext, steps: u32, sim_dt: f32) {
        let p = IntegrateQuatParams { count: self.count as u32, steps, sim_dt, _pad: 0 };
        ctx.queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    /// Record one dispatch into `pass`.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernel.dispatch(pass, &self.group, workgroups_for(self.count, Self::WORKGROUP_SIZE));
    }

    /// A bind group that reads angular velocities from, and integrates quaternions in, buffer
    /// ranges owned by someone else (a burn tensor, say), with this kernel's parameters.
    /// Each range must hold `len()` vec4s.
    pub fn bind_external(
        &self,
        ctx: &GpuContext,
        omegas: wgpu::BufferBinding<'_>,
        quats: wgpu::BufferBinding<'_>,
    ) -> Result<wgpu::BindGroup, GpuError> {
        let need = (self.count * 16) as u64;
        for (name, r) in [("omegas", &omegas), ("quats", &quats)] {
            let size = r.size.map(|s| s.get()).unwrap_or(r.buffer.size() - r.offset);
            if size < need {
                return Err(GpuError::Buffer {
                    label: format!("integrate_quat external {name}"),
                    what: format!("{size} bytes bound, {need} needed"),
                });
            }
        }
        let params = wgpu::BufferBinding { buffer: &self.params, offset: 0, size: None };
        self.kernel.bind_group_ranges(ctx, &[params, omegas, quats])
    }

    /// Record one dispatch over a bind group from [`Self::bind_external`].
    pub fn encode_with(&self, pass: &mut wgpu::ComputePass<'_>, group: &wgpu::BindGroup) {
        self.kernel.dispatch(pass, group, workgroups_for(self.count, Self::WORKGROUP_SIZE));
    }

    /// Encode, submit and wait for `dispatches` dispatches.
    pub fn run(&self, ctx: &GpuContext, dispatches: usize) -> Result<(), GpuError> {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for _ in 0..dispatches {
                self.encode(&mut pass);
            }
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait_idle()
    }
}
