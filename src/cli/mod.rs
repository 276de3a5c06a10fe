//! Command tree (clap derive). Each subcommand turns its flags into the library's options, runs
//! the library, maps the library's errors onto its flags and prints: human-readable text or,
//! with `--json`, one JSON document on stdout. Some subcommands still hold parts of their run's
//! lifecycle here (the sweep's ask/tell loop), which belongs in the library; the world model's
//! and finetuning's are `wm::lifecycle` and `ft::lifecycle`.

mod bench;
mod env;
mod export;
mod finetune;
mod info;
mod model;
mod plot;
mod pretrain;
mod render;
mod sim;
mod sweep;
mod wm;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use lift::gpu::{AdapterChoice, GpuContext};

/// The request field a library error names (`io::FieldError`, alone or inside the error of a
/// module that names its fields).
fn field_of(e: &anyhow::Error) -> Option<&lift::io::FieldError> {
    if let Some(lift::ft::FtError::Field(f)) = e.downcast_ref() {
        return Some(f);
    }
    if let Some(lift::wm::WmError::Field(f)) = e.downcast_ref() {
        return Some(f);
    }
    if let Some(lift::rl::RlError::Field(f)) = e.downcast_ref() {
        return Some(f);
    }
    if let Some(lift::sweep::study::SweepError::Field(f)) = e.downcast_ref() {
        return Some(f);
    }
    e.downcast_ref()
}

/// A library error as the command line says it: the request field it names becomes its flag
/// (`field_of`; `eval_speed` is `--eval-speed`).
fn flagged(e: impl Into<anyhow::Error>) -> anyhow::Error {
    let e: anyhow::Error = e.into();
    match field_of(&e) {
        Some(f) => {
            let value = f.value.as_ref().map(|v| format!(" {v}")).unwrap_or_default();
            anyhow::anyhow!("--{}{value}: {}", f.field.replace('_', "-"), f.what)
        }
        None => e,
    }
}

#[derive(Parser, Debug)]
#[command(name = "lift", version, about = "GPU-compute engine for humanoid RL (LIFT pipeline) on wgpu")]
pub struct Cli {
    /// Adapter: auto (GPU if any, else the CPU software adapter), gpu, or cpu.
    #[arg(long, global = true, env = "LIFT_ADAPTER", default_value = "auto")]
    pub adapter: String,
    /// burn's kernel fusion on the wgpu backend: on, or off (every tensor operation its own
    /// launch, for comparison).
    #[arg(long, global = true, env = "LIFT_FUSION", default_value = "on")]
    pub fusion: String,
    /// How hard autotune searches for the wgpu backend's matrix-product and reduction kernels:
    /// minimal, balanced, extensive or full (default: a cubecl.toml's, else balanced).
    #[arg(long, global = true, env = "LIFT_AUTOTUNE_LEVEL")]
    pub autotune_level: Option<String>,
    /// Directory autotune keeps its results in between runs (a build with the `tune-cache`
    /// feature; default: the Cargo project's target/environment, else ~/.cache/cubecl).
    #[arg(long, global = true, env = "LIFT_TUNE_CACHE")]
    pub tune_cache: Option<std::path::PathBuf>,
    #[command(subcommand)]
    pub command: Command,
}

/// The fusion and autotune flags, applied before anything touches a device.
fn configure_tuning(cli: &Cli) -> Result<()> {
    use lift::gpu::tuning::{TuneSettings, configure};
    let settings = TuneSettings {
        fusion: cli.fusion.parse().context("--fusion (or LIFT_FUSION)")?,
        level: cli
            .autotune_level
            .as_deref()
            .map(str::parse)
            .transpose()
            .context("--autotune-level (or LIFT_AUTOTUNE_LEVEL)")?,
        cache_dir: cli.tune_cache.clone(),
    };
    configure(&settings).context("--fusion, --autotune-level, --tune-cache")
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Adapters found, the one chosen, its limits, and the burn backend training would use.
    Info {
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Throughput benchmarks; each prints one JSON object.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Robot models: inspect and evaluate the reference dynamics.
    #[command(subcommand)]
    Model(model::ModelCommand),
    /// The batched GPU simulator.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Tasks (batched environments): list them, roll one out.
    #[command(subcommand)]
    Env(env::EnvCommand),
    /// SAC pretraining on a task (progress on stderr, metrics.jsonl in --out).
    Pretrain(pretrain::PretrainArgs),
    /// Evaluate a pretraining run's checkpoint: deterministic actions, one episode per env;
    /// return, episode length, terminations, velocity-tracking error (JSON on stdout).
    Eval(pretrain::EvalArgs),
    /// A logging run of a pretraining run's policy, no learning: transitions of its stochastic
    /// actor (or, --deterministic, its mean) in its task or a finetuning target, written as a
    /// transition log for the world model.
    Collect(pretrain::CollectArgs),
    /// The world model: train it on transition logs, evaluate its multi-step error, predict.
    #[command(subcommand)]
    Wm(wm::WmCommand),
    /// Finetune a pretrained policy in a target with its world model (Algorithm 1) or a
    /// baseline (progress on stderr, metrics.jsonl and a checkpoint per epoch in --out).
    Finetune(finetune::FinetuneArgs),
    /// Export a pretraining or finetuning run's deterministic policy (normalization folded in, tanh(μ) out)
    /// as an ONNX model with the task's observation layout, action order, default pose, action
    /// scale and control period in its metadata.
    Export(export::ExportArgs),
    /// Figures (PNG or SVG) of runs' metrics: curves against env steps and wall-clock, seeds
    /// as mean ± s.d., the world model's error against the horizon.
    Plot(plot::PlotArgs),
    /// Render a rollout (a run's policy, or zero/random actions) to a GIF, an MP4 (ffmpeg) or
    /// PNG frames: the robot's primitives and skeleton, the terrain, a following camera.
    Render(render::RenderArgs),
    /// Hyper-parameter search with Optuna (create-study/ask/tell against a journal file or a
    /// PostgreSQL URL); each trial is a `lift pretrain` run.
    Sweep(sweep::SweepArgs),
    /// The robot side of `lift finetune --bridge`, played by a simulated target.
    #[command(subcommand)]
    Bridge(BridgeCommand),
}

#[derive(Subcommand, Debug)]
pub enum BridgeCommand {
    /// Act with each published policy in the simulated target and drop the transitions into
    /// the bridge's inbox, batch by batch.
    Robot(finetune::RobotArgs),
}

/// Write `body` to `path` atomically (temporary file + rename): an interrupted run never
/// leaves a truncated file in place of a previous one.
pub fn write_atomic(path: &std::path::Path, body: &[u8]) -> Result<()> {
    lift::io::write_atomic(path, body).with_context(|| format!("--out {}: cannot write", path.display()))
}

/// Parse the `--adapter` value and create the device.
pub fn context(adapter: &str) -> Result<GpuContext> {
    let choice: AdapterChoice = adapter.parse().context("--adapter (or LIFT_ADAPTER)")?;
    GpuContext::new(choice).with_context(|| format!("--adapter {choice}"))
}

/// The largest count a flag takes (steps, rows, repetitions): far above any real run, low
/// enough that products of counts stay far from overflow.
pub const MAX_COUNT: u64 = 1_000_000_000_000;
/// The most parallel envs (or rows of one batch): 2^24, where f32 row indices stop being exact
/// and dispatch sizes run out on every adapter.
pub const MAX_ENVS: u64 = 1 << 24;

fn whole(s: &str, lo: u64, hi: u64) -> std::result::Result<usize, String> {
    let v: u64 = s.trim().parse().map_err(|_| format!("`{s}` is not a whole number"))?;
    if v < lo || v > hi {
        return Err(format!("{v} is out of range: from {lo} to {hi}"));
    }
    Ok(v as usize)
}

/// A count flag: a whole number from 1 to `MAX_COUNT`.
pub fn count(s: &str) -> std::result::Result<usize, String> {
    whole(s, 1, MAX_COUNT)
}

/// A count flag where 0 turns the thing off (e.g. `--eval-every 0`).
pub fn count_or_zero(s: &str) -> std::result::Result<usize, String> {
    whole(s, 0, MAX_COUNT)
}

/// An env-count or batch-size flag: from 1 to `MAX_ENVS`.
pub fn envs(s: &str) -> std::result::Result<usize, String> {
    whole(s, 1, MAX_ENVS)
}

/// A duration flag in seconds: finite, above 0, at most a year.
pub fn seconds(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if !(v > 0.0 && v <= 3.2e7) {
        return Err(format!("{v} is out of range: above 0 and at most 3.2e7 s"));
    }
    Ok(v)
}

/// Parse the command line; a usage error is printed as one line (clap's own text spans
/// several, with a hint that is the same for every error).
fn parse() -> Cli {
    match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => match e.kind() {
            clap::error::ErrorKind::DisplayHelp
            | clap::error::ErrorKind::DisplayVersion
            | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                let text = e.render().to_string();
                let line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("invalid arguments");
                let line = line.strip_prefix("error: ").unwrap_or(line);
                eprintln!("error: {line} (lift --help)");
                std::process::exit(2);
            }
        },
    }
}

pub fn run() -> Result<()> {
    let cli = parse();
    configure_tuning(&cli)?;
    match cli.command {
        Command::Info { json } => info::run(&cli.adapter, json),
        Command::Bench(cmd) => bench::run(&cli.adapter, cmd),
        Command::Env(cmd) => env::run(&cli.adapter, cmd),
        Command::Pretrain(args) => pretrain::run(&cli.adapter, args),
        Command::Eval(args) => pretrain::eval(&cli.adapter, args),
        Command::Collect(args) => pretrain::collect(&cli.adapter, args),
        Command::Model(cmd) => model::run(cmd),
        Command::Sim(cmd) => sim::run(&cli.adapter, cmd),
        Command::Wm(cmd) => wm::run(&cli.adapter, cmd),
        Command::Finetune(args) => finetune::run(&cli.adapter, args),
        Command::Export(args) => export::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Render(args) => render::run(&cli.adapter, args),
        Command::Bridge(BridgeCommand::Robot(args)) => finetune::robot(&cli.adapter, args),
    }
}
