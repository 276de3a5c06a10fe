//! Soft actor-critic (Haarnoja et al. 2018) as LIFT pretrains with it (appendix "Pretraining
//! Details of SAC"): a tanh-Gaussian actor on the actor observation, twin critics on the
//! privileged observation and the action (asymmetric actor-critic), target critics by Polyak
//! averaging, the temperature α tuned towards a target entropy −coef·|A|, AdamW.

use burn::module::{Module, Param};
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Distribution, Tensor, TensorData};

pub use crate::nn::Mlp;

use super::dist::{mean_action, sample_tanh_gaussian};
use super::polyak::polyak_update;
use super::replay::Batch;

/// The policy: observation → (pre-squash mean, log-std) of each action dimension.
#[derive(Module, Debug)]
pub struct Actor {
    net: Mlp,
}

impl Actor {
    pub fn new(obs: usize, hidden: &[usize], act: usize, device: &Device) -> Self {
        let mut sizes = vec![obs];
        sizes.extend(hidden);
        sizes.push(2 * act);
        Self { net: Mlp::new(&sizes, device) }
    }

    /// The MLP: its output is [μ | log σ].
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    pub fn forward(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let out = self.net.forward(obs);
        let a = out.dims()[1] / 2;
        (out.clone().narrow(1, 0, a), out.narrow(1, a, a))
    }
}

/// Twin Q networks on [privileged observation, action].
#[derive(Module, Debug)]
pub struct Critic {
    q1: Mlp,
    q2: Mlp,
}

impl Critic {
    pub fn new(input: usize, hidden: &[usize], device: &Device) -> Self {
        let mut sizes = vec![input];
        sizes.extend(hidden);
        sizes.push(1);
        Self { q1: Mlp::new(&sizes, device), q2: Mlp::new(&sizes, device) }
    }

    pub fn forward(&self, privileged: Tensor<2>, action: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let x = Tensor::cat(vec![privileged, action], 1);
        (self.q1.forward(x.clone()), self.q2.forward(x))
    }
}

/// The learned temperature, as log α.
#[derive(Module, Debug)]
pub struct Temperature {
    pub log_alpha: Param<Tensor<1>>,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SacConfig {
    pub actor_hidden: Vec<usize>,
    pub critic_hidden: Vec<usize>,
    pub gamma: f64,
    pub tau: f64,
    pub lr_actor: f64,
    pub lr_critic: f64,
    pub lr_alpha: f64,
    /// Target entropy = −coef · action dimension.
    pub target_entropy_coef: f64,
    pub init_log_alpha: f64,
    pub reward_scale: f64,
    pub batch: usize,
}

impl SacConfig {
    /// Check every setting; the error names the field (`sac.<field>`).
    pub fn validate(&self) -> Result<(), String> {
        for (name, h) in [("actor_hidden", &self.actor_hidden), ("critic_hidden", &self.critic_hidden)] {
            if h.is_empty() || h.iter().any(|&w| w == 0 || w > 1 << 16) {
                return Err(format!("sac.{name} {h:?}: one or more layer widths from 1 to 65536"));
            }
        }
        let unit = |name: &str, v: f64, lo_open: bool, hi_open: bool| {
            let ok = v.is_finite()
                && (if lo_open { v > 0.0 } else { v >= 0.0 })
                && (if hi_open { v < 1.0 } else { v <= 1.0 });
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "sac.{name} {v}: must be in {}0, 1{}",
                    if lo_open { "(" } else { "[" },
                    if hi_open { ")" } else { "]" }
                ))
            }
        };
        unit("gamma", self.gamma, false, true)?;
        unit("tau", self.tau, true, false)?;
        for (name, v) in
            [("lr_actor", self.lr_actor), ("lr_critic", self.lr_critic), ("lr_alpha", self.lr_alpha)]
        {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(format!("sac.{name} {v}: a learning rate above 0 and at most 1"));
            }
        }
        for (name, v) in [
            ("target_entropy_coef", self.target_entropy_coef),
            ("init_log_alpha", self.init_log_alpha),
            ("reward_scale", self.reward_scale),
        ] {
            if !v.is_finite() || v.abs() > 1e6 {
                return Err(format!("sac.{name} {v}: must be finite (and within ±1e6)"));
            }
        }
        if self.reward_scale <= 0.0 {
            return Err(format!("sac.reward_scale {}: must be above 0", self.reward_scale));
        }
        if self.batch == 0 || self.batch > 1 << 24 {
            return Err(format!("sac.batch {}: from 1 to 16777216 rows", self.batch));
        }
        Ok(())
    }

    /// Small networks (one hidden layer of 16) and batch (8) for tests and quick checks.
    pub fn tiny() -> Self {
        Self {
            actor_hidden: vec![16],
            critic_hidden: vec![16],
            gamma: 0.99,
            tau: 0.05,
            lr_actor: 1e-3,
            lr_critic: 1e-3,
            lr_alpha: 1e-3,
            target_entropy_coef: 1.0,
            init_log_alpha: -1.0,
            reward_scale: 1.0,
            batch: 8,
        }
    }
}

/// Bootstrapped soft Bellman target: r_scale·r + γ (1 − terminated) (min Q′ − α log π′).
/// Truncated transitions are not terminated: they bootstrap from their final observation.
pub fn bellman_target(
    reward: Tensor<2>,
    terminated: Tensor<2>,
    next_q_min: Tensor<2>,
    next_log_prob: Tensor<2>,
    alpha: Tensor<2>,
    gamma: f64,
    reward_scale: f64,
) -> Tensor<2> {
    let soft = next_q_min - alpha * next_log_prob;
    reward.mul_scalar(reward_scale) + (terminated.neg() + 1.0).mul_scalar(gamma) * soft
}

/// Temperature loss −log α · (log π + H_target): gradient descent raises α when the policy's
/// entropy (−log π) is below the target, and lowers it when above.
pub fn alpha_loss(log_alpha: Tensor<1>, log_prob: Tensor<2>, target_entropy: f64) -> Tensor<1> {
    let gap = (log_prob.detach() + target_entropy).mean();
    (log_alpha * gap).neg()
}

#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Losses {
    pub critic: f32,
    pub actor: f32,
    pub alpha: f32,
    pub alpha_value: f32,
    pub entropy: f32,
}

pub struct Sac {
    pub config: SacConfig,
    pub act_dim: usize,
    pub actor: Actor,
    pub critic: Critic,
    pub target: Critic,
    pub temperature: Temperature,
    opt_actor: ModuleOptimizer,
    opt_critic: ModuleOptimizer,
    opt_alpha: ModuleOptimizer,
    /// The autodiff device the networks train on.
    pub device: Device,
    pub updates: u64,
}

impl Sac {
    /// Networks on `device` (made an autodiff device here).
    pub fn new(config: SacConfig, obs_dim: usize, priv_dim: usize, act_dim: usize, device: &Device) -> Self {
        let device = device.clone().autodiff();
        let actor = Actor::new(obs_dim, &config.actor_hidden, act_dim, &device);
        let critic = Critic::new(priv_dim + act_dim, &config.critic_hidden, &device);
        // A separate module copied by value (a clone would share the lazily initialized
        // parameters, and `no_grad` on it would freeze the online critic too).
        let fresh = Critic::new(priv_dim + act_dim, &config.critic_hidden, &device);
        let target = polyak_update(fresh, &critic, 1.0).no_grad();
        let log_alpha = Tensor::from_data(TensorData::new(vec![config.init_log_alpha as f32], [1]), &device)
            .require_grad();
        Self {
            act_dim,
            actor,
            critic,
            target,
            temperature: Temperature { log_alpha: Param::from_tensor(log_alpha) },
            opt_actor: AdamWConfig::new().init(),
            opt_critic: AdamWConfig::new().init(),
            // No weight decay on log α (it would pull α towards 1).
            opt_alpha: AdamWConfig::new().with_weight_decay(0.0).init(),
            device,
            updates: 0,
            config,
        }
    }

    /// The optimizers' states (actor, critic, temperature), for checkpoints.
    pub fn optimizer_records(
        &self,
    ) -> (burn::optim::OptimizerRecord, burn::optim::OptimizerRecord, burn::optim::OptimizerRecord) {
        (self.opt_actor.to_record(), self.opt_critic.to_record(), self.opt_alpha.to_record())
    }

    pub fn load_optimizer_records(
        &mut self,
        actor: burn::optim::OptimizerRecord,
        critic: burn::optim::OptimizerRecord,
        alpha: burn::optim::OptimizerRecord,
    ) {
        let take = |o: &mut ModuleOptimizer| std::mem::replace(o, AdamWConfig::new().init());
        self.opt_actor = take(&mut self.opt_actor).load_record(actor);
        self.opt_critic = take(&mut self.opt_critic).load_record(critic);
        self.opt_alpha = take(&mut self.opt_alpha).load_record(alpha);
    }

    /// A fresh temperature: log α = `log_alpha` with a new optimizer (finetuning does not load
    /// pretraining's α, TASKS_REFERENCE.md §5).
    pub fn reset_temperature(&mut self, log_alpha: f64) {
        let t = Tensor::from_data(TensorData::new(vec![log_alpha as f32], [1]), &self.device).require_grad();
        self.temperature = Temperature { log_alpha: Param::from_tensor(t) };
        self.opt_alpha = AdamWConfig::new().with_weight_decay(0.0).init();
    }

    pub fn alpha(&self) -> f32 {
        self.temperature.log_alpha.val().exp().into_scalar::<f32>()
    }

    fn noise(&self, rows: usize) -> Tensor<2> {
        Tensor::random([rows, self.act_dim], Distribution::Normal(0.0, 1.0), &self.device)
    }

    /// Actions for observations [B, obs]: sampled, or the deterministic tanh(mean). Detached.
    pub fn act(&self, obs: Tensor<2>, stochastic: bool) -> Tensor<2> {
        let (mean, log_std) = self.actor.forward(obs.detach());
        if stochastic {
            let rows = mean.dims()[0];
            sample_tanh_gaussian(mean, log_std, self.noise(rows)).0.detach()
        } else {
            mean_action(mean).detach()
        }
    }

    /// One gradient step of the critics, the actor and α, then the Polyak target update.
    pub fn update(&mut self, b: Batch) -> Losses {
        let rows = b.obs.dims()[0];
        let c = &self.config;
        let alpha = self.temperature.log_alpha.val().exp().detach().reshape([1, 1]);
        // Critics.
        let (m2, s2) = self.actor.forward(b.next_obs);
        let (a2, logp2) = sample_tanh_gaussian(m2, s2, self.noise(rows));
        let (t1, t2) = self.target.forward(b.next_privileged, a2.detach());
        let y = bellman_target(
            b.reward,
            b.terminated,
            t1.min_pair(t2),
            logp2.detach(),
            alpha.clone(),
            c.gamma,
            c.reward_scale,
        )
        .detach();
        let (q1, q2) = self.critic.forward(b.privileged.clone(), b.action);
        let e1 = q1 - y.clone();
        let e2 = q2 - y;
        let critic_loss = (e1.clone() * e1).mean() + (e2.clone() * e2).mean();
        let mut grads = critic_loss.backward();
        let g = GradientsParams::from_module(&mut grads, &self.critic);
        self.critic = self.opt_critic.step(c.lr_critic, self.critic.clone(), g);
        // Actor.
        let (m, s) = self.actor.forward(b.obs);
        let (a, logp) = sample_tanh_gaussian(m, s, self.noise(rows));
        let (q1, q2) = self.critic.forward(b.privileged, a);
        let actor_loss = (alpha * logp.clone() - q1.min_pair(q2)).mean();
        let mut grads = actor_loss.backward();
        let g = GradientsParams::from_module(&mut grads, &self.actor);
        self.actor = self.opt_actor.step(c.lr_actor, self.actor.clone(), g);
        // Temperature.
        let target_entropy = -c.target_entropy_coef * self.act_dim as f64;
        let entropy = logp.clone().detach().mean().neg();
        let a_loss = alpha_loss(self.temperature.log_alpha.val(), logp, target_entropy);
        let mut grads = a_loss.backward();
        let g = GradientsParams::from_module(&mut grads, &self.temperature);
        self.temperature = self.opt_alpha.step(c.lr_alpha, self.temperature.clone(), g);
        // Targets.
        self.target = polyak_update(self.target.clone(), &self.critic, c.tau).no_grad();
        self.updates += 1;
        Losses {
            critic: critic_loss.into_scalar::<f32>(),
            actor: actor_loss.into_scalar::<f32>(),
            alpha: a_loss.into_scalar::<f32>(),
            alpha_value: self.alpha(),
            entropy: entropy.into_scalar::<f32>(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn col(v: Vec<f32>, dev: &Device) -> Tensor<2> {
        let n = v.len();
        Tensor::from_data(TensorData::new(v, [n, 1]), dev)
    }

    #[test]
    fn bellman_target_on_a_hand_computed_batch() {
        let dev = Device::flex();
        // Rows: continuing, terminated, truncated (not terminated: bootstraps).
        let y = bellman_target(
            col(vec![1.0, 2.0, -0.5], &dev),
            col(vec![0.0, 1.0, 0.0], &dev),
            col(vec![10.0, 10.0, 4.0], &dev),
            col(vec![-1.0, -1.0, 0.5], &dev),
            col(vec![0.1, 0.1, 0.1], &dev),
            0.9,
            2.0,
        );
        let y: Vec<f32> = y.into_data().try_to_vec::<f32>().unwrap();
        // 2·1 + 0.9·(10 + 0.1) = 11.09; 2·2 = 4; 2·(−0.5) + 0.9·(4 − 0.05) = 2.555.
        let want = [11.09f32, 4.0, 2.555];
        for (a, b) in y.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{y:?} vs {want:?}");
        }
    }

    #[test]
    fn alpha_rises_when_entropy_is_below_target_and_falls_above() {
        let dev = Device::flex().autodiff();
        for (log_prob, rises) in [(1.0f32, true), (-5.0, false)] {
            // Target entropy −1: log π = 1 means entropy −1... below? −log π = −1 < −0.5 target.
            let la = Tensor::<1>::from_data(TensorData::new(vec![0.0f32], [1]), &dev).require_grad();
            let loss = alpha_loss(la.clone(), col(vec![log_prob; 4], &dev), -0.5);
            let g = la.grad(&loss.backward()).unwrap().into_data().try_to_vec::<f32>().unwrap()[0];
            // Gradient descent moves log α by −lr·g.
            assert_eq!(-g > 0.0, rises, "log π {log_prob}: gradient {g}");
        }
    }

    #[test]
    fn polyak_target_follows_the_critic_slowly() {
        let _rng = crate::rl::TEST_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let dev = Device::flex();
        let config = SacConfig { tau: 0.5, batch: 4, ..SacConfig::tiny() };
        let mut sac = Sac::new(config, 3, 3, 1, &dev);
        let r =
            |n: usize, d: usize| Tensor::<2>::random([n, d], Distribution::Uniform(-1.0, 1.0), &sac.device);
        let b = Batch {
            obs: r(4, 3),
            privileged: r(4, 3),
            action: r(4, 1),
            reward: r(4, 1),
            next_obs: r(4, 3),
            next_privileged: r(4, 3),
            terminated: Tensor::zeros([4, 1], &sac.device),
        };
        let x = r(5, 3);
        let a = r(5, 1);
        let before = sac.target.forward(x.clone(), a.clone()).0;
        let losses = sac.update(b);
        assert!(losses.critic.is_finite() && losses.actor.is_finite());
        let after = sac.target.forward(x.clone(), a.clone()).0;
        let online = sac.critic.forward(x, a).0;
        // Linear layers average linearly only in their parameters; check the targets moved,
        // and stay between the old targets and the online critic on average.
        let d_after: f32 = (after.clone() - before.clone()).abs().mean().into_scalar();
        let d_online: f32 = (online - before).abs().mean().into_scalar();
        assert!(d_after > 0.0 && d_after < d_online, "{d_after} vs {d_online}");
    }
}
