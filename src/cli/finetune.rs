//! `lift finetune`: a pretrained policy and world model adapted to a target (Algorithm 1, or a
//! baseline), one epoch at a time, with metrics, a checkpoint per epoch and resume
//! (docs/finetune.md).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::Args;

use lift::envs::pendulum::{PendulumEnv, PendulumPhysics};
use lift::envs::{BatchEnv, TaskConfig, VecEnv};
use lift::ft::bridge::{self, Bridge};
use lift::ft::buffer::RowDims;
use lift::ft::collect::{Collector, EnvCollector};
use lift::ft::humanoid::HumanoidImagine;
use lift::ft::pendulum::{PendulumImagine, PendulumTarget, check_finetune_config, known_physics};
use lift::ft::target::{HumanoidTarget, Target};
use lift::ft::{FinetuneConfig, Finetuner, Imagine, Method, Resume, store};
use lift::gpu::TrainBackend;
use lift::logs::{MetricsLog, MetricsSpec};
use lift::rl::{Learner, Overrides, RunConfig, checkpoint};
use lift::sim::SimConfig;
use lift::wm::model::{ModelKind, WmConfig};
use lift::wm::{KnownModel, RowStep};

use super::{context, write_atomic};

#[derive(Args, Debug)]
pub struct FinetuneArgs {
    /// Run directory of `lift pretrain` (its checkpoint: actor, critics, optimizer moments,
    /// normalizer). Not read by --method ssrl beyond its network sizes.
    #[arg(long)]
    policy: Option<PathBuf>,
    /// Run directory of `lift wm train` (physics model for lift, ensemble for mbpo), or `none`
    /// for a fresh model (the "no WM pretraining" ablation). Not used by --method sac.
    #[arg(long)]
    wm: Option<String>,
    /// Target: a shipped name (`pendulum-heavy`) or a target TOML file.
    #[arg(long)]
    target: Option<String>,
    /// Commanded forward speed of a humanoid target (m/s; the paper's are 0.6, 1.0 and 1.5;
    /// default: the target file's `speed`).
    #[arg(long)]
    speed: Option<f64>,
    /// lift, sac, mbpo or ssrl.
    #[arg(long, default_value = "lift")]
    method: String,
    #[arg(long)]
    seed: Option<u64>,
    /// Epochs to run in total (default: the config's).
    #[arg(long, value_parser = super::count)]
    epochs: Option<usize>,
    /// TOML file with a [finetune] table (`ft::FinetuneConfig` fields) and a [wm] table for a
    /// fresh model.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run directory (created; an existing run is never overwritten).
    #[arg(long, default_value = "runs/finetune")]
    out: PathBuf,
    /// Continue the run in this directory from its last completed epoch.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Do not write TensorBoard event files beside metrics.jsonl (written by default).
    #[arg(long)]
    no_tensorboard: bool,
    /// Collect from a robot through this bridge directory instead of the simulated target
    /// (docs/finetune.md, "Bridge protocol"); evaluation stays on the simulated target.
    #[arg(long)]
    bridge: Option<PathBuf>,
    /// Seconds to wait for the robot's transitions before giving up.
    #[arg(long, default_value_t = 600.0, value_parser = super::seconds)]
    bridge_timeout: f64,
    /// Training backend: auto (wgpu on a GPU, flex on the CPU adapter), wgpu or flex.
    #[arg(long, default_value = "auto")]
    backend: String,
}

/// `lift bridge robot`: the robot side of the bridge, played by the simulated target.
#[derive(Args, Debug)]
pub struct RobotArgs {
    /// The bridge directory `lift finetune --bridge` uses.
    #[arg(long)]
    dir: PathBuf,
    /// Target the simulated robot is (a shipped name or a target TOML file).
    #[arg(long)]
    target: String,
    /// Commanded forward speed of a humanoid target (m/s; default: the target file's `speed`).
    #[arg(long)]
    speed: Option<f64>,
    /// Transitions per batch.
    #[arg(long, default_value_t = 200, value_parser = super::envs)]
    rows: usize,
    /// Batches to write before stopping.
    #[arg(long, value_parser = super::count)]
    batches: usize,
    /// Seconds to wait for the first policy.
    #[arg(long, default_value_t = 600.0, value_parser = super::seconds)]
    timeout: f64,
    #[arg(long, default_value_t = 0)]
    seed: u32,
}

/// The target of a run as recorded in its config.json.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
enum RunTarget {
    Pendulum(PendulumTarget),
    Humanoid(HumanoidTarget),
}

impl RunTarget {
    fn name(&self) -> &str {
        match self {
            Self::Pendulum(t) => &t.name,
            Self::Humanoid(t) => &t.name,
        }
    }
}

/// config.json of a finetuning run: everything needed to continue it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct FtRunConfig {
    task: String,
    method: Method,
    policy: Option<PathBuf>,
    wm: Option<String>,
    target: RunTarget,
    /// The source task's settings and simulator (a humanoid policy's pretraining run): the
    /// world model's known physics.
    #[serde(default)]
    source: Option<(TaskConfig, SimConfig)>,
    finetune: FinetuneConfig,
    wm_config: WmConfig,
    #[serde(default)]
    bridge: Option<PathBuf>,
    #[serde(default)]
    bridge_timeout_s: f64,
    backend: TrainBackend,
    adapter: String,
    lift_version: String,
}

/// The task a pretraining run trained (its checkpoint's record).
fn policy_task(dir: &Path) -> Result<(String, lift::rl::CheckpointState)> {
    let st = checkpoint::read_state(dir).with_context(|| format!("--policy {}", dir.display()))?;
    Ok((st.task.clone(), st))
}

fn new_run(args: &FinetuneArgs, backend: TrainBackend, adapter: &str) -> Result<FtRunConfig> {
    let method: Method = args.method.parse().map_err(anyhow::Error::msg).context("--method")?;
    let target_name = args.target.as_deref().context("--target: required (a shipped name or a TOML file)")?;
    let policy = args.policy.clone().context("--policy: required (a `lift pretrain` run directory)")?;
    let (task, _) = policy_task(&policy)?;
    let (target, mut finetune, mut wm_config, source) = match Target::load(target_name).context("--target")? {
        Target::Pendulum(t) => {
            if task != "pendulum" {
                bail!(
                    "--policy {}: a `{task}` policy; target `{}` finetunes `pendulum` policies",
                    policy.display(),
                    t.name
                );
            }
            if args.speed.is_some() {
                bail!("--speed: the pendulum target has no velocity command");
            }
            (RunTarget::Pendulum(t), check_finetune_config(), lift::ft::pendulum::check_wm_config(), None)
        }
        Target::Humanoid(mut t) => {
            if task != t.base_task {
                bail!(
                    "--policy {}: a `{task}` policy; target `{}` finetunes `{}` policies",
                    policy.display(),
                    t.name,
                    t.base_task
                );
            }
            if let Some(v) = args.speed {
                t = t.with_speed(v).context("--speed")?;
            }
            let source = source_settings(&policy, &task)?;
            (RunTarget::Humanoid(t), FinetuneConfig::default(), WmConfig::default(), Some(source))
        }
    };
    if let Some(path) = &args.config {
        let o = Overrides::load(path).context("--config")?;
        finetune = o.apply("finetune", &finetune).context("--config")?;
        wm_config = o.apply("wm", &wm_config).context("--config")?;
    }
    if let Some(s) = args.seed {
        finetune.seed = s;
    }
    if let Some(e) = args.epochs {
        finetune.epochs = e;
    }
    finetune.validate().context("--config, --epochs")?;
    let wm = match method {
        Method::Sac => {
            if args.wm.as_deref().is_some_and(|w| w != "none") {
                bail!("--wm: --method sac finetunes without a world model; drop --wm");
            }
            None
        }
        Method::Ssrl => {
            if args.wm.as_deref().is_some_and(|w| w != "none") {
                bail!("--wm: --method ssrl starts from scratch (no pretrained model); use --wm none");
            }
            Some("none".to_string())
        }
        Method::Lift | Method::Mbpo => {
            Some(args.wm.clone().context("--wm: required (a `lift wm train` run directory, or none)")?)
        }
    };
    wm_config.model = if method == Method::Mbpo { ModelKind::Ensemble } else { ModelKind::Physics };
    Ok(FtRunConfig {
        task,
        method,
        policy: Some(policy),
        wm,
        target,
        source,
        finetune,
        wm_config,
        bridge: args.bridge.clone(),
        bridge_timeout_s: args.bridge_timeout,
        backend,
        adapter: adapter.into(),
        lift_version: env!("CARGO_PKG_VERSION").into(),
    })
}

/// The source task's settings of a humanoid policy: its pretraining run's record
/// (`config.json`), or the preset's.
fn source_settings(policy: &Path, task: &str) -> Result<(TaskConfig, SimConfig)> {
    let path = policy.join("config.json");
    if let Ok(text) = std::fs::read_to_string(&path) {
        let rc: RunConfig = serde_json::from_str(&text)
            .with_context(|| format!("--policy {}: not a `lift pretrain` run config", path.display()))?;
        if let Some(t) = rc.task_config {
            return Ok((t, rc.sim));
        }
    }
    let t = TaskConfig::preset(task).with_context(|| format!("--policy {}", policy.display()))?;
    let sim = VecEnv::default_sim(&t);
    Ok((t, sim))
}

/// The world model's known physics of a run: the pendulum's, or the source task's row step
/// (with the device kernels on the wgpu backend).
fn known_of(rc: &FtRunConfig, ctx: &lift::gpu::GpuContext) -> Result<(KnownModel, Option<Arc<RowStep>>)> {
    match &rc.source {
        None => Ok((KnownModel::from(known_physics(&PendulumPhysics::default())?), None)),
        Some((task, sim)) => {
            let (known, step) = lift::ft::humanoid::source_physics(ctx, task, sim, rc.backend)
                .with_context(|| format!("task `{}`", task.name))?;
            Ok((known, Some(step)))
        }
    }
}

/// The world model a new run starts from: a pretrained run's, or a fresh one.
fn start_model(
    rc: &FtRunConfig,
    known: &KnownModel,
    device: &burn::tensor::Device,
) -> Result<Option<lift::wm::model::WorldModel>> {
    let Some(wm) = &rc.wm else { return Ok(None) };
    if wm == "none" {
        let dims = known.dims();
        let spec = (rc.wm_config.model == ModelKind::Physics).then(|| known.clone());
        return Ok(Some(lift::ft::fresh_model(device, &rc.wm_config, dims, spec)?));
    }
    let dir = Path::new(wm);
    let at = || format!("--wm {}", dir.display());
    let st = lift::wm::checkpoint::read_state(dir).with_context(at)?;
    if st.task != rc.task {
        bail!("--wm {}: a world model of `{}`, the policy's task is `{}`", dir.display(), st.task, rc.task);
    }
    let want = rc.wm_config.model;
    if st.config.model != want {
        bail!(
            "--wm {}: a {:?} model; --method {:?} needs a {want:?} model",
            dir.display(),
            st.config.model,
            rc.method
        );
    }
    let spec = (want == ModelKind::Physics).then(|| known.clone());
    let (model, _) = lift::wm::checkpoint::load(dir, spec, device).with_context(at)?;
    Ok(Some(model))
}

pub fn run(adapter: &str, args: FinetuneArgs) -> Result<()> {
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(args.backend.parse().with_context(|| "--backend")?, &ctx);
    let device = ctx.train_device(backend)?;
    let (out, rc, resumed) = match &args.resume {
        Some(dir) => {
            if args.policy.is_some() || args.wm.is_some() || args.target.is_some() || args.config.is_some() {
                bail!(
                    "--resume {}: a resumed run keeps its settings; drop --policy, --wm, --target and --config",
                    dir.display()
                );
            }
            let path = dir.join("config.json");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("--resume {}: cannot read", path.display()))?;
            let mut rc: FtRunConfig = serde_json::from_str(&text)
                .with_context(|| format!("--resume {}: not a finetuning run config", path.display()))?;
            if let Some(e) = args.epochs {
                rc.finetune.epochs = e;
            }
            (dir.clone(), rc, true)
        }
        None => {
            let rc = new_run(&args, backend, &ctx.summary.name)?;
            if args.out.join("config.json").exists() {
                bail!(
                    "--out {}: holds a run already (config.json); choose another directory or --resume it",
                    args.out.display()
                );
            }
            (args.out.clone(), rc, false)
        }
    };
    let (known, step) = known_of(&rc, &ctx)?;
    let (dims, wm_dim) = match &rc.target {
        RunTarget::Pendulum(t) => {
            let env = PendulumEnv::with_physics(&ctx, 1, &t.pendulum)?;
            (env.dims(), env.wm_dim())
        }
        RunTarget::Humanoid(t) => {
            let env = VecEnv::with_sim(&ctx, t.task.clone(), t.sim.clone(), 1)?;
            (env.dims(), env.wm_dim())
        }
    };
    let mut consumed = Vec::new();
    if resumed
        && lift::io::recover_dir(&out.join("checkpoint.tmp"), &store::checkpoint_dir(&out))
            .map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))
            .with_context(|| format!("--resume {}", out.display()))?
    {
        eprintln!("{}: finished the checkpoint swap a kill interrupted", out.display());
    }
    let (learner, model, resume, train) = if resumed && store::checkpoint_dir(&out).exists() {
        let r = store::load(&out, Some(known.clone()), &device)
            .with_context(|| format!("--resume {}", out.display()))?;
        consumed = r.state.bridge_consumed.clone();
        let resume = Resume { epoch: r.state.epochs_done, buffer: r.buffer, rng_state: r.state.rng_state };
        (r.learner, r.model, Some(resume), r.state.train)
    } else {
        let policy = rc.policy.as_ref().context("config.json: no policy")?;
        let (learner, train) = lift::ft::start_learner(rc.method, policy, dims, &device)
            .with_context(|| format!("--policy {}", policy.display()))?;
        (learner, start_model(&rc, &known, &device)?, None, train)
    };
    if let RunTarget::Humanoid(t) = &rc.target {
        // Checked before the run directory appears.
        HumanoidImagine::new(t, step.clone().context("a humanoid run has a row step")?)?;
    }
    if !resumed {
        // Everything loaded: only now does the run directory appear.
        std::fs::create_dir_all(&out).with_context(|| format!("--out {}", out.display()))?;
        write_atomic(&out.join("config.json"), serde_json::to_string_pretty(&rc)?.as_bytes())?;
    }
    let done = resume.as_ref().map_or(0, |r| r.epoch);
    if done >= rc.finetune.epochs {
        bail!("--epochs: the run has done {done} epochs already; ask for more");
    }
    let tensorboard = !args.no_tensorboard;
    let run =
        Run { ctx: &ctx, rc: &rc, out: &out, device: &device, train: &train, done, resumed, tensorboard };
    let start = Start { learner, model, resume };
    let bridge = match &rc.bridge {
        Some(dir) => {
            let rows = RowDims { obs: dims.0, privileged: dims.1, action: dims.2, wm: wm_dim };
            let timeout = std::time::Duration::from_secs_f64(rc.bridge_timeout_s.max(0.0));
            Some(
                Bridge::new(dir, &rc.task, rows, consumed, timeout)
                    .with_context(|| format!("--bridge {}", dir.display()))?,
            )
        }
        None => None,
    };
    let seed = (rc.finetune.seed as u32 ^ 0x7a9).wrapping_add(done as u32);
    let n_eval = rc.finetune.eval_envs;
    match &rc.target {
        RunTarget::Pendulum(t) => {
            let imagine = PendulumImagine::new(t.pendulum);
            let eval = PendulumEnv::with_physics(&ctx, n_eval, &t.pendulum)?;
            match bridge {
                Some(b) => run.drive(b, imagine, eval, 200, start),
                None => {
                    let env = PendulumEnv::with_physics(&ctx, 1, &t.pendulum)?;
                    run.drive(EnvCollector::new(&ctx, env, seed)?, imagine, eval, 200, start)
                }
            }
        }
        RunTarget::Humanoid(t) => {
            let step = step.context("a humanoid run has a row step")?;
            let imagine =
                HumanoidImagine::new(t, step)?.with_lagged_link_terms(rc.finetune.lagged_link_terms);
            let eval = VecEnv::with_sim(&ctx, t.evaluation_task(), t.sim.clone(), n_eval)?;
            let steps = t.task.episode_length as usize;
            match bridge {
                Some(b) => run.drive(b, imagine, eval, steps, start),
                None => {
                    let env = VecEnv::with_sim(&ctx, t.task.clone(), t.sim.clone(), 1)?;
                    run.drive(EnvCollector::new(&ctx, env, seed)?, imagine, eval, steps, start)
                }
            }
        }
    }
}

/// What a run starts from: the learner, the model and, when resuming, the saved state.
struct Start {
    learner: Learner,
    model: Option<lift::wm::model::WorldModel>,
    resume: Option<Resume>,
}

/// What every epoch of a run needs, whatever collects its transitions.
struct Run<'a> {
    ctx: &'a lift::gpu::GpuContext,
    rc: &'a FtRunConfig,
    out: &'a Path,
    device: &'a burn::tensor::Device,
    train: &'a lift::rl::TrainConfig,
    done: usize,
    resumed: bool,
    tensorboard: bool,
}

impl Run<'_> {
    fn publish<C: Collector, I: Imagine, E: BatchEnv>(&self, ft: &Finetuner<C, I, E>) -> Result<()> {
        let Some(dir) = &self.rc.bridge else { return Ok(()) };
        let d = ft.env_buffer.dims;
        bridge::publish(dir, &self.rc.task, &ft.learner, self.train, ft.epoch as u64, ft.epoch, d)
            .with_context(|| format!("--bridge {}", dir.display()))
    }

    fn drive<C: Collector, I: Imagine, E: BatchEnv>(
        &self,
        collector: C,
        imagine: I,
        eval_env: E,
        eval_steps: usize,
        start: Start,
    ) -> Result<()> {
        let (ctx, rc, out, done) = (self.ctx, self.rc, self.out, self.done);
        let train = self.train;
        let mut ft = Finetuner::new(
            rc.finetune.clone(),
            rc.method,
            start.learner,
            start.model,
            collector,
            imagine,
            eval_env,
            eval_steps,
            self.device,
            start.resume,
        )?;
        self.publish(&ft)?;
        let metrics_path = out.join("metrics.jsonl");
        // Lines of epochs the checkpoint does not hold (and a line torn by a kill) move to
        // metrics.rolled_back.jsonl, so the file's epochs run 0, 1, … once.
        let moved = lift::io::repair_jsonl(&metrics_path, &out.join("metrics.rolled_back.jsonl"), |v| {
            v["epoch"].as_u64().is_some_and(|e| (e as usize) < done)
        })
        .with_context(|| format!("{}", metrics_path.display()))?;
        if moved > 0 {
            eprintln!(
                "{}: {moved} bytes past the checkpoint moved to metrics.rolled_back.jsonl",
                metrics_path.display()
            );
        }
        let mut metrics = MetricsLog::open(&MetricsSpec {
            dir: out.to_path_buf(),
            step_key: "epoch",
            skip: &[],
            tensorboard: self.tensorboard,
            restart_at: self.resumed.then_some(done as i64),
        })
        .map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))?;
        eprintln!(
            "finetuning ({:?}) the `{}` policy in target `{}` from epoch {done} to {}",
            rc.method,
            rc.task,
            rc.target.name(),
            rc.finetune.epochs
        );
        let bar = indicatif::ProgressBar::new(rc.finetune.epochs as u64);
        bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} epoch {pos}/{len} {msg}").unwrap());
        bar.set_position(done as u64);
        let mut last = None;
        while ft.epoch < rc.finetune.epochs {
            let r = ft.run_epoch(ctx)?;
            // One write per line: a kill leaves at most a torn last line.
            metrics.append(&r).map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))?;
            let model = ft.trainer.as_ref().map(|t| &t.model);
            store::save(
                out,
                &rc.task,
                &ft.learner,
                train,
                model,
                &ft.env_buffer,
                ft.epoch,
                ft.rng_state(),
                ft.collector.finished_returns(),
                ft.collector.consumed(),
            )
            .with_context(|| format!("--out {}", out.display()))?;
            ft.collector.saved()?;
            self.publish(&ft)?;
            bar.set_position(ft.epoch as u64);
            let speed =
                r.eval.mean_forward_speed.map_or(String::new(), |v| format!(", forward speed {v:.2} m/s"));
            bar.set_message(format!(
                "env steps {}, eval return {:.1}{speed}, model rows/s {:.0}",
                r.env_steps, r.eval.mean_return, r.rollout_steps_per_s
            ));
            last = Some(r);
        }
        bar.finish();
        let last = last.expect("at least one epoch ran");
        println!(
            "{}",
            serde_json::json!({ "run": out, "task": rc.task, "method": rc.method, "target": rc.target.name(),
            "epochs": ft.epoch, "env_steps": last.env_steps, "eval": last.eval })
        );
        Ok(())
    }
}

/// `lift bridge robot`: play the robot from the simulated target for `--batches` batches: one
/// env of the target (a pendulum target's, or a humanoid target's task and simulator with
/// `--speed` applied) acting with the policy lift publishes.
pub fn robot(adapter: &str, args: RobotArgs) -> Result<()> {
    if args.rows == 0 || args.batches == 0 {
        bail!("--rows and --batches must be >= 1");
    }
    let target = Target::load(&args.target).context("--target")?;
    let ctx = context(adapter)?;
    let device = burn::tensor::Device::flex();
    let timeout = std::time::Duration::from_secs_f64(args.timeout.max(0.0));
    let at = || format!("--dir {}", args.dir.display());
    let n = match target {
        Target::Pendulum(t) => {
            if args.speed.is_some() {
                bail!("--speed: the pendulum target has no velocity command");
            }
            let env = PendulumEnv::with_physics(&ctx, 1, &t.pendulum)?;
            let mut collector = EnvCollector::new(&ctx, env, args.seed)?;
            bridge::play(
                &ctx,
                &args.dir,
                "pendulum",
                &mut collector,
                &device,
                args.rows,
                args.batches,
                timeout,
            )
            .with_context(at)?
        }
        Target::Humanoid(mut t) => {
            if let Some(v) = args.speed {
                t = t.with_speed(v).context("--speed")?;
            }
            let env = VecEnv::with_sim(&ctx, t.task.clone(), t.sim.clone(), 1)?;
            let mut collector = EnvCollector::new(&ctx, env, args.seed)?;
            let task = t.base_task.clone();
            bridge::play(&ctx, &args.dir, &task, &mut collector, &device, args.rows, args.batches, timeout)
                .with_context(at)?
        }
    };
    println!("{}", serde_json::json!({ "dir": args.dir, "batches": n, "rows": n * args.rows }));
    Ok(())
}
