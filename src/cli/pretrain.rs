//! `lift pretrain`: SAC on a task with a preset from the paper's table, progress on stderr and
//! JSONL metrics in the run directory.

use std::io::Write;

use anyhow::{Context, Result, bail};
use clap::Args;

use lift::envs::pendulum::PendulumEnv;
use lift::envs::{BatchEnv, TaskConfig, VecEnv};
use lift::gpu::{TrainBackend, TrainBackendChoice};
use lift::rl::checkpoint;
use lift::rl::overrides::Overrides;
use lift::rl::presets::{PRESETS, for_task, preset};
use lift::rl::train::{CheckpointPlan, EvalPlan, EvalReport, Learner, Progress, evaluate, log_fields, train};
use lift::rl::translog::TransitionLog;

use super::context;

#[derive(Args, Debug, Clone)]
pub struct PretrainArgs {
    /// Task: pendulum, or a humanoid task (`lift env list`).
    #[arg(long)]
    task: String,
    /// Hyper-parameter preset (default: the task's own).
    #[arg(long)]
    preset: Option<String>,
    /// Environment steps (transitions) to collect.
    #[arg(long, default_value_t = 200_000)]
    steps: usize,
    /// Parallel envs (default: the preset's).
    #[arg(long)]
    envs: Option<usize>,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Run directory for metrics.jsonl and config.json.
    #[arg(long, default_value = "runs/pretrain")]
    out: std::path::PathBuf,
    /// Log every transition (privileged / world-model states, actions, rewards, done flags) as
    /// .npy chunks with a manifest.json in this directory, for world-model pretraining.
    #[arg(long)]
    log_transitions: Option<std::path::PathBuf>,
    /// Continue the run in this directory from its checkpoint (its config; --steps is the new
    /// total). A missing, corrupt or mismatched checkpoint is an error.
    #[arg(long)]
    resume: Option<std::path::PathBuf>,
    /// Checkpoint every this many batched env steps (and at the end) into --out/checkpoint.
    #[arg(long, default_value_t = 100)]
    checkpoint_every: usize,
    /// Training backend: auto (wgpu on a GPU, flex on the CPU adapter), wgpu, flex, ndarray.
    #[arg(long, default_value = "auto")]
    backend: String,
    /// TOML overrides of the preset: [train] (and [train.sac]), [task], envs (docs/rl.md).
    /// Flags given on the command line win over the file.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Evaluate (deterministic actions, one full episode per env) every this many batched env
    /// steps and at the end; 0: only at the end.
    #[arg(long, default_value_t = 50)]
    eval_every: usize,
    /// Envs of each evaluation.
    #[arg(long, default_value_t = 1024)]
    eval_envs: usize,
}

/// One line for an evaluation report.
pub fn eval_line(r: &EvalReport) -> String {
    let track = match (r.lin_vel_error, r.ang_vel_error) {
        (Some(l), Some(a)) => format!(", tracking error |v_xy| {l:.3} m/s, |ω_z| {a:.3} rad/s"),
        _ => String::new(),
    };
    format!(
        "evaluation over {} envs: return {:.2}, episode length {:.1}, terminated {:.0} %{track}",
        r.envs,
        r.mean_return,
        r.mean_length,
        100.0 * r.terminated_fraction
    )
}

#[allow(clippy::too_many_arguments)]
fn run_on<E: BatchEnv>(
    ctx: &lift::gpu::GpuContext,
    env: &mut E,
    eval_env: &mut E,
    args: &PretrainArgs,
    mut config: lift::rl::train::TrainConfig,
    task_json: serde_json::Value,
    max_episode: usize,
) -> Result<()> {
    let n = env.num_envs();
    let backend = TrainBackend::resolve(args.backend.parse::<TrainBackendChoice>()?, ctx);
    let device = ctx.train_device(backend)?;
    let (mut learner, start) = match &args.resume {
        Some(dir) => {
            let (l, st) = checkpoint::load(dir, env.dims(), &device)
                .with_context(|| format!("--resume {}", dir.display()))?;
            if st.task != args.task {
                bail!(
                    "--resume {}: the checkpoint is of task `{}`, not `{}`",
                    dir.display(),
                    st.task,
                    args.task
                );
            }
            let saved_envs = st.env_steps / st.iterations_done.max(1);
            if saved_envs != n {
                bail!(
                    "--resume {}: the checkpoint ran {saved_envs} envs, this run has {n} (--envs)",
                    dir.display()
                );
            }
            config = st.config.clone();
            eprintln!("resuming {} at {} env-steps ({} updates)", dir.display(), st.env_steps, l.sac.updates);
            (l, st.iterations_done)
        }
        None => {
            config.seed = args.seed;
            (Learner::new(config.sac.clone(), env.dims(), &device, config.normalize), 0)
        }
    };
    config.iterations = args.steps.div_ceil(n);
    if start >= config.iterations {
        bail!("--steps {}: the checkpoint is already at {} env-steps", args.steps, start * n);
    }
    // A resumed run continues in its own directory.
    let out = args.resume.clone().unwrap_or_else(|| args.out.clone());
    std::fs::create_dir_all(&out).with_context(|| format!("--out {}: cannot create", out.display()))?;
    let cfg_json = serde_json::json!({ "task": args.task, "envs": n, "backend": backend.to_string(),
        "adapter": ctx.summary.name, "train": config, "task_config": task_json,
        "eval_every": args.eval_every, "eval_envs": eval_env.num_envs() });
    super::write_atomic(&out.join("config.json"), serde_json::to_string_pretty(&cfg_json)?.as_bytes())?;
    let metrics_path = out.join("metrics.jsonl");
    // Appended to on resume, so the metrics of the whole run stay in one file.
    let mut metrics = std::io::BufWriter::new(
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&metrics_path)
            .with_context(|| format!("{}: cannot open", metrics_path.display()))?,
    );
    let bar = indicatif::ProgressBar::new(config.iterations as u64);
    bar.set_position(start as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").unwrap());
    let mut log = match &args.log_transitions {
        Some(dir) => Some(
            TransitionLog::create(dir, &log_fields(env), 65_536, cfg_json.clone())
                .with_context(|| format!("--log-transitions {}", dir.display()))?,
        ),
        None => None,
    };
    let mut err = None;
    let plan = CheckpointPlan { run_dir: &out, every: args.checkpoint_every, task: &args.task };
    let eval_seed = args.seed.wrapping_add(1000);
    let eval_plan =
        EvalPlan { env: &mut *eval_env, every: args.eval_every, max_steps: max_episode, seed: eval_seed };
    let mut last_eval: Option<EvalReport> = None;
    train(
        ctx,
        &mut learner,
        env,
        &config,
        start,
        log.as_mut(),
        Some(&plan),
        Some(eval_plan),
        |p: &Progress| {
            let sps = p.env_steps as f64 / p.seconds.max(1e-9);
            if let Some(r) = &p.eval {
                bar.println(format!("[{} env-steps] {}", p.env_steps, eval_line(r)));
                last_eval = Some(*r);
            }
            bar.set_position(p.iteration as u64 + 1);
            bar.set_message(format!(
            "env-steps {} ({sps:.0}/s), updates {} ({:.1}/s), return {}, α {:.4}, critic {:.4}, actor {:.3}",
            p.env_steps,
            p.updates,
            p.updates as f64 / p.seconds.max(1e-9),
            p.recent_return.map_or("-".into(), |r| format!("{r:.2}")),
            p.losses.alpha_value,
            p.losses.critic,
            p.losses.actor
        ));
            if let Err(e) = writeln!(metrics, "{}", serde_json::to_string(p).unwrap()) {
                err.get_or_insert(e);
            }
        },
    )?;
    bar.finish();
    if let Some(mut l) = log {
        l.finish().with_context(|| format!("--log-transitions {}", l.dir.display()))?;
        eprintln!("transitions logged to {}", l.dir.display());
    }
    if let Some(e) = err {
        bail!("{}: {e}", metrics_path.display());
    }
    metrics.flush()?;
    let report = match last_eval {
        Some(r) => r,
        None => {
            let r = evaluate(ctx, &learner, eval_env, eval_seed, max_episode)?;
            eprintln!("{}", eval_line(&r));
            r
        }
    };
    let summary = serde_json::json!({ "eval": report, "env_steps": config.iterations * n,
        "updates": learner.sac.updates });
    println!("{summary}");
    Ok(())
}

/// The preset (or `--preset`), the `--config` overrides and the flags, in that order.
fn settings(args: &PretrainArgs) -> Result<(usize, lift::rl::train::TrainConfig, Option<Overrides>)> {
    let name = args.preset.clone().unwrap_or_else(|| for_task(&args.task).to_string());
    let Some((envs, config)) = preset(&name) else {
        bail!("--preset: unknown `{name}` (expected one of {})", PRESETS.join(", "));
    };
    let overrides = args.config.as_deref().map(Overrides::load).transpose().map_err(anyhow::Error::msg)?;
    let config = match &overrides {
        Some(o) => o.apply("train", &config).map_err(anyhow::Error::msg)?,
        None => config,
    };
    let envs = args.envs.or(overrides.as_ref().and_then(|o| o.envs)).unwrap_or(envs);
    if envs == 0 || args.steps == 0 {
        bail!("--envs and --steps must be >= 1");
    }
    Ok((envs, config, overrides))
}

/// The task config of `name` with the `[task]` overrides applied (validated).
pub fn task_config(name: &str, overrides: Option<&Overrides>) -> Result<TaskConfig> {
    let task = TaskConfig::preset(name)?;
    let task = match overrides {
        Some(o) => o.apply("task", &task).map_err(anyhow::Error::msg)?,
        None => task,
    };
    task.validate()?;
    Ok(task)
}

pub fn run(adapter: &str, args: PretrainArgs) -> Result<()> {
    let (envs, config, overrides) = settings(&args)?;
    let ctx = context(adapter)?;
    if args.task == "pendulum" {
        if overrides.as_ref().is_some_and(|o| o.task.is_some()) {
            bail!("--config: the pendulum has no [task] settings");
        }
        let mut env = PendulumEnv::new(&ctx, envs)?;
        let mut eval_env = PendulumEnv::new(&ctx, 32)?;
        return run_on(&ctx, &mut env, &mut eval_env, &args, config, serde_json::Value::Null, 200);
    }
    let task = task_config(&args.task, overrides.as_ref())?;
    let len = task.episode_length as usize;
    let mut env = VecEnv::new(&ctx, task.clone(), envs)?;
    let mut eval_env = VecEnv::new(&ctx, task.clone(), args.eval_envs.max(1))?;
    run_on(&ctx, &mut env, &mut eval_env, &args, config, serde_json::to_value(&task)?, len)
}

#[derive(Args, Debug, Clone)]
pub struct EvalArgs {
    /// Run directory of `lift pretrain` (its checkpoint/ and config.json).
    #[arg(long)]
    run: std::path::PathBuf,
    /// Envs (one deterministic episode each).
    #[arg(long, default_value_t = 1024)]
    envs: usize,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Evaluate on another task with the same sizes (default: the run's own task and settings).
    #[arg(long)]
    task: Option<String>,
    /// Training backend for the networks (as pretrain's --backend).
    #[arg(long, default_value = "auto")]
    backend: String,
}

/// `lift eval`: the checkpoint's deterministic policy over `--envs` full episodes.
pub fn eval(adapter: &str, args: EvalArgs) -> Result<()> {
    if args.envs == 0 {
        bail!("--envs must be >= 1");
    }
    let st = checkpoint::read_state(&args.run).with_context(|| format!("--run {}", args.run.display()))?;
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(args.backend.parse::<TrainBackendChoice>()?, &ctx);
    let device = ctx.train_device(backend)?;
    let name = args.task.clone().unwrap_or_else(|| st.task.clone());
    let report = if name == "pendulum" {
        let mut env = PendulumEnv::new(&ctx, args.envs)?;
        let (learner, _) = checkpoint::load(&args.run, env.dims(), &device)
            .with_context(|| format!("--run {}", args.run.display()))?;
        evaluate(&ctx, &learner, &mut env, args.seed, 200)?
    } else {
        // The run's own task settings (with its --config overrides) unless --task names another.
        let cfg_path = args.run.join("config.json");
        let saved: Option<TaskConfig> = std::fs::read_to_string(&cfg_path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("task_config").cloned())
            .and_then(|v| serde_json::from_value(v).ok());
        let task = match saved {
            Some(t) if args.task.is_none() => t,
            _ => task_config(&name, None)?,
        };
        let len = task.episode_length as usize;
        let mut env = VecEnv::new(&ctx, task, args.envs)?;
        let (learner, _) = checkpoint::load(&args.run, env.dims(), &device)
            .with_context(|| format!("--run {}", args.run.display()))?;
        evaluate(&ctx, &learner, &mut env, args.seed, len)?
    };
    eprintln!("{}", eval_line(&report));
    println!(
        "{}",
        serde_json::json!({ "run": args.run, "task": name, "env_steps_trained": st.env_steps,
            "updates": st.updates, "eval": report })
    );
    Ok(())
}
