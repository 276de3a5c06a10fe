//! Pendulum swing-up on the device (`shaders/envs/pendulum.wgsl`): Gymnasium Pendulum-v1's
//! dynamics, reward and 200-step truncation, batched like the humanoid tasks (rows to act on,
//! final rows of finished episodes, reward / terminated / truncated). The RL stack's learning
//! check.

use bytemuck::{Pod, Zeroable};

use crate::gpu::layout::KernelInfo;
use crate::gpu::{Binding, ComputeKernel, GpuBuffer, GpuContext, uniform_buffer, workgroups_for};
use crate::gpu_struct;

use super::EnvError;
use super::batch::{BatchEnv, StepRows, read_step};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct PendulumParams {
    pub num_envs: u32,
    pub seed: u32,
    pub episode_length: u32,
    pub force_reset: u32,
    pub ctrl_dt: f32,
    pub gravity: f32,
    pub mass: f32,
    pub length: f32,
    pub max_speed: f32,
    pub max_torque: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}
gpu_struct!(PendulumParams {
    num_envs,
    seed,
    episode_length,
    force_reset,
    ctrl_dt,
    gravity,
    mass,
    length,
    max_speed,
    max_torque,
    _pad0,
    _pad1
});

pub struct PendulumEnv {
    pub num_envs: usize,
    pub state: GpuBuffer<f32>,
    pub actions: GpuBuffer<f32>,
    pub cur: GpuBuffer<f32>,
    pub final_obs: GpuBuffer<f32>,
    pub rdone: GpuBuffer<f32>,
    params: PendulumParams,
    params_buf: wgpu::Buffer,
    kernel: ComputeKernel,
    group: wgpu::BindGroup,
}

impl PendulumEnv {
    pub const WORKGROUP_SIZE: u32 = 64;
    pub const SHADER: &'static str = "envs/pendulum.wgsl";
    pub const OBS: usize = 3;

    pub fn info() -> KernelInfo {
        KernelInfo { shader: Self::SHADER, entry: "step", workgroup_size: [Self::WORKGROUP_SIZE, 1, 1] }
    }

    pub fn new(ctx: &GpuContext, num_envs: usize) -> Result<Self, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::Config("pendulum: num_envs must be >= 1".into()));
        }
        let n = num_envs;
        let params = PendulumParams {
            num_envs: n as u32,
            seed: 0,
            episode_length: 200,
            force_reset: 0,
            ctrl_dt: 0.05,
            gravity: 10.0,
            mass: 1.0,
            length: 1.0,
            max_speed: 8.0,
            max_torque: 2.0,
            _pad0: 0.0,
            _pad1: 0.0,
        };
        use Binding::{ReadOnly as R, ReadWrite as W, Uniform as U};
        let kernel = ComputeKernel::new(ctx, Self::SHADER, "step", &[U, W, R, W, W, W])?;
        let state = GpuBuffer::zeroed(ctx, "pendulum state", 4 * n)?;
        let actions = GpuBuffer::zeroed(ctx, "pendulum actions", n)?;
        let cur = GpuBuffer::zeroed(ctx, "pendulum observations", 3 * n)?;
        let final_obs = GpuBuffer::zeroed(ctx, "pendulum final observations", 3 * n)?;
        let rdone = GpuBuffer::zeroed(ctx, "pendulum reward and done", 3 * n)?;
        let params_buf = uniform_buffer(ctx, "pendulum params", &params);
        let group = kernel.bind_group(
            ctx,
            &[&params_buf, state.raw(), actions.raw(), cur.raw(), final_obs.raw(), rdone.raw()],
        )?;
        Ok(Self { num_envs, state, actions, cur, final_obs, rdone, params, params_buf, kernel, group })
    }

    fn dispatch(&self, ctx: &GpuContext) {
        let mut enc =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pendulum") });
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            self.kernel.dispatch(&mut pass, &self.group, workgroups_for(self.num_envs, Self::WORKGROUP_SIZE));
        }
        ctx.queue.submit([enc.finish()]);
    }

    /// Fresh episodes in every env from `seed`.
    pub fn reset(&mut self, ctx: &GpuContext, seed: u32) -> Result<(), EnvError> {
        self.state.write(ctx, &vec![0.0; self.state.len()])?;
        self.params.seed = seed;
        self.params.force_reset = 1;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        self.dispatch(ctx);
        self.params.force_reset = 0;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        Ok(())
    }

    /// One step of every env with `actions` ([N], in [−1, 1]).
    pub fn step(&self, ctx: &GpuContext, actions: &[f32]) -> Result<(), EnvError> {
        if actions.len() != self.num_envs {
            return Err(EnvError::Config(format!(
                "pendulum actions: {} values for {} envs",
                actions.len(),
                self.num_envs
            )));
        }
        self.actions.write(ctx, actions)?;
        self.dispatch(ctx);
        Ok(())
    }

    /// (θ, θ̇) of every env.
    pub fn read_state(&self, ctx: &GpuContext) -> Result<Vec<[f32; 2]>, EnvError> {
        let s = self.state.read(ctx)?;
        let n = self.num_envs;
        Ok((0..n).map(|e| [s[e], s[n + e]]).collect())
    }

    pub fn write_state(&self, ctx: &GpuContext, th_thd: &[[f32; 2]]) -> Result<(), EnvError> {
        let mut s = self.state.read(ctx)?;
        let n = self.num_envs;
        for (e, x) in th_thd.iter().enumerate() {
            s[e] = x[0];
            s[n + e] = x[1];
        }
        Ok(self.state.write(ctx, &s)?)
    }
}

impl BatchEnv for PendulumEnv {
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    fn dims(&self) -> (usize, usize, usize) {
        (Self::OBS, Self::OBS, 1)
    }

    fn reset(&mut self, ctx: &GpuContext, seed: u32) -> Result<(), EnvError> {
        PendulumEnv::reset(self, ctx, seed)
    }

    fn current(&self, ctx: &GpuContext) -> Result<(Vec<f32>, Vec<f32>), EnvError> {
        let cur = self.cur.read(ctx)?;
        Ok((cur.clone(), cur))
    }

    fn step_rows(&mut self, ctx: &GpuContext, actions: &[f32]) -> Result<StepRows, EnvError> {
        self.step(ctx, actions)?;
        // The pendulum's rows are its observation only; the critic sees the same.
        let mut r = read_step(ctx, &self.cur, &self.final_obs, &self.rdone, Self::OBS, Self::OBS, 0)?;
        r.privileged = r.obs.clone();
        r.next_privileged = r.next_obs.clone();
        Ok(r)
    }
}

/// Gymnasium Pendulum-v1 step in f64: (θ′, θ̇′, reward) for torque `u` (already in ±2).
pub fn reference_step(th: f64, thd: f64, u: f64) -> (f64, f64, f64) {
    let norm = (th + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    let cost = norm * norm + 0.1 * thd * thd + 0.001 * u * u;
    let thd2 = (thd + (3.0 * 10.0 / 2.0 * th.sin() + 3.0 * u) * 0.05).clamp(-8.0, 8.0);
    (th + thd2 * 0.05, thd2, -cost)
}
