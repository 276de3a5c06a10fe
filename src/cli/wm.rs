//! `lift wm train|eval|predict`: the world model from transition logs (`lift pretrain
//! --log-transitions`), its open-loop multi-step error, and its predictions for given states.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use lift::gpu::TrainBackend;
use lift::wm::data::open_log;
use lift::wm::eval::multi_step_errors;
use lift::wm::lifecycle::{self, Open, Progress, TrainRequest};
use lift::wm::model::{ModelKind, WorldModel};
use lift::wm::train::{Trainer, WmData, split_windows};
use lift::wm::{KnownModel, RowStep};

use super::{context, flagged, write_atomic};

#[derive(Subcommand, Debug)]
pub enum WmCommand {
    /// Train a world model on transition logs (progress on stderr, metrics.jsonl, config.json
    /// and checkpoint/ in --out; a JSON summary on stdout).
    Train(TrainArgs),
    /// Open-loop multi-step error per feature group and the NLL of a trained model on logs
    /// (one JSON object).
    Eval(EvalArgs),
    /// Next states of given states and actions (JSON in, JSON out).
    Predict(PredictArgs),
}

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Transition-log directories (comma-separated), all of one task.
    #[arg(long, value_delimiter = ',', required = true)]
    data: Vec<PathBuf>,
    /// Run directory (created; an existing run is never overwritten).
    #[arg(long, default_value = "runs/wm")]
    out: PathBuf,
    /// Loss horizon H (default: the config's, 4).
    #[arg(long, value_parser = super::count)]
    horizon: Option<usize>,
    /// physics (known physics + residual network) or ensemble (MBPO-style black box).
    #[arg(long)]
    model: Option<String>,
    /// TOML file with a [wm] table of world-model settings (docs/wm.md); flags win.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Continue training the model of this run directory (its settings; statistics refitted).
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Do not write TensorBoard event files beside metrics.jsonl (written by default).
    #[arg(long)]
    no_tensorboard: bool,
    /// Epoch limit in all (default: the config's, 1000; early stopping usually ends sooner); a
    /// resumed run continues from its checkpoint's epoch to this one.
    #[arg(long, value_parser = super::count)]
    max_epochs: Option<usize>,
    #[arg(long)]
    seed: Option<u64>,
    /// Keep the logs in memory when they hold at most this many transitions; larger corpora
    /// are read chunk by chunk every epoch.
    #[arg(long, default_value_t = 2_000_000, value_parser = super::count_or_zero)]
    cache_rows: usize,
    /// Training backend: auto (wgpu on a GPU, flex on the CPU adapter), wgpu or flex.
    #[arg(long, default_value = "auto")]
    backend: String,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Run directory of `lift wm train`.
    #[arg(long)]
    run: PathBuf,
    /// Transition-log directories to evaluate on (comma-separated).
    #[arg(long, value_delimiter = ',', required = true)]
    data: Vec<PathBuf>,
    /// Horizons of the open-loop error (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2,5,10,20", value_parser = super::count)]
    horizons: Vec<usize>,
    /// Windows evaluated at most (evenly spaced over the data).
    #[arg(long, default_value_t = 2000, value_parser = super::count)]
    max_windows: usize,
    /// Write the JSON here too (atomically) besides stdout, and an SVG figure of the errors
    /// against the horizon beside it (same name, .svg).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct PredictArgs {
    #[arg(long)]
    run: PathBuf,
    /// JSON array of {"state": [...], "action": [...]} (normalized world-model rows, actions).
    #[arg(long)]
    states: PathBuf,
    /// Set the residual force to zero: the known physics alone (physics model only).
    #[arg(long)]
    physics_only: bool,
}

pub fn run(adapter: &str, cmd: WmCommand) -> Result<()> {
    match cmd {
        WmCommand::Train(a) => train(adapter, a),
        WmCommand::Eval(a) => eval(a),
        WmCommand::Predict(a) => predict(a),
    }
}

fn train(adapter: &str, args: TrainArgs) -> Result<()> {
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(
        args.backend.parse().with_context(|| format!("--backend {}", args.backend))?,
        &ctx,
    );
    let open = match &args.resume {
        Some(dir) => {
            if args.config.is_some() || args.model.is_some() {
                bail!(
                    "--resume {}: a resumed run keeps its settings; drop --config and --model",
                    dir.display()
                );
            }
            Open::Resume { dir }
        }
        None => {
            let model = match &args.model {
                Some(m) => Some(m.parse::<ModelKind>().map_err(anyhow::Error::msg).context("--model")?),
                None => None,
            };
            Open::New { out: &args.out, config: args.config.as_deref(), model }
        }
    };
    let req = TrainRequest {
        data: &args.data,
        horizon: args.horizon,
        max_epochs: args.max_epochs,
        seed: args.seed,
        cache_rows: args.cache_rows,
        tensorboard: !args.no_tensorboard,
    };
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} epoch {pos}/{len} {msg}").unwrap());
    let mut show = |p: Progress<'_>| match p {
        Progress::Notice(text) => bar.suspend(|| eprintln!("{text}")),
        Progress::Start { max_epochs } => bar.set_length(max_epochs as u64),
        Progress::Epoch(r) => {
            bar.set_position(r.epoch as u64);
            bar.set_message(format!(
                "train NLL {}, held-out NLL {:.3}, MSE {:.2e}, {:.1} steps/s",
                r.train_nll.map_or("-".into(), |x| format!("{x:.3}")),
                r.holdout_nll,
                r.holdout_mse.iter().sum::<f64>() / r.holdout_mse.len() as f64,
                r.steps_per_s
            ));
        }
    };
    let summary = lifecycle::train(&ctx, backend, open, &req, &mut show).map_err(flagged);
    bar.finish();
    println!("{}", serde_json::to_string(&summary?)?);
    Ok(())
}

/// A trained run's model, task, known physics and device (`wm::lifecycle::load_run`).
fn load_run(run: &Path) -> Result<(WorldModel, String, KnownModel, burn::tensor::Device)> {
    lifecycle::load_run(run).map_err(flagged)
}

/// The robot's row step of a humanoid world model; `what` names the command for the error.
fn robot<'a>(known: &'a KnownModel, what: &str) -> Result<&'a Arc<RowStep>> {
    known.row_step().with_context(|| {
        format!("{what}: the pendulum's world model is trained and used by `lift finetune`; {what} reads humanoid logs")
    })
}

fn eval(args: EvalArgs) -> Result<()> {
    if args.horizons.is_empty() || args.horizons.contains(&0) {
        bail!("--horizons: give one or more horizons of at least 1");
    }
    let (model, task, known, device) = load_run(&args.run)?;
    let step = robot(&known, "lift wm eval")?;
    let mut horizons = args.horizons.clone();
    horizons.sort();
    horizons.dedup();
    let mut logs = Vec::new();
    for d in &args.data {
        logs.push(open_log(d, &task, step.state_dim(), step.action_dim()).context("--data")?);
    }
    // Each log whole (eval data are expected to fit in memory); windows stay inside a log.
    let sets = logs.iter().map(|l| l.read_all()).collect::<Result<Vec<_>, _>>().context("--data")?;
    let (errors, windows) =
        multi_step_errors(&model, &step.codec, &sets, &horizons, args.max_windows, true, &device)
            .context("--data")?;
    let physics_only = if model.config.model == ModelKind::Physics {
        Some(multi_step_errors(&model, &step.codec, &sets, &horizons, args.max_windows, false, &device)?.0)
    } else {
        None
    };
    // NLL over the model's own loss horizon on (a sample of) the same data.
    let trainer = Trainer::new(model.clone(), &device);
    let mut cfg = model.config.clone();
    cfg.holdout_fraction = 0.0;
    let mut budget = args.max_windows.max(cfg.batch);
    let windows_of: Vec<_> = sets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (mut w, _) = split_windows(t, cfg.horizon, &cfg, i);
            w.truncate(budget);
            budget -= w.len();
            w
        })
        .collect();
    let ho = trainer.holdout(&WmData::from_transitions(sets), &windows_of)?;
    let out = serde_json::json!({
        "run": args.run, "task": task, "model": model.config.model, "windows": windows,
        "horizons": errors, "physics_only": physics_only,
        "nll": ho.nll, "mse": ho.mse, "loss_horizon": cfg.horizon, "nll_windows": ho.windows,
    });
    if let Some(path) = &args.out {
        write_atomic(path, serde_json::to_string_pretty(&out)?.as_bytes())?;
        let title = format!("{} ({:?}): open-loop error vs horizon", args.run.display(), model.config.model);
        let second = physics_only.as_deref().map(|p| ("known physics alone", p));
        let svg = lift::wm::eval::errors_svg(&title, &errors, second);
        write_atomic(&path.with_extension("svg"), svg.as_bytes())?;
    }
    println!("{out}");
    Ok(())
}

#[derive(serde::Deserialize)]
struct PredictIn {
    state: Vec<f32>,
    action: Vec<f32>,
}

fn predict(args: PredictArgs) -> Result<()> {
    let (model, _, known, device) = load_run(&args.run)?;
    let step = robot(&known, "lift wm predict")?;
    if args.physics_only && model.config.model != ModelKind::Physics {
        bail!("--physics-only: the run's model is an ensemble; it has no known physics");
    }
    let file = args.states.display().to_string();
    let text =
        std::fs::read_to_string(&args.states).with_context(|| format!("--states {file}: cannot read"))?;
    let items: Vec<PredictIn> = serde_json::from_str(&text)
        .with_context(|| format!("--states {file}: not a JSON array of {{\"state\", \"action\"}}"))?;
    let (d, a) = (step.state_dim(), step.action_dim());
    let mut out = Vec::with_capacity(items.len());
    for (i, it) in items.iter().enumerate() {
        if it.state.len() != d || it.action.len() != a {
            bail!(
                "--states {file}: item {i} has a state of {} and an action of {} values; the model needs {d} and {a}",
                it.state.len(),
                it.action.len()
            );
        }
        let t = |x: &[f32], w: usize| {
            burn::tensor::Tensor::<2>::from_data(burn::tensor::TensorData::new(x.to_vec(), [1, w]), &device)
        };
        let p = model.predict(t(&it.state, d), t(&it.action, a), !args.physics_only)?;
        let mean: Vec<f32> = p.mean.into_data().try_to_vec().map_err(|e| anyhow::anyhow!("{e:?}"))?;
        let logvar: Vec<f32> = p.logvar.into_data().try_to_vec().map_err(|e| anyhow::anyhow!("{e:?}"))?;
        out.push(serde_json::json!({ "state": it.state, "action": it.action, "next_state": mean, "logvar": logvar }));
    }
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
