//! Collection in the target: one env, reset when done (the env's own auto-reset), actions from
//! the learner's deterministic policy tanh(μ) (LIFT) or its stochastic one (the SAC baseline).

use crate::envs::BatchEnv;
use crate::gpu::GpuContext;
use crate::rl::Learner;

use super::FtError;
use super::buffer::{RealRow, RowDims};

/// Where real transitions come from (the target env; an external robot later).
pub trait Collector {
    fn dims(&self) -> RowDims;
    /// At least `steps` transitions (exactly `steps` from an env) acted on by `learner`.
    fn collect(
        &mut self,
        ctx: &GpuContext,
        learner: &Learner,
        steps: usize,
        stochastic: bool,
    ) -> Result<Vec<RealRow>, FtError>;
    /// Returns of the episodes finished so far (oldest first).
    fn finished_returns(&self) -> &[f64];
    /// Sources of the rows collected so far that a checkpoint records (the bridge's batches).
    fn consumed(&self) -> &[String] {
        &[]
    }
    /// Called once a checkpoint holds every collected row (the bridge archives its batches).
    fn saved(&mut self) -> Result<(), FtError> {
        Ok(())
    }
}

/// A boxed collector is a collector (the bridge or an env, chosen at run time).
impl<C: Collector + ?Sized> Collector for Box<C> {
    fn dims(&self) -> RowDims {
        (**self).dims()
    }
    fn collect(
        &mut self,
        ctx: &GpuContext,
        learner: &Learner,
        steps: usize,
        stochastic: bool,
    ) -> Result<Vec<RealRow>, FtError> {
        (**self).collect(ctx, learner, steps, stochastic)
    }
    fn finished_returns(&self) -> &[f64] {
        (**self).finished_returns()
    }
    fn consumed(&self) -> &[String] {
        (**self).consumed()
    }
    fn saved(&mut self) -> Result<(), FtError> {
        (**self).saved()
    }
}

/// One env of a `BatchEnv` task.
pub struct EnvCollector<E: BatchEnv> {
    pub env: E,
    obs: Vec<f32>,
    privileged: Vec<f32>,
    wm: Vec<f32>,
    episode_return: f64,
    returns: Vec<f64>,
}

impl<E: BatchEnv> EnvCollector<E> {
    /// Reset `env` (which must hold exactly one env) from `seed`.
    pub fn new(ctx: &GpuContext, mut env: E, seed: u32) -> Result<Self, FtError> {
        if env.num_envs() != 1 {
            return Err(FtError::Config(format!("collection uses one env, got {}", env.num_envs())));
        }
        if env.wm_dim() == 0 {
            return Err(FtError::Config("the target task has no world-model state".into()));
        }
        env.reset(ctx, seed)?;
        let (obs, privileged) = env.current(ctx)?;
        let wm = env.current_wm(ctx)?;
        Ok(Self { env, obs, privileged, wm, episode_return: 0.0, returns: Vec::new() })
    }
}

impl<E: BatchEnv> Collector for EnvCollector<E> {
    fn dims(&self) -> RowDims {
        RowDims::of(self.env.dims(), self.env.wm_dim())
    }

    fn collect(
        &mut self,
        ctx: &GpuContext,
        learner: &Learner,
        steps: usize,
        stochastic: bool,
    ) -> Result<Vec<RealRow>, FtError> {
        let o = self.env.dims().obs;
        let mut out = Vec::with_capacity(steps);
        for _ in 0..steps {
            let action = learner.act(self.obs.clone(), o, stochastic);
            let r = self.env.step_rows(ctx, &action)?;
            let (terminated, truncated) = (r.terminated[0] != 0.0, r.truncated[0] != 0.0);
            self.episode_return += r.reward[0] as f64;
            if terminated || truncated {
                self.returns.push(self.episode_return);
                self.episode_return = 0.0;
            }
            out.push(RealRow {
                obs: std::mem::replace(&mut self.obs, r.obs),
                privileged: std::mem::replace(&mut self.privileged, r.privileged),
                wm: std::mem::replace(&mut self.wm, r.wm_state),
                action,
                reward: r.reward[0],
                next_obs: r.next_obs,
                next_privileged: r.next_privileged,
                next_wm: r.next_wm_state,
                terminated,
                truncated,
            });
        }
        Ok(out)
    }

    fn finished_returns(&self) -> &[f64] {
        &self.returns
    }
}
