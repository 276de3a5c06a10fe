//! Algorithm 1 (docs/finetune.md, "The loop") and the SAC baseline, one epoch at a time.
//!
//! LIFT (and the MBPO / SSRL variants, which differ in the model and the starting networks):
//! prefill with the deterministic policy; then per epoch e: (1) fit the world model on the
//! whole env buffer (statistics refitted, early stopping); (2) collect `steps_per_epoch`
//! deterministic steps; (3) `hupts(e)` blocks of [a rollout of `rollout_starts` start states
//! over H(e) steps into the model buffer, then `updates_per_block` SAC updates on
//! `model_samples` model-buffer rows and `real_samples` env-buffer rows shuffled together];
//! (4) a deterministic evaluation. SAC: stochastic collection, `sac_updates_per_step` updates
//! per env step on the env replay, the same minibatch size, the same evaluation.

use std::time::Instant;

use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::envs::BatchEnv;
use crate::gpu::GpuContext;
use crate::rl::{Batch, EvalReport, Learner, Losses, Replay, evaluate};
use crate::wm::KnownModel;
use crate::wm::model::{ModelKind, WmConfig, WorldModel};
use crate::wm::train::{Shuffler, Trainer, WmData, fit_scaling};

use super::FtError;
use super::buffer::EnvBuffer;
use super::collect::Collector;
use super::config::{FinetuneConfig, Method};
use super::drift::{ActionResponse, Drift, action_response, drift};
use super::rollout::{Imagine, RolloutStats, judge_terms, rollout};

/// Where a resumed run continues (`ft::store`).
pub struct Resume {
    /// Epochs completed.
    pub epoch: usize,
    pub buffer: EnvBuffer,
    pub rng_state: u64,
}

/// Wall-clock seconds of each phase of an epoch.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct PhaseSeconds {
    pub model_fit: f64,
    pub collect: f64,
    pub rollout: f64,
    pub update: f64,
    pub eval: f64,
    /// The closed-loop drift and the sampled-action probes' comparison (`ft::drift`).
    #[serde(default)]
    pub drift: f64,
}

/// The world model's fit in one epoch.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ModelFit {
    pub epochs: usize,
    pub holdout_mse: f64,
    pub train_windows: usize,
}

/// What an epoch measures beside its training (`EpochReport`'s fields of the same names).
#[derive(Default)]
struct Diagnostics {
    real_terms: std::collections::BTreeMap<String, f64>,
    model_terms: std::collections::BTreeMap<String, f64>,
    drift: Option<Drift>,
    action_response: Option<ActionResponse>,
}

/// One epoch (a line of `metrics.jsonl`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct EpochReport {
    pub epoch: usize,
    pub method: Method,
    /// Target-env steps so far (prefill included).
    pub env_steps: usize,
    pub updates: u64,
    pub hupts: usize,
    pub horizon: usize,
    pub model_capacity: usize,
    pub model_fit: Option<ModelFit>,
    /// Imagined rows kept, dropped (non-finite), their mean reward, done fraction and reward
    /// terms.
    pub rollout: RolloutStats,
    /// The same reward terms of the first rollout block's start rows as recorded in the target
    /// (their own actions and reached states, judged by the code that judges imagined ones):
    /// what the target pays beside what imagination pays.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub real_terms: std::collections::BTreeMap<String, f64>,
    /// The same rows' terms with the reached state the model predicts for their recorded
    /// actions (one step, the mean): the model's part of the gap between the two above, apart
    /// from the stochastic actor's and the horizon's.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub model_terms: std::collections::BTreeMap<String, f64>,
    /// The model's closed-loop drift under the policy of this epoch, before its updates, from
    /// the rows it has just collected (`ft::drift`; None without a model or a speed to read).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drift: Option<Drift>,
    /// The model's answer to the stochastic actor's sampled actions against the simulated
    /// target's, at the states this epoch's collection probed (`FinetuneConfig::probe_every`;
    /// `ft::drift::action_response`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub action_response: Option<ActionResponse>,
    /// Imagined env-steps per second (rows / rollout seconds).
    pub rollout_steps_per_s: f64,
    /// Mean return of the collection episodes that ended this epoch.
    pub collect_return: Option<f64>,
    pub eval: EvalReport,
    pub alpha: f64,
    pub losses: Losses,
    pub seconds: PhaseSeconds,
}

pub struct Finetuner<C: Collector, I: Imagine, E: BatchEnv> {
    pub config: FinetuneConfig,
    pub method: Method,
    pub learner: Learner,
    /// The world model and its optimizer (None for SAC).
    pub trainer: Option<Trainer>,
    pub collector: C,
    pub imagine: I,
    pub eval_env: E,
    pub eval_steps: usize,
    pub env_buffer: EnvBuffer,
    /// LIFT: the model buffer (imagined rows and every real one); SAC: the env replay.
    pub replay: Replay,
    /// The next epoch to run.
    pub epoch: usize,
    plain: Device,
    rng: Shuffler,
    losses: Losses,
    returns_seen: usize,
}

/// Insert `b` into `replay`, only its newest rows where it is larger than the ring.
fn insert_newest(replay: &mut Replay, b: Batch) {
    let (n, cap) = (b.rows(), replay.capacity);
    replay.insert(if n > cap { b.narrow(n - cap, cap) } else { b });
}

fn index_tensor(idx: Vec<i64>, dev: &Device) -> Tensor<1, Int> {
    let n = idx.len();
    Tensor::from_data(TensorData::new(idx, [n]), dev)
}

impl<C: Collector, I: Imagine, E: BatchEnv> Finetuner<C, I, E> {
    /// A finetuner of `learner` (pretrained, or fresh for SSRL) with `model` (None for SAC) on
    /// the training device `plain` (the learner's plain device). Sets the finetuning SAC
    /// settings and, unless `resume` continues a run, a fresh temperature; the optimizer moments
    /// and the normalizer are kept.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        config: FinetuneConfig,
        method: Method,
        mut learner: Learner,
        model: Option<WorldModel>,
        collector: C,
        imagine: I,
        eval_env: E,
        eval_steps: usize,
        plain: &Device,
        resume: Option<Resume>,
    ) -> Result<Self, FtError> {
        config.validate()?;
        if method.uses_model() != model.is_some() {
            return Err(FtError::Config(format!(
                "method {method:?} {} a world model",
                if method.uses_model() { "needs" } else { "takes no" }
            )));
        }
        let dims = collector.dims();
        let eval_dims = eval_env.dims();
        if dims.learner() != eval_dims {
            return Err(FtError::Config("the evaluation env's sizes differ from the target's".into()));
        }
        if learner.dims() != eval_dims {
            return Err(FtError::Config(format!(
                "the policy has (obs, privileged, action) sizes {}, the target {eval_dims}",
                learner.dims()
            )));
        }
        if let Some(m) = &model
            && (m.dims.state, m.dims.action) != (dims.wm, dims.action)
        {
            return Err(FtError::Config(format!(
                "the world model has (state, action) sizes ({}, {}), the target ({}, {})",
                m.dims.state, m.dims.action, dims.wm, dims.action
            )));
        }
        let sac = &mut learner.sac.config;
        sac.lr_actor = config.lr;
        sac.lr_critic = config.lr;
        sac.lr_alpha = config.lr_alpha;
        sac.gamma = config.gamma;
        sac.tau = config.tau;
        sac.reward_scale = config.reward_scale;
        sac.target_entropy_coef = config.target_entropy_coef;
        sac.batch = config.minibatch();
        let (epoch, env_buffer, rng) = match resume {
            Some(r) => {
                if r.buffer.dims != dims {
                    return Err(FtError::Config(
                        "the saved env buffer's sizes differ from the target's".into(),
                    ));
                }
                (r.epoch, r.buffer, Shuffler::from_state(r.rng_state))
            }
            None => {
                learner.sac.reset_temperature(config.init_log_alpha);
                (0, EnvBuffer::new(dims, config.env_buffer), Shuffler::new(config.seed ^ 0xf1e7))
            }
        };
        learner.sac.device.seed(config.seed.wrapping_add(epoch as u64));
        let trainer = model.map(|m| Trainer::new(m, plain));
        let cap = if method.uses_model() { config.model_capacity(epoch) } else { config.env_buffer };
        let replay = Replay::new(cap, eval_dims, &learner.sac.device);
        let mut ft = Self {
            env_buffer,
            rng,
            config,
            method,
            learner,
            trainer,
            collector,
            imagine,
            eval_env,
            eval_steps,
            replay,
            epoch,
            plain: plain.clone(),
            losses: Losses::default(),
            returns_seen: 0,
        };
        if ft.epoch > 0 && !ft.method.uses_model() {
            // The SAC baseline's replay is the env buffer: refill it.
            let n = ft.env_buffer.len();
            let dev = ft.learner.sac.device.clone();
            for start in (0..n).step_by(4096) {
                let idx: Vec<usize> = (start..(start + 4096).min(n)).collect();
                let b = ft.env_buffer.batch(&idx, &dev);
                insert_newest(&mut ft.replay, b);
            }
        }
        Ok(ft)
    }

    /// The state of the real-row sampler (saved with a checkpoint).
    pub fn rng_state(&self) -> u64 {
        self.rng.state()
    }

    fn stochastic(&self) -> bool {
        self.method == Method::Sac
    }

    /// Collect `steps` real transitions into the env buffer, the replay and the normalizer;
    /// the SAC baseline updates after each step.
    fn collect(&mut self, ctx: &GpuContext, steps: usize) -> Result<(), FtError> {
        let per_step = if self.method == Method::Sac && self.epoch_started() { 1 } else { steps };
        let mut left = steps;
        while left > 0 {
            let k = per_step.min(left);
            let rows = self.collector.collect(ctx, &self.learner, k, self.stochastic())?;
            let mut kept = 0;
            for r in rows {
                kept += self.env_buffer.push(r) as usize;
            }
            left -= k;
            if kept == 0 {
                continue;
            }
            // The rows just pushed are the last `kept` of the buffer (all of it if they
            // outnumber its capacity).
            let n = self.env_buffer.len();
            let kept = kept.min(n);
            let idx: Vec<usize> = (n - kept..n).collect();
            let batch = self.env_buffer.batch(&idx, &self.learner.sac.device);
            if self.learner.normalize {
                self.learner.obs_norm.update(batch.obs.clone());
                self.learner.priv_norm.update(batch.privileged.clone());
            }
            insert_newest(&mut self.replay, batch);
            if self.method == Method::Sac && self.epoch_started() {
                for _ in 0..self.config.sac_updates_per_step * k {
                    let b = self.replay.gather(
                        self.replay.sample_indices(self.config.minibatch(), &self.learner.sac.device),
                    );
                    self.update(b);
                }
            }
        }
        Ok(())
    }

    /// Whether prefill is over (updates start with epoch 0).
    fn epoch_started(&self) -> bool {
        self.env_buffer.pushed >= self.config.prefill_steps
    }

    fn update(&mut self, f: Batch) {
        let l = &self.learner;
        let b = Batch {
            obs: l.norm_obs(f.obs),
            privileged: l.norm_priv(f.privileged),
            next_obs: l.norm_obs(f.next_obs),
            next_privileged: l.norm_priv(f.next_privileged),
            ..f
        };
        self.losses = self.learner.sac.update(b);
    }

    /// Prefill: `prefill_steps` target steps with the policy (deterministic for LIFT).
    pub fn prefill(&mut self, ctx: &GpuContext) -> Result<(), FtError> {
        let steps = self.config.prefill_steps.saturating_sub(self.env_buffer.pushed);
        self.collect(ctx, steps)
    }

    /// Fit the world model on the env buffer; None without a model.
    fn fit_model(&mut self) -> Result<Option<ModelFit>, FtError> {
        let Some(trainer) = self.trainer.as_mut() else { return Ok(None) };
        let data = WmData::from_transitions(vec![self.env_buffer.transitions()]);
        if self.config.refit_statistics || trainer.model.scaling.is_identity() {
            let spec: Option<KnownModel> = trainer.model.spec.clone();
            let scaling = fit_scaling(&data, &trainer.model.config, trainer.model.dims, spec.as_ref())?;
            let dev = trainer.device.clone();
            trainer.model.set_scaling(scaling, &dev);
        }
        let summary = trainer.fit(&data, |_, _| Ok(()))?;
        let mse = summary.best_holdout_mse.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(Some(ModelFit { epochs: summary.epochs, holdout_mse: mse, train_windows: summary.train_windows }))
    }

    fn sample_real(&mut self, n: usize) -> Vec<usize> {
        let len = self.env_buffer.len() as u64;
        (0..n).map(|_| (self.rng.next_u64() % len) as usize).collect()
    }

    /// Rollout blocks with their updates (LIFT's step 3).
    fn imagine_and_update(
        &mut self,
        ctx: &GpuContext,
        secs: &mut PhaseSeconds,
    ) -> Result<(RolloutStats, Diagnostics), FtError> {
        let e = self.epoch;
        let cfg = self.config.clone();
        let h = cfg.horizon(e);
        let cap = cfg.model_capacity(e);
        if cap != self.replay.capacity {
            self.replay = self.replay.resized(cap);
        }
        let trainer = self.trainer.as_ref().expect("a model-based method has its model");
        let model = trainer.model.for_prediction(&self.plain);
        let dev = self.learner.sac.device.clone();
        let t = Instant::now();
        let plain = self.plain.clone();
        let mut predict = |s: Tensor<2>, a: Tensor<2>| -> Result<Tensor<2>, FtError> {
            Ok(model.predict(s.to_device(&plain), a.to_device(&plain), true)?.mean.to_device(&dev))
        };
        let mut diag = Diagnostics::default();
        if cfg.drift_horizon > 0 {
            diag.drift = drift(
                ctx,
                &mut predict,
                &self.learner,
                &mut self.imagine,
                &self.env_buffer,
                cfg.steps_per_epoch,
                cfg.rollout_starts,
                cfg.drift_horizon,
            )?;
        }
        let probes = self.collector.take_probes();
        diag.action_response =
            action_response(ctx, &mut predict, &mut self.imagine, &probes, cfg.rollout_starts, &dev)?;
        secs.drift = t.elapsed().as_secs_f64();
        let mut total = RolloutStats::default();
        let (mut reward_sum, mut done_sum, mut noise_sum) = (0.0, 0.0, 0.0);
        for block in 0..cfg.hupts(e) {
            let t = Instant::now();
            let idx = self.sample_real(cfg.rollout_starts);
            if block == 0 {
                let (s, a, next) = self.env_buffer.wm_transitions(&idx, &dev);
                let pred = model.predict(
                    s.clone().to_device(&self.plain),
                    a.clone().to_device(&self.plain),
                    true,
                )?;
                let pred = pred.mean.to_device(&dev);
                diag.real_terms = judge_terms(ctx, &mut self.imagine, (s.clone(), a.clone(), next))?;
                diag.model_terms = judge_terms(ctx, &mut self.imagine, (s, a, pred))?;
            }
            let starts = self.env_buffer.starts(&idx, &dev);
            let (batch, st) = rollout(
                ctx,
                &model,
                &self.plain,
                &self.learner,
                &mut self.imagine,
                starts,
                h,
                if cfg.obs_noise { cfg.obs_noise_scale } else { 0.0 },
                cfg.imagination_std_scale,
            )?;
            total.rows += st.rows;
            total.nonfinite += st.nonfinite;
            reward_sum += st.mean_reward * st.rows as f64;
            done_sum += st.done_fraction * st.rows as f64;
            noise_sum += st.obs_noise_std;
            for (k, v) in &st.terms {
                *total.terms.entry(k.clone()).or_insert(0.0) += v * st.rows as f64;
            }
            if let Some(b) = batch {
                insert_newest(&mut self.replay, b);
            }
            secs.rollout += t.elapsed().as_secs_f64();
            let t = Instant::now();
            if self.replay.len > 0 {
                let model_rows = self.replay.gather(self.replay.sample_indices(cfg.model_samples, &dev));
                let real_idx = self.sample_real(cfg.real_samples);
                let mixed = Batch::cat(vec![model_rows, self.env_buffer.batch(&real_idx, &dev)]);
                let mut order: Vec<i64> = (0..mixed.rows() as i64).collect();
                self.rng.shuffle(&mut order);
                let mixed = mixed.select(index_tensor(order, &dev));
                let mb = cfg.minibatch();
                for u in 0..cfg.updates_per_block {
                    self.update(mixed.narrow(u * mb, mb));
                }
            }
            secs.update += t.elapsed().as_secs_f64();
        }
        if total.rows > 0 {
            total.mean_reward = reward_sum / total.rows as f64;
            total.done_fraction = done_sum / total.rows as f64;
            total.terms.values_mut().for_each(|v| *v /= total.rows as f64);
        }
        total.obs_noise_std = noise_sum / cfg.hupts(e).max(1) as f64;
        Ok((total, diag))
    }

    /// The deterministic evaluation on the evaluation envs (what each epoch ends with).
    pub fn evaluate(&mut self, ctx: &GpuContext) -> Result<EvalReport, FtError> {
        Ok(evaluate(ctx, &self.learner, &mut self.eval_env, self.config.eval_seed, self.eval_steps)?)
    }

    /// One epoch of the method; prefill first if it has not run.
    pub fn run_epoch(&mut self, ctx: &GpuContext) -> Result<EpochReport, FtError> {
        self.prefill(ctx)?;
        let mut secs = PhaseSeconds::default();
        let e = self.epoch;
        let step = Some(("epoch", e as u64));
        crate::io::doing("finetuning: the world model's fit", step);
        let t = Instant::now();
        let model_fit = self.fit_model()?;
        secs.model_fit = t.elapsed().as_secs_f64();
        crate::io::doing("finetuning: collecting target transitions", step);
        let t = Instant::now();
        self.collect(ctx, self.config.steps_per_epoch)?;
        secs.collect = t.elapsed().as_secs_f64();
        crate::io::doing("finetuning: imagination rollouts and updates", step);
        let (rollout, Diagnostics { real_terms, model_terms, drift, action_response }) =
            if self.method.uses_model() {
                self.imagine_and_update(ctx, &mut secs)?
            } else {
                // The SAC baseline's updates happened during collection.
                Default::default()
            };
        crate::io::doing("finetuning: the evaluation", step);
        let t = Instant::now();
        let eval = self.evaluate(ctx)?;
        secs.eval = t.elapsed().as_secs_f64();
        let returns = self.collector.finished_returns();
        let new = &returns[self.returns_seen.min(returns.len())..];
        let collect_return = (!new.is_empty()).then(|| new.iter().sum::<f64>() / new.len() as f64);
        self.returns_seen = returns.len();
        let report = EpochReport {
            epoch: e,
            method: self.method,
            env_steps: self.env_buffer.pushed + self.env_buffer.rejected,
            updates: self.learner.sac.updates,
            hupts: if self.method.uses_model() { self.config.hupts(e) } else { 0 },
            horizon: if self.method.uses_model() { self.config.horizon(e) } else { 0 },
            model_capacity: self.replay.capacity,
            model_fit,
            rollout_steps_per_s: rollout.rows as f64 / secs.rollout.max(1e-9),
            rollout,
            real_terms,
            model_terms,
            drift,
            action_response,
            collect_return,
            eval,
            alpha: self.learner.sac.alpha() as f64,
            losses: self.losses,
            seconds: secs,
        };
        self.epoch += 1;
        Ok(report)
    }
}

/// A fresh world model (SSRL, `--wm none`) of `dims` with the known physics `spec` (a physics
/// model) or none (an ensemble): random weights, identity statistics until the first fit.
pub fn fresh_model(
    device: &Device,
    config: &WmConfig,
    dims: crate::wm::model::WmDims,
    spec: Option<crate::wm::KnownModel>,
) -> Result<WorldModel, FtError> {
    let out = if config.model == ModelKind::Physics { dims.force } else { dims.state };
    let scaling = crate::wm::model::Scaling {
        input_mean: vec![0.0; dims.state + dims.action],
        input_std: vec![1.0; dims.state + dims.action],
        output_mean: vec![0.0; out],
        output_std: vec![1.0; out],
    };
    // Seeded initial weights (the model's seed fixes them).
    device.seed(config.seed ^ 0x1417_1417);
    Ok(WorldModel::new(config.clone(), dims, scaling, spec, device)?)
}

/// The learner a finetuning run starts from, and the pretraining run's training config: the
/// checkpoint of `policy_dir`, or for SSRL fresh networks of its sizes and settings.
pub fn start_learner(
    method: Method,
    policy_dir: &std::path::Path,
    dims: crate::envs::Dims,
    device: &Device,
) -> Result<(Learner, crate::rl::TrainConfig), FtError> {
    let st = crate::rl::checkpoint::read_state(policy_dir).map_err(crate::rl::RlError::from)?;
    let learner = if method == Method::Ssrl {
        device.seed(u64::from(st.config.seed) ^ 0x1417_1417);
        Learner::new(st.config.sac.clone(), dims, device, st.config.normalize)
    } else {
        crate::rl::checkpoint::load(policy_dir, dims, device).map_err(crate::rl::RlError::from)?.0
    };
    Ok((learner, st.config))
}
