//! `lift env list|rollout` and `lift bench env`.

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use serde_json::json;

use lift::envs::{TASKS, TaskConfig, VecEnv};

use super::{context, write_atomic};

#[derive(Subcommand, Debug)]
pub enum EnvCommand {
    /// The built-in tasks with their observation sizes.
    List,
    /// A task's observation layouts (actor, privileged, world-model state) as markdown tables:
    /// index range, kernel constant key, content, normalization.
    Layout {
        /// Task name (`lift env list`).
        task: String,
    },
    /// Step a task and write per-step observations, reward terms and done flags as JSONL.
    Rollout {
        /// Task name (`lift env list`).
        task: String,
        #[arg(long, default_value_t = 16, value_parser = super::envs)]
        envs: usize,
        #[arg(long, default_value_t = 100, value_parser = super::count)]
        steps: usize,
        /// zero (all-zero actions: the default pose) or random (uniform in [−1, 1]).
        #[arg(long, default_value = "zero")]
        policy: String,
        #[arg(long, default_value_t = 0)]
        seed: u32,
        /// Comma-separated envs to record (default: env 0).
        #[arg(long, default_value = "0", value_delimiter = ',', value_parser = super::count_or_zero)]
        record: Vec<usize>,
        /// Record no env (only the summary: episodes, mean episode length, mean reward).
        #[arg(long)]
        no_record: bool,
        /// TOML overrides of the task preset (its `[task]` table, as for `lift pretrain --config`).
        #[arg(long)]
        config: Option<std::path::PathBuf>,
        /// Output JSONL file (written atomically).
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// Evaluate the task's reward terms with the CPU f64 oracle on states recorded elsewhere
    /// (MuJoCo orders, mapped by joint name; `scripts/playground_parity.py` writes them):
    /// a header line {joints, actuator_joints}, then one state per line. Writes one line per
    /// state: its unscaled terms, contact flags and the scales.
    Terms {
        /// Task name (`lift env list`).
        task: String,
        /// Input JSONL (see `lift::envs::parity`).
        #[arg(long)]
        states: std::path::PathBuf,
        /// TOML overrides of the task preset (its `[task]` table).
        #[arg(long)]
        config: Option<std::path::PathBuf>,
        /// Output JSONL file (written atomically).
        #[arg(long)]
        out: std::path::PathBuf,
    },
}

pub fn run(adapter: &str, cmd: EnvCommand) -> Result<()> {
    match cmd {
        EnvCommand::List => {
            for name in TASKS {
                let c = TaskConfig::preset(name)?;
                let (lift::envs::Dims { obs: o, privileged: p, .. }, w) = (c.dims(), c.wm_dim());
                println!(
                    "{name:<32} robot {:<9} actor obs {o:>3}  privileged {p:>3}  wm state {w:>2}  terrain {:?}",
                    c.robot, c.terrain
                );
            }
            Ok(())
        }
        EnvCommand::Layout { task } => {
            let c = TaskConfig::preset(&task)?;
            let model = lift::robot::RobotModel::load(&c.robot)?;
            print!("{}", lift::envs::layout::markdown_for(c.variant, model.nu()));
            Ok(())
        }
        EnvCommand::Terms { task, states, config, out } => {
            terms(&task_config(&task, config.as_deref())?, &states, &out)
        }
        EnvCommand::Rollout { task, envs, steps, policy, seed, record, no_record, config, out } => {
            let record = if no_record { Vec::new() } else { record };
            if envs == 0 || steps == 0 {
                bail!("--envs and --steps must be >= 1");
            }
            if let Some(e) = record.iter().find(|&&e| e >= envs) {
                bail!("--record: env {e} out of range (--envs {envs})");
            }
            let random = match policy.as_str() {
                "zero" => false,
                "random" => true,
                p => bail!("--policy: unknown `{p}` (expected zero or random)"),
            };
            let config = task_config(&task, config.as_deref())?;
            let ctx = context(adapter)?;
            let mut env = VecEnv::new(&ctx, config, envs).context("creating the task")?;
            env.reset(&ctx, seed)?;
            let mut body = Vec::new();
            let (mut episodes, mut falls, mut ended_steps) = (0usize, 0usize, 0usize);
            let mut length = vec![0usize; envs];
            let mut reward_sum = 0.0f64;
            for t in 0..steps {
                let actions: Vec<f32> = if random {
                    lift::envs::rng::uniform_actions(env.actions.len(), t as u32, seed, 0xac7)
                } else {
                    vec![0.0; env.actions.len()]
                };
                env.write_actions(&ctx, &actions)?;
                env.step(&ctx, 1);
                let rdone = env.rdone.read(&ctx)?;
                for e in 0..envs {
                    length[e] += 1;
                    reward_sum += rdone[3 * e] as f64;
                    let (term, trunc) = (rdone[3 * e + 1] != 0.0, rdone[3 * e + 2] != 0.0);
                    if term || trunc {
                        episodes += 1;
                        falls += term as usize;
                        ended_steps += length[e];
                        length[e] = 0;
                    }
                }
                if record.is_empty() {
                    continue;
                }
                let rows = env.read(&ctx)?;
                for &e in &record {
                    let r = &rows[e];
                    let terms: serde_json::Map<String, serde_json::Value> = env
                        .config
                        .terms()
                        .iter()
                        .zip(&r.terms)
                        .map(|(k, v)| (k.to_string(), json!(v)))
                        .collect();
                    let line = json!({
                        "step": t, "env": e, "reward": r.reward, "terminated": r.terminated,
                        "truncated": r.truncated, "terms": terms, "next_obs": r.next_obs,
                        "next_privileged": r.next_privileged, "next_wm_state": r.next_wm_state,
                        "obs": r.obs,
                    });
                    body.extend_from_slice(line.to_string().as_bytes());
                    body.push(b'\n');
                }
            }
            let mean_len = if episodes > 0 { ended_steps as f64 / episodes as f64 } else { f64::NAN };
            // The scale of every term (`reward = Σ scale · term · ctrl_dt`, then the task's clip).
            let scales = scales_json(&env.config);
            let summary = json!({
                "summary": true, "task": task, "policy": policy, "envs": envs, "steps": steps, "seed": seed,
                "episodes_ended": episodes, "terminated": falls, "truncated": episodes - falls,
                "mean_episode_length": mean_len, "mean_reward_per_step": reward_sum / (envs * steps) as f64,
                "scales": scales,
            });
            body.extend_from_slice(summary.to_string().as_bytes());
            body.push(b'\n');
            write_atomic(&out, &body)?;
            eprintln!(
                "{task}: {steps} steps × {envs} envs, {policy} policy: {episodes} episodes ended ({falls} terminated), \
                 mean length of ended episodes {mean_len:.1} steps; wrote {}",
                out.display()
            );
            Ok(())
        }
    }
}

/// Every term's scale (`reward = Σ scale · term · ctrl_dt`, then the task's clip), 0 for the
/// terms the task does not weigh.
fn scales_json(config: &TaskConfig) -> serde_json::Map<String, serde_json::Value> {
    config
        .terms()
        .iter()
        .map(|k| (k.to_string(), json!(config.scales.get(*k).copied().unwrap_or(0.0))))
        .collect()
}

/// The preset `task` with the `[task]` table of an override file applied.
fn task_config(task: &str, overrides: Option<&std::path::Path>) -> Result<TaskConfig> {
    let preset = TaskConfig::preset(task)?;
    let Some(path) = overrides else { return Ok(preset) };
    let o = lift::rl::Overrides::load(path).context("--config")?;
    let config = o.apply("task", &preset).context("--config")?;
    config.validate().with_context(|| format!("--config {}", path.display()))?;
    Ok(config)
}

/// `lift env terms`: the oracle's terms of recorded states.
fn terms(config: &TaskConfig, states: &std::path::Path, out: &std::path::Path) -> Result<()> {
    use lift::envs::parity::{OrderMap, StateRecord, StatesHeader};
    let task = &config.name;
    let model = lift::robot::RobotModel::load(&config.robot)?;
    let terrain = config.terrain_model();
    let ctrl_dt = VecEnv::default_sim(config).ctrl_dt();
    let text = std::fs::read_to_string(states).with_context(|| format!("--states {}", states.display()))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, head) =
        lines.next().with_context(|| format!("{}: empty (expected a header line)", states.display()))?;
    let header: StatesHeader =
        serde_json::from_str(head).map_err(|e| anyhow::anyhow!("{}:1: header: {e}", states.display()))?;
    let map = OrderMap::new(&model, &header).map_err(|e| anyhow::anyhow!("{}:1: {e}", states.display()))?;
    let names = config.terms();
    let mut body = Vec::new();
    let mut n = 0usize;
    for (i, line) in lines {
        let rec: StateRecord =
            serde_json::from_str(line).map_err(|e| anyhow::anyhow!("{}:{}: {e}", states.display(), i + 1))?;
        let input = map.input(&rec).map_err(|e| anyhow::anyhow!("{}:{}: {e}", states.display(), i + 1))?;
        let r = lift::envs::reference::evaluate(config, &model, &terrain, ctrl_dt, &input);
        let terms: serde_json::Map<String, serde_json::Value> =
            names.iter().zip(&r.terms).map(|(k, v)| (k.to_string(), json!(v))).collect();
        let line = json!({ "terms": terms, "terminated": r.terminated, "upstream": rec.upstream });
        body.extend_from_slice(line.to_string().as_bytes());
        body.push(b'\n');
        n += 1;
    }
    let scales = scales_json(config);
    body.extend_from_slice(
        json!({ "summary": true, "task": task, "states": n, "scales": scales }).to_string().as_bytes(),
    );
    body.push(b'\n');
    write_atomic(out, &body)?;
    eprintln!("{task}: terms of {n} recorded states; wrote {}", out.display());
    Ok(())
}

pub fn bench(adapter: &str, task: &str, envs: &[usize], steps: usize, reps: usize) -> Result<()> {
    let config = TaskConfig::preset(task)?;
    let ctx = context(adapter)?;
    let mut out = Vec::new();
    for &n in envs {
        if n == 0 || steps == 0 {
            bail!("--envs and --steps must be positive");
        }
        let (e, s) = lift::qa::bench::env(&ctx, &config, n, steps, reps)
            .with_context(|| format!("bench env at {n} envs"))?;
        let overhead = s.items_per_second / e.items_per_second - 1.0;
        eprintln!(
            "{n:>6} envs: task {:>10.0} env-steps/s, its simulator alone {:>10.0}: task overhead {:.1} %",
            e.items_per_second,
            s.items_per_second,
            100.0 * overhead
        );
        out.push(json!({ "env": e, "sim": s, "task_overhead": overhead }));
    }
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
