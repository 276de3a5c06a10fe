//! A world-model training run as a directory (`lift wm train`; docs/wm.md): its `config.json`
//! (`WmRunConfig`), the known physics of the logs' task, a new run's checks, the resume
//! sequence (an interrupted checkpoint swap finished, the model and the fit's state loaded,
//! the metrics past the checkpoint moved aside: `io::RunFiles`) and the fit loop with a
//! checkpoint after every epoch. Errors in a request's settings name its field
//! (`io::FieldError`); what the loop does goes to a callback (`Progress`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use burn::tensor::Device;

use crate::envs::TaskConfig;
use crate::envs::pendulum::PendulumPhysics;
use crate::gpu::{GpuContext, TrainBackend};
use crate::io::{FieldError, RunFiles};
use crate::logs::{MetricsLog, MetricsSpec};
use crate::rl::{Overrides, RunConfig, task_settings};
use crate::sim::SimConfig;

use super::checkpoint::{self, FitCheckpoint};
use super::data::{LogInfo, log_task, open_log};
use super::model::{ModelKind, WmConfig, WorldModel};
use super::pendulum::KnownPendulum;
use super::train::{EpochRecord, FitState, TrainSummary, Trainer, WmData, fit_scaling};
use super::{KnownModel, RowStep, StepSpec, WmError};

/// config.json of a world-model run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct WmRunConfig {
    pub task: String,
    /// The transition logs it trains on.
    pub data: Vec<PathBuf>,
    pub wm: WmConfig,
    pub backend: TrainBackend,
    pub adapter: String,
    pub lift_version: String,
}

fn field(field: &'static str, value: Option<&Path>, what: impl std::fmt::Display) -> WmError {
    FieldError::new(field, value, what).into()
}

/// The task settings the logs in `dir` were written with (their manifest's run config), or the
/// task's defaults when the manifest has none.
pub fn logged_settings(dir: &Path, task: &str) -> Result<(TaskConfig, SimConfig), WmError> {
    let path = dir.join("manifest.json");
    let bad = |what: String| WmError::Data(format!("{}: {what}", path.display()));
    let text = std::fs::read_to_string(&path).map_err(|e| bad(format!("cannot read ({e})")))?;
    let m: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not valid JSON ({e})")))?;
    if let Some(Ok(cfg)) = m.get("meta").map(|meta| serde_json::from_value::<RunConfig>(meta.clone()))
        && let Some(t) = cfg.task_config
    {
        if t.name != task {
            return Err(bad(format!(
                "field `meta.task` is `{task}` but `meta.task_config.name` is `{}`",
                t.name
            )));
        }
        return Ok((t, cfg.sim));
    }
    match task_settings(task, None).map_err(|e| bad(e.to_string()))? {
        (Some(t), sim) => Ok((t, sim)),
        (None, _) => Err(bad(format!("task `{task}` has no world-model state"))),
    }
}

impl KnownModel {
    /// The known physics of `task`'s world model on the CPU backend: the pendulum's, or the
    /// robot's row step under the settings the logs in `dir` were written with.
    pub fn of_logged_task(dir: &Path, task: &str) -> Result<Self, WmError> {
        if task == "pendulum" {
            let robot = crate::robot::RobotModel::load("pendulum")
                .map_err(|e| WmError::Config(format!("robot pendulum: {e}")))?;
            return Ok(KnownPendulum::from_model(&robot, &PendulumPhysics::default())?.into());
        }
        let (config, sim) = logged_settings(dir, task)?;
        let model = crate::robot::RobotModel::load(&config.robot)
            .map_err(|e| WmError::Config(format!("robot {}: {e}", config.robot)))?;
        let step = RowStep::new(&config, &model, &sim)
            .map_err(|e| WmError::Config(format!("task `{task}`: {e}")))?;
        Ok(StepSpec::cpu(Arc::new(step)).into())
    }

    /// A robot's row step (its codec names the feature groups and rows of a humanoid's world
    /// model); None for the pendulum.
    pub fn row_step(&self) -> Option<&Arc<RowStep>> {
        match self {
            Self::Robot(s) => Some(&s.0),
            Self::Pendulum(_) => None,
        }
    }

    /// The training device of `backend` and the known physics for it: the one place a physics
    /// step is chosen per backend (a robot's device kernels on wgpu, `StepSpec::for_backend`).
    pub fn for_backend(&self, ctx: &GpuContext, backend: TrainBackend) -> Result<(Device, Self), WmError> {
        match self {
            Self::Robot(s) => {
                let (device, spec) = StepSpec::for_backend(s.0.clone(), ctx, backend)?;
                Ok((device, spec.into()))
            }
            Self::Pendulum(p) => {
                let device = ctx.train_device(backend).map_err(|e| WmError::Config(e.to_string()))?;
                Ok((device, (*p).into()))
            }
        }
    }
}

/// The logs of `dirs` (the request's `data`), all of one task, validated for its world model:
/// the task, its known physics on the CPU and the logs.
pub fn open_logs(dirs: &[PathBuf]) -> Result<(String, KnownModel, Vec<LogInfo>), WmError> {
    let at = |e: WmError| field("data", None, e);
    let first = dirs.first().ok_or_else(|| field("data", None, "no directory given"))?;
    let task = log_task(first).map_err(at)?;
    let known = KnownModel::of_logged_task(first, &task).map_err(at)?;
    let dims = known.dims();
    let mut logs = Vec::new();
    for d in dirs {
        let t = log_task(d).map_err(at)?;
        if t != task {
            let what = format!(
                "{}: field `meta.task` is `{t}`, the first log's ({}) is `{task}`",
                d.join("manifest.json").display(),
                first.display()
            );
            return Err(field("data", None, what));
        }
        logs.push(open_log(d, &task, dims.state, dims.action).map_err(at)?);
    }
    Ok((task, known, logs))
}

/// What a training run is asked for; None keeps the config's (or the resumed run's) value.
#[derive(Clone, Debug)]
pub struct TrainRequest<'a> {
    /// Transition-log directories, all of one task.
    pub data: &'a [PathBuf],
    pub horizon: Option<usize>,
    pub max_epochs: Option<usize>,
    pub seed: Option<u64>,
    /// Keep the logs in memory up to this many transitions.
    pub cache_rows: usize,
    pub tensorboard: bool,
}

/// How the run directory is opened.
#[derive(Clone, Debug)]
pub enum Open<'a> {
    /// A new run in `out` (refused where a run is already) with the settings of `config` (a
    /// TOML file's `[wm]` table) and the model kind `model`.
    New { out: &'a Path, config: Option<&'a Path>, model: Option<ModelKind> },
    /// The run in `dir`, continued from its checkpoint with its own settings.
    Resume { dir: &'a Path },
}

/// What the fit reports as it goes.
pub enum Progress<'a> {
    /// Something the run decided or repaired on its own.
    Notice(String),
    /// The fit starts: at most `max_epochs` epochs in all.
    Start { max_epochs: usize },
    /// An epoch ended (its metrics line and checkpoint are written).
    Epoch(&'a EpochRecord),
}

/// The last line `lift wm train` prints.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub run: PathBuf,
    pub task: String,
    pub model: ModelKind,
    pub summary: TrainSummary,
}

/// Open, check and train a world-model run on the logs of `req` with the training `backend`,
/// reporting through `progress`.
pub fn train(
    ctx: &GpuContext,
    backend: TrainBackend,
    open: Open<'_>,
    req: &TrainRequest<'_>,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Summary, WmError> {
    let (task, known, logs) = open_logs(req.data)?;
    let (device, spec) = known.for_backend(ctx, backend).map_err(|e| field("backend", None, e))?;
    let dims = known.dims();
    let (files, mut cfg, resumed) = match open {
        Open::Resume { dir } => {
            let files = RunFiles::new(dir);
            let at = |e: &dyn std::fmt::Display| field("resume", Some(dir), e);
            if let Some(notice) = files.recover_checkpoint()? {
                progress(Progress::Notice(notice));
            }
            if files.checkpoint_dir().exists() {
                let st = checkpoint::read_state(dir).map_err(|e| at(&e))?;
                if st.task != task {
                    return Err(at(&format!("the model is for `{}`, the data hold `{task}`", st.task)));
                }
                (files, st.config, true)
            } else {
                // Killed before its first checkpoint: start again with the recorded settings.
                let rc: WmRunConfig = files.read_config("a world-model run's config")?;
                if rc.task != task {
                    return Err(at(&format!("the run is for `{}`, the data hold `{task}`", rc.task)));
                }
                progress(Progress::Notice(format!(
                    "{}: no checkpoint yet, starting again from epoch 0",
                    dir.display()
                )));
                (files, rc.wm, false)
            }
        }
        Open::New { out, config, model } => {
            let mut cfg = WmConfig::default();
            if let Some(path) = config {
                let o = Overrides::load(path).map_err(|e| field("config", None, e))?;
                cfg = o.apply("wm", &cfg).map_err(|e| field("config", None, e))?;
            }
            if let Some(m) = model {
                cfg.model = m;
            }
            let files = RunFiles::new(out);
            files.check_free().map_err(|e| field("out", None, e))?;
            (files, cfg, false)
        }
    };
    let run_dir = files.path().to_path_buf();
    if let Some(h) = req.horizon {
        cfg.horizon = h;
    }
    if let Some(e) = req.max_epochs {
        cfg.max_epochs = e;
    }
    if let Some(s) = req.seed {
        cfg.seed = s;
    }
    cfg.validate().map_err(|e| field("config", None, e))?;
    std::fs::create_dir_all(&run_dir).map_err(|e| field("out", Some(&run_dir), e))?;
    let data = WmData::new(logs, req.cache_rows).map_err(|e| field("data", None, e))?;
    progress(Progress::Notice(format!(
        "world model ({:?}) of {task} on {} transitions from {} log(s), H = {}",
        cfg.model,
        data.rows(),
        data.logs.len(),
        cfg.horizon
    )));
    let physics = (cfg.model == ModelKind::Physics).then(|| spec.clone());
    let scaling = fit_scaling(&data, &cfg, dims, physics.as_ref()).map_err(|e| field("data", None, e))?;
    let mut fit_resume = None;
    let model = if resumed {
        let at = |e: WmError| field("resume", Some(&run_dir), e);
        let (mut m, _) = checkpoint::load(&run_dir, physics.clone(), &device).map_err(at)?;
        fit_resume = checkpoint::load_fit(&run_dir, &m).map_err(at)?;
        m.config = cfg.clone();
        m.set_scaling(scaling, &device);
        m
    } else {
        // Seeded initial weights: a run's seed fixes them.
        device.seed(cfg.seed ^ 0x1417_1417);
        WorldModel::new(cfg.clone(), dims, scaling, physics, &device)?
    };
    // A resumed run's metrics end at its checkpoint's epoch; a fresh start keeps none of a
    // killed attempt's.
    let next_epoch = fit_resume.as_ref().map_or(0, |(r, _)| r.progress.epoch + 1);
    if let Some(notice) = files.repair_metrics("epoch", next_epoch as u64)? {
        progress(Progress::Notice(notice));
    }
    let run_config = WmRunConfig {
        task: task.clone(),
        data: req.data.to_vec(),
        wm: cfg.clone(),
        backend,
        adapter: ctx.summary.name.clone(),
        lift_version: env!("CARGO_PKG_VERSION").into(),
    };
    files.save_config(&run_config)?;
    let mut metrics = MetricsLog::open(&MetricsSpec {
        dir: run_dir.clone(),
        step_key: "epoch",
        skip: &[],
        tensorboard: req.tensorboard,
        restart_at: (next_epoch > 0).then_some(next_epoch as i64),
    })
    .map_err(|(p, e)| WmError::Data(format!("{}: {e}", p.display())))?;
    let mut trainer = Trainer::new(model, &device);
    let resume = match fit_resume {
        Some((r, opt)) => {
            trainer.load_optimizer(opt).map_err(|e| field("resume", Some(&run_dir), e))?;
            progress(Progress::Notice(format!(
                "resuming {} after epoch {}",
                run_dir.display(),
                r.progress.epoch
            )));
            Some(r)
        }
        None => None,
    };
    let mut last = None;
    progress(Progress::Start { max_epochs: cfg.max_epochs });
    let summary = trainer.fit_from(&data, resume, |r: &EpochRecord, s: &FitState<'_>| {
        // The epoch's metrics line first (one write), then the current model with what it
        // takes to continue (the best members are restored and saved at the end).
        metrics.append(r).map_err(|(p, e)| WmError::Data(format!("{}: {e}", p.display())))?;
        crate::io::doing("world-model training: the checkpoint", Some(("epoch", r.epoch as u64)));
        if r.epoch > 0 {
            checkpoint::save_fit(&run_dir, &task, s.model, r.epoch, Some(FitCheckpoint::of(s)))?;
        }
        // The next epoch's training follows this callback.
        crate::io::doing("world-model training", Some(("epoch", r.epoch as u64 + 1)));
        last = Some(FitCheckpoint::of(s));
        progress(Progress::Epoch(r));
        Ok(())
    })?;
    // The final model (best members, elites) and the early-stopping state: resuming it with a
    // larger epoch limit continues from its best members.
    let fit = last.map(|mut f| {
        f.best = trainer.model.net.clone();
        f
    });
    checkpoint::save_fit(&run_dir, &task, &trainer.model, summary.epochs, fit)
        .map_err(|e| field("out", Some(&run_dir), e))?;
    Ok(Summary { run: run_dir, task, model: cfg.model, summary })
}

/// A trained run's model on the CPU, its task and known physics (from the run's first log).
pub fn load_run(run: &Path) -> Result<(WorldModel, String, KnownModel, Device), WmError> {
    let at = |e: WmError| field("run", Some(run), e);
    let st = checkpoint::read_state(run).map_err(at)?;
    let files = RunFiles::new(run);
    let rc: WmRunConfig = files.read_config("a world-model run config")?;
    let first = rc
        .data
        .first()
        .ok_or_else(|| WmError::Data(format!("{}: field `data`: no log", files.config_path().display())))?;
    let (_, known, _) = open_logs(std::slice::from_ref(first))
        .map_err(|e| WmError::Data(format!("{} (field `data`): {e}", files.config_path().display())))?;
    let device = Device::flex();
    let physics = (st.config.model == ModelKind::Physics).then(|| known.clone());
    let (model, _) = checkpoint::load(run, physics, &device).map_err(at)?;
    Ok((model, st.task, known, device))
}
