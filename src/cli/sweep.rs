//! `lift sweep`: hyper-parameter search driven by Optuna's command line (`optuna create-study`,
//! `ask`, `tell`) against a storage URL: a journal file for one machine, a PostgreSQL URL for
//! several machines running `lift sweep` on the same study at once. Each trial is one
//! `lift pretrain` process with the asked parameters in an override file (the loop is
//! `sweep::study`).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use lift::sweep::Objective;
use lift::sweep::study::Study;

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Study name (created if missing; several machines can share one).
    #[arg(long)]
    study: String,
    /// Optuna storage: a journal file path (one machine; with --storage-class
    /// JournalFileBackend) or a database URL (postgresql://user@host/db for many machines)
    /// without a password: the driver reads that from ~/.pgpass, PGPASSFILE or PGPASSWORD (a URL
    /// holding one is refused, since every local user sees a process's arguments).
    #[arg(long)]
    storage: String,
    /// Optuna's storage class hint (JournalFileBackend for a journal file).
    #[arg(long)]
    storage_class: Option<String>,
    /// Search space: a JSON file mapping dotted preset fields (train.sac.lr_actor, envs,
    /// task.action_scale, …) to Optuna distributions as `optuna ask --search-space` takes them.
    #[arg(long)]
    space: PathBuf,
    /// Trials this process runs.
    #[arg(long, default_value_t = 10, value_parser = super::count)]
    trials: usize,
    /// final-return, best-return (maximized) or steps-to:RETURN (env steps to reach RETURN,
    /// minimized).
    #[arg(long, default_value = "final-return")]
    objective: String,
    /// Task to pretrain.
    #[arg(long)]
    task: String,
    /// Environment steps of each trial.
    #[arg(long, value_parser = super::count)]
    steps: usize,
    /// Override file the trial parameters are applied over (as `lift pretrain --config`).
    #[arg(long)]
    base_config: Option<PathBuf>,
    /// Directory of the trials' runs (trial-N for trial number N).
    #[arg(long, default_value = "runs/sweep")]
    out: PathBuf,
    /// The Optuna executable.
    #[arg(long, default_value = "optuna", env = "LIFT_OPTUNA")]
    optuna: String,
    /// Optuna sampler class (TPESampler by default in Optuna).
    #[arg(long)]
    sampler: Option<String>,
    /// More `lift pretrain` flags for every trial (after `--`: --preset, --envs, --seed,
    /// --eval-every, --eval-envs, …).
    #[arg(last = true)]
    pretrain: Vec<String>,
}

pub fn run(args: SweepArgs) -> Result<()> {
    let objective: Objective = args.objective.parse().map_err(anyhow::Error::msg).context("--objective")?;
    if args.pretrain.iter().any(|a| lift::sweep::study::SET_BY_SWEEP.contains(&a.as_str())) {
        bail!(
            "flags after --: --config, --out, --task, --steps and --resume are set by lift sweep (--base-config, --out, --task, --steps)"
        );
    }
    let study = Study {
        name: args.study,
        storage: args.storage,
        storage_class: args.storage_class,
        space: args.space,
        trials: args.trials,
        objective,
        objective_name: args.objective,
        task: args.task,
        steps: args.steps,
        base_config: args.base_config,
        out: args.out,
        optuna: args.optuna,
        sampler: args.sampler,
        pretrain: args.pretrain,
        lift: std::env::current_exe().context("the lift executable")?,
    };
    let summary = lift::sweep::study::run(&study, &mut |line| eprintln!("{line}")).map_err(super::flagged)?;
    println!("{summary}");
    Ok(())
}
