//! Throughput measurements shared by `lift bench` (JSON) and the criterion benches in `benches/`.

use std::time::Instant;

use serde::Serialize;

use crate::gpu::{GpuContext, GpuError};
use crate::sim::kernels::IntegrateQuat;

/// One benchmark result, printed as JSON by `lift bench`.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub bench: String,
    pub adapter: String,
    pub adapter_type: String,
    pub backend: String,
    /// Problem size (elements, envs).
    pub size: usize,
    /// Work items per repetition (element updates).
    pub items_per_rep: u64,
    pub reps: usize,
    pub seconds: f64,
    pub items_per_second: f64,
    /// For simulator benches: physics steps (substeps × env-steps) per second.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics_steps_per_second: Option<f64>,
}

/// Deterministic pseudo-random unit quaternions and rates for the benchmark and tests.
pub fn sample_quats(n: usize, seed: u64) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut quats = Vec::with_capacity(n);
    let mut omegas = Vec::with_capacity(n);
    for _ in 0..n {
        let q = [next(), next(), next(), next()];
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-6);
        quats.push(q.map(|x| (x / norm) as f32));
        omegas.push([(next() * 10.0) as f32, (next() * 10.0) as f32, (next() * 10.0) as f32, 0.0]);
    }
    (quats, omegas)
}

/// Quaternion-integration smoke kernel: `n` quaternions, `steps` integration steps per dispatch,
/// `reps` timed dispatches (after one warm-up). Items are quaternion updates.
pub fn integrate_quat(ctx: &GpuContext, n: usize, steps: u32, reps: usize) -> Result<BenchReport, GpuError> {
    let (quats, omegas) = sample_quats(n, 7);
    let kernel = IntegrateQuat::new(ctx, &quats, &omegas)?;
    kernel.set_params(ctx, steps, 0.002);
    kernel.run(ctx, 1)?;
    let t = Instant::now();
    kernel.run(ctx, reps)?;
    let seconds = t.elapsed().as_secs_f64();
    let items_per_rep = n as u64 * steps as u64;
    Ok(BenchReport {
        bench: "integrate_quat".into(),
        adapter: ctx.summary.name.clone(),
        adapter_type: ctx.summary.device_type.clone(),
        backend: ctx.summary.backend.clone(),
        size: n,
        items_per_rep,
        reps,
        seconds,
        items_per_second: (items_per_rep * reps as u64) as f64 / seconds,
        physics_steps_per_second: None,
    })
}

/// Simulator throughput: `num_envs` envs of `robot` standing at its first keyframe with PD
/// targets there, stepped `steps` control steps (after a warm-up), one submit per
/// `steps_per_submit` control steps. Items are env-steps (control steps × envs).
/// Seconds for `steps` control steps submitted by `submit(k)` in chunks of 10, from an idle
/// device until the device is idle again.
fn time_steps(ctx: &GpuContext, steps: usize, submit: &dyn Fn(usize)) -> Result<f64, crate::gpu::GpuError> {
    ctx.wait_idle()?;
    let t = Instant::now();
    let mut done = 0;
    while done < steps {
        let k = 10.min(steps - done);
        submit(k);
        done += k;
    }
    ctx.wait_idle()?;
    Ok(t.elapsed().as_secs_f64())
}

pub fn sim(
    ctx: &GpuContext,
    robot: &crate::robot::RobotModel,
    config: &crate::sim::SimConfig,
    num_envs: usize,
    steps: usize,
) -> Result<BenchReport, crate::sim::SimError> {
    use crate::sim::{Simulator, Terrain};
    let sim = Simulator::new(ctx, robot.clone(), config.clone(), Terrain::default(), num_envs)?;
    let q = robot.keyframes.first().map(|k| k.q.clone()).unwrap_or_else(|| robot.zero_q());
    sim.reset_all_to(ctx, &q)?;
    sim.step(ctx, 2);
    let seconds = time_steps(ctx, steps, &|k| sim.step(ctx, k))?;
    Ok(BenchReport::env_steps(ctx, format!("sim/{}", robot.name), num_envs, steps, config.substeps, seconds))
}

impl BenchReport {
    /// A simulator or task report: `steps` control steps of `num_envs` envs in `seconds`.
    pub fn env_steps(
        ctx: &GpuContext,
        bench: String,
        num_envs: usize,
        steps: usize,
        substeps: u32,
        seconds: f64,
    ) -> Self {
        let env_steps = (num_envs * steps) as f64;
        BenchReport {
            bench,
            adapter: ctx.summary.name.clone(),
            adapter_type: ctx.summary.device_type.clone(),
            backend: ctx.summary.backend.clone(),
            size: num_envs,
            items_per_rep: num_envs as u64,
            reps: steps,
            seconds,
            items_per_second: env_steps / seconds,
            physics_steps_per_second: Some(env_steps * substeps as f64 / seconds),
        }
    }
}

/// Task throughput against the bare simulator on the same envs: `steps` control steps of
/// `num_envs` envs of `config` (simulator, task kernels, auto-resets) with fixed uniformly
/// random actions on the device, and `steps` steps of the task's simulator alone, alternated
/// `reps` times; each report keeps the fastest repetition (the least disturbed by other load).
pub fn env(
    ctx: &GpuContext,
    config: &crate::envs::TaskConfig,
    num_envs: usize,
    steps: usize,
    reps: usize,
) -> Result<(BenchReport, BenchReport), crate::envs::EnvError> {
    use crate::envs::VecEnv;
    let mut env = VecEnv::new(ctx, config.clone(), num_envs)?;
    env.reset(ctx, 1)?;
    let actions = crate::envs::rng::uniform_actions(env.actions.len(), 0, 5, 0);
    env.write_actions(ctx, &actions)?;
    env.step(ctx, 2);
    env.sim.step(ctx, 2);
    let (mut best_env, mut best_sim) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..reps.max(1) {
        best_env = best_env.min(time_steps(ctx, steps, &|k| env.step(ctx, k))?);
        best_sim = best_sim.min(time_steps(ctx, steps, &|k| env.sim.step(ctx, k))?);
    }
    let substeps = env.sim.config.substeps;
    let report =
        |bench: String, seconds: f64| BenchReport::env_steps(ctx, bench, num_envs, steps, substeps, seconds);
    Ok((report(format!("env/{}", config.name), best_env), report(format!("sim/{}", config.robot), best_sim)))
}

/// The training loop's data path per control step on `num_envs` envs of `config`: actions in
/// and every row out as tensors on a burn device (`BatchEnv::step_tensors`), forced to finish
/// (a scalar of the rows is read back). Reports (seconds per step) for the host path (rows read
/// back and uploaded to burn's CPU backend `flex`), for the device path (burn's wgpu backend on
/// the simulator's device, buffer-to-buffer copies) when `device_path`, and for the bare env
/// step with no rows moved.
pub fn data_path(
    ctx: &GpuContext,
    config: &crate::envs::TaskConfig,
    num_envs: usize,
    steps: usize,
    device_path: bool,
) -> Result<Vec<(String, f64)>, crate::envs::EnvError> {
    use crate::envs::{BatchEnv, VecEnv};
    use burn::tensor::{Device, Tensor, TensorData};
    let mut env = VecEnv::new(ctx, config.clone(), num_envs)?;
    let nu = env.nu();
    let actions = crate::envs::rng::uniform_actions(num_envs * nu, 0, 5, 0);
    let mut devices = vec![("host (flex)".to_string(), Device::flex())];
    if device_path {
        devices.push(("device (wgpu)".to_string(), ctx.burn_device()?));
    }
    let mut out = Vec::new();
    for (name, dev) in devices {
        env.reset(ctx, 1)?;
        let t = || Tensor::<2>::from_data(TensorData::new(actions.clone(), [num_envs, nu]), &dev);
        let mut run = |k: usize| -> Result<f64, crate::envs::EnvError> {
            let t0 = Instant::now();
            for _ in 0..k {
                let r = env.step_tensors(ctx, t(), &dev)?;
                // Consume what a learner would: every row (sum forces the work, one scalar back).
                let s = r.obs.sum()
                    + r.privileged.sum()
                    + r.next_obs.sum()
                    + r.next_privileged.sum()
                    + r.rdone.sum();
                let _ = s.into_scalar::<f32>();
            }
            Ok(t0.elapsed().as_secs_f64() / k as f64)
        };
        run(3)?;
        out.push((name, run(steps)?));
    }
    env.reset(ctx, 1)?;
    env.write_actions(ctx, &actions)?;
    let bare = time_steps(ctx, steps, &|k| env.step(ctx, k))? / steps as f64;
    out.push(("bare env step".to_string(), bare));
    Ok(out)
}
