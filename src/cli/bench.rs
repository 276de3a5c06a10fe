//! `lift bench`: throughput benchmarks over the library's bench code; each prints JSON.

use anyhow::{Context, Result, bail};
use clap::Subcommand;

use lift::gpu::TrainBackend;

use super::{context, env};

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Batched body-frame quaternion integration (the smoke kernel).
    Quat {
        /// Number of quaternions.
        #[arg(long, default_value_t = 1 << 20, value_parser = super::count)]
        n: usize,
        /// Integration steps per dispatch.
        #[arg(long, default_value_t = 10)]
        steps: u32,
        /// Timed dispatches.
        #[arg(long, default_value_t = 20, value_parser = super::count)]
        reps: usize,
    },
    /// Task env-steps/s (simulator + observations, rewards, resets) next to the bare simulator.
    Env {
        /// Task name (`lift env list`).
        task: String,
        /// Comma-separated env counts.
        #[arg(long, default_value = "1024", value_delimiter = ',', value_parser = super::envs)]
        envs: Vec<usize>,
        /// Timed control steps per repetition.
        #[arg(long, default_value_t = 50, value_parser = super::count)]
        steps: usize,
        /// Repetitions (task and simulator alternated; the fastest of each is reported).
        #[arg(long, default_value_t = 5, value_parser = super::count)]
        reps: usize,
    },
    /// Seconds per AdamW update of a critic-sized MLP on each burn backend (backend choice).
    Train {
        /// Comma-separated backends: flex, wgpu.
        #[arg(long, default_value = "flex", value_delimiter = ',')]
        backends: Vec<String>,
        #[arg(long, default_value_t = 1024, value_parser = super::envs)]
        batch: usize,
        /// Layer sizes, input first (default: the paper's critic on T1LowDim, 109 + 12 inputs).
        #[arg(long, default_value = "121,1024,512,256,1", value_delimiter = ',', value_parser = super::envs)]
        sizes: Vec<usize>,
        #[arg(long, default_value_t = 20, value_parser = super::count)]
        updates: usize,
    },
    /// A baseline learner's training loop (PPO, FastTD3) on a task at a preset's sizes:
    /// env-steps/s, updates/s, seconds per 10⁶ env steps and the loop's phases (JSON).
    Learner {
        /// ppo or fasttd3.
        #[arg(long)]
        algo: String,
        #[arg(long, default_value = "t1-lowdim-joystick")]
        task: String,
        /// The learner's preset (default: playground, or pendulum for the pendulum).
        #[arg(long)]
        preset: Option<String>,
        /// Parallel envs (default: the preset's).
        #[arg(long, value_parser = super::envs)]
        envs: Option<usize>,
        /// Timed iterations (PPO: rollouts; FastTD3: batched steps).
        #[arg(long, default_value_t = 4, value_parser = super::count)]
        iterations: usize,
    },
    /// Full SAC gradient updates/s (critics, actor, α, targets) for a task's sizes.
    Sac {
        /// Minibatch rows (default: the preset's, 1,024 without one).
        #[arg(long, value_parser = super::envs)]
        batch: Option<usize>,
        /// Networks: `paper` (actor 512-256-128, critics 1024-512-256) or comma-separated
        /// hidden sizes used for both, e.g. 256,256 (default: the preset's, `paper` without one).
        #[arg(long)]
        nets: Option<String>,
        /// Take the networks, batch and the rest of the SAC settings from this preset
        /// (`lift pretrain --preset`); --nets and --batch still win.
        #[arg(long)]
        preset: Option<String>,
        /// Task whose observation, privileged and action sizes set the input and output layers.
        #[arg(long, default_value = "t1-lowdim-joystick")]
        task: String,
        /// Backend: auto (wgpu on a GPU, flex on the CPU adapter), wgpu, flex.
        #[arg(long, default_value = "auto")]
        backend: String,
        #[arg(long, default_value_t = 20, value_parser = super::count)]
        updates: usize,
        #[arg(long, default_value_t = 3, value_parser = super::count_or_zero)]
        warmup: usize,
        /// The plain burn path (autodiff, burn's AdamW) instead of the fused host operations
        /// the CPU backend (flex) trains with by default; other backends always run plain.
        #[arg(long)]
        plain: bool,
        /// Layer-normalized critics (`SacConfig::critic_layer_norm`; default: the preset's).
        #[arg(long)]
        critic_layer_norm: bool,
    },
    /// The host replay at a preset's sizes: one batched step's insert and one minibatch's
    /// sample with one-step and n-step returns (the host loop's replay work per batched step).
    Replay {
        /// The preset whose envs, replay capacity, batch, n-step returns and updates per step
        /// are measured.
        #[arg(long, default_value = "cpu-walk")]
        preset: String,
        /// Task whose observation, privileged and action sizes make the rows.
        #[arg(long, default_value = "t1-lowdim-joystick")]
        task: String,
        /// Replay capacity (default: the preset's).
        #[arg(long, value_parser = super::envs)]
        capacity: Option<usize>,
        #[arg(long, default_value_t = 200, value_parser = super::count)]
        reps: usize,
    },
    /// The training loop's data path per env step: host rows (read back, uploaded to burn's
    /// CPU backend) against device tensors (burn's wgpu backend on the simulator's device).
    Datapath {
        #[arg(long, default_value = "t1-lowdim-joystick")]
        task: String,
        #[arg(long, default_value_t = 1024, value_parser = super::envs)]
        envs: usize,
        #[arg(long, default_value_t = 50, value_parser = super::count)]
        steps: usize,
        /// Skip the device path (e.g. where burn's wgpu backend is not wanted on the adapter).
        #[arg(long)]
        host_only: bool,
    },
    /// World-model training-step time (batch, H-step NLL, backward, Adam) and predicted
    /// transitions/s, for the physics-informed model and the ensemble, on synthetic rows.
    Wm {
        #[arg(long, default_value = "t1-lowdim-sim-finetune")]
        task: String,
        /// Comma-separated models: physics, ensemble.
        #[arg(long, default_value = "physics,ensemble", value_delimiter = ',')]
        models: Vec<String>,
        /// Comma-separated backends: flex, wgpu.
        #[arg(long, default_value = "flex,wgpu", value_delimiter = ',')]
        backends: Vec<String>,
        #[arg(long, default_value_t = 200, value_parser = super::envs)]
        batch: usize,
        #[arg(long, default_value_t = 4, value_parser = super::count)]
        horizon: usize,
        /// Hidden widths (default: the paper's 4 × 400).
        #[arg(long, default_value = "400,400,400,400", value_delimiter = ',', value_parser = super::envs)]
        hidden: Vec<usize>,
        #[arg(long, default_value_t = 10, value_parser = super::count)]
        reps: usize,
        #[arg(long, default_value_t = 2, value_parser = super::count_or_zero)]
        warmup: usize,
    },
    /// Imagined transitions/s of a finetuning rollout (actor, world model with its known
    /// physics, the task kernel's reward) on the pendulum system, fresh networks.
    Rollout {
        /// Start states per rollout (the paper's 400).
        #[arg(long, default_value_t = 400, value_parser = super::envs)]
        starts: usize,
        #[arg(long, default_value_t = 10, value_parser = super::count)]
        horizon: usize,
        /// World-model hidden widths (the paper's 4 × 400 by default).
        #[arg(long, default_value = "400,400,400,400", value_delimiter = ',', value_parser = super::envs)]
        hidden: Vec<usize>,
        #[arg(long, default_value_t = 5, value_parser = super::count)]
        reps: usize,
        #[arg(long, default_value_t = 1, value_parser = super::count_or_zero)]
        warmup: usize,
        /// Backend: auto (wgpu on a GPU, flex on the CPU adapter), wgpu, flex.
        #[arg(long, default_value = "auto")]
        backend: String,
        /// A humanoid finetuning target (`t1-sim-to-sim` or a file): T1's networks and known
        /// physics, rewards by the target task's kernel (default: the pendulum system).
        #[arg(long)]
        target: Option<String>,
    },
    /// Numeric soak: control steps under random and adversarial actions, every step checked
    /// for non-finite values in the rows a learner stores; envs flagged by the simulator's
    /// guard counted (docs/reliability.md).
    Soak {
        /// Comma-separated tasks (default: every task).
        #[arg(long, value_delimiter = ',')]
        tasks: Vec<String>,
        #[arg(long, default_value_t = 4096, value_parser = super::envs)]
        envs: usize,
        /// Control steps per task and action mode.
        #[arg(long, default_value_t = 1000, value_parser = super::count)]
        steps: usize,
        /// Comma-separated action modes: random, saturated, alternating.
        #[arg(long, default_value = "random,saturated,alternating", value_delimiter = ',')]
        actions: Vec<String>,
        #[arg(long, default_value_t = 1)]
        seed: u32,
    },
    /// Fuzz every parser a user feeds (URDF, sidecar, override, target, config.json,
    /// checkpoint state.json, transition-log manifest, .npy, states JSON) with seeded
    /// structured mutations; fails on any panic, multi-line or file-less error, hang or huge
    /// allocation (docs/reliability.md).
    Fuzz {
        /// Comma-separated targets (default: every target; `--list` names them).
        #[arg(long, value_delimiter = ',')]
        targets: Vec<String>,
        /// Seconds per target.
        #[arg(long, default_value_t = 10.0, value_parser = super::seconds)]
        seconds: f64,
        /// Executions per target at most.
        #[arg(long, default_value_t = 1_000_000_000_000, value_parser = super::count)]
        execs: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory for the inputs of findings (and the scratch files).
        #[arg(long, default_value = "fuzz-out")]
        out: std::path::PathBuf,
        /// List the targets and exit.
        #[arg(long)]
        list: bool,
    },
    /// Simulator env-steps/s and physics-steps/s for a robot at several env counts.
    Sim {
        /// Built-in robot or sidecar path.
        robot: String,
        /// Comma-separated env counts.
        #[arg(long, default_value = "1,64,1024,4096,8192", value_delimiter = ',', value_parser = super::envs)]
        envs: Vec<usize>,
        /// Timed control steps per env count.
        #[arg(long, default_value_t = 50, value_parser = super::count)]
        steps: usize,
    },
}

pub fn run(adapter: &str, cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Fuzz { targets, seconds, execs, seed, out, list } => {
            fuzz(&targets, seconds, execs, seed, &out, list)
        }
        BenchCommand::Quat { n, steps, reps } => {
            if n == 0 || reps == 0 || steps == 0 {
                bail!("--n, --steps and --reps must be positive");
            }
            let ctx = context(adapter)?;
            let report = lift::qa::bench::integrate_quat(&ctx, n, steps, reps).context("bench quat")?;
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        BenchCommand::Sim { robot, envs, steps } => {
            let model = lift::robot::RobotModel::load(&robot)?;
            let ctx = context(adapter)?;
            let config = lift::sim::SimConfig::default();
            let mut reports = Vec::new();
            for n in envs {
                if n == 0 || steps == 0 {
                    bail!("--envs and --steps must be positive");
                }
                let r = lift::qa::bench::sim(&ctx, &model, &config, n, steps)
                    .with_context(|| format!("bench sim at {n} envs"))?;
                eprintln!("{n:>6} envs: {:>12.0} env-steps/s", r.items_per_second);
                reports.push(r);
            }
            println!("{}", serde_json::to_string_pretty(&reports)?);
            Ok(())
        }
        BenchCommand::Train { backends, batch, sizes, updates } => {
            if sizes.len() < 2 || sizes.contains(&0) || batch == 0 || updates == 0 {
                bail!("--sizes needs at least two positive sizes; --batch and --updates must be positive");
            }
            let ctx = context(adapter)?;
            let mut out = Vec::new();
            for b in backends {
                let choice = b.parse().with_context(|| format!("--backends {b}"))?;
                let backend = TrainBackend::resolve(choice, &ctx);
                let device = ctx.train_device(backend)?;
                let (secs, loss) = lift::qa::train_probe::time_updates(&device, &sizes, batch, 3, updates);
                eprintln!(
                    "{backend}: {:.1} ms per update ({:.1} updates/s), final loss {loss:.4}",
                    secs * 1e3,
                    1.0 / secs
                );
                out.push(serde_json::json!({
                    "bench": "train_probe", "backend": backend.to_string(), "adapter": ctx.summary.name,
                    "batch": batch, "sizes": sizes, "seconds_per_update": secs, "updates_per_second": 1.0 / secs,
                }));
            }
            println!("{}", serde_json::to_string_pretty(&out)?);
            Ok(())
        }
        BenchCommand::Learner { algo, task, preset, envs, iterations } => {
            use lift::qa::train_probe::host_learner_bench;
            let ctx = context(adapter)?;
            let (p, e) = (preset.as_deref(), envs);
            let r = match algo.as_str() {
                "ppo" => host_learner_bench::<lift::rl::ppo::Ppo>(&ctx, &task, p, e, iterations),
                "fasttd3" => host_learner_bench::<lift::rl::fasttd3::FastTd3>(&ctx, &task, p, e, iterations),
                other => anyhow::bail!("--algo {other}: expected ppo or fasttd3"),
            }
            .map_err(super::flagged)?;
            eprintln!(
                "{} on {} ({} envs): {:.0} env-steps/s, {:.1} updates/s, {:.0} s per 10⁶ env steps",
                r.algo,
                r.task,
                r.envs,
                r.env_steps_per_second,
                r.updates_per_second,
                r.seconds_per_million_env_steps
            );
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(())
        }
        BenchCommand::Sac {
            batch,
            nets,
            preset,
            task,
            backend,
            updates,
            warmup,
            plain,
            critic_layer_norm,
        } => {
            use lift::qa::train_probe::{Nets, SacBench, sac_bench};
            let nets = match nets {
                None => Nets::Default,
                Some(n) => n.parse().map_err(|e: String| anyhow::anyhow!("--nets {e}"))?,
            };
            let backend = backend.parse().with_context(|| format!("--backend {backend}"))?;
            let ctx = context(adapter)?;
            let bench =
                SacBench { task, preset, nets, batch, backend, updates, warmup, plain, critic_layer_norm };
            let r = sac_bench(&ctx, &bench).map_err(super::flagged)?;
            eprintln!(
                "{} ({}): {:.1} ms per SAC update ({:.2} updates/s), {:.3} GFLOP of products, {:.1} GFLOP/s, {:.0} dispatches per update",
                r.backend,
                r.ops,
                r.seconds_per_update * 1e3,
                r.updates_per_second,
                r.flops_per_update / 1e9,
                r.gflops_per_second,
                r.dispatches_per_update
            );
            if let (Some(s), Some(g)) = (r.products_alone_seconds, r.products_alone_gflops_per_second) {
                eprintln!(
                    "the update's products alone: {:.1} ms ({g:.1} GFLOP/s); the update runs at {:.0} % of that",
                    s * 1e3,
                    100.0 * s / r.seconds_per_update
                );
            }
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(())
        }
        BenchCommand::Datapath { task, envs, steps, host_only } => {
            if envs == 0 || steps == 0 {
                bail!("--envs and --steps must be positive");
            }
            let ctx = context(adapter)?;
            let config = lift::envs::TaskConfig::preset(&task).with_context(|| format!("--task {task}"))?;
            let rows = lift::qa::bench::data_path(&ctx, &config, envs, steps, !host_only)?;
            let mut out = Vec::new();
            for (path, secs) in rows {
                eprintln!(
                    "{path:>16}: {:.2} ms per env step ({:.0} env-steps/s)",
                    secs * 1e3,
                    envs as f64 / secs
                );
                out.push(serde_json::json!({ "bench": "data_path", "path": path, "task": task, "envs": envs,
                    "adapter": ctx.summary.name, "seconds_per_step": secs, "env_steps_per_second": envs as f64 / secs }));
            }
            println!("{}", serde_json::to_string_pretty(&out)?);
            Ok(())
        }
        BenchCommand::Wm { task, models, backends, batch, horizon, hidden, reps, warmup } => {
            if batch == 0 || horizon == 0 || reps == 0 || hidden.is_empty() || hidden.contains(&0) {
                bail!("--batch, --horizon, --reps and every --hidden width must be positive");
            }
            let config = lift::envs::TaskConfig::preset(&task).with_context(|| format!("--task {task}"))?;
            let model = lift::robot::RobotModel::load(&config.robot)?;
            let sim = lift::envs::VecEnv::default_sim(&config);
            let step = std::sync::Arc::new(
                lift::wm::RowStep::new(&config, &model, &sim).with_context(|| format!("--task {task}"))?,
            );
            let ctx = context(adapter)?;
            let mut out = Vec::new();
            for b in &backends {
                let backend =
                    TrainBackend::resolve(b.parse().with_context(|| format!("--backends {b}"))?, &ctx);
                let (device, spec) = lift::wm::StepSpec::for_backend(step.clone(), &ctx, backend)
                    .with_context(|| format!("--backends {b}"))?;
                // On the CPU backend both training paths, side by side: the fused host path
                // (the default) and burn's autodiff (`fused = false`).
                let paths: &[bool] = if backend == TrainBackend::Flex { &[true, false] } else { &[false] };
                for m in &models {
                    for &fused in paths {
                        let mut cfg = lift::wm::model::WmConfig {
                            model: m
                                .parse()
                                .map_err(anyhow::Error::msg)
                                .with_context(|| format!("--models {m}"))?,
                            batch,
                            horizon,
                            fused,
                            ..Default::default()
                        };
                        cfg.l2 = vec![5e-5; hidden.len() + 1];
                        cfg.hidden = hidden.clone();
                        let r = lift::qa::wm::bench(
                            spec.clone(),
                            cfg,
                            &backend.to_string(),
                            &device,
                            reps,
                            warmup,
                        )?;
                        eprintln!(
                            "{} on {backend} ({} path, {}): {:.1} ms per training step (best {:.1}), {:.0} dispatches per step, {:.0} predicted transitions/s",
                            r.model,
                            r.path,
                            ctx.summary.name,
                            r.step_s_median * 1e3,
                            r.step_s_best * 1e3,
                            r.dispatches_per_step,
                            r.predicted_per_s
                        );
                        out.push(
                            serde_json::json!({ "bench": "wm", "adapter": ctx.summary.name, "result": r }),
                        );
                    }
                }
            }
            println!("{}", serde_json::to_string_pretty(&out)?);
            Ok(())
        }
        BenchCommand::Replay { preset, task, capacity, reps } => {
            let (envs, train) = lift::rl::presets::preset(&preset).with_context(|| {
                format!("--preset {preset}: one of {}", lift::rl::presets::PRESETS.join(", "))
            })?;
            let config = lift::envs::TaskConfig::preset(&task).with_context(|| format!("--task {task}"))?;
            let model = lift::robot::RobotModel::load(&config.robot)?;
            let dims = config.dims_for(model.nu());
            let capacity = capacity.unwrap_or(train.replay_capacity);
            let batch = train.sac.batch;
            let mut n_steps = vec![1];
            if train.n_step > 1 {
                n_steps.push(train.n_step);
            }
            let mirror =
                train.mirror.then(|| lift::envs::mirror::Mirror::of_task(&config, &model)).transpose()?;
            let r = lift::qa::replay::replay(dims, envs, capacity, batch, &n_steps, reps, mirror.as_ref());
            if let Some(m) = r.mirror_s {
                eprintln!("mirror image of half a batch of {batch}: {:.3} ms", m * 1e3);
            }
            let per_step = |s: f64| r.insert_s + train.updates_per_step as f64 * s;
            for &(n, s) in &r.sample_s {
                eprintln!(
                    "{envs} envs, {} rows, batch {batch}, {n}-step returns: insert {:.3} ms, sample {:.3} ms; \
                     per batched step ({} samples): {:.2} ms",
                    r.capacity,
                    r.insert_s * 1e3,
                    s * 1e3,
                    train.updates_per_step,
                    per_step(s) * 1e3
                );
            }
            println!(
                "{}",
                serde_json::to_string_pretty(
                    &serde_json::json!({ "bench": "replay", "preset": preset, "task": task,
                    "updates_per_step": train.updates_per_step, "result": r })
                )?
            );
            Ok(())
        }
        BenchCommand::Env { task, envs, steps, reps } => env::bench(adapter, &task, &envs, steps, reps),
        BenchCommand::Soak { tasks, envs, steps, actions, seed } => {
            if envs == 0 || steps == 0 {
                bail!("--envs and --steps must be >= 1");
            }
            let modes = actions
                .iter()
                .map(|a| a.parse::<lift::qa::soak::SoakActions>().map_err(anyhow::Error::msg))
                .collect::<Result<Vec<_>>>()
                .context("--actions")?;
            let tasks: Vec<String> = if tasks.is_empty() {
                lift::envs::TASKS.iter().map(|t| t.to_string()).collect()
            } else {
                tasks
            };
            let configs = tasks
                .iter()
                .map(|t| lift::envs::TaskConfig::preset(t).with_context(|| format!("--tasks {t}")))
                .collect::<Result<Vec<_>>>()?;
            let ctx = context(adapter)?;
            let mut reports = Vec::new();
            for config in &configs {
                let sim = lift::envs::VecEnv::default_sim(config);
                for &mode in &modes {
                    let r = lift::qa::soak::soak(&ctx, config, &sim, envs, steps, mode, seed)
                        .with_context(|| format!("--tasks {}", config.name))?;
                    eprintln!(
                        "{} {:?}: {} env-steps in {:.0} s, {} episodes, {} flagged env-steps, {} non-finite values",
                        r.task,
                        r.actions,
                        r.env_steps,
                        r.seconds,
                        r.episodes,
                        r.flagged_env_steps,
                        r.nonfinite_values
                    );
                    reports.push(r);
                }
            }
            let total: u64 = reports.iter().map(|r| r.env_steps).sum();
            let nonfinite: u64 = reports.iter().map(|r| r.nonfinite_values).sum();
            println!(
                "{}",
                serde_json::to_string_pretty(
                    &serde_json::json!({ "bench": "soak", "adapter": ctx.summary.name,
                    "env_steps": total, "nonfinite_values": nonfinite, "runs": reports })
                )?
            );
            if nonfinite > 0 {
                bail!("soak: {nonfinite} non-finite values reached the rows a learner stores");
            }
            Ok(())
        }
        BenchCommand::Rollout { starts, horizon, hidden, reps, warmup, backend, target } => {
            let ctx = context(adapter)?;
            let backend = TrainBackend::resolve(backend.parse().context("--backend")?, &ctx);
            let device = ctx.train_device(backend)?;
            let flags = "--starts, --horizon, --hidden, --reps";
            let r = match target {
                None => {
                    lift::qa::rollout::bench_rollout(&ctx, &device, starts, horizon, &hidden, reps, warmup)
                        .context(flags)?
                }
                Some(name) => {
                    let lift::ft::target::Target::Humanoid(t) =
                        lift::ft::target::Target::load(&name).context("--target")?
                    else {
                        bail!(
                            "--target {name}: a pendulum target; the pendulum bench is the default (drop --target)"
                        );
                    };
                    let src = lift::envs::TaskConfig::preset(&t.base_task).context("--target")?;
                    let sim = lift::envs::VecEnv::default_sim(&src);
                    let (known, step) = lift::ft::humanoid::source_physics(&ctx, &src, &sim, backend)?;
                    lift::qa::rollout::bench_rollout_humanoid(
                        &ctx, &device, &t, known, step, starts, horizon, &hidden, reps, warmup,
                    )
                    .context(flags)?
                }
            };
            eprintln!(
                "rollout of {} starts × H {} on {backend} ({}): {:.1} ms, {:.0} imagined transitions/s",
                r.starts,
                r.horizon,
                ctx.summary.name,
                r.seconds_median * 1e3,
                r.rows_per_s
            );
            println!(
                "{}",
                serde_json::to_string_pretty(
                    &serde_json::json!({ "bench": "rollout", "adapter": ctx.summary.name, "backend": backend, "result": r })
                )?
            );
            Ok(())
        }
    }
}

fn fuzz(
    names: &[String],
    seconds: f64,
    execs: usize,
    seed: u64,
    out: &std::path::Path,
    list: bool,
) -> Result<()> {
    if !(seconds > 0.0 && seconds.is_finite()) {
        bail!("--seconds must be a positive number of seconds, got {seconds}");
    }
    if execs == 0 {
        bail!("--execs must be >= 1");
    }
    let scratch = out.join("scratch");
    let all = lift::qa::fuzz::targets(&scratch);
    if list {
        for t in &all {
            println!("{:<12} {} ({} seeds)", t.name, t.what, t.seeds.len());
        }
        return Ok(());
    }
    for n in names {
        if !all.iter().any(|t| t.name == n) {
            let known: Vec<&str> = all.iter().map(|t| t.name).collect();
            bail!("--targets: unknown target `{n}` (known: {})", known.join(", "));
        }
    }
    let chosen: Vec<_> =
        all.iter().filter(|t| names.is_empty() || names.iter().any(|n| n == t.name)).collect();
    let budget = lift::qa::fuzz::Budget { execs, seconds };
    let mut reports = Vec::new();
    for t in chosen {
        let r = lift::qa::fuzz::fuzz(t, budget, seed, &scratch);
        eprintln!(
            "{:<12} {:>8} execs in {:>5.1} s ({:>7.0}/s): {} accepted, {} rejected, {} findings, slowest {:.1} ms, peak {}",
            r.target,
            r.execs,
            r.seconds,
            r.execs as f64 / r.seconds.max(1e-9),
            r.accepted,
            r.rejected,
            r.findings,
            r.slowest_ms,
            r.peak_alloc_bytes
                .map_or("not counted".into(), |b| format!("{:.1} MiB", b as f64 / (1 << 20) as f64))
        );
        for f in &r.examples {
            eprintln!("  {:?}: {}", f.kind, f.message.lines().next().unwrap_or(""));
        }
        reports.push(r);
    }
    let findings: usize = reports.iter().map(|r| r.findings).sum();
    let saved = lift::qa::fuzz::save_findings(&reports, &out.join("findings")).context("--out")?;
    let execs: usize = reports.iter().map(|r| r.execs).sum();
    println!(
        "{}",
        serde_json::to_string_pretty(&serde_json::json!({ "bench": "fuzz", "seed": seed, "execs": execs,
            "findings": findings, "allocations_counted": lift::qa::fuzz::allocations_tracked(),
            "saved": saved, "targets": reports }))?
    );
    if findings > 0 {
        bail!("fuzz: {findings} findings (inputs under {})", out.join("findings").display());
    }
    Ok(())
}
