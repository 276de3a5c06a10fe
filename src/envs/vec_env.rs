//! `VecEnv`: N envs of one task on the device. Shapes are fixed at creation; one control step
//! is one submit (actions → PD targets and pushes, 10 physics substeps, sensors, rewards,
//! terminations, auto-reset, observations) with no host round trip. The host reads only what
//! it asks for.

use crate::gpu::{GpuBuffer, GpuContext, uniform_buffer};
use crate::robot::RobotModel;
use crate::sim::{SimConfig, Simulator};

use super::EnvError;
use super::joystick::{
    FLAG_FORCE_RESET, FrameParams, JointParams, JoystickKernels, TaskBuffers, TaskParams, frames,
    joint_params, task_params, task_slots,
};
use super::task::TaskConfig;

/// Everything the kernels wrote for one env after a step (see `VecEnv::read`).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvStep {
    pub obs: Vec<f32>,
    pub privileged: Vec<f32>,
    pub wm_state: Vec<f32>,
    /// The same of the state the step reached (before any auto-reset): `final` for a finished
    /// episode, else the row to act on.
    pub next_obs: Vec<f32>,
    pub next_privileged: Vec<f32>,
    pub next_wm_state: Vec<f32>,
    pub reward: f32,
    pub terminated: bool,
    pub truncated: bool,
    /// Unscaled reward terms, `TaskConfig::terms()` order.
    pub terms: Vec<f32>,
}

pub struct VecEnv {
    pub config: TaskConfig,
    pub sim: Simulator,
    pub num_envs: usize,
    pub obs_dim: usize,
    pub priv_dim: usize,
    pub wm_dim: usize,
    /// obs_dim + priv_dim + wm_dim: the row length of `cur` and `final_obs`.
    pub row: usize,
    /// Actions to execute, [N][NU] row-major.
    pub actions: GpuBuffer<f32>,
    /// [N][row]: actor obs | privileged obs | wm state, to act on (after auto-reset).
    pub cur: GpuBuffer<f32>,
    /// [N][row]: a finished episode's last observation (for bootstrapping through truncation);
    /// written only for envs whose `rdone` terminated or truncated flag is set.
    pub final_obs: GpuBuffer<f32>,
    /// [N][3]: reward, terminated, truncated.
    pub rdone: GpuBuffer<f32>,
    /// [N][terms]: unscaled reward terms (`TaskConfig::terms()`).
    pub terms: GpuBuffer<f32>,
    /// Per-env task state, [slot][N] (joystick::T_* slots).
    pub task: GpuBuffer<f32>,
    _frames: GpuBuffer<FrameParams>,
    _joints: GpuBuffer<JointParams>,
    _scales: GpuBuffer<f32>,
    params_buf: wgpu::Buffer,
    params: TaskParams,
    kernels: JoystickKernels,
}

impl VecEnv {
    /// `num_envs` envs of the task `config` with the task's default simulator settings
    /// (`default_sim`).
    pub fn new(ctx: &GpuContext, config: TaskConfig, num_envs: usize) -> Result<Self, EnvError> {
        let sim_config = Self::default_sim(&config);
        Self::with_sim(ctx, config, sim_config, num_envs)
    }

    /// The simulator settings a task runs with unless told otherwise: `SimConfig`'s defaults
    /// with the floor friction of the task (`nominal_friction`).
    pub fn default_sim(config: &TaskConfig) -> SimConfig {
        SimConfig { friction: config.nominal_friction, ..SimConfig::default() }
    }

    /// `num_envs` envs of the task `config` stepped with the simulator settings `sim_config`
    /// (validated).
    pub fn with_sim(
        ctx: &GpuContext,
        config: TaskConfig,
        sim_config: SimConfig,
        num_envs: usize,
    ) -> Result<Self, EnvError> {
        config.validate()?;
        sim_config.validate().map_err(|e| EnvError::Config(format!("task `{}`: {e}", config.name)))?;
        if num_envs == 0 {
            return Err(EnvError::Config(format!("task `{}`: num_envs must be >= 1", config.name)));
        }
        let model = RobotModel::load(&config.robot)?;
        if !model.floating() || (!config.variant.is_playground() && model.nu() != 12) {
            return Err(EnvError::Config(format!(
                "task `{}` needs a floating humanoid{}; robot `{}` has {} actuated joints",
                config.name,
                if config.variant.is_playground() { "" } else { " with 12 actuated joints (t1_12dof)" },
                config.robot,
                model.nu()
            )));
        }
        let home = model
            .keyframe(&config.keyframe)
            .ok_or_else(|| {
                EnvError::Config(format!(
                    "task `{}`: robot `{}` has no `{}` keyframe (field keyframe)",
                    config.name, model.name, config.keyframe
                ))
            })?
            .clone();
        let default_q: Vec<f64> = model.actuated_q_indices().iter().map(|&i| home.q[i]).collect();
        let terrain = config.terrain_model();
        let set = frames(&model, &config)?;
        let joints = joint_params(&model, &config, &default_q)?;
        let params =
            task_params(&config, &model, &terrain, num_envs, sim_config.ctrl_dt(), sim_config.gravity)?;
        let sim = Simulator::new(ctx, model.clone(), sim_config, terrain, num_envs)?;
        let super::Dims { obs: obs_dim, privileged: priv_dim, .. } = config.dims_for(model.nu());
        let wm_dim = config.wm_dim_for(model.nu());
        let row = obs_dim + priv_dim + wm_dim;
        let n = num_envs;
        let nu = model.nu();
        let frames_buf = GpuBuffer::from_slice(ctx, "task frames", &set.params)?;
        let joints_buf = GpuBuffer::from_slice(ctx, "task joints", &joints)?;
        let scales = GpuBuffer::from_slice(ctx, "reward scales", &config.scale_vector()?)?;
        let task = GpuBuffer::zeroed(ctx, "task state", task_slots(nu) * n)?;
        let actions = GpuBuffer::zeroed(ctx, "actions", nu * n)?;
        let cur = GpuBuffer::zeroed(ctx, "observations", row * n)?;
        let final_obs = GpuBuffer::zeroed(ctx, "final observations", row * n)?;
        let rdone = GpuBuffer::zeroed(ctx, "reward and done flags", 3 * n)?;
        let terms = GpuBuffer::zeroed(ctx, "reward terms", config.terms().len() * n)?;
        let params_buf = uniform_buffer(ctx, "task params", &params);
        let kernels = JoystickKernels::new(
            ctx,
            &sim,
            &config,
            &set,
            &params_buf,
            &TaskBuffers {
                frames: &frames_buf,
                joints: &joints_buf,
                task: &task,
                actions: &actions,
                cur: &cur,
                next: &final_obs,
                rdone: &rdone,
                terms: &terms,
                scales: &scales,
            },
        )?;
        Ok(Self {
            config,
            sim,
            num_envs,
            obs_dim,
            priv_dim,
            wm_dim,
            row,
            actions,
            cur,
            final_obs,
            rdone,
            terms,
            task,
            _frames: frames_buf,
            _joints: joints_buf,
            _scales: scales,
            params_buf,
            params,
            kernels,
        })
    }

    pub fn nu(&self) -> usize {
        self.sim.model.nu()
    }

    /// Start a fresh episode in every env from `seed`: counters cleared, parameters, commands
    /// and states drawn on the device. The same seed gives the same episodes.
    pub fn reset(&mut self, ctx: &GpuContext, seed: u32) -> Result<(), EnvError> {
        self.task.write(ctx, &vec![0.0; self.task.len()])?;
        self.params.seed = seed;
        self.params.flags |= FLAG_FORCE_RESET;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        self.observe(ctx);
        self.params.flags &= !FLAG_FORCE_RESET;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        Ok(())
    }

    /// The buffers stepping changes: simulator state, controls, per-env parameters, guard and
    /// contact scratch, task state, the rows to act on and the last episodes' final rows.
    fn state_buffers(&self) -> [(&'static str, &GpuBuffer<f32>); 7] {
        let st = &self.sim.state;
        [
            ("sim.state", &st.state),
            ("sim.ctrl", &st.ctrl),
            ("sim.env_params", &st.env_params),
            ("sim.aux", &st.aux),
            ("task", &self.task),
            ("cur", &self.cur),
            ("final_obs", &self.final_obs),
        ]
    }

    /// The env's mutable state: `state_buffers` and the reset seed.
    pub fn snapshot(&self, ctx: &GpuContext) -> Result<super::EnvSnapshot, EnvError> {
        let mut buffers = Vec::new();
        for (label, b) in self.state_buffers() {
            buffers.push((label.to_string(), b.read(ctx)?));
        }
        Ok(super::EnvSnapshot { seed: self.params.seed, buffers })
    }

    /// Put back a `snapshot` of an env of the same task, settings and env count.
    pub fn restore(&mut self, ctx: &GpuContext, snap: &super::EnvSnapshot) -> Result<(), EnvError> {
        for (label, b) in self.state_buffers() {
            b.write(ctx, snap.take(label, b.len())?)?;
        }
        self.params.seed = snap.seed;
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        Ok(())
    }

    /// Record one control step of every env (the actions already in `self.actions`).
    pub fn encode_step(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernels.encode_pre(pass);
        self.sim.encode_step(pass);
        self.kernels.encode_post(pass);
    }

    /// Every env's generalized positions (the simulator's q: base position, base quaternion
    /// w-first, joints), env order; what a viewer draws.
    pub fn positions(&self, ctx: &GpuContext) -> Result<Vec<Vec<f32>>, EnvError> {
        Ok(self.sim.state.read_all(ctx)?.0)
    }

    /// The ground the envs stand on.
    pub fn terrain(&self) -> &crate::sim::Terrain {
        &self.sim.terrain
    }

    /// Submit `steps` control steps with the actions in `self.actions` (no wait).
    pub fn step(&self, ctx: &GpuContext, steps: usize) {
        let mut enc =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("env step") });
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for _ in 0..steps {
                self.encode_step(&mut pass);
            }
        }
        ctx.queue.submit([enc.finish()]);
    }

    /// Run the task's post-step alone on what the buffers hold now (no actions, no physics):
    /// observations, rewards, terminations and auto-resets. For tests and tools that craft
    /// states.
    pub fn observe(&self, ctx: &GpuContext) {
        self.submit_one(ctx, |k, pass| k.encode_post(pass));
    }

    /// Record the task's post-step alone (what `observe` submits).
    pub fn encode_observe(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernels.encode_post(pass);
    }

    /// Set or clear a runtime flag of the task kernel (`joystick::FLAG_*` bits of
    /// `TaskParams::flags`, e.g. `FLAG_JUDGE` for an imagination env).
    pub fn set_runtime_flag(&mut self, ctx: &GpuContext, flag: u32, on: bool) {
        if on {
            self.params.flags |= flag;
        } else {
            self.params.flags &= !flag;
        }
        ctx.queue.write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
    }

    /// Run the task's pre-step alone: PD targets from `self.actions`, pushes that are due.
    pub fn apply_actions(&self, ctx: &GpuContext) {
        self.submit_one(ctx, |k, pass| k.encode_pre(pass));
    }

    fn submit_one(&self, ctx: &GpuContext, f: impl Fn(&JoystickKernels, &mut wgpu::ComputePass<'_>)) {
        let mut enc =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("env pass") });
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            f(&self.kernels, &mut pass);
        }
        ctx.queue.submit([enc.finish()]);
    }

    /// Overwrite the per-env task state, `rows[env][slot]` (slots as `read_task_state`).
    pub fn write_task_state(&self, ctx: &GpuContext, rows: &[Vec<f32>]) -> Result<(), EnvError> {
        let n = self.num_envs;
        let slots = self.task.len() / n;
        if rows.len() != n || rows.iter().any(|r| r.len() != slots) {
            return Err(EnvError::Config(format!("task state: {n} rows of {slots} slots expected")));
        }
        let mut flat = vec![0.0; self.task.len()];
        for (e, r) in rows.iter().enumerate() {
            for (s, x) in r.iter().enumerate() {
                flat[s * n + e] = *x;
            }
        }
        Ok(self.task.write(ctx, &flat)?)
    }

    /// Upload actions, [N][NU] row-major.
    pub fn write_actions(&self, ctx: &GpuContext, actions: &[f32]) -> Result<(), EnvError> {
        if actions.len() != self.actions.len() {
            return Err(EnvError::Config(format!(
                "actions: {} values, {} expected ({} envs × {} joints)",
                actions.len(),
                self.actions.len(),
                self.num_envs,
                self.nu()
            )));
        }
        Ok(self.actions.write(ctx, actions)?)
    }

    /// Read back everything the last step wrote, per env (a test and tool path, not the loop's).
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<EnvStep>, EnvError> {
        let (cur, next, rdone, terms) =
            (self.cur.read(ctx)?, self.final_obs.read(ctx)?, self.rdone.read(ctx)?, self.terms.read(ctx)?);
        let (o, p, r) = (self.obs_dim, self.priv_dim, self.row);
        let nt = self.config.terms().len();
        Ok((0..self.num_envs)
            .map(|e| {
                let c = &cur[e * r..(e + 1) * r];
                let done = rdone[3 * e + 1] != 0.0 || rdone[3 * e + 2] != 0.0;
                let x = if done { &next[e * r..(e + 1) * r] } else { c };
                EnvStep {
                    obs: c[..o].to_vec(),
                    privileged: c[o..o + p].to_vec(),
                    wm_state: c[o + p..].to_vec(),
                    next_obs: x[..o].to_vec(),
                    next_privileged: x[o..o + p].to_vec(),
                    next_wm_state: x[o + p..].to_vec(),
                    reward: rdone[3 * e],
                    terminated: rdone[3 * e + 1] != 0.0,
                    truncated: rdone[3 * e + 2] != 0.0,
                    terms: terms[e * nt..(e + 1) * nt].to_vec(),
                }
            })
            .collect())
    }

    /// The per-env task state, [env][slot].
    pub fn read_task_state(&self, ctx: &GpuContext) -> Result<Vec<Vec<f32>>, EnvError> {
        let t = self.task.read(ctx)?;
        let n = self.num_envs;
        let slots = t.len() / n;
        Ok((0..n).map(|e| (0..slots).map(|s| t[s * n + e]).collect()).collect())
    }
}
