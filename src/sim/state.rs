//! `SimState`: structure-of-arrays GPU buffers for N envs, sized once, and `EnvParams`, the
//! per-env randomizable physical parameters.

use crate::gpu::{GpuBuffer, GpuContext, GpuError};

use super::model::ModelSizes;

/// Physical parameters one env may randomize (all multiplicative scales are 1 nominally).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvParams {
    /// Floor friction coefficient.
    pub friction: f64,
    /// Mass added to the root body at its centre of mass (kg).
    pub added_mass: f64,
    /// Per-body mass scale (the rotational inertia scales with it).
    pub mass_scale: Vec<f64>,
    /// Per-actuator scales of kp, kd, joint damping, armature and friction loss.
    pub kp_scale: Vec<f64>,
    pub kd_scale: Vec<f64>,
    pub damping_scale: Vec<f64>,
    pub armature_scale: Vec<f64>,
    pub frictionloss_scale: Vec<f64>,
}

impl EnvParams {
    pub fn nominal(sizes: &ModelSizes, friction: f64) -> Self {
        Self {
            friction,
            added_mass: 0.0,
            mass_scale: vec![1.0; sizes.nb],
            kp_scale: vec![1.0; sizes.nu],
            kd_scale: vec![1.0; sizes.nu],
            damping_scale: vec![1.0; sizes.nu],
            armature_scale: vec![1.0; sizes.nu],
            frictionloss_scale: vec![1.0; sizes.nu],
        }
    }

    /// The slot vector of `shaders/sim/step_physics.wgsl` (`P_*` constants), length `nparam`.
    pub fn slots(&self) -> Vec<f32> {
        let mut s = vec![self.friction as f32, self.added_mass as f32];
        for v in [
            &self.mass_scale,
            &self.kp_scale,
            &self.kd_scale,
            &self.damping_scale,
            &self.armature_scale,
            &self.frictionloss_scale,
        ] {
            s.extend(v.iter().map(|x| *x as f32));
        }
        s
    }
}

/// Per-env outputs of the last step, read back from the aux buffer.
#[derive(Clone, Debug, Default)]
pub struct EnvOutputs {
    /// Non-zero when the env went non-finite or out of bounds (it is frozen until reset).
    pub status: f32,
    pub qacc: Vec<f32>,
    pub actuator_force: Vec<f32>,
    /// World-frame force on each contact point (N), x y z per point.
    pub contact_force: Vec<[f32; 3]>,
}

/// Component-major GPU buffers (`x[i * num_envs + env]`) of N envs.
pub struct SimState {
    pub num_envs: usize,
    pub sizes: ModelSizes,
    /// q (nq rows) then v (nv rows).
    pub state: GpuBuffer<f32>,
    /// PD position targets (nu rows).
    pub ctrl: GpuBuffer<f32>,
    /// Randomized parameters (nparam rows).
    pub env_params: GpuBuffer<f32>,
    /// Outputs (naux rows): status, qacc, actuator force, contact force, warm-start impulses.
    pub aux: GpuBuffer<f32>,
}

fn transpose_into(rows: usize, n: usize, env: usize, values: &[f32], out: &mut [f32]) {
    for (i, x) in values.iter().enumerate().take(rows) {
        out[i * n + env] = *x;
    }
}

impl SimState {
    pub fn new(
        ctx: &GpuContext,
        sizes: ModelSizes,
        num_envs: usize,
        nominal: &EnvParams,
    ) -> Result<Self, GpuError> {
        if num_envs == 0 {
            return Err(GpuError::Buffer { label: "sim state".into(), what: "num_envs must be >= 1".into() });
        }
        let n = num_envs;
        let mut params = vec![0f32; sizes.nparam() * n];
        let slots = nominal.slots();
        for env in 0..n {
            transpose_into(slots.len(), n, env, &slots, &mut params);
        }
        Ok(Self {
            num_envs,
            sizes,
            state: GpuBuffer::zeroed(ctx, "sim state q|v", (sizes.nq + sizes.nv) * n)?,
            ctrl: GpuBuffer::zeroed(ctx, "sim ctrl", sizes.nu.max(1) * n)?,
            env_params: GpuBuffer::from_slice(ctx, "sim env params", &params)?,
            aux: GpuBuffer::zeroed(ctx, "sim aux", sizes.naux() * n)?,
        })
    }

    fn check_env(&self, env: usize) -> Result<(), GpuError> {
        if env >= self.num_envs {
            return Err(GpuError::Buffer {
                label: "sim state".into(),
                what: format!("env {env} out of range (num_envs {})", self.num_envs),
            });
        }
        Ok(())
    }

    fn check_len(&self, what: &str, got: usize, want: usize) -> Result<(), GpuError> {
        if got != want {
            return Err(GpuError::Buffer {
                label: "sim state".into(),
                what: format!("{what} has {got} values, {want} expected"),
            });
        }
        Ok(())
    }

    /// Set every env's q and v (`qs[env]` has nq values, `vs[env]` nv) and clear the outputs.
    pub fn write_all(&self, ctx: &GpuContext, qs: &[Vec<f64>], vs: &[Vec<f64>]) -> Result<(), GpuError> {
        let (n, s) = (self.num_envs, self.sizes);
        self.check_len("q list", qs.len(), n)?;
        self.check_len("v list", vs.len(), n)?;
        let mut host = vec![0f32; (s.nq + s.nv) * n];
        for env in 0..n {
            self.check_len("q", qs[env].len(), s.nq)?;
            self.check_len("v", vs[env].len(), s.nv)?;
            let row: Vec<f32> = qs[env].iter().chain(&vs[env]).map(|x| *x as f32).collect();
            transpose_into(row.len(), n, env, &row, &mut host);
        }
        self.state.write(ctx, &host)?;
        self.aux.write(ctx, &vec![0f32; s.naux() * n])
    }

    /// Set one env's q and v and clear its outputs (status, warm start).
    pub fn write_env(&self, ctx: &GpuContext, env: usize, q: &[f64], v: &[f64]) -> Result<(), GpuError> {
        self.check_env(env)?;
        self.check_len("q", q.len(), self.sizes.nq)?;
        self.check_len("v", v.len(), self.sizes.nv)?;
        let n = self.num_envs;
        for (i, x) in q.iter().chain(v).enumerate() {
            self.state.write_at(ctx, i * n + env, &[*x as f32])?;
        }
        for i in 0..self.sizes.naux() {
            self.aux.write_at(ctx, i * n + env, &[0.0])?;
        }
        Ok(())
    }

    /// Set every env's PD targets (`targets[env]` has nu values).
    pub fn write_ctrl(&self, ctx: &GpuContext, targets: &[Vec<f64>]) -> Result<(), GpuError> {
        let (n, nu) = (self.num_envs, self.sizes.nu);
        self.check_len("ctrl list", targets.len(), n)?;
        let mut host = vec![0f32; nu.max(1) * n];
        for (env, t) in targets.iter().enumerate() {
            self.check_len("ctrl", t.len(), nu)?;
            let row: Vec<f32> = t.iter().map(|x| *x as f32).collect();
            transpose_into(nu, n, env, &row, &mut host);
        }
        self.ctrl.write(ctx, &host)
    }

    /// Set every env's physical parameters.
    pub fn write_params(&self, ctx: &GpuContext, params: &[EnvParams]) -> Result<(), GpuError> {
        let n = self.num_envs;
        self.check_len("params list", params.len(), n)?;
        let mut host = vec![0f32; self.sizes.nparam() * n];
        for (env, p) in params.iter().enumerate() {
            let slots = p.slots();
            self.check_len("params", slots.len(), self.sizes.nparam())?;
            transpose_into(slots.len(), n, env, &slots, &mut host);
        }
        self.env_params.write(ctx, &host)
    }

    /// Every env's (q, v), read back.
    pub fn read_all(&self, ctx: &GpuContext) -> Result<(Vec<Vec<f32>>, Vec<Vec<f32>>), GpuError> {
        let (n, s) = (self.num_envs, self.sizes);
        let host = self.state.read(ctx)?;
        let q = (0..n).map(|e| (0..s.nq).map(|i| host[i * n + e]).collect()).collect();
        let v = (0..n).map(|e| (0..s.nv).map(|i| host[(s.nq + i) * n + e]).collect()).collect();
        Ok((q, v))
    }

    /// Every env's outputs of the last step, read back.
    pub fn read_outputs(&self, ctx: &GpuContext) -> Result<Vec<EnvOutputs>, GpuError> {
        let (n, s) = (self.num_envs, self.sizes);
        let host = self.aux.read(ctx)?;
        let at = |slot: usize, env: usize| host[slot * n + env];
        Ok((0..n)
            .map(|e| EnvOutputs {
                status: at(0, e),
                qacc: (0..s.nv).map(|i| at(1 + i, e)).collect(),
                actuator_force: (0..s.nu).map(|i| at(1 + s.nv + i, e)).collect(),
                contact_force: (0..s.nc)
                    .map(|c| {
                        let b = 1 + s.nv + s.nu + 3 * c;
                        [at(b, e), at(b + 1, e), at(b + 2, e)]
                    })
                    .collect(),
            })
            .collect())
    }
}
