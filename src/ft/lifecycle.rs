//! A finetuning run as a directory (`lift finetune`; docs/finetune.md): its `config.json`
//! (`FtRunConfig`: everything needed to continue it), the checks of a new run, made before
//! anything is written, the resume sequence (an interrupted checkpoint swap finished, the
//! checkpoint loaded, the metrics past it moved aside: `io::RunFiles`), and the epoch loop with
//! a checkpoint after every epoch and the policy published to the bridge when there is one.
//! Errors in the settings of a request name its field (`FtError::Field`); what the loop does is
//! reported through a callback (`Progress`), so the caller decides what to print.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use burn::tensor::Device;

use crate::envs::pendulum::PendulumPhysics;
use crate::envs::{BatchEnv, TaskConfig, VecEnv};
use crate::gpu::{GpuContext, TrainBackend};
use crate::io::{FieldError, RunFiles};
use crate::logs::{MetricsLog, MetricsSpec};
use crate::rl::{EvalReport, Overrides, RunConfig, TrainConfig, checkpoint};
use crate::sim::SimConfig;
use crate::wm::model::{ModelKind, WmConfig, WorldModel};
use crate::wm::{KnownModel, RowStep};

use super::bridge::{self, Bridge};
use super::buffer::RowDims;
use super::collect::{Collector, EnvCollector};
use super::humanoid::HumanoidImagine;
use super::pendulum::{PendulumImagine, check_finetune_config, check_wm_config, known_pendulum};
use super::rollout::Imagine;
use super::run::{EpochReport, Finetuner, Resume, fresh_model, start_learner};
use super::target::Target;
use super::{FinetuneConfig, FtError, Method, store};

/// config.json of a finetuning run: everything needed to continue it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FtRunConfig {
    /// The policy's task (the target's `policy_task`).
    pub task: String,
    pub method: Method,
    pub policy: Option<PathBuf>,
    /// The world model's run directory, `none` for a fresh model, None without a model.
    pub wm: Option<String>,
    pub target: Target,
    /// The source task's settings and simulator (a humanoid policy's pretraining run): the
    /// world model's known physics.
    #[serde(default)]
    pub source: Option<(TaskConfig, SimConfig)>,
    pub finetune: FinetuneConfig,
    pub wm_config: WmConfig,
    #[serde(default)]
    pub bridge: Option<PathBuf>,
    #[serde(default)]
    pub bridge_timeout_s: f64,
    pub backend: TrainBackend,
    pub adapter: String,
    pub lift_version: String,
}

/// What a new run is asked for.
#[derive(Clone, Debug)]
pub struct RunRequest<'a> {
    pub method: Method,
    /// A `lift pretrain` run directory.
    pub policy: &'a Path,
    /// A `lift wm train` run directory or `none` (lift, mbpo, ssrl).
    pub wm: Option<&'a str>,
    /// A shipped target's name or a target file.
    pub target: &'a str,
    /// The commanded forward speed of a humanoid target (default: the target file's).
    pub speed: Option<f64>,
    /// A TOML file with `[finetune]` and `[wm]` tables.
    pub config: Option<&'a Path>,
    pub seed: Option<u64>,
    pub epochs: Option<usize>,
    /// Collect through this bridge directory instead of the simulated target.
    pub bridge: Option<&'a Path>,
    pub bridge_timeout_s: f64,
}

/// How a run directory is opened.
#[derive(Clone, Debug)]
pub enum Open<'a> {
    /// A new run in `out` (refused where a run is already).
    New { out: &'a Path, request: RunRequest<'a> },
    /// The run in `dir`, continued from its last completed epoch to `epochs` in all (default:
    /// its config's).
    Resume { dir: &'a Path, epochs: Option<usize> },
}

/// What the loop reports as it goes.
pub enum Progress<'a> {
    /// Something the run repaired or decided on its own (a finished checkpoint swap, metrics
    /// moved aside).
    Notice(String),
    /// The loop starts at epoch `from` of `to`.
    Start { config: &'a FtRunConfig, from: usize, to: usize },
    /// An epoch ended (its metrics line and checkpoint are written).
    Epoch(&'a EpochReport),
}

/// The last line `lift finetune` prints.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub run: PathBuf,
    pub task: String,
    pub method: Method,
    pub target: String,
    pub epochs: usize,
    pub env_steps: usize,
    pub eval: EvalReport,
}

fn field(field: &'static str, value: Option<&Path>, what: impl std::fmt::Display) -> FtError {
    FieldError::new(field, value, what).into()
}

impl FtRunConfig {
    /// A new run's settings, checked: the policy's task against the target's, the world model
    /// against the method, the config file's tables, seed and epochs.
    pub fn new(req: &RunRequest<'_>, backend: TrainBackend, adapter: &str) -> Result<Self, FtError> {
        // A finetuning run's policy continues from its last epoch's learner.
        let home = if RunFiles::new(req.policy).holds_run() {
            crate::rl::saved::policy_home(req.policy).map_err(|e| field("policy", Some(req.policy), e))?
        } else {
            req.policy.to_path_buf()
        };
        let policy = home.as_path();
        if RunFiles::new(policy).holds_run() {
            crate::rl::require_sac(policy, "finetuning").map_err(|e| field("policy", Some(policy), e))?;
        }
        let st = checkpoint::read_state(policy).map_err(|e| field("policy", Some(policy), e))?;
        let task = st.task;
        let target = Target::load(req.target).map_err(|e| field("target", None, e))?;
        if task != target.policy_task() {
            return Err(field(
                "policy",
                Some(policy),
                format!(
                    "a `{task}` policy; target `{}` finetunes `{}` policies",
                    target.name(),
                    target.policy_task()
                ),
            ));
        }
        let target = target.with_speed(req.speed)?;
        let (mut finetune, mut wm_config, source) = match &target {
            Target::Pendulum(_) => (check_finetune_config(), check_wm_config(), None),
            Target::Humanoid(_) => {
                (FinetuneConfig::default(), WmConfig::default(), Some(source_settings(policy, &task)?))
            }
        };
        if let Some(path) = req.config {
            let at = |e: &dyn std::fmt::Display| field("config", None, e);
            let o = Overrides::load(path).map_err(|e| at(&e))?;
            finetune = o.apply("finetune", &finetune).map_err(|e| at(&e))?;
            wm_config = o.apply("wm", &wm_config).map_err(|e| at(&e))?;
        }
        if let Some(s) = req.seed {
            finetune.seed = s;
        }
        if let Some(e) = req.epochs {
            finetune.epochs = e;
        }
        finetune.validate().map_err(|e| field("config", None, e))?;
        let wm = req.wm.filter(|w| *w != "none");
        let wm = match req.method {
            Method::Sac if wm.is_some() => {
                return Err(field(
                    "wm",
                    None,
                    "the sac method finetunes without a world model; leave it out",
                ));
            }
            Method::Sac => None,
            Method::Ssrl if wm.is_some() => {
                return Err(field(
                    "wm",
                    None,
                    "the ssrl method starts from scratch (no pretrained model); use none",
                ));
            }
            Method::Ssrl => Some("none".to_string()),
            Method::Lift | Method::Mbpo => Some(
                req.wm
                    .ok_or_else(|| field("wm", None, "required (a `lift wm train` run directory, or none)"))?
                    .to_string(),
            ),
        };
        wm_config.model = if req.method == Method::Mbpo { ModelKind::Ensemble } else { ModelKind::Physics };
        Ok(Self {
            task,
            method: req.method,
            policy: Some(policy.to_path_buf()),
            wm,
            target,
            source,
            finetune,
            wm_config,
            bridge: req.bridge.map(Path::to_path_buf),
            bridge_timeout_s: req.bridge_timeout_s,
            backend,
            adapter: adapter.into(),
            lift_version: env!("CARGO_PKG_VERSION").into(),
        })
    }

    /// The finetuned policy's record in the pretraining run's format (`checkpoint/policy/
    /// config.json`, beside its learner), so that `lift eval`, `lift export`, `lift render` and
    /// `lift collect` read a finetuning run as they read a pretraining run
    /// (`rl::saved::policy_home`): the policy's own task and simulator (the source's), `train`
    /// its finetuning settings; this run's config.json names the target.
    pub fn policy_record(&self, train: &TrainConfig) -> RunConfig {
        let (task_config, sim) = match &self.source {
            Some((t, s)) => (Some(t.clone()), s.clone()),
            None => (None, SimConfig::default()),
        };
        RunConfig {
            task: self.task.clone(),
            task_config,
            sim,
            train: train.clone(),
            envs: 1,
            eval_every: 0,
            eval_envs: self.finetune.eval_envs,
            eval_speed: None,
            seed: self.finetune.seed as u32,
            backend: self.backend,
            adapter: self.adapter.clone(),
            lift_version: env!("CARGO_PKG_VERSION").into(),
            preset: String::new(),
            overrides: None,
            git_revision: crate::rl::git_revision(),
            from_config: None,
        }
    }
}

/// The source task's settings of a humanoid policy: its pretraining run's record
/// (`config.json`), or the preset's.
fn source_settings(policy: &Path, task: &str) -> Result<(TaskConfig, SimConfig), FtError> {
    let files = RunFiles::new(policy);
    if files.holds_run() {
        let rc: RunConfig =
            files.read_config("a `lift pretrain` run config").map_err(|e| field("policy", None, e))?;
        if let Some(t) = rc.task_config {
            return Ok((t, rc.sim));
        }
    }
    let t = TaskConfig::preset(task).map_err(|e| field("policy", Some(policy), e))?;
    let sim = VecEnv::default_sim(&t);
    Ok((t, sim))
}

/// The world model's known physics of a run: the pendulum's, or the source task's row step
/// (with the device kernels on the wgpu backend).
fn known_of(rc: &FtRunConfig, ctx: &GpuContext) -> Result<(KnownModel, Option<Arc<RowStep>>), FtError> {
    match &rc.source {
        None => Ok((KnownModel::from(known_pendulum(&PendulumPhysics::default())?), None)),
        Some((task, sim)) => {
            let (known, step) = super::humanoid::source_physics(ctx, task, sim, rc.backend)
                .map_err(|e| FtError::Config(format!("task `{}`: {e}", task.name)))?;
            Ok((known, Some(step)))
        }
    }
}

/// The world model a new run starts from: a pretrained run's, or a fresh one.
fn start_model(rc: &FtRunConfig, known: &KnownModel, device: &Device) -> Result<Option<WorldModel>, FtError> {
    let Some(wm) = &rc.wm else { return Ok(None) };
    let want = rc.wm_config.model;
    let spec = (want == ModelKind::Physics).then(|| known.clone());
    if wm == "none" {
        return Ok(Some(fresh_model(device, &rc.wm_config, known.dims(), spec)?));
    }
    let dir = Path::new(wm);
    let st = crate::wm::checkpoint::read_state(dir).map_err(|e| field("wm", Some(dir), e))?;
    if st.task != rc.task {
        let what = format!("a world model of `{}`, the policy's task is `{}`", st.task, rc.task);
        return Err(field("wm", Some(dir), what));
    }
    if st.config.model != want {
        let what = format!("a {:?} model; method {:?} needs a {want:?} model", st.config.model, rc.method);
        return Err(field("wm", Some(dir), what));
    }
    let (model, _) = crate::wm::checkpoint::load(dir, spec, device).map_err(|e| field("wm", Some(dir), e))?;
    Ok(Some(model))
}

/// Open, check and run a finetuning run to its last epoch on `device` (the training backend's;
/// `backend` is recorded in a new run's config), reporting through `progress`. A new run's
/// directory appears only once everything it needs has loaded.
pub fn run(
    ctx: &GpuContext,
    backend: TrainBackend,
    device: &Device,
    open: Open<'_>,
    tensorboard: bool,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Summary, FtError> {
    let (files, rc, resumed) = match open {
        Open::Resume { dir, epochs } => {
            let files = RunFiles::new(dir);
            let mut rc: FtRunConfig =
                files.read_config("a finetuning run config").map_err(|e| field("resume", Some(dir), e))?;
            if let Some(e) = epochs {
                rc.finetune.epochs = e;
            }
            (files, rc, true)
        }
        Open::New { out, request } => {
            let rc = FtRunConfig::new(&request, backend, &ctx.summary.name)?;
            let files = RunFiles::new(out);
            files.check_free()?;
            (files, rc, false)
        }
    };
    let out = files.path();
    let (known, step) = known_of(&rc, ctx)?;
    // The one target env: its sizes now, the collector's env later (unless a bridge collects).
    let target_env = rc.target.envs(ctx, 1, false)?;
    let (dims, wm_dim) = (target_env.dims(), target_env.wm_dim());
    let mut consumed = Vec::new();
    if resumed && let Some(notice) = files.recover_checkpoint().map_err(|e| field("resume", Some(out), e))? {
        progress(Progress::Notice(notice));
    }
    let (learner, model, resume, train) = if resumed && files.checkpoint_dir().exists() {
        let r = store::load(out, Some(known.clone()), device).map_err(|e| field("resume", Some(out), e))?;
        consumed = r.state.bridge_consumed.clone();
        let resume = Resume { epoch: r.state.epochs_done, buffer: r.buffer, rng_state: r.state.rng_state };
        (r.learner, r.model, Some(resume), r.state.train)
    } else {
        let policy = rc.policy.as_deref().ok_or_else(|| FtError::Config("config.json: no policy".into()))?;
        let (learner, train) =
            start_learner(rc.method, policy, dims, device).map_err(|e| field("policy", Some(policy), e))?;
        (learner, start_model(&rc, &known, device)?, None, train)
    };
    let imagine: Box<dyn Imagine> = match &rc.target {
        Target::Pendulum(t) => Box::new(PendulumImagine::new(t.pendulum)),
        Target::Humanoid(t) => {
            let step = step.ok_or_else(|| FtError::Config("a humanoid run has a row step".into()))?;
            Box::new(HumanoidImagine::new(t, step)?.with_lagged_link_terms(rc.finetune.lagged_link_terms))
        }
    };
    let done = resume.as_ref().map_or(0, |r| r.epoch);
    if done >= rc.finetune.epochs {
        return Err(field("epochs", None, format!("the run has done {done} epochs already; ask for more")));
    }
    if !resumed {
        // Everything loaded: only now does the run directory appear.
        files.create(&rc)?;
    }
    let collector: Box<dyn Collector> = match &rc.bridge {
        Some(dir) => {
            let rows = RowDims::of(dims, wm_dim);
            let timeout = Duration::from_secs_f64(rc.bridge_timeout_s.max(0.0));
            let b = Bridge::new(dir, &rc.task, rows, consumed, timeout)
                .map_err(|e| field("bridge", Some(dir), e))?;
            Box::new(b)
        }
        None => {
            let seed = (rc.finetune.seed as u32 ^ 0x7a9).wrapping_add(done as u32);
            Box::new(EnvCollector::new(ctx, target_env, seed)?.with_probes(rc.finetune.probe_every))
        }
    };
    let eval = rc.target.envs(ctx, rc.finetune.eval_envs, true)?;
    let mut ft = Finetuner::new(
        rc.finetune.clone(),
        rc.method,
        learner,
        model,
        collector,
        imagine,
        eval,
        rc.target.episode_steps(),
        device,
        resume,
    )?;
    let run = Loop { rc: &rc, files: &files, train: &train };
    run.publish(&ft)?;
    if let Some(notice) = files.repair_metrics("epoch", done as u64)? {
        progress(Progress::Notice(notice));
    }
    let mut metrics = MetricsLog::open(&MetricsSpec {
        dir: out.to_path_buf(),
        step_key: "epoch",
        skip: &[],
        tensorboard,
        restart_at: resumed.then_some(done as i64),
    })
    .map_err(|(p, e)| FtError::Config(format!("{}: {e}", p.display())))?;
    progress(Progress::Start { config: &rc, from: done, to: rc.finetune.epochs });
    let mut last = None;
    while ft.epoch < rc.finetune.epochs {
        let r = ft.run_epoch(ctx)?;
        // One write per line: a kill leaves at most a torn last line.
        metrics.append(&r).map_err(|(p, e)| FtError::Config(format!("{}: {e}", p.display())))?;
        run.save(&mut ft)?;
        run.publish(&ft)?;
        progress(Progress::Epoch(&r));
        last = Some(r);
    }
    let last = last.expect("at least one epoch ran");
    Ok(Summary {
        run: out.to_path_buf(),
        task: rc.task.clone(),
        method: rc.method,
        target: rc.target.name().to_string(),
        epochs: ft.epoch,
        env_steps: last.env_steps,
        eval: last.eval,
    })
}

/// What every epoch's end needs.
struct Loop<'a> {
    rc: &'a FtRunConfig,
    files: &'a RunFiles,
    train: &'a TrainConfig,
}

type Ft = Finetuner<Box<dyn Collector>, Box<dyn Imagine>, Box<dyn BatchEnv>>;

impl Loop<'_> {
    /// The learner to the bridge's robot (a run with a bridge).
    fn publish(&self, ft: &Ft) -> Result<(), FtError> {
        let Some(dir) = &self.rc.bridge else { return Ok(()) };
        let d = ft.env_buffer.dims;
        bridge::publish(dir, &self.rc.task, &ft.learner, self.train, ft.epoch as u64, ft.epoch, d)
            .map_err(|e| field("bridge", Some(dir), e))
    }

    /// The epoch's checkpoint; then the collector may let go of what it holds.
    fn save(&self, ft: &mut Ft) -> Result<(), FtError> {
        let out = self.files.path();
        let model = ft.trainer.as_ref().map(|t| &t.model);
        store::save(
            out,
            &self.rc.task,
            &ft.learner,
            &self.rc.policy_record(self.train),
            model,
            &ft.env_buffer,
            ft.epoch,
            ft.rng_state(),
            ft.collector.finished_returns(),
            ft.collector.consumed(),
        )
        .map_err(|e| FtError::Config(format!("{}: {e}", out.display())))?;
        ft.collector.saved()
    }
}

/// `lift bridge robot`: play the robot from the simulated `target` (with its command set) for
/// `batches` batches of `rows` transitions: one env of the target's task acting with the
/// policy lift publishes in `dir` (`bridge::play`). Returns the batches written.
pub fn play_target(
    ctx: &GpuContext,
    dir: &Path,
    target: &Target,
    rows: usize,
    batches: usize,
    timeout: Duration,
    seed: u32,
) -> Result<usize, FtError> {
    let device = Device::flex();
    let mut collector = EnvCollector::new(ctx, target.envs(ctx, 1, false)?, seed)?;
    bridge::play(ctx, dir, target.policy_task(), &mut collector, &device, rows, batches, timeout)
}
