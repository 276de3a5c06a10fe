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
    /// The sampled-action probes taken since the last call (`EnvCollector::with_probes`; none
    /// for a collector that cannot put its env back).
    fn take_probes(&mut self) -> Vec<Probe> {
        Vec::new()
    }
}

/// A simulated target's answer to a sampled action at a state the deterministic policy visited
/// (`EnvCollector::with_probes`): the env stepped with the stochastic actor's sample, then put
/// back, then stepped with the deterministic action as collection does. Never a row of the env
/// buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// The world-model state both actions start from.
    pub wm: Vec<f32>,
    pub deterministic: Outcome,
    pub sampled: Outcome,
}

/// One action from a probed state and what the target did with it.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub action: Vec<f32>,
    pub next_wm: Vec<f32>,
    pub next_privileged: Vec<f32>,
    pub reward: f32,
}

impl Outcome {
    /// `action` and env 0's reached rows of the step it made.
    fn of(action: Vec<f32>, r: &crate::envs::StepRows) -> Self {
        Self {
            action,
            next_wm: r.next_wm_state.clone(),
            next_privileged: r.next_privileged.clone(),
            reward: r.reward[0],
        }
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
    fn take_probes(&mut self) -> Vec<Probe> {
        (**self).take_probes()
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
    /// Probe every this many steps (0: never), the steps taken, the probes not yet taken, and
    /// the probes' own normal generator (collection draws nothing from it).
    probe_every: usize,
    steps: usize,
    probes: Vec<Probe>,
    probe_rng: crate::wm::train::Shuffler,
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
        Ok(Self {
            env,
            obs,
            privileged,
            wm,
            episode_return: 0.0,
            returns: Vec::new(),
            probe_every: 0,
            steps: 0,
            probes: Vec::new(),
            probe_rng: crate::wm::train::Shuffler::new(u64::from(seed) ^ 0x9e37_79b9),
        })
    }

    /// Before every `every`-th step (0: never), probe the target with a sample of the learner's
    /// stochastic actor (`Probe`). The env is snapshotted and restored around the probe, so the
    /// collected rows are those of a collector without probes. Needs the learner's host actor
    /// (`Learner::act_rows`); without it no probe is taken.
    pub fn with_probes(mut self, every: usize) -> Self {
        self.probe_every = every;
        self
    }

    /// Step the env from its current state with a sample of `learner`'s actor and put it back:
    /// the sampled half of a `Probe` (None without the host actor).
    fn probe_sampled(&mut self, ctx: &GpuContext, learner: &Learner) -> Result<Option<Outcome>, FtError> {
        let na = self.env.dims().action;
        let eps: Vec<f32> = (0..na).map(|_| self.probe_rng.normal() as f32).collect();
        let Some(sampled) = learner.act_rows(&self.obs, Some(&eps)) else { return Ok(None) };
        let snap = self.env.snapshot(ctx)?;
        let r = self.env.step_rows(ctx, &sampled)?;
        self.env.restore(ctx, &snap)?;
        Ok(Some(Outcome::of(sampled, &r)))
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
            let probe = if self.probe_every > 0 && self.steps % self.probe_every == 0 {
                self.probe_sampled(ctx, learner)?
            } else {
                None
            };
            self.steps += 1;
            let action = learner.act(self.obs.clone(), o, stochastic);
            let r = self.env.step_rows(ctx, &action)?;
            if let Some(sampled) = probe {
                let deterministic = Outcome::of(action.clone(), &r);
                self.probes.push(Probe { wm: self.wm.clone(), deterministic, sampled });
            }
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

    fn take_probes(&mut self) -> Vec<Probe> {
        std::mem::take(&mut self.probes)
    }
}
