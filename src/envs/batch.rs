//! `BatchEnv`: what a learner needs of a batched task, implemented by `VecEnv` (the humanoid
//! tasks) and `PendulumEnv` (the learning check). Two data paths (docs/rl.md):
//! - host rows (`step_rows`): the env's buffers are read back to the host, then uploaded to the
//!   training device; the path of a burn CPU backend on the software adapter;
//! - device tensors (`step_tensors`): when the learner's burn device is the simulator's wgpu
//!   device, `VecEnv` copies its buffers into burn tensors and the actions out of one with
//!   buffer-to-buffer copies on the GPU, with no host round trip for the rows.

use burn::tensor::{Device, Tensor, TensorData};

use crate::gpu::{GpuBuffer, GpuContext, with_tensor_buffer};

use super::EnvError;
use super::pendulum::PendulumEnv;
use super::vec_env::VecEnv;

/// One step of every env, row-major [N][dim].
#[derive(Clone, Debug)]
pub struct StepRows {
    /// What to act on next (a fresh episode's first observation where one ended).
    pub obs: Vec<f32>,
    pub privileged: Vec<f32>,
    /// The state each env reached (a finished episode's final observation where one ended).
    pub next_obs: Vec<f32>,
    pub next_privileged: Vec<f32>,
    /// World-model state to act on / reached ([N][wm_dim]; empty for tasks without one).
    pub wm_state: Vec<f32>,
    pub next_wm_state: Vec<f32>,
    pub reward: Vec<f32>,
    pub terminated: Vec<f32>,
    pub truncated: Vec<f32>,
}

/// One step of every env as tensors on the training device, [N][dim].
#[derive(Clone, Debug)]
pub struct StepTensors {
    pub obs: Tensor<2>,
    pub privileged: Tensor<2>,
    pub next_obs: Tensor<2>,
    pub next_privileged: Tensor<2>,
    /// World-model states (None for tasks without one).
    pub wm_state: Option<Tensor<2>>,
    pub next_wm_state: Option<Tensor<2>>,
    /// [N][3]: reward, terminated, truncated.
    pub rdone: Tensor<2>,
}

fn host_tensor(v: Vec<f32>, cols: usize, dev: &Device) -> Tensor<2> {
    let n = v.len() / cols.max(1);
    Tensor::from_data(TensorData::new(v, [n, cols]), dev)
}

/// `StepTensors` of host rows (the host data path).
fn tensors_of_rows(r: StepRows, dims: (usize, usize, usize), wm: usize, dev: &Device) -> StepTensors {
    let (o, p, _) = dims;
    let n = r.reward.len();
    let mut rdone = Vec::with_capacity(3 * n);
    for e in 0..n {
        rdone.extend([r.reward[e], r.terminated[e], r.truncated[e]]);
    }
    StepTensors {
        obs: host_tensor(r.obs, o, dev),
        privileged: host_tensor(r.privileged, p, dev),
        next_obs: host_tensor(r.next_obs, o, dev),
        next_privileged: host_tensor(r.next_privileged, p, dev),
        wm_state: (wm > 0).then(|| host_tensor(r.wm_state, wm, dev)),
        next_wm_state: (wm > 0).then(|| host_tensor(r.next_wm_state, wm, dev)),
        rdone: host_tensor(rdone, 3, dev),
    }
}

/// The host path of `BatchEnv::current_tensors`: read back, upload to `dev`.
fn host_current_tensors<E: BatchEnv + ?Sized>(
    env: &E,
    ctx: &GpuContext,
    dev: &Device,
) -> Result<(Tensor<2>, Tensor<2>, Option<Tensor<2>>), EnvError> {
    let (o, p, _) = env.dims();
    let (obs, privileged) = env.current(ctx)?;
    let wm = env.wm_dim();
    let wm_t = if wm > 0 { Some(host_tensor(env.current_wm(ctx)?, wm, dev)) } else { None };
    Ok((host_tensor(obs, o, dev), host_tensor(privileged, p, dev), wm_t))
}

/// The host path of `BatchEnv::step_tensors`: actions to the host, `step_rows`, rows to `dev`.
fn host_step_tensors<E: BatchEnv + ?Sized>(
    env: &mut E,
    ctx: &GpuContext,
    actions: Tensor<2>,
    dev: &Device,
) -> Result<StepTensors, EnvError> {
    let a: Vec<f32> =
        actions.into_data().try_to_vec::<f32>().map_err(|e| EnvError::Config(format!("actions: {e:?}")))?;
    let (dims, wm) = (env.dims(), env.wm_dim());
    Ok(tensors_of_rows(env.step_rows(ctx, &a)?, dims, wm, dev))
}

pub trait BatchEnv {
    fn num_envs(&self) -> usize;
    /// (actor observation, privileged observation, action) sizes.
    fn dims(&self) -> (usize, usize, usize);
    /// Size of the task's world-model state (0: none).
    fn wm_dim(&self) -> usize {
        0
    }
    fn reset(&mut self, ctx: &GpuContext, seed: u32) -> Result<(), EnvError>;
    /// The rows to act on now: (obs, privileged).
    fn current(&self, ctx: &GpuContext) -> Result<(Vec<f32>, Vec<f32>), EnvError>;
    /// The world-model state rows to act on now (empty without one).
    fn current_wm(&self, _ctx: &GpuContext) -> Result<Vec<f32>, EnvError> {
        Ok(Vec::new())
    }
    /// Execute `actions` ([N][A], in [−1, 1]) for one control step.
    fn step_rows(&mut self, ctx: &GpuContext, actions: &[f32]) -> Result<StepRows, EnvError>;
    /// The rows to act on now as tensors on `dev`: (obs, privileged, world-model state).
    fn current_tensors(
        &self,
        ctx: &GpuContext,
        dev: &Device,
    ) -> Result<(Tensor<2>, Tensor<2>, Option<Tensor<2>>), EnvError> {
        host_current_tensors(self, ctx, dev)
    }
    /// One control step with `actions` ([N][A] on `dev`), everything it wrote as tensors on
    /// `dev`. The default goes through the host (`step_rows`).
    fn step_tensors(
        &mut self,
        ctx: &GpuContext,
        actions: Tensor<2>,
        dev: &Device,
    ) -> Result<StepTensors, EnvError> {
        host_step_tensors(self, ctx, actions, dev)
    }
    /// Velocity-tracking errors of each env's reached state, from its privileged row:
    /// (‖c_xy − v_xy‖ in m/s, |c_ω − ω_z| in rad/s). None for tasks without a velocity command.
    fn tracking_errors(&self, _next_privileged: &[f32]) -> Option<Vec<[f64; 2]>> {
        None
    }
}

/// Split rows of `row` values into columns [a, b) for each env.
fn columns(rows: &[f32], row: usize, a: usize, b: usize) -> Vec<f32> {
    rows.chunks(row).flat_map(|r| r[a..b].iter().copied()).collect()
}

/// Read back one step: `rdone` and the rows to act on always, the final rows only when some
/// episode ended (they are stale elsewhere), assembled per env.
fn read_step(
    ctx: &GpuContext,
    cur: &GpuBuffer<f32>,
    fin: &GpuBuffer<f32>,
    rdone: &GpuBuffer<f32>,
    row: usize,
    o: usize,
    p: usize,
) -> Result<StepRows, EnvError> {
    let (cur, rdone) = (cur.read(ctx)?, rdone.read(ctx)?);
    let n = rdone.len() / 3;
    let done = |e: usize| rdone[3 * e + 1] != 0.0 || rdone[3 * e + 2] != 0.0;
    let mut next = cur.clone();
    if (0..n).any(done) {
        let fin = fin.read(ctx)?;
        for e in (0..n).filter(|&e| done(e)) {
            next[e * row..(e + 1) * row].copy_from_slice(&fin[e * row..(e + 1) * row]);
        }
    }
    let cur = &cur;
    Ok(StepRows {
        obs: columns(cur, row, 0, o),
        privileged: columns(cur, row, o, o + p),
        next_obs: columns(&next, row, 0, o),
        next_privileged: columns(&next, row, o, o + p),
        wm_state: columns(cur, row, o + p, row),
        next_wm_state: columns(&next, row, o + p, row),
        reward: (0..n).map(|e| rdone[3 * e]).collect(),
        terminated: (0..n).map(|e| rdone[3 * e + 1]).collect(),
        truncated: (0..n).map(|e| rdone[3 * e + 2]).collect(),
    })
}

impl BatchEnv for VecEnv {
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    fn tracking_errors(&self, next_privileged: &[f32]) -> Option<Vec<[f64; 2]>> {
        Some(
            next_privileged
                .chunks(self.priv_dim)
                .map(|row| {
                    let (c, v) = self.config.tracking_from_privileged(row);
                    [((c[0] - v[0]).powi(2) + (c[1] - v[1]).powi(2)).sqrt(), (c[2] - v[2]).abs()]
                })
                .collect(),
        )
    }

    fn dims(&self) -> (usize, usize, usize) {
        (self.obs_dim, self.priv_dim, self.nu())
    }

    fn wm_dim(&self) -> usize {
        self.wm_dim
    }

    fn reset(&mut self, ctx: &GpuContext, seed: u32) -> Result<(), EnvError> {
        VecEnv::reset(self, ctx, seed)
    }

    fn current_wm(&self, ctx: &GpuContext) -> Result<Vec<f32>, EnvError> {
        let cur = self.cur.read(ctx)?;
        Ok(columns(&cur, self.row, self.obs_dim + self.priv_dim, self.row))
    }

    fn current(&self, ctx: &GpuContext) -> Result<(Vec<f32>, Vec<f32>), EnvError> {
        let cur = self.cur.read(ctx)?;
        Ok((
            columns(&cur, self.row, 0, self.obs_dim),
            columns(&cur, self.row, self.obs_dim, self.obs_dim + self.priv_dim),
        ))
    }

    fn step_rows(&mut self, ctx: &GpuContext, actions: &[f32]) -> Result<StepRows, EnvError> {
        self.write_actions(ctx, actions)?;
        self.step(ctx, 1);
        read_step(ctx, &self.cur, &self.final_obs, &self.rdone, self.row, self.obs_dim, self.priv_dim)
    }

    fn current_tensors(
        &self,
        ctx: &GpuContext,
        dev: &Device,
    ) -> Result<(Tensor<2>, Tensor<2>, Option<Tensor<2>>), EnvError> {
        if !on_sim_device(dev) {
            return host_current_tensors(self, ctx, dev);
        }
        let cur = Tensor::<2>::empty([self.num_envs, self.row], dev);
        copy_into(ctx, &cur, |enc, dst| {
            enc.copy_buffer_to_buffer(self.cur.raw(), 0, dst.buffer, dst.offset, self.cur.byte_size())
        })?;
        let (o, p, w) = (self.obs_dim, self.priv_dim, self.wm_dim);
        Ok((
            cur.clone().narrow(1, 0, o),
            cur.clone().narrow(1, o, p),
            (w > 0).then(|| cur.narrow(1, o + p, w)),
        ))
    }

    fn step_tensors(
        &mut self,
        ctx: &GpuContext,
        actions: Tensor<2>,
        dev: &Device,
    ) -> Result<StepTensors, EnvError> {
        if !on_sim_device(dev) {
            return host_step_tensors(self, ctx, actions, dev);
        }
        let (n, row) = (self.num_envs, self.row);
        if actions.dims() != [n, self.nu()] {
            return Err(EnvError::Config(format!(
                "actions: shape {:?}, [{n}, {}] expected",
                actions.dims(),
                self.nu()
            )));
        }
        // Actions in, one control step, the rows out: one submit, no host round trip.
        let actions = actions.detach();
        let cur = Tensor::<2>::empty([n, row], dev);
        let fin = Tensor::<2>::empty([n, row], dev);
        let rdone = Tensor::<2>::empty([n, 3], dev);
        let gpu = |e: crate::gpu::GpuError| EnvError::Gpu(e);
        with_tensor_buffer(&actions, |a| {
            with_tensor_buffer(&cur, |c| {
                with_tensor_buffer(&fin, |f| {
                    with_tensor_buffer(&rdone, |r| {
                        let mut enc = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("env step (device data path)"),
                        });
                        enc.copy_buffer_to_buffer(
                            a.buffer,
                            a.offset,
                            self.actions.raw(),
                            0,
                            self.actions.byte_size(),
                        );
                        {
                            let mut pass = enc.begin_compute_pass(&Default::default());
                            self.encode_step(&mut pass);
                        }
                        enc.copy_buffer_to_buffer(
                            self.cur.raw(),
                            0,
                            c.buffer,
                            c.offset,
                            self.cur.byte_size(),
                        );
                        enc.copy_buffer_to_buffer(
                            self.final_obs.raw(),
                            0,
                            f.buffer,
                            f.offset,
                            self.final_obs.byte_size(),
                        );
                        enc.copy_buffer_to_buffer(
                            self.rdone.raw(),
                            0,
                            r.buffer,
                            r.offset,
                            self.rdone.byte_size(),
                        );
                        ctx.queue.submit([enc.finish()]);
                    })
                })
            })
        })
        .and_then(|x| x)
        .and_then(|x| x)
        .and_then(|x| x)
        .map_err(gpu)?;
        // The reached state: the final row where an episode ended, else the row to act on.
        let done = rdone.clone().narrow(1, 1, 2).sum_dim(1).greater_elem(0.0).expand([n, row]);
        let next = cur.clone().mask_where(done, fin);
        let (o, p, w) = (self.obs_dim, self.priv_dim, self.wm_dim);
        let cols = |t: &Tensor<2>, a: usize, b: usize| t.clone().narrow(1, a, b);
        Ok(StepTensors {
            obs: cols(&cur, 0, o),
            privileged: cols(&cur, o, p),
            next_obs: cols(&next, 0, o),
            next_privileged: cols(&next, o, p),
            wm_state: (w > 0).then(|| cols(&cur, o + p, w)),
            next_wm_state: (w > 0).then(|| cols(&next, o + p, w)),
            rdone,
        })
    }
}

/// Is `dev` a cubecl (wgpu) device, i.e. the simulator's own (the only wgpu device lift
/// creates for burn is the one it shares, `GpuContext::burn_device`)?
fn on_sim_device(dev: &Device) -> bool {
    with_tensor_buffer(&Tensor::<2>::zeros([1, 1], dev), |_| ()).is_ok()
}

/// Record `f` (copies into `dst`'s buffer) and submit it.
fn copy_into(
    ctx: &GpuContext,
    dst: &Tensor<2>,
    f: impl FnOnce(&mut wgpu::CommandEncoder, wgpu::BufferBinding<'_>),
) -> Result<(), EnvError> {
    with_tensor_buffer(dst, |b| {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        f(&mut enc, b);
        ctx.queue.submit([enc.finish()]);
    })?;
    Ok(())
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
