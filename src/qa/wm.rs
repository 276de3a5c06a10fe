//! `lift bench wm`: the world model's training-step time (batch, H-step loss, backward, Adam)
//! and its prediction throughput, on synthetic transitions of the task's robot (random states
//! near the home pose, random actions, next states from the known physics with a random
//! residual), so the benchmark needs no log.

use std::time::Instant;

use burn::tensor::{Device, Tensor, TensorData};

use crate::wm::data::{Field, Transitions};
use crate::wm::model::{Scaling, WmConfig, WmDims, WorldModel};
use crate::wm::train::{Shuffler, Trainer, window_batch};
use crate::wm::{Carried, RowStep, StepSpec, WmError, WmState};

/// One benchmark result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WmBench {
    pub model: String,
    pub backend: String,
    /// Where the training step ran: `host` (the fused host path, `wm::host`) or `burn` (burn's
    /// autodiff on the backend).
    pub path: String,
    pub batch: usize,
    pub horizon: usize,
    pub hidden: Vec<usize>,
    /// Median and best seconds per training step (forward over H steps, backward, Adam).
    pub step_s_median: f64,
    pub step_s_best: f64,
    /// Predicted transitions per second (forward only, batch `predict_batch`).
    pub predict_batch: usize,
    pub predicted_per_s: f64,
    /// The physics operation alone: forward and backward seconds for `batch · horizon` rows.
    pub op_forward_s: Option<f64>,
    pub op_backward_s: Option<f64>,
    /// Compute dispatches per training step (`gpu::dispatches`: burn's kernel launches and the
    /// physics operation's own kernels; 0 on the host path and the CPU backend).
    pub dispatches_per_step: f64,
    pub dispatches: crate::gpu::dispatches::Dispatches,
    /// Whether burn's fusers ran (`gpu::tuning`; the wgpu backend only).
    pub fusion: crate::gpu::tuning::Fusion,
    /// Seconds of the warm-up steps together (autotune's search and the fused kernels'
    /// compilation happen here on the wgpu backend).
    pub warmup_s: f64,
}

fn uniform(rng: &mut Shuffler, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// `rows` synthetic consecutive transitions of one env (no done), from a random start per
/// 10 steps.
pub fn synthetic(step: &RowStep, rows: usize, seed: u64) -> Result<Transitions, WmError> {
    let mut rng = Shuffler::new(seed);
    let m = &step.physics.model;
    let (d, nu) = (step.state_dim(), step.action_dim());
    let mut t = Transitions { state_dim: d, action_dim: nu, envs: 1, ..Default::default() };
    let mut row = Vec::new();
    for r in 0..rows {
        if r % 10 == 0 {
            let mut q = m.zero_q();
            q[2] = uniform(&mut rng, 0.6, 0.7);
            let quat = glam::DQuat::from_euler(
                glam::EulerRot::ZYX,
                uniform(&mut rng, -3.0, 3.0),
                uniform(&mut rng, -0.2, 0.2),
                uniform(&mut rng, -0.2, 0.2),
            );
            q[3..7].copy_from_slice(&[quat.w, quat.x, quat.y, quat.z]);
            for (k, &b) in m.actuated.iter().enumerate() {
                q[m.bodies[b].q_index] = step.physics.pd.default_q[k] + uniform(&mut rng, -0.2, 0.2);
            }
            let v = (0..m.nv).map(|_| uniform(&mut rng, -0.5, 0.5)).collect();
            let carried =
                Carried { command: [0.8, 0.0, 0.0], phase: 0.1, frequency: 1.5, action: vec![0.0; nu] };
            row = step.codec.encode(&WmState { q, v, carried });
        }
        let action: Vec<f64> = (0..nu).map(|_| uniform(&mut rng, -0.5, 0.5)).collect();
        let force: Vec<f64> = (0..m.nv).map(|_| uniform(&mut rng, -5.0, 5.0)).collect();
        let next = step.forward(&row, &action, &force)?;
        t.state.extend(row.iter().map(|&x| x as f32));
        t.action.extend(action.iter().map(|&x| x as f32));
        t.next_state.extend(next.iter().map(|&x| x as f32));
        t.done.push(r % 10 == 9);
        t.finite.push(true);
        row = next;
    }
    Ok(t)
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

/// Time `reps` training steps (after `warmup`) of a `config` model on `device`, and the
/// prediction throughput.
pub fn bench(
    spec: StepSpec,
    config: WmConfig,
    backend: &str,
    device: &Device,
    reps: usize,
    warmup: usize,
) -> Result<WmBench, WmError> {
    let step = spec.0.clone();
    let dims = WmDims { state: step.state_dim(), action: step.action_dim(), force: step.force_dim() };
    let data = synthetic(&step, 4000, 7)?;
    let physics = config.model == crate::wm::model::ModelKind::Physics;
    let out = if physics { dims.force } else { dims.state };
    let scaling = Scaling {
        input_mean: vec![0.0; dims.state + dims.action],
        input_std: vec![1.0; dims.state + dims.action],
        output_mean: vec![0.0; out],
        output_std: vec![if physics { 5.0 } else { 0.05 }; out],
    };
    let model = WorldModel::new(config.clone(), dims, scaling, physics.then(|| spec.clone().into()), device)?;
    let mut trainer = Trainer::new(model, device);
    let windows = data.windows(config.horizon);
    let mut times = Vec::new();
    let step = |i: usize, trainer: &mut Trainer| -> Result<f64, WmError> {
        let start = (i * config.batch) % (windows.len() - config.batch);
        let batch = window_batch(&data, &windows[start..start + config.batch], &trainer.device);
        let t0 = Instant::now();
        trainer.step(&batch)?;
        Ok(t0.elapsed().as_secs_f64())
    };
    let w0 = Instant::now();
    for i in 0..warmup {
        step(i, &mut trainer)?;
    }
    trainer.sync();
    let warmup_s = w0.elapsed().as_secs_f64();
    let (timed, dispatches) = crate::gpu::dispatches::counted(|| -> Result<(), WmError> {
        for i in warmup..warmup + reps {
            times.push(step(i, &mut trainer)?);
        }
        trainer.sync();
        Ok(())
    });
    timed?;
    let host_path = trainer.is_host();
    // Prediction throughput: forward only on the inner device.
    let predict_batch = 2000;
    let d = &data;
    let rows = |f: Field, w: usize| -> Tensor<2> {
        Tensor::from_data(TensorData::new(d.gather(f, 0..predict_batch), [predict_batch, w]), device)
    };
    let (s, a) = (rows(Field::State, dims.state), rows(Field::Action, dims.action));
    let model = trainer.model.for_prediction(device);
    let _ = model.predict(s.clone(), a.clone(), true)?.mean.into_data();
    let t0 = Instant::now();
    let n_pred = 3;
    for _ in 0..n_pred {
        let _ = model.predict(s.clone(), a.clone(), true)?.mean.into_data();
    }
    let predicted_per_s = (n_pred * predict_batch) as f64 / t0.elapsed().as_secs_f64();
    // The operation alone at the training step's size.
    let (op_forward_s, op_backward_s) = if physics {
        let n = config.batch * config.horizon;
        let ad = device.clone().autodiff();
        let take = |f: Field, w: usize| -> Tensor<2> {
            Tensor::from_data(TensorData::new(d.gather(f, (0..n).map(|r| r % d.rows())), [n, w]), &ad)
        };
        let state = take(Field::State, dims.state).require_grad();
        let action = take(Field::Action, dims.action);
        let force = Tensor::<2>::zeros([n, dims.force], &ad).require_grad();
        // Once untimed: the first pass compiles (and on burn's wgpu backend autotunes) the
        // reduction and the gradient's kernels at these shapes.
        let next = crate::wm::physics_step(state.clone(), action.clone(), force.clone(), &spec)?;
        let g = next.sum().backward();
        let _ = state.grad(&g).map(|x| x.into_data());
        let t0 = Instant::now();
        let next = crate::wm::physics_step(state.clone(), action, force, &spec)?;
        let _ = next.clone().detach().into_data();
        let fwd = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let g = next.sum().backward();
        let _ = state.grad(&g).map(|x| x.into_data());
        (Some(fwd), Some(t1.elapsed().as_secs_f64()))
    } else {
        (None, None)
    };
    Ok(WmBench {
        model: format!("{:?}", config.model).to_lowercase(),
        backend: backend.into(),
        path: if host_path { "host" } else { "burn" }.into(),
        batch: config.batch,
        horizon: config.horizon,
        hidden: config.hidden.clone(),
        step_s_median: median(times.clone()),
        step_s_best: times.iter().copied().fold(f64::INFINITY, f64::min),
        predict_batch,
        predicted_per_s,
        op_forward_s,
        op_backward_s,
        dispatches_per_step: dispatches.total() as f64 / reps.max(1) as f64,
        dispatches,
        fusion: crate::gpu::tuning::fusion(),
        warmup_s,
    })
}
