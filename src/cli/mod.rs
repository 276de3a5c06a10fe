//! Command tree (clap derive). Each subcommand turns its flags into plain options and calls the
//! library; output is human-readable text or, with `--json`, one JSON document on stdout.

mod bench;
mod env;
mod finetune;
mod info;
mod model;
mod pretrain;
mod sim;
mod wm;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use lift::gpu::{AdapterChoice, GpuContext};

#[derive(Parser, Debug)]
#[command(name = "lift", version, about = "GPU-compute engine for humanoid RL (LIFT pipeline) on wgpu")]
pub struct Cli {
    /// Adapter: auto (GPU if any, else the CPU software adapter), gpu, or cpu.
    #[arg(long, global = true, env = "LIFT_ADAPTER", default_value = "auto")]
    pub adapter: String,
    #[command(subcommand)]
    pub command: Command,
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
    /// The world model: train it on transition logs, evaluate its multi-step error, predict.
    #[command(subcommand)]
    Wm(wm::WmCommand),
    /// Finetune a pretrained policy in a target with its world model (Algorithm 1) or a
    /// baseline (progress on stderr, metrics.jsonl and a checkpoint per epoch in --out).
    Finetune(finetune::FinetuneArgs),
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

pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Info { json } => info::run(&cli.adapter, json),
        Command::Bench(cmd) => bench::run(&cli.adapter, cmd),
        Command::Env(cmd) => env::run(&cli.adapter, cmd),
        Command::Pretrain(args) => pretrain::run(&cli.adapter, args),
        Command::Eval(args) => pretrain::eval(&cli.adapter, args),
        Command::Model(cmd) => model::run(cmd),
        Command::Sim(cmd) => sim::run(&cli.adapter, cmd),
        Command::Wm(cmd) => wm::run(&cli.adapter, cmd),
        Command::Finetune(args) => finetune::run(&cli.adapter, args),
        Command::Bridge(BridgeCommand::Robot(args)) => finetune::robot(&cli.adapter, args),
    }
}
