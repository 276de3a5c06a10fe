//! `lift pretrain`: SAC on a task with a preset from the paper's table, progress on stderr and
//! JSONL metrics in the run directory.

use anyhow::{Context, Result, bail};
use clap::Args;

use lift::envs::BatchEnv;
use lift::gpu::TrainBackend;
use lift::rl::host_run::{HostEvent, HostLearner, HostOpen, pretrain};
use lift::rl::lifecycle::{self, Event, Open, Options};
use lift::rl::{
    EvalReport, Overrides, RunDir, RunRequest, TransitionLog, checkpoint, evaluate_policy, log_fields,
    task_settings,
};

use super::context;

#[derive(Args, Debug, Clone)]
pub struct PretrainArgs {
    /// Task: pendulum, or a humanoid task (`lift env list`).
    #[arg(long, required_unless_present = "from_config")]
    task: Option<String>,
    /// Rerun a recorded run: every setting from its config.json (task, simulator, preset,
    /// overrides, envs, steps, seed, evaluation), into --out.
    #[arg(long, conflicts_with_all = ["task", "preset", "config", "resume", "envs", "seed", "eval_speed"])]
    from_config: Option<std::path::PathBuf>,
    /// Hyper-parameter preset (default: the task's own; with --algo ppo or fasttd3:
    /// playground, or pendulum for the pendulum).
    #[arg(long)]
    preset: Option<String>,
    /// Learner: sac (LIFT's pretraining, the default), ppo (as Brax and MuJoCo Playground train
    /// it; presets playground, cpu-ppo, pendulum; --eval-every and --checkpoint-every then count
    /// rollouts) or fasttd3 (presets playground, cpu-fasttd3, pendulum). A resumed run keeps its
    /// own.
    #[arg(long)]
    algo: Option<String>,
    /// Environment steps (transitions) to collect.
    #[arg(long, default_value_t = 200_000, value_parser = super::count)]
    steps: usize,
    /// Parallel envs (default: the preset's).
    #[arg(long, value_parser = super::envs)]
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
    /// Continue the run in this directory from its checkpoint (its config.json; --steps is the
    /// new total). A missing, corrupt or mismatched checkpoint or config is an error.
    #[arg(long)]
    resume: Option<std::path::PathBuf>,
    /// Keep the replay buffer, the training envs' state and the episode statistics in every
    /// checkpoint (chunked .npy files inside the atomic checkpoint), so that a run resumed from
    /// one is bitwise the uninterrupted run on the same adapter. Costs the replay's size on
    /// disk per checkpoint.
    #[arg(long)]
    checkpoint_replay: bool,
    /// Checkpoint every this many batched env steps (and at the end) into --out/checkpoint.
    #[arg(long, default_value_t = 100, value_parser = super::count_or_zero)]
    checkpoint_every: usize,
    /// Training backend: auto (wgpu on a GPU, flex on the CPU adapter), wgpu, flex.
    #[arg(long, default_value = "auto")]
    backend: String,
    /// TOML overrides of the preset: [train] (and [train.sac]), [task], [sim], envs (docs/rl.md).
    /// Flags given on the command line win over the file.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Evaluate (deterministic actions, one full episode per env) every this many batched env
    /// steps and at the end; 0: only at the end.
    #[arg(long, default_value_t = 50, value_parser = super::count_or_zero)]
    eval_every: usize,
    /// Envs of each evaluation (default: 32 for the pendulum, 1024 for the humanoid tasks).
    #[arg(long, value_parser = super::envs)]
    eval_envs: Option<usize>,
    /// Also evaluate at each evaluation with the command fixed at (V, 0, 0) m/s (humanoid
    /// tasks; the forward speed the policy walks at when asked for V, `eval_fixed` in the
    /// metrics).
    #[arg(long)]
    eval_speed: Option<f64>,
    /// Do not write TensorBoard event files beside metrics.jsonl (they are written by default:
    /// `tensorboard --logdir RUN`).
    #[arg(long)]
    no_tensorboard: bool,
}

/// One line for an evaluation report.
pub fn eval_line(r: &EvalReport) -> String {
    let track = match (r.lin_vel_error, r.ang_vel_error) {
        (Some(l), Some(a)) => format!(
            ", tracking error |v_xy| {l:.3} m/s, |ω_z| {a:.3} rad/s, forward speed {:.3} m/s",
            r.mean_forward_speed.unwrap_or(f64::NAN)
        ),
        _ => String::new(),
    };
    // Copies of one episode are not separate episodes: say how many starts there were.
    let starts = match r.distinct_starts {
        d if d > 0 && d < r.envs => format!(" ({d} distinct start{})", if d == 1 { "" } else { "s" }),
        _ => String::new(),
    };
    format!(
        "evaluation over {} envs{starts}: return {:.2}, episode length {:.1}, terminated {:.0} %{track}",
        r.envs,
        r.mean_return,
        r.mean_length,
        100.0 * r.terminated_fraction
    )
}

pub fn run(adapter: &str, args: PretrainArgs) -> Result<()> {
    if args.envs == Some(0) || args.steps == 0 || args.eval_envs == Some(0) {
        bail!("--envs, --eval-envs and --steps must be >= 1");
    }
    // A resumed run keeps the learner it was made with (a directory that is not a run falls to
    // SAC's resume, which says what is wrong with it).
    let algo = match (&args.resume, args.algo.as_deref()) {
        (Some(dir), asked) => {
            let own = lift::rl::algo_of(dir).unwrap_or_else(|_| "sac".into());
            if let Some(a) = asked.filter(|a| *a != own) {
                bail!("--algo {a}: --resume {} is a `{own}` run", dir.display());
            }
            own
        }
        (None, asked) => asked.unwrap_or("sac").to_string(),
    };
    match algo.as_str() {
        "sac" => {}
        "ppo" => return run_host::<lift::rl::ppo::Ppo>(adapter, args),
        "fasttd3" => return run_host::<lift::rl::fasttd3::FastTd3>(adapter, args),
        other => bail!("--algo {other}: expected sac, ppo or fasttd3"),
    }
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(args.backend.parse().with_context(|| "--backend")?, &ctx);
    let overrides = args.config.as_deref().map(Overrides::load).transpose().context("--config")?;
    let open = if let Some(from) = &args.from_config {
        Open::Rerun { out: &args.out, from }
    } else {
        let task = args.task.as_deref().context("--task: required")?;
        match &args.resume {
            Some(dir) => {
                resume_keeps_its_settings(&args, dir)?;
                Open::Resume { dir, task, envs: args.envs, steps: args.steps }
            }
            None => {
                let request = RunRequest {
                    task,
                    preset: args.preset.as_deref(),
                    overrides: overrides.as_ref(),
                    envs: args.envs,
                    steps: args.steps,
                    seed: args.seed,
                    eval_every: args.eval_every,
                    eval_envs: args.eval_envs,
                };
                Open::New { out: &args.out, request, eval_speed: args.eval_speed }
            }
        }
    };
    let options = Options {
        log_transitions: args.log_transitions.as_deref(),
        checkpoint_every: args.checkpoint_every,
        checkpoint_replay: args.checkpoint_replay,
        tensorboard: !args.no_tensorboard,
    };
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").unwrap());
    let mut show = |e: Event<'_>| match e {
        Event::Notice(text) => bar.suspend(|| eprintln!("{text}")),
        Event::Start { start, iterations } => {
            bar.set_length(iterations as u64);
            bar.set_position(start as u64);
        }
        Event::Step(p) => {
            let sps = p.env_steps as f64 / p.seconds.max(1e-9);
            if let Some(r) = &p.eval {
                bar.println(format!("[{} env-steps] {}", p.env_steps, eval_line(r)));
            }
            if let Some(r) = &p.eval_fixed {
                bar.println(format!("[{} env-steps] fixed command: {}", p.env_steps, eval_line(r)));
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
        }
        Event::FinalEval(r) => bar.suspend(|| eprintln!("{}", eval_line(r))),
    };
    let summary = lifecycle::pretrain(&ctx, backend, open, &options, &mut show).map_err(super::flagged);
    bar.finish();
    println!("{}", serde_json::to_string(&summary?)?);
    Ok(())
}

/// A resumed run keeps its own settings: the flags that would change them are refused.
fn resume_keeps_its_settings(args: &PretrainArgs, dir: &std::path::Path) -> Result<()> {
    if args.config.is_some() || args.preset.is_some() || args.eval_speed.is_some() {
        bail!(
            "--resume {}: a resumed run keeps its own settings (config.json); drop --config, --preset and --eval-speed",
            dir.display()
        );
    }
    Ok(())
}

/// `lift pretrain --algo ppo|fasttd3`: the run's lifecycle is `rl::host_run`'s.
fn run_host<L: HostLearner>(adapter: &str, args: PretrainArgs) -> Result<()> {
    let algo = L::ALGO;
    if args.from_config.is_some() {
        bail!("--from-config: reruns SAC runs; start a {algo} run again with its --preset and --config");
    }
    if args.log_transitions.is_some() {
        bail!(
            "--log-transitions: a {algo} run logs no transitions (the world model learns from SAC runs' logs)"
        );
    }
    if args.checkpoint_replay {
        bail!(
            "--checkpoint-replay: {algo} checkpoints keep no transitions (a resumed run starts fresh episodes)"
        );
    }
    if !matches!(args.backend.as_str(), "auto" | "flex") {
        bail!("--backend {}: {algo} trains on the host's fused operations (auto or flex)", args.backend);
    }
    let overrides = args.config.as_deref().map(Overrides::load).transpose().context("--config")?;
    let task = args.task.as_deref().context("--task: required")?;
    let open = match &args.resume {
        Some(dir) => {
            resume_keeps_its_settings(&args, dir)?;
            HostOpen::Resume { dir, task, envs: args.envs, steps: args.steps }
        }
        None => HostOpen::New {
            out: &args.out,
            request: RunRequest {
                task,
                preset: args.preset.as_deref(),
                overrides: overrides.as_ref(),
                envs: args.envs,
                steps: args.steps,
                seed: args.seed,
                eval_every: args.eval_every,
                eval_envs: args.eval_envs,
            },
            eval_speed: args.eval_speed,
        },
    };
    let ctx = context(adapter)?;
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").unwrap());
    let mut show = |e: HostEvent<'_, L::Progress>| match e {
        HostEvent::Notice(text) => bar.suspend(|| eprintln!("{text}")),
        HostEvent::Start { start, iterations } => {
            bar.set_length(iterations as u64);
            bar.set_position(start as u64);
        }
        HostEvent::Step(p) => {
            let v = serde_json::to_value(p).unwrap_or_default();
            let steps = v["env_steps"].as_u64().unwrap_or(0);
            for (key, label) in [("eval", ""), ("eval_fixed", "fixed command: ")] {
                if let Ok(r) = serde_json::from_value::<EvalReport>(v[key].clone()) {
                    bar.println(format!("[{steps} env-steps] {label}{}", eval_line(&r)));
                }
            }
            bar.set_position(v["iteration"].as_u64().unwrap_or(0) + 1);
            let losses: Vec<String> = v["losses"]
                .as_object()
                .map(|m| {
                    m.iter().map(|(k, x)| format!("{k} {:.4}", x.as_f64().unwrap_or(f64::NAN))).collect()
                })
                .unwrap_or_default();
            bar.set_message(format!(
                "env-steps {steps} ({:.0}/s), updates {}, return {}, {}",
                steps as f64 / v["seconds"].as_f64().unwrap_or(0.0).max(1e-9),
                v["updates"],
                v["recent_return"].as_f64().map_or("-".into(), |r| format!("{r:.2}")),
                losses.join(", ")
            ));
        }
        HostEvent::FinalEval(r) => bar.suspend(|| eprintln!("{}", eval_line(r))),
    };
    let summary = pretrain::<L>(&ctx, open, args.checkpoint_every, !args.no_tensorboard, &mut show)
        .map_err(super::flagged);
    bar.finish();
    println!("{}", serde_json::to_string(&summary?)?);
    Ok(())
}

#[derive(Args, Debug, Clone)]
pub struct EvalArgs {
    /// Run directory of `lift pretrain` (its checkpoint/ and config.json) or of `lift finetune`
    /// (its last epoch's policy).
    #[arg(long)]
    run: std::path::PathBuf,
    /// Envs (one deterministic episode each).
    #[arg(long, default_value_t = 1024, value_parser = super::envs)]
    envs: usize,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    #[command(flatten)]
    place: PolicyPlace,
}

/// Where a run's policy acts and on which backend (`lift eval`, `lift collect`).
#[derive(Args, Debug, Clone)]
pub struct PolicyPlace {
    /// Act in another task with the same sizes (default: the run's own task and settings).
    #[arg(long)]
    task: Option<String>,
    /// Act in a finetuning target instead (a shipped name such as `t1-sim-to-sim`, or a target
    /// TOML file), from its evaluation envs' reset spread (`[eval]`; a target's own episodes may
    /// all start from one state): the gap a target opens, before any finetuning.
    #[arg(long, conflicts_with = "task")]
    target: Option<String>,
    /// A fixed forward command (m/s): the target's (default: the target file's), or, without
    /// --target, every episode of the run's task (or --task) commanded (V, 0, 0).
    #[arg(long)]
    speed: Option<f64>,
    /// Training backend for the networks (as pretrain's --backend).
    #[arg(long, default_value = "auto")]
    backend: String,
}

/// Where a run's policy acts (`lift eval`, `lift collect`): the task (None: the pendulum) and
/// simulator settings from its own config, `--task`, or a finetuning target `--target` (the
/// task of its evaluation envs, `HumanoidTarget::evaluation_task`), with `--speed`, and the
/// pendulum's physics.
/// What `policy_settings` needs of the run whose policy acts.
struct Saved<'a> {
    task: &'a str,
    task_config: Option<&'a lift::envs::TaskConfig>,
    sim: &'a lift::sim::SimConfig,
}

fn policy_settings(
    saved: &Saved<'_>,
    run: &std::path::Path,
    place: &PolicyPlace,
) -> Result<(Option<lift::envs::TaskConfig>, lift::sim::SimConfig, lift::envs::pendulum::PendulumPhysics)> {
    let (task, target, speed) = (place.task.as_deref(), place.target.as_deref(), place.speed);
    let name = task.map(str::to_string).unwrap_or_else(|| saved.task.to_string());
    let mut pendulum = lift::envs::pendulum::PendulumPhysics::default();
    let (task, sim) = match target {
        Some(t) => match target_for(t, speed, saved.task, run)? {
            lift::ft::target::Target::Humanoid(h) => (Some(h.evaluation_task()), h.sim),
            lift::ft::target::Target::Pendulum(p) => {
                pendulum = p.pendulum;
                (None, saved.sim.clone())
            }
        },
        None if name == saved.task => (saved.task_config.cloned(), saved.sim.clone()),
        None => task_settings(&name, None).with_context(|| format!("--task {name}"))?,
    };
    let task = match (task, speed, target) {
        (Some(t), Some(v), None) => {
            Some(t.with_forward_command(v).map_err(anyhow::Error::msg).context("--speed")?)
        }
        (None, Some(_), None) => bail!("--speed: the pendulum has no velocity command"),
        (t, _, _) => t,
    };
    Ok((task, sim, pendulum))
}

/// The finetuning target `--target t` at `--speed`, for the policy of `run` (a `policy_task`
/// run): a target that finetunes another task's policies is refused (`lift eval`, `lift collect`,
/// `lift render`).
pub(super) fn target_for(
    t: &str,
    speed: Option<f64>,
    policy_task: &str,
    run: &std::path::Path,
) -> Result<lift::ft::target::Target> {
    let target = lift::ft::target::Target::load(t).context("--target")?;
    if target.policy_task() != policy_task {
        bail!(
            "--target {t}: finetunes `{}` policies; --run {} is a `{policy_task}` run",
            target.policy_task(),
            run.display()
        );
    }
    target.with_speed(speed).map_err(super::flagged)
}

/// `lift eval`: the checkpoint's deterministic policy over `--envs` full episodes, on the run's
/// own task and simulator settings (its config.json) or on `--task`'s defaults.
pub fn eval(adapter: &str, args: EvalArgs) -> Result<()> {
    if args.envs == 0 {
        bail!("--envs must be >= 1");
    }
    let at = || format!("--run {}", args.run.display());
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(args.place.backend.parse().with_context(|| "--backend")?, &ctx);
    let device = ctx.train_device(backend)?;
    let (mut policy, info) = lift::rl::load_policy(&args.run, &device).with_context(at)?;
    let name = args.place.task.clone().unwrap_or_else(|| info.task.clone());
    let saved = Saved { task: &info.task, task_config: info.task_config.as_ref(), sim: &info.sim };
    let (task, sim, pendulum) = policy_settings(&saved, &args.run, &args.place)?;
    let envs = || format!("--envs {}", args.envs);
    let steps = lift::envs::episode_steps(task.as_ref());
    let mut env = lift::envs::boxed(&ctx, task, sim, &pendulum, args.envs).with_context(envs)?;
    if env.dims() != policy.dims() {
        bail!(
            "--run {}: its policy's (obs, privileged, action) sizes {} differ from `{name}`'s {}",
            args.run.display(),
            policy.dims(),
            env.dims()
        );
    }
    let report = evaluate_policy(&ctx, &mut |o| policy.act(o), &mut env, args.seed, steps)?;
    eprintln!("{}", eval_line(&report));
    println!(
        "{}",
        serde_json::json!({ "run": args.run, "algo": info.algo, "task": name, "target": args.place.target, "speed": args.place.speed, "env_steps_trained": info.env_steps,
            "updates": info.updates, "eval": report })
    );
    Ok(())
}

#[derive(Args, Debug, Clone)]
pub struct CollectArgs {
    /// Run directory of `lift pretrain` (or `lift finetune`) whose policy acts.
    #[arg(long)]
    run: std::path::PathBuf,
    /// Transition log to create (the `--log-transitions` format, for `lift wm train --data` and
    /// `lift wm eval --data`); an existing log there is an error.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Transitions to log, all envs together (rounded up to whole batched steps).
    #[arg(long, default_value_t = 100_000, value_parser = super::count)]
    steps: usize,
    #[arg(long, default_value_t = 256, value_parser = super::envs)]
    envs: usize,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Act with the policy's mean (what LIFT executes in a target); default: actions sampled
    /// from the stochastic actor (what pretraining collected).
    #[arg(long)]
    deterministic: bool,
    #[command(flatten)]
    place: PolicyPlace,
}

/// `lift collect`: a logging run of a pretrained policy (no learning): `--steps` transitions of
/// `--envs` envs into a transition log, with the stochastic actor or (`--deterministic`) its mean.
pub fn collect(adapter: &str, args: CollectArgs) -> Result<()> {
    let at = || format!("--run {}", args.run.display());
    lift::rl::require_sac(&args.run, "a logging run").with_context(at)?;
    let home = lift::rl::saved::policy_home(&args.run).with_context(at)?;
    let (_, saved) = RunDir::open(&home).with_context(at)?;
    let place = Saved { task: &saved.task, task_config: saved.task_config.as_ref(), sim: &saved.sim };
    let (task, sim, pendulum) = policy_settings(&place, &args.run, &args.place)?;
    let out = || format!("--out {}", args.out.display());
    if args.out.join("manifest.json").exists() {
        bail!(
            "--out {}: holds a transition log already (manifest.json); choose another directory",
            args.out.display()
        );
    }
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(args.place.backend.parse().with_context(|| "--backend")?, &ctx);
    let device = ctx.train_device(backend)?;
    let envs = || format!("--envs {}", args.envs);
    let steps = args.steps.div_ceil(args.envs);
    let stochastic = !args.deterministic;
    // The manifest's `meta` is the run config the rows were made under (the task and simulator
    // settings acted in, the env count), as `lift pretrain --log-transitions` writes it, so that
    // `lift wm train` takes its known physics from the same settings; what the logging run was
    // goes beside it in collect.json.
    let mut logged = saved.clone();
    (logged.task_config, logged.sim, logged.envs) = (task.clone(), sim.clone(), args.envs);
    if let Some(t) = &task {
        logged.task = t.name.clone();
    }
    let meta = serde_json::to_value(&logged)?;
    let mut env = lift::envs::boxed(&ctx, task, sim, &pendulum, args.envs).with_context(envs)?;
    let (learner, _) = checkpoint::load(&home, env.dims(), &device).with_context(at)?;
    let mut log = TransitionLog::create(&args.out, &log_fields(&env), 65_536, meta).with_context(out)?;
    let report = lift::rl::collect(&ctx, &learner, &mut env, steps, args.seed, stochastic, &mut log)?;
    log.finish().with_context(out)?;
    let log_dir = log.dir.clone();
    let record = serde_json::json!({ "run": args.run, "task": logged.task, "target": args.place.target,
        "speed": args.place.speed, "stochastic": stochastic, "seed": args.seed, "collect": report });
    super::write_atomic(&log_dir.join("collect.json"), serde_json::to_string_pretty(&record)?.as_bytes())?;
    eprintln!(
        "{} transitions ({} envs × {} steps, {} actions) in {}: {} episodes ended, mean return {:.2}, \
         length {:.1}, terminated {:.0} %",
        report.transitions,
        report.envs,
        report.steps,
        if stochastic { "stochastic" } else { "deterministic" },
        log_dir.display(),
        report.episodes,
        report.mean_return,
        report.mean_length,
        100.0 * report.terminated_fraction
    );
    println!("{}", serde_json::json!({ "run": args.run, "out": log_dir, "collect": report }));
    Ok(())
}
