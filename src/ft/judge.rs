//! `Judge`: the task kernel's own reward, termination and observation of imagined transitions
//! (docs/finetune.md, "Humanoid imagination"). An imagination env is a `VecEnv` of the target task
//! with one env per imagined row that is never stepped: for a batch of transitions `s_t → s_{t+1}`
//! under `a_t` (normalized world-model rows), a generated loader (`shaders/envs/judge_load.wgsl`,
//! `sim::codegen::wm_load_wgsl`) decodes `s_{t+1}` into the simulator state with the world model's
//! own codec, and `s_t` into the task state the transition starts from (command, gait frequency and
//! phase, the previous action); then the task kernel's `post_step` runs with `FLAG_JUDGE`: forward
//! kinematics **of the reached state**, the sensors, the reward terms, the termination, the clock
//! advanced, and the observation rows of the reached state, with no truncation and no reset. One
//! source for the reward of the simulator and of imagination. On the simulator's wgpu device the
//! rows move by buffer copies inside one submit (no host round trip); elsewhere through the host.
//!
//! Not covered: reward terms that read the simulator's step outputs (actuator torques and
//! accelerations) have no value for an imagined transition, so a task that weights them is
//! refused. The released code's one-step lag of the link-based terms (FK of `s_t`, not of the
//! predicted state; docs/finetune.md, "Not built") is not reproduced.

use burn::tensor::Tensor;

use crate::envs::joystick::{FLAG_JUDGE, T_AIR, T_CMD, T_CMD_STEP, T_FREQ, T_LAST_ACT, T_PHASE, T_STEP};
use crate::envs::{EnvError, TaskConfig, VecEnv, host_tensor};
use crate::gpu::layout::KernelInfo;
use crate::gpu::shader::{compose_with, raw};
use crate::gpu::{
    Binding, ComputeKernel, GpuBuffer, GpuContext, GpuError, uniform_buffer, with_tensor_buffers,
    workgroups_for,
};
use crate::sim::SimConfig;
use crate::sim::codegen::{LoadSlots, Topology, wm_load_wgsl};
use crate::wm::RowStep;
use crate::wm::gpu::{WmGpu, WmParams};

/// Reward terms computed from the simulator's step outputs (torques, accelerations), which an
/// imagined transition does not have.
pub const STEP_OUTPUT_TERMS: [&str; 5] = ["torques", "torque_tiredness", "power", "dof_acc", "root_acc"];

/// Judged transitions, row-major host rows.
#[derive(Clone, Debug, PartialEq)]
pub struct JudgedRows {
    /// The reached state's actor, privileged and world-model rows as the task kernel writes
    /// them.
    pub obs: Vec<f32>,
    pub privileged: Vec<f32>,
    pub wm: Vec<f32>,
    pub reward: Vec<f32>,
    pub terminated: Vec<f32>,
}

/// Judged transitions as tensors ([B, dim]; reward and terminated [B, 1]).
#[derive(Clone, Debug)]
pub struct Judged {
    pub obs: Tensor<2>,
    pub privileged: Tensor<2>,
    pub reward: Tensor<2>,
    pub terminated: Tensor<2>,
}

pub struct Judge {
    pub env: VecEnv,
    load: ComputeKernel,
    group: wgpu::BindGroup,
    _params: wgpu::Buffer,
    state_in: GpuBuffer<f32>,
    next_in: GpuBuffer<f32>,
    rows: usize,
    dim: usize,
}

impl Judge {
    pub const SHADER: &'static str = "envs/judge_load.wgsl";
    /// The include replaced by the generated `wm_load()`.
    pub const GENERATED: &'static str = "envs/judge_generated.wgsl";
    pub const WORKGROUP_SIZE: u32 = 64;

    pub fn info() -> KernelInfo {
        KernelInfo { shader: Self::SHADER, entry: "judge_load", workgroup_size: [Self::WORKGROUP_SIZE, 1, 1] }
    }

    /// The loader's generated body for `step` (its codec) on its robot.
    pub fn load_body(step: &RowStep) -> String {
        let slots = LoadSlots {
            zero: vec![T_STEP, T_CMD_STEP, T_AIR, T_AIR + 1],
            command: T_CMD,
            frequency: T_FREQ,
            phase: T_PHASE,
            last_action: T_LAST_ACT,
        };
        wm_load_wgsl(&Topology::of(&step.physics.model), &WmGpu::kernel_spec(step), &slots)
    }

    /// An imagination env of `config` under `sim` for batches of `rows` transitions of the
    /// world model whose row step is `step`. Errors name the task and the term or size at fault.
    pub fn new(
        ctx: &GpuContext,
        config: TaskConfig,
        sim: SimConfig,
        step: &RowStep,
        rows: usize,
    ) -> Result<Self, EnvError> {
        let scales = config.scale_vector()?;
        for (name, w) in config.terms().iter().zip(&scales) {
            if STEP_OUTPUT_TERMS.contains(name) && *w != 0.0 {
                return Err(EnvError::Config(format!(
                    "task `{}`: imagined rewards cannot compute term `{name}` (it needs the \
                     simulator's torques or accelerations); its scale must be 0 to finetune in a \
                     world model",
                    config.name
                )));
            }
        }
        let name = config.name.clone();
        let mut env = VecEnv::with_sim(ctx, config, sim, rows)?;
        let dim = step.codec.dim();
        if env.wm_dim != dim || env.nu() != step.codec.nu() {
            return Err(EnvError::Config(format!(
                "task `{name}`: world-model rows of {dim} entries and {} actions expected, the task has {} and {}",
                step.codec.nu(),
                env.wm_dim,
                env.nu()
            )));
        }
        env.set_runtime_flag(ctx, FLAG_JUDGE, true);
        let body = Self::load_body(step);
        let source = compose_with(Self::SHADER, &|p| {
            if p == Self::GENERATED { Some(body.clone()) } else { raw(p).map(str::to_string) }
        })?;
        use Binding::{ReadWrite as W, Uniform as U};
        let load = ComputeKernel::from_source(ctx, Self::SHADER, &source, "judge_load", &[U, W, W, W, W])?;
        let state_in = GpuBuffer::zeroed(ctx, "judge start rows", rows * dim)?;
        let next_in = GpuBuffer::zeroed(ctx, "judge reached rows", rows * dim)?;
        let params = WmParams { batch: rows as u32, _pad0: 0, _pad1: 0, _pad2: 0 };
        let params = uniform_buffer(ctx, "judge params", &params);
        let group = load.bind_group(
            ctx,
            &[&params, state_in.raw(), next_in.raw(), env.sim.state.state.raw(), env.task.raw()],
        )?;
        Ok(Self { env, load, group, _params: params, state_in, next_in, rows, dim })
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    fn check(&self, what: &str, len: usize, width: usize) -> Result<(), EnvError> {
        if len != self.rows * width {
            return Err(EnvError::Config(format!(
                "judge: {what} has {len} values, {} expected ({} rows × {width})",
                self.rows * width,
                self.rows
            )));
        }
        Ok(())
    }

    /// Record the loader and the judging post-step.
    fn encode(&self, enc: &mut wgpu::CommandEncoder) {
        let mut pass = enc.begin_compute_pass(&Default::default());
        self.load.dispatch(&mut pass, &self.group, workgroups_for(self.rows, Self::WORKGROUP_SIZE));
        self.env.encode_observe(&mut pass);
    }

    /// Judge `state → next` under `action` ([rows][dim], [rows][nu], [rows][dim]), host rows.
    pub fn judge_rows(
        &mut self,
        ctx: &GpuContext,
        state: &[f32],
        action: &[f32],
        next: &[f32],
    ) -> Result<JudgedRows, EnvError> {
        self.check("state", state.len(), self.dim)?;
        self.check("next", next.len(), self.dim)?;
        self.state_in.write(ctx, state)?;
        self.next_in.write(ctx, next)?;
        self.env.write_actions(ctx, action)?;
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        self.encode(&mut enc);
        ctx.queue.submit([enc.finish()]);
        let (cur, rdone) = (self.env.cur.read(ctx)?, self.env.rdone.read(ctx)?);
        let (o, p, r) = (self.env.obs_dim, self.env.priv_dim, self.env.row);
        let cols = |a: usize, b: usize| crate::envs::columns(&cur, r, a, b);
        Ok(JudgedRows {
            obs: cols(0, o),
            privileged: cols(o, o + p),
            wm: cols(o + p, r),
            reward: rdone.chunks(3).map(|x| x[0]).collect(),
            terminated: rdone.chunks(3).map(|x| x[1]).collect(),
        })
    }

    /// `judge_rows` on tensors of the training device: buffer copies within one submit on the
    /// simulator's wgpu device, the host path elsewhere.
    pub fn judge(
        &mut self,
        ctx: &GpuContext,
        state: &Tensor<2>,
        action: &Tensor<2>,
        next: &Tensor<2>,
    ) -> Result<Judged, EnvError> {
        let dev = state.device();
        let (o, p, r) = (self.env.obs_dim, self.env.priv_dim, self.env.row);
        if !crate::envs::on_sim_device(&dev) {
            let read = |t: &Tensor<2>| {
                t.clone()
                    .into_data()
                    .convert::<f32>()
                    .try_to_vec::<f32>()
                    .map_err(|e| EnvError::Config(format!("judge: {e:?}")))
            };
            let j = self.judge_rows(ctx, &read(state)?, &read(action)?, &read(next)?)?;
            return Ok(Judged {
                obs: host_tensor(j.obs, o, &dev),
                privileged: host_tensor(j.privileged, p, &dev),
                reward: host_tensor(j.reward, 1, &dev),
                terminated: host_tensor(j.terminated, 1, &dev),
            });
        }
        let b = self.rows;
        for (what, t, w) in
            [("state", state, self.dim), ("action", action, self.env.nu()), ("next", next, self.dim)]
        {
            if t.dims() != [b, w] {
                return Err(EnvError::Config(format!(
                    "judge: {what} has shape {:?}, [{b}, {w}] expected",
                    t.dims()
                )));
            }
        }
        let cur = Tensor::<2>::empty([b, r], &dev);
        let rdone = Tensor::<2>::empty([b, 3], &dev);
        let (s, a, n) = (state.clone().detach(), action.clone().detach(), next.clone().detach());
        with_tensor_buffers(&[&s, &a, &n, &cur, &rdone], |bufs| {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            let copy =
                |enc: &mut wgpu::CommandEncoder, from: &wgpu::BufferBinding<'_>, to: &wgpu::Buffer, size| {
                    enc.copy_buffer_to_buffer(from.buffer, from.offset, to, 0, size)
                };
            copy(&mut enc, &bufs[0], self.state_in.raw(), self.state_in.byte_size());
            copy(&mut enc, &bufs[1], self.env.actions.raw(), self.env.actions.byte_size());
            copy(&mut enc, &bufs[2], self.next_in.raw(), self.next_in.byte_size());
            self.encode(&mut enc);
            enc.copy_buffer_to_buffer(
                self.env.cur.raw(),
                0,
                bufs[3].buffer,
                bufs[3].offset,
                self.env.cur.byte_size(),
            );
            enc.copy_buffer_to_buffer(
                self.env.rdone.raw(),
                0,
                bufs[4].buffer,
                bufs[4].offset,
                self.env.rdone.byte_size(),
            );
            ctx.queue.submit([enc.finish()]);
        })
        .map_err(|e: GpuError| EnvError::Gpu(e))?;
        Ok(Judged {
            obs: cur.clone().narrow(1, 0, o),
            privileged: cur.narrow(1, o, p),
            reward: rdone.clone().narrow(1, 0, 1),
            terminated: rdone.narrow(1, 1, 1),
        })
    }
}
