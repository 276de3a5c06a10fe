//! `BatchEnv`: what a learner needs of a batched task, implemented by `VecEnv` (the humanoid
//! tasks) and `PendulumEnv` (the learning check). Rows cross to the host here; a learner on the
//! simulator's wgpu device can bind the same buffers instead.

use crate::gpu::{GpuBuffer, GpuContext};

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
