//! `lift finetune`: a pretrained policy and world model adapted to a target (Algorithm 1, or a
//! baseline), one epoch at a time, with metrics, a checkpoint per epoch and resume
//! (docs/finetune.md); the run itself is `ft::lifecycle`. And `lift bridge robot`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;

use lift::ft::lifecycle::{self, Open, Progress, RunRequest};
use lift::ft::target::Target;
use lift::gpu::TrainBackend;

use super::{context, flagged};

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

pub fn run(adapter: &str, args: FinetuneArgs) -> Result<()> {
    let ctx = context(adapter)?;
    let backend = TrainBackend::resolve(args.backend.parse().with_context(|| "--backend")?, &ctx);
    let device = ctx.train_device(backend)?;
    let open = match &args.resume {
        Some(dir) => {
            if args.policy.is_some() || args.wm.is_some() || args.target.is_some() || args.config.is_some() {
                bail!(
                    "--resume {}: a resumed run keeps its settings; drop --policy, --wm, --target and --config",
                    dir.display()
                );
            }
            Open::Resume { dir, epochs: args.epochs }
        }
        None => {
            let method = args.method.parse().map_err(anyhow::Error::msg).context("--method")?;
            let target =
                args.target.as_deref().context("--target: required (a shipped name or a TOML file)")?;
            let policy =
                args.policy.as_deref().context("--policy: required (a `lift pretrain` run directory)")?;
            let request = RunRequest {
                method,
                policy,
                wm: args.wm.as_deref(),
                target,
                speed: args.speed,
                config: args.config.as_deref(),
                seed: args.seed,
                epochs: args.epochs,
                bridge: args.bridge.as_deref(),
                bridge_timeout_s: args.bridge_timeout,
            };
            Open::New { out: &args.out, request }
        }
    };
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} epoch {pos}/{len} {msg}").unwrap());
    let mut show = |p: Progress<'_>| match p {
        Progress::Notice(text) => bar.suspend(|| eprintln!("{text}")),
        Progress::Start { config, from, to } => {
            bar.suspend(|| {
                eprintln!(
                    "finetuning ({:?}) the `{}` policy in target `{}` from epoch {from} to {to}",
                    config.method,
                    config.task,
                    config.target.name()
                )
            });
            bar.set_length(to as u64);
            bar.set_position(from as u64);
        }
        Progress::Epoch(r) => {
            bar.set_position(r.epoch as u64 + 1);
            let speed =
                r.eval.mean_forward_speed.map_or(String::new(), |v| format!(", forward speed {v:.2} m/s"));
            let drift = r.drift.as_ref().and_then(|d| d.at.last()).map_or(String::new(), |a| {
                format!(", {}-step speed model {:.2} / target {:.2} m/s", a.h, a.model_speed, a.target_speed)
            });
            bar.set_message(format!(
                "env steps {}, eval return {:.1}{speed}, model rows/s {:.0}{drift}",
                r.env_steps, r.eval.mean_return, r.rollout_steps_per_s
            ));
        }
    };
    let summary =
        lifecycle::run(&ctx, backend, &device, open, !args.no_tensorboard, &mut show).map_err(flagged);
    bar.finish();
    println!("{}", serde_json::to_string(&summary?)?);
    Ok(())
}

/// `lift bridge robot`: play the robot from the simulated target for `--batches` batches: one
/// env of the target (a pendulum target's, or a humanoid target's task and simulator with
/// `--speed` applied) acting with the policy lift publishes.
pub fn robot(adapter: &str, args: RobotArgs) -> Result<()> {
    if args.rows == 0 || args.batches == 0 {
        bail!("--rows and --batches must be >= 1");
    }
    let target = Target::load(&args.target).context("--target")?.with_speed(args.speed).map_err(flagged)?;
    let ctx = context(adapter)?;
    let timeout = Duration::from_secs_f64(args.timeout.max(0.0));
    let n = lifecycle::play_target(&ctx, &args.dir, &target, args.rows, args.batches, timeout, args.seed)
        .with_context(|| format!("--dir {}", args.dir.display()))?;
    println!("{}", serde_json::json!({ "dir": args.dir, "batches": n, "rows": n * args.rows }));
    Ok(())
}
