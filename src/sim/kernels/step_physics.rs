//! `StepPhysics` (`shaders/sim/step_physics.wgsl`): one control step of every env, entirely on
//! the device: one dispatch runs all `substeps` physics steps of every env, with each env's state
//! held in registers between substeps (the step body is generated per model: `sim::codegen`).

use bytemuck::{Pod, Zeroable};

use crate::gpu::layout::KernelInfo;
use crate::gpu::shader::{compose_with, raw};
use crate::gpu::{Binding, ComputeKernel, GpuBuffer, GpuContext, GpuError, uniform_buffer, workgroups_for};
use crate::gpu_struct;
use crate::robot::RobotModel;
use crate::sim::codegen::{StepOptions, Topology, step_env_wgsl_with};
use crate::sim::config::SimConfig;
use crate::sim::model::{ModelBuffers, ModelSizes};
use crate::sim::state::SimState;
use crate::sim::terrain::Terrain;

/// Uniform parameters of the step kernel (twin of `SimParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct SimParams {
    pub num_envs: u32,
    pub substeps: u32,
    pub solver_iterations: u32,
    /// 0 plane, 1 heightfield.
    pub terrain_kind: u32,
    pub gravity: [f32; 4],
    pub sim_dt: f32,
    pub timeconst: f32,
    pub dampratio: f32,
    pub impedance: f32,
    pub hf_nx: u32,
    pub hf_ny: u32,
    pub hf_cell: f32,
    pub max_speed: f32,
    /// Heightfield origin x, y and base (plane) height z.
    pub hf_origin: [f32; 4],
    /// Impedance of the friction (tangent) rows.
    pub friction_impedance: f32,
    pub _pad0: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}
gpu_struct!(SimParams {
    num_envs,
    substeps,
    solver_iterations,
    terrain_kind,
    gravity,
    sim_dt,
    timeconst,
    dampratio,
    impedance,
    hf_nx,
    hf_ny,
    hf_cell,
    max_speed,
    hf_origin,
    friction_impedance,
    _pad0,
    _pad1,
    _pad2
});

/// The fused physics-step kernel, with its bind group over one `SimState` (built once).
pub struct StepPhysics {
    kernel: ComputeKernel,
    group: wgpu::BindGroup,
    _params: wgpu::Buffer,
    _terrain: GpuBuffer<f32>,
    /// [substeps][NV][N] residual generalized forces when `SimConfig::report_residual`, else
    /// one unused element.
    residual: GpuBuffer<f32>,
    num_envs: usize,
}

impl StepPhysics {
    pub const WORKGROUP_SIZE: u32 = 64;
    pub const SHADER: &'static str = "sim/step_physics.wgsl";
    pub const ENTRY: &'static str = "step_physics";

    pub fn info() -> KernelInfo {
        KernelInfo { shader: Self::SHADER, entry: Self::ENTRY, workgroup_size: [Self::WORKGROUP_SIZE, 1, 1] }
    }

    /// The include that `source` replaces with the step generated for the model's tree.
    pub const GENERATED: &'static str = "sim/step_generated.wgsl";

    /// The kernel's WGSL specialised to a model: its sizes and the step generated for its tree.
    pub fn source(sizes: &ModelSizes, topology: &Topology, options: StepOptions) -> Result<String, GpuError> {
        let consts = sizes.wgsl();
        let step = step_env_wgsl_with(topology, options);
        compose_with(Self::SHADER, &|p| match p {
            "sim/model_sizes.wgsl" => Some(consts.clone()),
            Self::GENERATED => Some(step.clone()),
            _ => raw(p).map(str::to_string),
        })
    }

    /// The kernel's WGSL for a robot model, exactly as `new` compiles it for that model's
    /// buffers (includes resolved, the generated step in place); no device needed.
    pub fn source_for(model: &RobotModel) -> Result<String, GpuError> {
        Self::source(&ModelSizes::of(model), &Topology::of(model), StepOptions::default())
    }

    pub fn new(
        ctx: &GpuContext,
        model: &ModelBuffers,
        state: &SimState,
        config: &SimConfig,
        terrain: &Terrain,
    ) -> Result<Self, GpuError> {
        let options = StepOptions { report_residual: config.report_residual };
        let source = Self::source(&model.sizes, &model.topology, options)?;
        let kernel = ComputeKernel::from_source(
            ctx,
            Self::SHADER,
            &source,
            Self::ENTRY,
            &[
                Binding::Uniform,
                Binding::ReadOnly,
                Binding::ReadOnly,
                Binding::ReadOnly,
                Binding::ReadOnly,
                Binding::ReadOnly,
                Binding::ReadWrite,
                Binding::ReadOnly,
                Binding::ReadWrite,
                Binding::ReadWrite,
            ],
        )?;
        let residual_len = if config.report_residual {
            config.substeps as usize * model.sizes.nv * state.num_envs
        } else {
            1
        };
        let residual = GpuBuffer::zeroed(ctx, "residual forces", residual_len)?;
        let (kind, nx, ny, cell, origin, samples) = terrain.gpu_fields();
        let terrain_buf = GpuBuffer::from_slice(ctx, "terrain heights", &samples)?;
        let p = SimParams {
            num_envs: state.num_envs as u32,
            substeps: config.substeps,
            solver_iterations: config.solver_iterations,
            terrain_kind: kind,
            gravity: [config.gravity[0] as f32, config.gravity[1] as f32, config.gravity[2] as f32, 0.0],
            sim_dt: config.sim_dt as f32,
            timeconst: config.timeconst as f32,
            dampratio: config.dampratio as f32,
            impedance: config.impedance as f32,
            hf_nx: nx,
            hf_ny: ny,
            hf_cell: cell,
            max_speed: config.max_speed as f32,
            hf_origin: [origin[0], origin[1], origin[2], 0.0],
            friction_impedance: config.friction_impedance as f32,
            _pad0: 0.0,
            _pad1: 0.0,
            _pad2: 0.0,
        };
        let params = uniform_buffer(ctx, "sim params", &p);
        let group = kernel.bind_group(
            ctx,
            &[
                &params,
                model.bodies.raw(),
                model.dofs.raw(),
                model.contacts.raw(),
                terrain_buf.raw(),
                state.env_params.raw(),
                state.state.raw(),
                state.ctrl.raw(),
                state.aux.raw(),
                residual.raw(),
            ],
        )?;
        Ok(Self { kernel, group, _params: params, _terrain: terrain_buf, residual, num_envs: state.num_envs })
    }

    /// The residual forces of the last control step (`SimConfig::report_residual`).
    pub fn residual_buffer(&self) -> &GpuBuffer<f32> {
        &self.residual
    }

    /// The heightfield samples the kernel reads (one element for a plane).
    pub fn terrain_buffer(&self) -> &GpuBuffer<f32> {
        &self._terrain
    }

    /// Record one control step (`substeps` physics steps) for all envs.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernel.dispatch(pass, &self.group, workgroups_for(self.num_envs, Self::WORKGROUP_SIZE));
    }
}
