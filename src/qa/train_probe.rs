//! A training-step probe for choosing the burn backend: SAC's MLP at the paper's critic size
//! trained with AdamW on random regression data, timed per update. Written once against
//! `burn::tensor::Device`; the device decides the backend (wgpu or flex).

use burn::optim::{AdamWConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};

use crate::rl::sac::Mlp;

/// Seconds per AdamW update of an MLP `sizes` on a batch of `batch` rows (after `warmup`
/// updates), and the final loss (to show the updates learn).
pub fn time_updates(
    device: &Device,
    sizes: &[usize],
    batch: usize,
    warmup: usize,
    updates: usize,
) -> (f64, f32) {
    let dev = device.clone().autodiff();
    let (d_in, d_out) = (sizes[0], *sizes.last().unwrap());
    let mut model = Mlp::new(sizes, &dev);
    let mut optim = AdamWConfig::new().init();
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut rand = |n: usize| -> Vec<f32> {
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            })
            .collect()
    };
    let x = Tensor::<2>::from_data(TensorData::new(rand(batch * d_in), [batch, d_in]), &dev);
    let y = Tensor::<2>::from_data(TensorData::new(rand(batch * d_out), [batch, d_out]), &dev);
    let mut loss_value = 0.0;
    let mut t0 = std::time::Instant::now();
    for i in 0..warmup + updates {
        if i == warmup {
            let _ = device.sync();
            t0 = std::time::Instant::now();
        }
        let err = model.forward(x.clone()) - y.clone();
        let loss = (err.clone() * err).mean();
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-3, model, grads);
        if i + 1 == warmup + updates {
            loss_value = loss.into_scalar::<f32>();
        }
    }
    let _ = device.sync();
    (t0.elapsed().as_secs_f64() / updates as f64, loss_value)
}

/// Seconds per full SAC update (`Sac::update`: critics, actor, α, Polyak targets) with the
/// networks and batch of `config`, for observation/privileged/action sizes `dims`, on a fixed
/// random batch (after `warmup` updates). The losses are read back every update, as training
/// does.
pub fn time_sac_updates(
    device: &Device,
    config: &crate::rl::SacConfig,
    dims: crate::envs::Dims,
    warmup: usize,
    updates: usize,
) -> SacTiming {
    use crate::rl::replay::Batch;
    use crate::rl::sac::Sac;
    let crate::envs::Dims { obs: o, privileged: p, action: a } = dims;
    let mut sac = Sac::new(config.clone(), o, p, a, device);
    let dev = sac.device.clone();
    let b = config.batch;
    let uniform = |cols: usize, lo: f64, hi: f64| {
        Tensor::<2>::random([b, cols], burn::tensor::Distribution::Uniform(lo, hi), &dev)
    };
    let batch = || Batch {
        obs: uniform(o, -1.0, 1.0),
        privileged: uniform(p, -1.0, 1.0),
        action: uniform(a, -1.0, 1.0),
        reward: uniform(1, 0.0, 0.1),
        next_obs: uniform(o, -1.0, 1.0),
        next_privileged: uniform(p, -1.0, 1.0),
        terminated: uniform(1, 0.0, 1.0).greater_elem(0.98).float(),
    };
    let fixed = batch();
    let w0 = std::time::Instant::now();
    for _ in 0..warmup {
        sac.update(fixed.clone());
    }
    let _ = device.sync();
    let warmup_seconds = w0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let ((), dispatches) = crate::gpu::dispatches::counted(|| {
        for _ in 0..updates {
            sac.update(fixed.clone());
        }
        let _ = device.sync();
    });
    SacTiming { seconds_per_update: t0.elapsed().as_secs_f64() / updates as f64, warmup_seconds, dispatches }
}

/// What `time_sac_updates` measured.
#[derive(Clone, Copy, Debug)]
pub struct SacTiming {
    pub seconds_per_update: f64,
    /// The warm-up updates together (on burn's wgpu backend: autotune's search and the fused
    /// kernels' compilation happen here).
    pub warmup_seconds: f64,
    pub dispatches: crate::gpu::dispatches::Dispatches,
}

/// Seconds of the matrix products alone of one fused SAC update (`rl::fused::update_flops`
/// counts them), run on scratch buffers in the update's own pattern: the actor's products on
/// the rayon pool, each critic's on its own thread beside its twin. The update's time over this
/// is what everything that is not a product costs (after `warmup` rounds, mean of `reps`). With
/// a `policy_delay` of d the actor's step (its forward at the observations, the critics at its
/// actions, its backward) runs in every d-th round only, as in the update.
pub fn time_update_products(
    dims: crate::envs::Dims,
    actor_hidden: &[usize],
    critic_hidden: &[usize],
    rows: usize,
    policy_delay: usize,
    warmup: usize,
    reps: usize,
) -> f64 {
    use crate::nn::host::{Threads, matmul};
    let crate::envs::Dims { obs: o, privileged: p, action: a } = dims;
    let chain = |input: usize, hidden: &[usize], out: usize| -> Vec<usize> {
        std::iter::once(input).chain(hidden.iter().copied()).chain(std::iter::once(out)).collect()
    };
    let (sa, sc) = (chain(o, actor_hidden, 2 * a), chain(p + a, critic_hidden, 1));
    let widest = sa.iter().chain(&sc).copied().max().unwrap_or(1);
    let buf = || vec![0.5f32; rows.max(widest) * widest];
    // Forward, backward with weight gradients (and input gradients below the first layer), and
    // backward with input gradients only (the first layer's `first_cols` columns of them).
    let fwd = |s: &[usize], x: &mut [f32], y: &mut [f32], w: &[f32], t: Threads| {
        for win in s.windows(2) {
            matmul(y, x, w, (rows, win[1], win[0]), false, false, false, t);
        }
    };
    let bwd = |s: &[usize],
               x: &mut [f32],
               y: &mut [f32],
               w: &[f32],
               weights: bool,
               first_cols: usize,
               t: Threads| {
        for (i, win) in s.windows(2).enumerate().rev() {
            let (k, n) = (win[0], win[1]);
            if weights {
                matmul(y, x, w, (k, n, rows), true, false, false, t);
            }
            if i > 0 {
                matmul(y, x, w, (rows, k, n), false, true, false, t);
            } else if first_cols > 0 {
                matmul(y, x, w, (rows, first_cols, n), false, true, false, t);
            }
        }
    };
    let (mut ax, mut ay, aw) = (buf(), buf(), buf());
    let mut c: [(Vec<f32>, Vec<f32>, Vec<f32>); 2] = [(buf(), buf(), buf()), (buf(), buf(), buf())];
    let mut once = |actor_step: bool| {
        fwd(&sa, &mut ax, &mut ay, &aw, Threads::Pool);
        let [c0, c1] = &mut c;
        let critic = |(x, y, w): &mut (Vec<f32>, Vec<f32>, Vec<f32>)| {
            fwd(&sc, x, y, w, Threads::One); // target
            fwd(&sc, x, y, w, Threads::One); // critic step
            bwd(&sc, x, y, w, true, 0, Threads::One);
        };
        rayon::join(|| critic(c0), || critic(c1));
        if !actor_step {
            return;
        }
        fwd(&sa, &mut ax, &mut ay, &aw, Threads::Pool);
        let through = |(x, y, w): &mut (Vec<f32>, Vec<f32>, Vec<f32>)| {
            fwd(&sc, x, y, w, Threads::One);
            bwd(&sc, x, y, w, false, a, Threads::One);
        };
        rayon::join(|| through(c0), || through(c1));
        bwd(&sa, &mut ax, &mut ay, &aw, true, 0, Threads::Pool);
    };
    let d = policy_delay.max(1);
    for i in 0..warmup {
        once(i % d == 0);
    }
    let t0 = std::time::Instant::now();
    for i in 0..reps {
        once(i % d == 0);
    }
    t0.elapsed().as_secs_f64() / reps.max(1) as f64
}

/// The networks `sac_bench` times.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Nets {
    /// The preset's own with a preset; the paper's without one.
    Default,
    /// The paper's T1 networks (actor 512-256-128, critics 1024-512-256: `rl::presets`).
    Paper,
    /// The same hidden sizes for the actor and the critics.
    Hidden(Vec<usize>),
}

impl std::str::FromStr for Nets {
    type Err = String;
    /// `paper` or comma-separated positive sizes (`256,256`).
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim() == "paper" {
            return Ok(Self::Paper);
        }
        s.split(',')
            .map(|x| x.trim().parse::<usize>().ok().filter(|v| *v > 0))
            .collect::<Option<Vec<_>>>()
            .map(Self::Hidden)
            .ok_or_else(|| format!("`{s}`: expected `paper` or positive sizes like 256,256"))
    }
}

/// One timing of the full SAC update (`lift bench sac`): a task's row widths, a preset's
/// networks, batch and SAC settings (or the task's own preset with the paper's networks at
/// batch 1,024), on a backend.
#[derive(Clone, Debug)]
pub struct SacBench {
    pub task: String,
    pub preset: Option<String>,
    pub nets: Nets,
    /// Minibatch rows (None: the preset's with a preset, 1,024 without).
    pub batch: Option<usize>,
    pub backend: crate::gpu::TrainBackendChoice,
    pub updates: usize,
    pub warmup: usize,
    /// burn's autodiff and AdamW instead of the fused host path (other backends are plain).
    pub plain: bool,
    /// Layer-normalized critics whatever the preset says.
    pub critic_layer_norm: bool,
}

/// What `sac_bench` measured (the JSON `lift bench sac` prints).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SacBenchReport {
    pub bench: &'static str,
    pub backend: String,
    /// `fused` or `plain`.
    pub ops: &'static str,
    pub adapter: String,
    pub task: String,
    pub preset: Option<String>,
    /// `{"obs", "privileged", "action"}`.
    #[serde(serialize_with = "dims_object")]
    pub dims: crate::envs::Dims,
    pub actor_hidden: Vec<usize>,
    pub critic_hidden: Vec<usize>,
    pub batch: usize,
    pub updates: usize,
    pub critic_layer_norm: bool,
    pub policy_delay: usize,
    pub seconds_per_update: f64,
    pub updates_per_second: f64,
    /// The update's matrix products (`rl::fused::update_flops`).
    pub flops_per_update: f64,
    pub gflops_per_second: f64,
    /// The same products alone in the update's threading pattern (fused path only): the bound
    /// the update would reach if nothing but the products cost time.
    pub products_alone_seconds: Option<f64>,
    pub products_alone_gflops_per_second: Option<f64>,
    /// Compute dispatches per update (`gpu::dispatches`: burn's kernel launches and lift's own
    /// kernels; 0 on the CPU backends, which dispatch none).
    pub dispatches_per_update: f64,
    /// The same, summed over the timed updates.
    pub dispatches: crate::gpu::dispatches::Dispatches,
    /// Whether burn's fusers ran (`gpu::tuning`; the wgpu backend only).
    pub fusion: crate::gpu::tuning::Fusion,
    /// Seconds of the warm-up updates together.
    pub warmup_seconds: f64,
}

fn dims_object<S: serde::Serializer>(d: &crate::envs::Dims, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(3))?;
    m.serialize_entry("obs", &d.obs)?;
    m.serialize_entry("privileged", &d.privileged)?;
    m.serialize_entry("action", &d.action)?;
    m.end()
}

/// Time `b` on `ctx`'s training device. Errors name the request's field at fault.
pub fn sac_bench(
    ctx: &crate::gpu::GpuContext,
    b: &SacBench,
) -> Result<SacBenchReport, crate::io::FieldError> {
    use crate::rl::presets;
    let field = |field: &'static str, value: &str, what: String| crate::io::FieldError {
        field,
        value: Some(value.to_string()),
        what,
    };
    if b.updates == 0 {
        return Err(field("updates", "0", "must be positive".into()));
    }
    let (_, mut train) = match &b.preset {
        Some(name) => presets::preset(name)
            .ok_or_else(|| field("preset", name, format!("one of {}", presets::PRESETS.join(", "))))?,
        None => presets::preset(presets::for_task(&b.task))
            .ok_or_else(|| field("task", &b.task, "no preset for this task".into()))?,
    };
    let paper = presets::preset("t1-lowdim-joystick").expect("the paper's row").1.sac;
    let (actor, critic) = match (&b.nets, &b.preset) {
        (Nets::Default, Some(_)) => (train.sac.actor_hidden.clone(), train.sac.critic_hidden.clone()),
        (Nets::Default, None) | (Nets::Paper, _) => (paper.actor_hidden.clone(), paper.critic_hidden.clone()),
        (Nets::Hidden(h), _) => (h.clone(), h.clone()),
    };
    let config =
        crate::envs::TaskConfig::preset(&b.task).map_err(|e| field("task", &b.task, e.to_string()))?;
    // The action size is the robot's actuated-joint count; the observation sizes follow.
    let robot =
        crate::robot::RobotModel::load(&config.robot).map_err(|e| field("task", &b.task, e.to_string()))?;
    let dims = config.dims_for(robot.nu());
    let backend = crate::gpu::TrainBackend::resolve(b.backend, ctx);
    let device =
        ctx.train_device(backend).map_err(|e| field("backend", &backend.to_string(), e.to_string()))?;
    let batch = b.batch.unwrap_or(if b.preset.is_some() { train.sac.batch } else { 1024 });
    if batch == 0 {
        return Err(field("batch", "0", "must be positive".into()));
    }
    train.sac.actor_hidden = actor.clone();
    train.sac.critic_hidden = critic.clone();
    train.sac.batch = batch;
    train.sac.fused = !b.plain;
    train.sac.critic_layer_norm |= b.critic_layer_norm;
    let fused = !b.plain && backend == crate::gpu::TrainBackend::Flex;
    let timing = time_sac_updates(&device, &train.sac, dims, b.warmup, b.updates);
    let (secs, dispatches) = (timing.seconds_per_update, timing.dispatches);
    let delay = train.sac.policy_delay;
    let flops = crate::rl::fused::update_flops(dims, &actor, &critic, batch, delay);
    let products =
        fused.then(|| time_update_products(dims, &actor, &critic, batch, delay, b.warmup, b.updates));
    Ok(SacBenchReport {
        bench: "sac_update",
        backend: backend.to_string(),
        ops: if fused { "fused" } else { "plain" },
        adapter: ctx.summary.name.clone(),
        task: b.task.clone(),
        preset: b.preset.clone(),
        dims,
        actor_hidden: actor,
        critic_hidden: critic,
        batch,
        updates: b.updates,
        critic_layer_norm: train.sac.critic_layer_norm,
        policy_delay: delay,
        seconds_per_update: secs,
        updates_per_second: 1.0 / secs,
        flops_per_update: flops,
        gflops_per_second: flops / secs / 1e9,
        products_alone_seconds: products,
        products_alone_gflops_per_second: products.map(|s| flops / s / 1e9),
        dispatches_per_update: dispatches.total() as f64 / b.updates as f64,
        dispatches,
        fusion: crate::gpu::tuning::fusion(),
        warmup_seconds: timing.warmup_seconds,
    })
}

/// What `host_learner_bench` measured (the JSON `lift bench learner` prints): a host learner's
/// training loop on a task at a preset's sizes, without evaluations or files.
#[derive(Clone, Debug, serde::Serialize)]
pub struct HostLearnerReport {
    pub bench: &'static str,
    pub algo: &'static str,
    pub adapter: String,
    pub task: String,
    pub preset: String,
    pub envs: usize,
    pub iterations: usize,
    pub env_steps: usize,
    pub updates: u64,
    pub seconds: f64,
    pub env_steps_per_second: f64,
    pub updates_per_second: f64,
    /// Wall-clock of 10⁶ env steps at this rate (collection and updates together).
    pub seconds_per_million_env_steps: f64,
    /// The loop's own phase seconds over the run (`act`, `env`, `update`, …).
    pub phases: serde_json::Value,
}

/// Train a host learner (`rl::host_run::HostLearner`: PPO, FastTD3) of preset `preset` (the
/// learner's default for the task when None) on `task` for `iterations` iterations of `envs`
/// envs (the preset's when None), and time it. Errors name the request's field at fault.
pub fn host_learner_bench<L: crate::rl::host_run::HostLearner>(
    ctx: &crate::gpu::GpuContext,
    task: &str,
    preset: Option<&str>,
    envs: Option<usize>,
    iterations: usize,
) -> Result<HostLearnerReport, crate::rl::RlError> {
    use crate::rl::host_run::HostRunConfig;
    if iterations == 0 {
        return Err(crate::io::FieldError::new("iterations", None, "must be positive").into());
    }
    // One iteration's env steps at the preset's sizes, so that the request asks for exactly
    // `iterations` of them.
    let name = preset.unwrap_or_else(|| L::default_preset(task));
    let per = {
        let (preset_envs, c) = L::preset(name).ok_or_else(|| {
            crate::io::FieldError::new("preset", None, format!("`{name}`: one of {}", L::PRESETS.join(", ")))
        })?;
        L::env_steps(&c, 1, envs.unwrap_or(preset_envs))
    };
    let request = crate::rl::RunRequest {
        task,
        preset: Some(name),
        overrides: None,
        envs,
        steps: per * iterations,
        seed: 0,
        eval_every: 0,
        eval_envs: Some(1),
    };
    let config = HostRunConfig::<L::Config>::new::<L>(&request, None, &ctx.summary.name)?;
    let mut learner = L::new(config.learner.clone(), config.dims())
        .map_err(|e| crate::io::FieldError::new("preset", None, e))?;
    let pendulum = crate::envs::pendulum::PendulumPhysics::default();
    let mut env =
        crate::envs::boxed(ctx, config.task_config.clone(), config.sim.clone(), &pendulum, config.envs)?;
    let t0 = std::time::Instant::now();
    let mut phases = serde_json::Value::Null;
    learner.train(
        ctx,
        &mut env,
        0,
        None::<crate::rl::EvalPlan<'_, Box<dyn crate::envs::BatchEnv>>>,
        &mut |_, p| {
            phases = serde_json::to_value(p).ok().map(|v| v["phases"].clone()).unwrap_or_default();
            Ok(())
        },
    )?;
    let seconds = t0.elapsed().as_secs_f64();
    let env_steps = L::env_steps(&config.learner, L::iterations(&config.learner), config.envs);
    let updates = learner.updates();
    let rate = env_steps as f64 / seconds.max(1e-9);
    Ok(HostLearnerReport {
        bench: "learner",
        algo: L::ALGO,
        adapter: ctx.summary.name.clone(),
        task: task.into(),
        preset: name.into(),
        envs: config.envs,
        iterations: L::iterations(&config.learner),
        env_steps,
        updates,
        seconds,
        env_steps_per_second: rate,
        updates_per_second: updates as f64 / seconds.max(1e-9),
        seconds_per_million_env_steps: 1e6 / rate.max(1e-9),
        phases,
    })
}
