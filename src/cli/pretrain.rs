//! `lift pretrain`: SAC on a task with a preset from the paper's table, progress on stderr and
//! JSONL metrics in the run directory.

use std::io::Write;

use anyhow::{Context, Result, bail};
use clap::Args;

use lift::envs::pendulum::PendulumEnv;
use lift::envs::{BatchEnv, TaskConfig, VecEnv};
use lift::gpu::{TrainBackend, TrainBackendChoice};
use lift::rl::checkpoint;
use lift::rl::presets::{PRESETS, preset};
use lift::rl::train::{CheckpointPlan, Learner, Progress, evaluate, log_fields, train};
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
}

fn run_on<E: BatchEnv>(
    ctx: &lift::gpu::GpuContext,
    env: &mut E,
    eval_env: &mut E,
    args: &PretrainArgs,
    mut config: lift::rl::train::TrainConfig,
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
        "adapter": ctx.summary.name, "train": config });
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
    train(ctx, &mut learner, env, &config, start, log.as_mut(), Some(&plan), |p: &Progress| {
        let sps = p.env_steps as f64 / p.seconds.max(1e-9);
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
    })?;
    bar.finish();
    if let Some(mut l) = log {
        l.finish().with_context(|| format!("--log-transitions {}", l.dir.display()))?;
        eprintln!("transitions logged to {}", l.dir.display());
    }
    if let Some(e) = err {
        bail!("{}: {e}", metrics_path.display());
    }
    metrics.flush()?;
    let (ret, len) = evaluate(ctx, &learner, eval_env, args.seed + 1000, max_episode)?;
    let summary = serde_json::json!({ "eval_return": ret, "eval_episode_length": len,
        "env_steps": config.iterations * n, "updates": learner.sac.updates });
    eprintln!("evaluation (deterministic actions): mean return {ret:.2}, mean episode length {len:.1}");
    println!("{summary}");
    Ok(())
}

pub fn run(adapter: &str, args: PretrainArgs) -> Result<()> {
    let name = args.preset.clone().unwrap_or_else(|| args.task.clone());
    let Some((envs, config)) = preset(&name) else {
        bail!("--preset: unknown `{name}` (expected one of {})", PRESETS.join(", "));
    };
    let envs = args.envs.unwrap_or(envs);
    if envs == 0 || args.steps == 0 {
        bail!("--envs and --steps must be >= 1");
    }
    let ctx = context(adapter)?;
    if args.task == "pendulum" {
        let mut env = PendulumEnv::new(&ctx, envs)?;
        let mut eval_env = PendulumEnv::new(&ctx, 32)?;
        return run_on(&ctx, &mut env, &mut eval_env, &args, config, 200);
    }
    let task = TaskConfig::preset(&args.task)?;
    let len = task.episode_length as usize;
    let mut env = VecEnv::new(&ctx, task.clone(), envs)?;
    let mut eval_env = VecEnv::new(&ctx, task, envs.min(1024))?;
    run_on(&ctx, &mut env, &mut eval_env, &args, config, len)
}
