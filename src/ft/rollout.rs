//! Imagination rollouts (docs/finetune.md, "Imagination rollouts"; paper Algorithm 1 line 9): from
//! start states of the env buffer, H steps of the world model with the stochastic actor. Each step:
//! the actor acts on the (σ-noised) observation of the current state, the model predicts the next
//! state's mean and log-variance, the task's own code gives reward and termination of the
//! transition, and rows that are done start again from their start state. The propagated state is
//! the mean; the predicted σ only perturbs what the actor sees. Everything stays on the training
//! device within the rollout; rows with a non-finite value (a diverged model) are dropped after it,
//! counted, and restart from their start state like done ones.

use burn::tensor::{Bool, Device, Distribution, Int, Tensor, TensorData};

use crate::gpu::GpuContext;
use crate::rl::{Batch, Learner};
use crate::wm::model::WorldModel;

use super::FtError;
pub use super::judge::Judged;

/// What a rollout needs of the task: the noise map, and the reached state's observation rows,
/// reward and termination by the task's own code.
pub trait Imagine {
    /// The names of the reward terms `judge` returns (`Judged::terms`; none by default).
    fn term_names(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// The forward speed (m/s) of each privileged row (`privileged` holds whole rows); None for
    /// a task without a velocity command.
    fn forward_speed(&self, _privileged: &[f32]) -> Option<Vec<f64>> {
        None
    }
    /// The std of each actor-observation entry for world-model state std rows (the entries
    /// that get no noise are 0).
    fn obs_std(&self, wm_std: Tensor<2>) -> Tensor<2>;
    /// Imagined transitions `state → next` under `action` (world-model rows), judged by the
    /// code the task's env uses: the noise-free actor and privileged rows of `next`, reward and
    /// terminated ([B, 1] each).
    fn judge(
        &mut self,
        ctx: &GpuContext,
        state: &Tensor<2>,
        action: &Tensor<2>,
        next: &Tensor<2>,
    ) -> Result<Judged, FtError>;
}

/// A boxed task is a task (the target's kind chosen at run time).
impl<I: Imagine + ?Sized> Imagine for Box<I> {
    fn term_names(&self) -> Vec<&'static str> {
        (**self).term_names()
    }
    fn forward_speed(&self, privileged: &[f32]) -> Option<Vec<f64>> {
        (**self).forward_speed(privileged)
    }
    fn obs_std(&self, wm_std: Tensor<2>) -> Tensor<2> {
        (**self).obs_std(wm_std)
    }
    fn judge(
        &mut self,
        ctx: &GpuContext,
        state: &Tensor<2>,
        action: &Tensor<2>,
        next: &Tensor<2>,
    ) -> Result<Judged, FtError> {
        (**self).judge(ctx, state, action, next)
    }
}

/// What one rollout did.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RolloutStats {
    /// Rows kept (finite) and dropped.
    pub rows: usize,
    pub nonfinite: usize,
    /// Fraction of kept rows that terminated.
    pub done_fraction: f64,
    pub mean_reward: f64,
    /// Mean std of the noise on the actor's observation (over steps, rows and entries).
    pub obs_noise_std: f64,
    /// The mean of each unscaled reward term over the kept rows (`Imagine::term_names`; empty
    /// for a task without named terms): what the imagined transitions are paid for.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub terms: std::collections::BTreeMap<String, f64>,
}

/// The mean over rows of each column of `terms` ([B, NT]), by name.
pub fn term_means(
    names: &[&'static str],
    terms: Tensor<2>,
) -> Result<std::collections::BTreeMap<String, f64>, FtError> {
    let m: Vec<f32> = terms.mean_dim(0).into_data().convert::<f32>().try_to_vec::<f32>()?;
    Ok(names.iter().zip(m).map(|(n, v)| (n.to_string(), v as f64)).collect())
}

/// The reward terms of recorded transitions `state → next` under `action` (world-model rows of
/// the env buffer) by the same code as imagined ones: the real side of `RolloutStats::terms`.
pub fn judge_terms<I: Imagine>(
    ctx: &GpuContext,
    task: &mut I,
    (state, action, next): (Tensor<2>, Tensor<2>, Tensor<2>),
) -> Result<std::collections::BTreeMap<String, f64>, FtError> {
    let names = task.term_names();
    match task.judge(ctx, &state, &action, &next)?.terms {
        Some(t) if !names.is_empty() => term_means(&names, t),
        _ => Ok(Default::default()),
    }
}

/// Rows that hold only finite values, as a [B, 1] bool.
fn finite_rows(x: &Tensor<2>) -> Tensor<2, Bool> {
    (x.clone() - x.clone()).sum_dim(1).equal_elem(0.0)
}

/// `x` where `keep` ([B, 1]) holds, `other` elsewhere.
fn pick(keep: &Tensor<2, Bool>, x: Tensor<2>, other: Tensor<2>) -> Tensor<2> {
    let dims = x.dims();
    x.mask_where(keep.clone().bool_not().expand(dims), other)
}

/// Roll `model` (prediction on `plain`, the training device's plain device) for `horizon`
/// steps from `starts` (world-model state, actor observation, privileged observation rows on
/// the learner's device) with the learner's stochastic actor, its σ scaled by `std_scale` (1: its
/// own distribution); the actor's next observation gets `obs_noise` × the predicted σ of
/// Gaussian noise (0: none). Returns the finite transitions
/// (rows of step 0 first; None if none is) and what happened.
#[allow(clippy::too_many_arguments)]
pub fn rollout<I: Imagine>(
    ctx: &GpuContext,
    model: &WorldModel,
    plain: &Device,
    learner: &Learner,
    task: &mut I,
    starts: (Tensor<2>, Tensor<2>, Tensor<2>),
    horizon: usize,
    obs_noise: f64,
    std_scale: f64,
) -> Result<(Option<Batch>, RolloutStats), FtError> {
    let dev = learner.sac.device.clone();
    let (s0, o0, p0) = starts;
    let b = s0.dims()[0];
    let (mut s, mut obs, mut pv) = (s0.clone(), o0.clone(), p0.clone());
    let mut parts = Vec::with_capacity(horizon);
    let mut finite = Vec::with_capacity(horizon);
    let mut terms = Vec::with_capacity(horizon);
    let mut noise_std: Option<Tensor<1>> = None;
    for _ in 0..horizon {
        let a = learner.act_tensor_scaled(obs.clone(), std_scale as f32);
        let pred = model.predict(s.clone().to_device(plain), a.clone().to_device(plain), true)?;
        let next = pred.mean.to_device(&dev);
        let Judged { obs: clean, privileged: npv, reward, terminated, terms: t } =
            task.judge(ctx, &s, &a, &next)?;
        terms.extend(t);
        // The task writes non-finite entries of its rows as 0; a diverged prediction must not
        // hide behind that.
        let fin = finite_rows(&next);
        finite.push(fin.clone().float());
        let nobs = if obs_noise > 0.0 {
            let std = task.obs_std(pred.logvar.mul_scalar(0.5).exp().to_device(&dev)).mul_scalar(obs_noise);
            let m = std.clone().mean();
            noise_std = Some(match noise_std {
                None => m,
                Some(x) => x + m,
            });
            let eps = Tensor::random(clean.dims(), Distribution::Normal(0.0, 1.0), &dev);
            clean + std * eps
        } else {
            clean
        };
        let row = Batch {
            obs,
            privileged: pv,
            action: a,
            reward,
            next_obs: nobs.clone(),
            next_privileged: npv.clone(),
            terminated: terminated.clone(),
        };
        // Continue where the row is finite and not done; restart from the start otherwise.
        let go = fin
            .bool_and(finite_rows(&nobs))
            .bool_and(finite_rows(&row.reward))
            .bool_and(terminated.lower_elem(0.5));
        s = pick(&go, next, s0.clone());
        obs = pick(&go, nobs, o0.clone());
        pv = pick(&go, npv, p0.clone());
        parts.push(row);
    }
    let all = Batch::cat(parts);
    // One read after the rollout: which rows are finite, their rewards and terminations.
    let ok = finite_rows(&all.obs)
        .bool_and(finite_rows(&all.next_obs))
        .bool_and(finite_rows(&all.privileged))
        .bool_and(finite_rows(&all.next_privileged))
        .bool_and(finite_rows(&all.reward))
        .bool_and(Tensor::cat(finite, 0).greater_elem(0.5));
    // As f32: a bool tensor's element type differs between backends (u8, u32).
    let ok: Vec<bool> =
        ok.float().into_data().convert::<f32>().try_to_vec::<f32>()?.iter().map(|&x| x != 0.0).collect();
    let keep: Vec<i64> = (0..ok.len()).filter(|&i| ok[i]).map(|i| i as i64).collect();
    let n = keep.len();
    let obs_noise_std = match noise_std {
        Some(x) => x.into_scalar::<f32>() as f64 / horizon as f64,
        None => 0.0,
    };
    let mut stats = RolloutStats { rows: n, nonfinite: b * horizon - n, obs_noise_std, ..Default::default() };
    if n == 0 {
        return Ok((None, stats));
    }
    let names = task.term_names();
    let terms = (terms.len() == horizon && !names.is_empty()).then(|| Tensor::cat(terms, 0));
    let (kept, terms) = if n == ok.len() {
        (all, terms)
    } else {
        let idx = Tensor::<1, Int>::from_data(TensorData::new(keep, [n]), &dev);
        (all.select(idx.clone()), terms.map(|t| t.select(0, idx)))
    };
    if let Some(t) = terms {
        stats.terms = term_means(&names, t)?;
    }
    let rd: Vec<f32> = Tensor::cat(vec![kept.reward.clone(), kept.terminated.clone()], 1)
        .mean_dim(0)
        .into_data()
        .try_to_vec::<f32>()?;
    stats.mean_reward = rd[0] as f64;
    stats.done_fraction = rd[1] as f64;
    Ok((Some(kept), stats))
}
