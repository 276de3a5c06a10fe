//! The learning check of the RL stack: SAC on the batched pendulum swing-up (Gymnasium
//! Pendulum-v1 dynamics and reward on the device), from collection through replay to updates
//! and deterministic evaluation. The training device is burn's (flex on a CPU adapter, or the
//! simulator's wgpu device); observations cross to it through the host here.

use burn::tensor::{Device, Tensor, TensorData};

use crate::envs::EnvError;
use crate::envs::pendulum::PendulumEnv;
use crate::gpu::GpuContext;

use super::replay::Replay;
use super::sac::{Batch, Losses, Sac, SacConfig};

#[derive(Clone, Debug, serde::Serialize)]
pub struct PendulumRun {
    pub envs: usize,
    pub iterations: usize,
    /// Gradient steps per iteration (one iteration = one step of every env).
    pub updates_per_iteration: usize,
    /// Random-action iterations before the policy acts (and minimum replay fill).
    pub warmup_iterations: usize,
    pub eval_envs: usize,
    pub seed: u32,
    pub sac: SacConfig,
}

impl Default for PendulumRun {
    fn default() -> Self {
        Self {
            envs: 8,
            iterations: 1250,
            updates_per_iteration: 8,
            warmup_iterations: 64,
            eval_envs: 32,
            seed: 1,
            sac: SacConfig {
                actor_hidden: vec![64, 64],
                critic_hidden: vec![64, 64],
                gamma: 0.99,
                tau: 0.01,
                lr_actor: 1e-3,
                lr_critic: 1e-3,
                lr_alpha: 1e-3,
                target_entropy_coef: 1.0,
                init_log_alpha: -1.0,
                reward_scale: 0.1,
                batch: 256,
            },
        }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct PendulumReport {
    /// Mean undiscounted return of deterministic 200-step episodes after training.
    pub eval_return: f64,
    pub env_steps: usize,
    pub updates: u64,
    pub last_losses: Losses,
    pub seconds: f64,
}

fn rows(v: Vec<f32>, cols: usize, dev: &Device) -> Tensor<2> {
    let n = v.len() / cols;
    Tensor::from_data(TensorData::new(v, [n, cols]), dev)
}

/// Mean return of deterministic actions over `envs` fresh 200-step episodes.
pub fn evaluate_pendulum(ctx: &GpuContext, sac: &Sac, envs: usize, seed: u32) -> Result<f64, EnvError> {
    let mut env = PendulumEnv::new(ctx, envs)?;
    env.reset(ctx, seed)?;
    let mut total = 0.0f64;
    for _ in 0..200 {
        let obs = rows(env.cur.read(ctx)?, 3, &sac.device);
        let a: Vec<f32> = sac.act(obs, false).into_data().try_to_vec::<f32>().unwrap();
        env.step(ctx, &a)?;
        let rd = env.rdone.read(ctx)?;
        total += (0..envs).map(|e| rd[3 * e] as f64).sum::<f64>();
    }
    Ok(total / envs as f64)
}

/// Train SAC on the pendulum and evaluate it.
pub fn learn_pendulum(
    ctx: &GpuContext,
    device: &Device,
    run: &PendulumRun,
) -> Result<PendulumReport, EnvError> {
    let t0 = std::time::Instant::now();
    // Network initialisation, policy noise and replay sampling draw from burn's generator.
    device.seed(run.seed as u64);
    let n = run.envs;
    let mut env = PendulumEnv::new(ctx, n)?;
    env.reset(ctx, run.seed)?;
    let mut sac = Sac::new(run.sac.clone(), 3, 3, 1, device);
    let dev = sac.device.clone();
    let mut replay = Replay::new(
        run.iterations * n,
        &[("obs", 3), ("action", 1), ("reward", 1), ("next_obs", 3), ("terminated", 1)],
        &dev,
    );
    let mut last = Losses::default();
    let mut obs = env.cur.read(ctx)?;
    for it in 0..run.iterations {
        let actions: Vec<f32> = if it < run.warmup_iterations {
            (0..n as u32)
                .map(|e| 2.0 * crate::envs::rng::uniform4([e, it as u32, run.seed, 3])[0] - 1.0)
                .collect()
        } else {
            sac.act(rows(obs.clone(), 3, &dev), true).into_data().try_to_vec::<f32>().unwrap()
        };
        env.step(ctx, &actions)?;
        let (cur, fin, rd) = (env.cur.read(ctx)?, env.final_obs.read(ctx)?, env.rdone.read(ctx)?);
        // The reached state's observation: the final row where an episode ended (truncation:
        // bootstrap from it), else the row to act on.
        let mut next = cur.clone();
        for e in 0..n {
            if rd[3 * e + 2] != 0.0 || rd[3 * e + 1] != 0.0 {
                next[3 * e..3 * e + 3].copy_from_slice(&fin[3 * e..3 * e + 3]);
            }
        }
        let reward: Vec<f32> = (0..n).map(|e| rd[3 * e]).collect();
        let term: Vec<f32> = (0..n).map(|e| rd[3 * e + 1]).collect();
        replay.insert(vec![
            rows(obs, 3, &dev),
            rows(actions, 1, &dev),
            rows(reward, 1, &dev),
            rows(next, 3, &dev),
            rows(term, 1, &dev),
        ]);
        obs = cur;
        if it + 1 >= run.warmup_iterations {
            for _ in 0..run.updates_per_iteration {
                let f = replay.gather(replay.sample_indices(run.sac.batch, &dev));
                last = sac.update(Batch {
                    obs: f[0].clone(),
                    privileged: f[0].clone(),
                    action: f[1].clone(),
                    reward: f[2].clone(),
                    next_obs: f[3].clone(),
                    next_privileged: f[3].clone(),
                    terminated: f[4].clone(),
                });
            }
        }
    }
    let eval_return = evaluate_pendulum(ctx, &sac, run.eval_envs, run.seed + 1000)?;
    Ok(PendulumReport {
        eval_return,
        env_steps: run.iterations * n,
        updates: sac.updates,
        last_losses: last,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
