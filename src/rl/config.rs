//! SAC's settings (`SacConfig`) and the losses an update reports (`Losses`): plain data that the
//! update's two paths (`rl::sac`'s burn path, `rl::fused`'s host path), the presets and the run
//! files share, kept apart from both so that neither path depends on the other for them.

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
    /// Update with the fused host operations (`rl::fused`) where the networks live on burn's
    /// CPU backend (flex); false keeps the plain burn path (autodiff, burn's AdamW) everywhere.
    /// Both compute the same update (tests/integration/sac_fused.rs) and write the same files.
    #[serde(default = "fused_default")]
    pub fused: bool,
    /// The actor's output layer starts with burn's initial weights and bias times this (1:
    /// burn's U(±1/√fan-in) as everywhere else). A small value starts the policy at μ ≈ 0 — the
    /// default pose, where the clipped humanoid rewards are positive — instead of wherever the
    /// random output layer points (docs/PERF.md, the one-hour CPU learning curve).
    #[serde(default = "one")]
    pub actor_output_scale: f64,
    /// Start every action dimension's log σ here (the log-σ half of the output bias); `None`:
    /// burn's initial bias. With a small `actor_output_scale`, −1.9 starts at σ ≈ 0.15, about the
    /// spread of the target entropy −0.5 per dimension.
    #[serde(default)]
    pub actor_init_log_std: Option<f64>,
    /// The actor and the temperature are updated on every `policy_delay`-th update only (the
    /// critics and targets on every one), as TD3's delayed policy updates: 1 updates all on
    /// every update (SAC as the paper runs it).
    #[serde(default = "one_update")]
    pub policy_delay: usize,
    /// Upper bound of the actor's log σ (the lower one is `dist::LOG_STD_MIN`); the default is
    /// `dist::LOG_STD_MAX`, the paper's. A lower bound keeps the exploration noise where the
    /// clipped humanoid reward stays informative (docs/PERF.md, the walking T1).
    #[serde(default = "log_std_max_default")]
    pub log_std_max: f64,
    /// Normalize each hidden pre-activation of the critics (and their targets) per row before
    /// its swish: layer normalization without affine parameters (`nn::host::HostMlp::
    /// layer_norm`), which keeps a high update-to-data critic's features on one scale. The
    /// checkpoint's tensors are the same; the setting says how they are read.
    #[serde(default)]
    pub critic_layer_norm: bool,
}

fn log_std_max_default() -> f64 {
    super::dist::LOG_STD_MAX
}

fn one() -> f64 {
    1.0
}

fn one_update() -> usize {
    1
}

fn fused_default() -> bool {
    true
}

impl SacConfig {
    /// Check every setting; the error names the field (`sac.<field>`).
    pub fn validate(&self) -> Result<(), String> {
        if !(super::dist::LOG_STD_MIN < self.log_std_max && self.log_std_max <= super::dist::LOG_STD_MAX) {
            return Err(format!(
                "sac.log_std_max {}: above {} and at most {}",
                self.log_std_max,
                super::dist::LOG_STD_MIN,
                super::dist::LOG_STD_MAX
            ));
        }
        if !(1..=100).contains(&self.policy_delay) {
            return Err(format!("sac.policy_delay {}: from 1 to 100", self.policy_delay));
        }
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
        if !(self.actor_output_scale.is_finite()
            && self.actor_output_scale > 0.0
            && self.actor_output_scale <= 1e3)
        {
            return Err(format!(
                "sac.actor_output_scale {}: must be above 0 and at most 1000",
                self.actor_output_scale
            ));
        }
        if let Some(v) = self.actor_init_log_std {
            if !(super::dist::LOG_STD_MIN..=super::dist::LOG_STD_MAX).contains(&v) {
                return Err(format!(
                    "sac.actor_init_log_std {v}: must be within the log-std bounds [{}, {}]",
                    super::dist::LOG_STD_MIN,
                    super::dist::LOG_STD_MAX
                ));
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
            fused: true,
            actor_output_scale: 1.0,
            actor_init_log_std: None,
            policy_delay: 1,
            log_std_max: super::dist::LOG_STD_MAX,
            critic_layer_norm: false,
        }
    }
}

/// What one update measured (the last actor step's values where the update had none).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Losses {
    pub critic: f32,
    pub actor: f32,
    pub alpha: f32,
    pub alpha_value: f32,
    pub entropy: f32,
}
