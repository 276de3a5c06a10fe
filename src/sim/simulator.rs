//! `Simulator`: a model, its GPU buffers, N envs of state and the step kernel, built once.

use crate::gpu::{GpuContext, GpuError};
use crate::robot::RobotModel;

use super::config::SimConfig;
use super::kernels::StepPhysics;
use super::model::ModelBuffers;
use super::state::{EnvParams, SimState};
use super::terrain::Terrain;

/// Errors of simulator setup.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    Config(String),
}

/// N envs of one robot on one terrain, stepped by [`StepPhysics`].
pub struct Simulator {
    pub model: RobotModel,
    pub config: SimConfig,
    pub terrain: Terrain,
    pub buffers: ModelBuffers,
    pub state: SimState,
    pub kernel: StepPhysics,
}

impl Simulator {
    pub fn new(
        ctx: &GpuContext,
        model: RobotModel,
        config: SimConfig,
        terrain: Terrain,
        num_envs: usize,
    ) -> Result<Self, SimError> {
        config.validate().map_err(SimError::Config)?;
        terrain.validate().map_err(SimError::Config)?;
        let buffers = ModelBuffers::new(ctx, &model)?;
        let nominal = EnvParams::nominal(&buffers.sizes, config.friction);
        let state = SimState::new(ctx, buffers.sizes, num_envs, &nominal)?;
        let kernel = StepPhysics::new(ctx, &buffers, &state, &config, &terrain)?;
        Ok(Self { model, config, terrain, buffers, state, kernel })
    }

    pub fn num_envs(&self) -> usize {
        self.state.num_envs
    }

    /// Nominal parameters of one env (the defaults every env starts with).
    pub fn nominal_params(&self) -> EnvParams {
        EnvParams::nominal(&self.buffers.sizes, self.config.friction)
    }

    /// Put every env in configuration `q` at rest, with PD targets at `q`'s joint angles.
    pub fn reset_all_to(&self, ctx: &GpuContext, q: &[f64]) -> Result<(), GpuError> {
        let n = self.num_envs();
        self.state.write_all(ctx, &vec![q.to_vec(); n], &vec![vec![0.0; self.model.nv]; n])?;
        let targets: Vec<f64> = self.model.actuated_q_indices().iter().map(|&i| q[i]).collect();
        self.state.write_ctrl(ctx, &vec![targets; n])
    }

    /// The residual generalized force of every substep of the last control step, per env:
    /// `[env][substep][dof]` (`SimConfig::report_residual` must be on).
    pub fn read_residual(&self, ctx: &GpuContext) -> Result<Vec<Vec<Vec<f32>>>, SimError> {
        if !self.config.report_residual {
            return Err(SimError::Config(
                "the simulator reports residual forces only with report_residual on".into(),
            ));
        }
        let raw = self.kernel.residual_buffer().read(ctx)?;
        let (n, nv) = (self.num_envs(), self.model.nv);
        let substeps = self.config.substeps as usize;
        Ok((0..n)
            .map(|e| (0..substeps).map(|k| (0..nv).map(|i| raw[(k * nv + i) * n + e]).collect()).collect())
            .collect())
    }

    /// Record one control step of every env into `pass`.
    pub fn encode_step(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernel.encode(pass);
    }

    /// Submit `steps` control steps in one command buffer (no wait, no readback).
    pub fn step(&self, ctx: &GpuContext, steps: usize) {
        let mut enc =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sim step") });
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for _ in 0..steps {
                self.encode_step(&mut pass);
            }
        }
        ctx.queue.submit([enc.finish()]);
    }
}
