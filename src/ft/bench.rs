//! `lift bench rollout`: imagined transitions per second of `ft::rollout` (actor, world model
//! with its known physics, the task kernel's reward, resets) on the pendulum system, fresh
//! networks of the given sizes, start states spread over the circle.

use std::time::Instant;

use burn::tensor::{Device, Tensor, TensorData};

use crate::envs::pendulum::PendulumPhysics;
use crate::gpu::GpuContext;
use crate::rl::Learner;
use crate::rl::check::PendulumRun;

use super::FtError;
use super::pendulum::{PendulumImagine, check_wm_config, fresh_model};
use super::rollout::rollout;

#[derive(Clone, Debug, serde::Serialize)]
pub struct RolloutBench {
    pub system: &'static str,
    pub starts: usize,
    pub horizon: usize,
    pub model_hidden: Vec<usize>,
    pub actor_hidden: Vec<usize>,
    /// Seconds per rollout (median and best of `reps`) and imagined rows per second.
    pub seconds_median: f64,
    pub seconds_best: f64,
    pub rows_per_s: f64,
    pub reps: usize,
}

pub fn bench_rollout(
    ctx: &GpuContext,
    device: &Device,
    starts: usize,
    horizon: usize,
    model_hidden: &[usize],
    reps: usize,
    warmup: usize,
) -> Result<RolloutBench, FtError> {
    if starts == 0 || horizon == 0 || reps == 0 || model_hidden.is_empty() || model_hidden.contains(&0) {
        return Err(FtError::Config(
            "rollout bench: starts, horizon, reps and hidden widths must be positive".into(),
        ));
    }
    let sac = PendulumRun::default().train.sac;
    let actor_hidden = sac.actor_hidden.clone();
    let learner = Learner::new(sac, (3, 3, 1), device, false);
    let mut cfg = check_wm_config();
    cfg.hidden = model_hidden.to_vec();
    cfg.l2 = vec![5e-5; model_hidden.len() + 1];
    let model = fresh_model(device, &cfg)?.valid_on(device);
    let mut task = PendulumImagine::new(PendulumPhysics::default());
    let rows: Vec<f32> = (0..starts)
        .flat_map(|e| {
            let th = std::f32::consts::TAU * e as f32 / starts as f32;
            [th.cos(), th.sin(), 0.0]
        })
        .collect();
    let adev = learner.sac.device.clone();
    let s0 = Tensor::<2>::from_data(TensorData::new(rows, [starts, 3]), &adev);
    let mut times = Vec::with_capacity(reps);
    for k in 0..warmup + reps {
        let t = Instant::now();
        let (batch, _) = rollout(
            ctx,
            &model,
            device,
            &learner,
            &mut task,
            (s0.clone(), s0.clone(), s0.clone()),
            horizon,
            true,
        )?;
        // Wait for the device: read one value of the result.
        if let Some(b) = batch {
            let _ = b.reward.narrow(0, 0, 1).into_data();
        }
        if k >= warmup {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    Ok(RolloutBench {
        system: "pendulum",
        starts,
        horizon,
        model_hidden: model_hidden.to_vec(),
        actor_hidden,
        seconds_median: median,
        seconds_best: times[0],
        rows_per_s: (starts * horizon) as f64 / median,
        reps,
    })
}
