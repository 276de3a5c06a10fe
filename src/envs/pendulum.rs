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

/// Control steps of a pendulum episode before it is truncated.
pub const EPISODE_LENGTH: usize = 200;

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
    /// 0: step; 1: reward only (the reward of each env's state under its action, written to
    /// `rdone`, the state left unchanged; the world model's imagined transitions).
    pub mode: u32,
    /// Viscous joint friction (N·m·s/rad), 0 in Pendulum-v1.
    pub damping: f32,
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
    mode,
    damping
});

/// The physical constants of a pendulum (Pendulum-v1's by default). A finetuning target changes
/// some of them (`ft::Target`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PendulumPhysics {
    /// Rod mass (kg) and length (m); the rod is uniform, pivoted at one end.
    pub mass: f64,
    pub length: f64,
    /// Viscous joint friction (N·m·s/rad).
    pub damping: f64,
    pub gravity: f64,
    /// Speed clip |θ̇| (rad/s) and torque at |a| = 1 (N·m).
    pub max_speed: f64,
    pub max_torque: f64,
    /// Control period (s).
    pub ctrl_dt: f64,
}

impl Default for PendulumPhysics {
    fn default() -> Self {
        Self {
            mass: 1.0,
            length: 1.0,
            damping: 0.0,
            gravity: 10.0,
            max_speed: 8.0,
            max_torque: 2.0,
            ctrl_dt: 0.05,
        }
    }
}

impl PendulumPhysics {
    /// A one-line error naming the first invalid field.
    pub fn validate(&self) -> Result<(), EnvError> {
        let pos = [
            ("mass", self.mass),
            ("length", self.length),
            ("gravity", self.gravity),
            ("max_speed", self.max_speed),
            ("max_torque", self.max_torque),
            ("ctrl_dt", self.ctrl_dt),
        ];
        for (k, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(EnvError::Config(format!("pendulum `{k}` = {v}: must be finite and > 0")));
            }
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(EnvError::Config(format!(
                "pendulum `damping` = {}: must be finite and >= 0",
                self.damping
            )));
        }
        Ok(())
    }

    /// Gymnasium's step in f64 with these constants: (θ′, θ̇′, reward) for torque `u` (N·m,
    /// already clipped). The reward is that of the state before the step.
    pub fn reference_step(&self, th: f64, thd: f64, u: f64) -> (f64, f64, f64) {
        let pi = std::f64::consts::PI;
        let norm = (th + pi).rem_euclid(2.0 * pi) - pi;
        let cost = norm * norm + 0.1 * thd * thd + 0.001 * u * u;
        let (g, m, l) = (self.gravity, self.mass, self.length);
        let acc = 3.0 * g / (2.0 * l) * th.sin() + 3.0 / (m * l * l) * (u - self.damping * thd);
        let thd2 = (thd + acc * self.ctrl_dt).clamp(-self.max_speed, self.max_speed);
        (th + thd2 * self.ctrl_dt, thd2, -cost)
    }
}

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
    /// Its rows' widths: the actor and the critics see the same observation.
    pub const DIMS: super::Dims = super::Dims::new(Self::OBS, Self::OBS, 1);

    pub fn info() -> KernelInfo {
        KernelInfo { shader: Self::SHADER, entry: "step", workgroup_size: [Self::WORKGROUP_SIZE, 1, 1] }
    }

    /// `num_envs` Pendulum-v1 envs.
    pub fn new(ctx: &GpuContext, num_envs: usize) -> Result<Self, EnvError> {
        Self::with_physics(ctx, num_envs, &PendulumPhysics::default())
    }

    /// `num_envs` envs with the constants `physics`.
    pub fn with_physics(
        ctx: &GpuContext,
        num_envs: usize,
        physics: &PendulumPhysics,
    ) -> Result<Self, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::Config("pendulum: num_envs must be >= 1".into()));
        }
        physics.validate()?;
        let n = num_envs;
        let params = PendulumParams {
            num_envs: n as u32,
            seed: 0,
            episode_length: EPISODE_LENGTH as u32,
            force_reset: 0,
            ctrl_dt: physics.ctrl_dt as f32,
            gravity: physics.gravity as f32,
            mass: physics.mass as f32,
            length: physics.length as f32,
            max_speed: physics.max_speed as f32,
            max_torque: physics.max_torque as f32,
            mode: 0,
            damping: physics.damping as f32,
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

    /// The kernel's reward of each (θ, θ̇) state under its action ([N], in [−1, 1]), without
    /// stepping: the reward of imagined transitions comes from the task's own code. Overwrites
    /// the env's state (θ, θ̇; episode step 0) and `rdone`.
    pub fn rewards(
        &mut self,
        ctx: &GpuContext,
        th_thd: &[[f32; 2]],
        actions: &[f32],
    ) -> Result<Vec<f32>, EnvError> {
        let n = self.num_envs;
        if th_thd.len() != n || actions.len() != n {
            return Err(EnvError::Config(format!(
                "pendulum rewards: {} states and {} actions for {n} envs",
                th_thd.len(),
                actions.len()
            )));
        }
        let mut s = vec![0.0f32; 4 * n];
        for (e, x) in th_thd.iter().enumerate() {
            s[e] = x[0];
            s[n + e] = x[1];
        }
        self.state.write(ctx, &s)?;
        self.actions.write(ctx, actions)?;
        self.params.mode = 1;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        self.dispatch(ctx);
        self.params.mode = 0;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        let rd = self.rdone.read(ctx)?;
        Ok((0..n).map(|e| rd[3 * e]).collect())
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
    fn snapshot(&self, ctx: &GpuContext) -> Result<super::EnvSnapshot, EnvError> {
        let mut buffers = Vec::new();
        for (label, b) in [("state", &self.state), ("cur", &self.cur), ("final_obs", &self.final_obs)] {
            buffers.push((label.to_string(), b.read(ctx)?));
        }
        Ok(super::EnvSnapshot { seed: self.params.seed, buffers })
    }
    fn restore(&mut self, ctx: &GpuContext, snap: &super::EnvSnapshot) -> Result<(), EnvError> {
        for (label, b) in [("state", &self.state), ("cur", &self.cur), ("final_obs", &self.final_obs)] {
            b.write(ctx, snap.take(label, b.len())?)?;
        }
        self.params.seed = snap.seed;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        Ok(())
    }
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    fn dims(&self) -> super::Dims {
        Self::DIMS
    }

    fn reset(&mut self, ctx: &GpuContext, seed: u32) -> Result<(), EnvError> {
        PendulumEnv::reset(self, ctx, seed)
    }

    /// The world-model state is the observation (cos θ, sin θ, θ̇) (`wm::pendulum`).
    fn wm_dim(&self) -> usize {
        Self::OBS
    }

    fn current(&self, ctx: &GpuContext) -> Result<(Vec<f32>, Vec<f32>), EnvError> {
        let cur = self.cur.read(ctx)?;
        Ok((cur.clone(), cur))
    }

    fn current_wm(&self, ctx: &GpuContext) -> Result<Vec<f32>, EnvError> {
        self.cur.read(ctx).map_err(Into::into)
    }

    fn step_rows(&mut self, ctx: &GpuContext, actions: &[f32]) -> Result<StepRows, EnvError> {
        self.step(ctx, actions)?;
        // The pendulum's rows are its observation only; the critic and the world model see the
        // same.
        let mut r = read_step(ctx, &self.cur, &self.final_obs, &self.rdone, Self::OBS, Self::OBS, 0)?;
        r.privileged = r.obs.clone();
        r.next_privileged = r.next_obs.clone();
        r.wm_state = r.obs.clone();
        r.next_wm_state = r.next_obs.clone();
        Ok(r)
    }
}

/// Gymnasium Pendulum-v1 step in f64: (θ′, θ̇′, reward) for torque `u` (already in ±2).
pub fn reference_step(th: f64, thd: f64, u: f64) -> (f64, f64, f64) {
    PendulumPhysics::default().reference_step(th, thd, u)
}
