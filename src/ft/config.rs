//! `FinetuneConfig`: every number of Algorithm 1 (docs/finetune.md, "The loop") with the released
//! values as defaults, and the methods compared.

use super::FtError;

/// What is finetuned and how (paper §4.3 baselines).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// LIFT: pretrained policy and world model; deterministic collection, exploration in the
    /// model.
    Lift,
    /// SAC finetuned in the target with stochastic collection, no model.
    Sac,
    /// LIFT's loop with the black-box ensemble (5 members, 3 elites, state deltas).
    Mbpo,
    /// LIFT's loop from scratch: no pretrained policy and no pretrained model.
    Ssrl,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lift" => Ok(Self::Lift),
            "sac" => Ok(Self::Sac),
            "mbpo" => Ok(Self::Mbpo),
            "ssrl" => Ok(Self::Ssrl),
            _ => Err(format!("unknown method `{s}` (lift, sac, mbpo, ssrl)")),
        }
    }
}

impl Method {
    pub fn uses_model(self) -> bool {
        self != Self::Sac
    }
}

/// The numbers of the finetuning loop. Defaults are the released LIFT values for T1.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FinetuneConfig {
    /// Epochs to run (the paper's 4 × 10⁴ target steps are about epoch 38).
    pub epochs: usize,
    /// Env steps with the deterministic policy before epoch 0.
    pub prefill_steps: usize,
    /// Env steps collected per epoch.
    pub steps_per_epoch: usize,
    /// Rollout blocks per epoch: ⌊hupts_base + hupts_slope · e⌋, at most `hupts_max`.
    pub hupts_base: f64,
    pub hupts_slope: f64,
    pub hupts_max: usize,
    /// Start states per rollout block, sampled with replacement from the env buffer.
    pub rollout_starts: usize,
    /// Rollout horizon ⌊clip(horizon_base + horizon_slope · e, 1, horizon_max)⌋.
    pub horizon_base: f64,
    pub horizon_slope: f64,
    pub horizon_max: usize,
    /// Env buffer capacity (FIFO).
    pub env_buffer: usize,
    /// Model (SAC) buffer capacity: min(hupts · starts · H, model_buffer_max).
    pub model_buffer_max: usize,
    /// Per block: model-buffer and real samples, shuffled into `updates_per_block` minibatches.
    pub model_samples: usize,
    pub real_samples: usize,
    pub updates_per_block: usize,
    /// SAC settings while finetuning (AdamW; weight decay is burn's AdamW default, 1e-4).
    pub lr: f64,
    pub gamma: f64,
    pub tau: f64,
    pub reward_scale: f64,
    /// The fresh temperature: log α₀, its learning rate, target entropy −coef · |A|.
    pub init_log_alpha: f64,
    pub lr_alpha: f64,
    pub target_entropy_coef: f64,
    /// σ-noise on the actor's observation of imagined states (docs/finetune.md, "Imagination
    /// rollouts").
    pub obs_noise: bool,
    /// The noise's standard deviation as a multiple of the predicted σ (1: the released rule;
    /// smaller values keep the policy's inputs closer to the model's mean prediction).
    pub obs_noise_scale: f64,
    /// The actor's exploration in imagination: rollouts act with tanh(μ + k σ ε), k this scale
    /// (1: the actor's own distribution, as released; 0: its deterministic action). Only the
    /// imagined data change; the SAC updates keep the actor's own σ and entropy.
    pub imagination_std_scale: f64,
    /// Score the link terms of imagined transitions (contacts, feet, trunk height: `ft::judge::
    /// LINK_TERMS`) at the state they start from, as the released code's world model does (a
    /// one-step lag); off: every term at the predicted state.
    pub lagged_link_terms: bool,
    /// Refit the world model's normalization statistics (its input mean and std, its output
    /// scale) to the env buffer before every fit, as a model trained from scratch on that
    /// buffer would have them. Off: a pretrained model keeps the statistics of the data it was
    /// pretrained on (hundreds of thousands of source transitions, against the few thousand
    /// target transitions of the first epochs; new statistics change what the pretrained
    /// network computes until the fit has undone it). A fresh model (`--wm none`) fits its
    /// statistics at its first fit either way.
    pub refit_statistics: bool,
    /// The model's closed-loop drift under the current policy (`ft::drift`), measured each
    /// epoch of a model-based method over this many steps from the rows just collected (0: not
    /// measured). It draws no random number and changes nothing the run learns.
    pub drift_horizon: usize,
    /// Probe the simulated target every this many collection steps with a sample of the
    /// stochastic actor, putting the env back after it (`collect::Probe`), and compare the
    /// model's answer with the target's each epoch (`drift::action_response`). A diagnostic of
    /// simulated targets only (LIFT never acts stochastically in the target; the bridge takes
    /// no probes); 0, the default, never.
    pub probe_every: usize,
    /// The SAC baseline: gradient updates per env step (minibatch as LIFT's).
    pub sac_updates_per_step: usize,
    /// Deterministic evaluation per epoch.
    pub eval_envs: usize,
    pub eval_seed: u32,
    pub seed: u64,
}

impl Default for FinetuneConfig {
    fn default() -> Self {
        Self {
            epochs: 38,
            prefill_steps: 1000,
            steps_per_epoch: 1000,
            hupts_base: 10.0,
            hupts_slope: 247.5,
            hupts_max: 1000,
            rollout_starts: 400,
            horizon_base: 1.0,
            horizon_slope: 1.9,
            horizon_max: 20,
            env_buffer: 60_000,
            model_buffer_max: 400_000,
            model_samples: 5120,
            real_samples: 300,
            updates_per_block: 20,
            lr: 2e-4,
            gamma: 0.99,
            tau: 0.001,
            reward_scale: 1.0,
            init_log_alpha: -7.1308988302963465,
            lr_alpha: 3e-4,
            target_entropy_coef: 0.5,
            obs_noise: true,
            obs_noise_scale: 1.0,
            imagination_std_scale: 1.0,
            lagged_link_terms: false,
            refit_statistics: true,
            drift_horizon: 20,
            probe_every: 0,
            sac_updates_per_step: 20,
            eval_envs: 1024,
            eval_seed: 7,
            seed: 0,
        }
    }
}

impl FinetuneConfig {
    /// Rollout blocks (each followed by `updates_per_block` updates) in epoch `e`.
    pub fn hupts(&self, e: usize) -> usize {
        ((self.hupts_base + self.hupts_slope * e as f64).floor() as usize).min(self.hupts_max)
    }

    /// Rollout horizon in epoch `e`.
    pub fn horizon(&self, e: usize) -> usize {
        (self.horizon_base + self.horizon_slope * e as f64).clamp(1.0, self.horizon_max as f64).floor()
            as usize
    }

    /// Model-buffer capacity in epoch `e`.
    pub fn model_capacity(&self, e: usize) -> usize {
        (self.hupts(e) * self.rollout_starts * self.horizon(e)).min(self.model_buffer_max).max(1)
    }

    /// Rows per minibatch.
    pub fn minibatch(&self) -> usize {
        (self.model_samples + self.real_samples) / self.updates_per_block.max(1)
    }

    /// Target-env steps after epoch `e` (prefill included).
    pub fn env_steps_after(&self, e: usize) -> usize {
        self.prefill_steps + (e + 1) * self.steps_per_epoch
    }

    /// Check the settings; errors name the field.
    pub fn validate(&self) -> Result<(), FtError> {
        let bad = |f: &str, why: &str| Err(FtError::Config(format!("finetune config: field `{f}` {why}")));
        for (f, v) in [
            ("steps_per_epoch", self.steps_per_epoch),
            ("rollout_starts", self.rollout_starts),
            ("horizon_max", self.horizon_max),
            ("env_buffer", self.env_buffer),
            ("model_buffer_max", self.model_buffer_max),
            ("updates_per_block", self.updates_per_block),
            ("eval_envs", self.eval_envs),
        ] {
            if v == 0 {
                return bad(f, "must be at least 1");
            }
        }
        if self.minibatch() == 0 {
            return bad("model_samples", "and `real_samples` give empty minibatches");
        }
        for (f, v) in [("lr", self.lr), ("lr_alpha", self.lr_alpha), ("tau", self.tau)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(f, "must be finite and > 0");
            }
        }
        if !(self.obs_noise_scale.is_finite() && self.obs_noise_scale >= 0.0) {
            return bad("obs_noise_scale", "must be finite and >= 0");
        }
        if !(0.0..=4.0).contains(&self.imagination_std_scale) {
            return bad("imagination_std_scale", "must be in [0, 4]");
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad("gamma", "must be in [0, 1]");
        }
        if self.prefill_steps + self.steps_per_epoch > self.env_buffer {
            return bad("env_buffer", "is smaller than the prefill and one epoch's steps");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_match_the_released_numbers() {
        let c = FinetuneConfig::default();
        // The released schedules (docs/finetune.md, "The loop"): hupts 10, 257, 505, …, capped
        // at 1000; H 1 at epoch 0 to 20 at epoch 10;
        // capacity 4,000 at epoch 0, 205,600 at epoch 1, then 400,000.
        assert_eq!((c.hupts(0), c.hupts(1), c.hupts(2), c.hupts(4), c.hupts(5)), (10, 257, 505, 1000, 1000));
        assert_eq!(
            (c.horizon(0), c.horizon(1), c.horizon(5), c.horizon(10), c.horizon(30)),
            (1, 2, 10, 20, 20)
        );
        assert_eq!((c.model_capacity(0), c.model_capacity(1), c.model_capacity(2)), (4000, 205_600, 400_000));
        assert_eq!(c.minibatch(), 271);
        // 4 × 10⁴ target steps are about epoch 38.
        assert_eq!(c.env_steps_after(38), 40_000);
        c.validate().unwrap();
    }

    /// The finetuning configs the docs measure with parse and validate (their `[finetune]` table).
    #[test]
    fn the_documented_configs_are_valid() {
        for (name, text) in [
            ("finetune-t1-cpu", include_str!("../../docs/configs/finetune-t1-cpu.toml")),
            ("finetune-t1-cpu-real50", include_str!("../../docs/configs/finetune-t1-cpu-real50.toml")),
            ("finetune-t1-cpu-real50-h1", include_str!("../../docs/configs/finetune-t1-cpu-real50-h1.toml")),
            (
                "finetune-t1-released-epoch",
                include_str!("../../docs/configs/finetune-t1-released-epoch.toml"),
            ),
        ] {
            let t: toml::Table = toml::from_str(text).unwrap();
            let c: FinetuneConfig =
                t["finetune"].clone().try_into().unwrap_or_else(|e| panic!("{name}: {e}"));
            c.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(c.minibatch(), 271, "{name}: the released minibatch size");
        }
    }

    #[test]
    fn the_imagination_scale_is_checked_by_name_and_defaults_to_the_released_rule() {
        let c: FinetuneConfig = toml::from_str("epochs = 2").unwrap();
        assert_eq!(c.imagination_std_scale, 1.0, "a config without it keeps the actor's own σ");
        for bad in [-0.1, 4.5, f64::NAN] {
            let e = FinetuneConfig { imagination_std_scale: bad, ..FinetuneConfig::default() }.validate();
            assert!(e.unwrap_err().to_string().contains("imagination_std_scale"), "{bad}");
        }
        FinetuneConfig { imagination_std_scale: 0.0, ..FinetuneConfig::default() }.validate().unwrap();
    }
}
