//! Numeric soak (docs/reliability.md, "Numeric soak"; `lift bench soak`): many control steps of a
//! task under random and adversarial actions, checking after every step that no non-finite value
//! reaches what a learner stores: the rows to act on, the final rows of finished episodes (the
//! bootstrapping `next_obs`), the rewards and the done flags. A replay row is made of exactly these
//! values, so a clean soak means a clean replay. It also counts the env-steps the simulator's
//! non-finite guard flagged (its status slot: the env went non-finite or out of bounds and was
//! frozen until its reset).

use serde::Serialize;

use crate::envs::{EnvError, TaskConfig, VecEnv};
use crate::gpu::GpuContext;

/// How the soak picks actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SoakActions {
    /// Uniform in [−1, 1], fresh every step.
    Random,
    /// ±1 on every joint, the signs redrawn every 25 steps (bang-bang against the limits).
    Saturated,
    /// +1 and −1 on alternate steps, alternating joints out of phase (the fastest reversal).
    Alternating,
}

impl std::str::FromStr for SoakActions {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "random" => Ok(Self::Random),
            "saturated" => Ok(Self::Saturated),
            "alternating" => Ok(Self::Alternating),
            _ => Err(format!("unknown action mode `{s}` (expected random, saturated or alternating)")),
        }
    }
}

/// What one soak did.
#[derive(Clone, Debug, Serialize)]
pub struct SoakReport {
    pub task: String,
    pub actions: SoakActions,
    pub envs: usize,
    pub steps: usize,
    pub env_steps: u64,
    /// Episodes that ended (terminated or truncated).
    pub episodes: u64,
    /// Env-steps after which the simulator's guard had an env flagged.
    pub flagged_env_steps: u64,
    /// Non-finite values found in rows to act on, final rows of finished episodes, rewards or
    /// done flags (must be 0).
    pub nonfinite_values: u64,
    pub seconds: f64,
}

/// Actions of `mode` for control step `step` (row-major [envs][nu]).
pub fn soak_actions(mode: SoakActions, envs: usize, nu: usize, step: u32, seed: u32) -> Vec<f32> {
    let n = envs * nu;
    match mode {
        SoakActions::Random => crate::envs::rng::uniform_actions(n, step, seed, 0),
        SoakActions::Saturated => crate::envs::rng::uniform_actions(n, step / 25, seed, 1)
            .into_iter()
            .map(|x| if x < 0.0 { -1.0 } else { 1.0 })
            .collect(),
        SoakActions::Alternating => {
            (0..n).map(|i| if (i % nu + step as usize) % 2 == 0 { 1.0 } else { -1.0 }).collect()
        }
    }
}

/// `steps` control steps of `envs` envs of `config` under the simulator settings `sim`, with
/// actions of `mode`, from reset `seed`.
pub fn soak(
    ctx: &GpuContext,
    config: &TaskConfig,
    sim: &crate::sim::SimConfig,
    envs: usize,
    steps: usize,
    mode: SoakActions,
    seed: u32,
) -> Result<SoakReport, EnvError> {
    if envs == 0 || steps == 0 {
        return Err(EnvError::Config("soak: envs and steps must be >= 1".into()));
    }
    let start = std::time::Instant::now();
    let mut env = VecEnv::with_sim(ctx, config.clone(), sim.clone(), envs)?;
    env.reset(ctx, seed)?;
    let nu = env.nu();
    let row = env.row;
    let bad = |xs: &[f32]| xs.iter().filter(|x| !x.is_finite()).count() as u64;
    let mut r = SoakReport {
        task: config.name.clone(),
        actions: mode,
        envs,
        steps,
        env_steps: 0,
        episodes: 0,
        flagged_env_steps: 0,
        nonfinite_values: 0,
        seconds: 0.0,
    };
    for t in 0..steps {
        env.write_actions(ctx, &soak_actions(mode, envs, nu, t as u32, seed))?;
        // The control step's three kernels in order (what `VecEnv::step` records in one pass),
        // with the guard's status read between the physics and the post-step, whose auto-reset
        // clears it. Slot 0 of the simulator's outputs is the status, [N] first.
        env.apply_actions(ctx);
        env.sim.step(ctx, 1);
        let status = env.sim.state.aux.read_range(ctx, 0, envs)?;
        r.flagged_env_steps += status.iter().filter(|&&s| s != 0.0).count() as u64;
        env.observe(ctx);
        let (cur, rdone) = (env.cur.read(ctx)?, env.rdone.read(ctx)?);
        r.nonfinite_values += bad(&cur) + bad(&rdone);
        let done: Vec<usize> =
            (0..envs).filter(|&e| rdone[3 * e + 1] != 0.0 || rdone[3 * e + 2] != 0.0).collect();
        if !done.is_empty() {
            let fin = env.final_obs.read(ctx)?;
            for &e in &done {
                r.nonfinite_values += bad(&fin[e * row..(e + 1) * row]);
            }
        }
        r.episodes += done.len() as u64;
        r.env_steps += envs as u64;
    }
    r.seconds = start.elapsed().as_secs_f64();
    Ok(r)
}
