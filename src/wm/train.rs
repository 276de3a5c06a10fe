//! Training a world model from transition logs (docs/wm.md, "Training"): the statistics
//! fitted on the data at every call, a held-out split per chunk, H-step minibatches of one
//! env's consecutive transitions, Adam, and early stopping on the held-out MSE with each
//! member's best parameters restored (the ensemble's elites are the best members). The data
//! are read chunk by chunk, so a corpus larger than memory trains; chunks are kept in memory
//! when they all fit in `cache_rows`.

use std::borrow::Cow;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rayon::prelude::*;

use super::WmError;
use super::data::{LogInfo, Transitions, Window};
use super::host::{HostWindows, HostWm, host_trainable};
use super::known::KnownModel;
use super::model::{ModelKind, Scaling, WindowBatch, WmConfig, WmDims, WorldModel};

/// A small deterministic generator (SplitMix64) for shuffles.
#[derive(Clone, Debug)]
pub struct Shuffler(u64);

impl Shuffler {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// The generator's state (to continue it after a restart: `from_state`).
    pub fn state(&self) -> u64 {
        self.0
    }
    pub fn from_state(state: u64) -> Self {
        Self(state)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// A standard normal draw (Box–Muller, one of the pair).
    pub fn normal(&mut self) -> f64 {
        let u = |x: u64| ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(self.next_u64()), u(self.next_u64()));
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
    /// Fisher–Yates.
    pub fn shuffle<T>(&mut self, x: &mut [T]) {
        for i in (1..x.len()).rev() {
            let j = (self.next_u64() % (i as u64 + 1)) as usize;
            x.swap(i, j);
        }
    }
}

/// The training data: one or many logs, their chunks, optionally cached.
pub struct WmData {
    pub logs: Vec<LogInfo>,
    /// (log, chunk) of every chunk.
    pub chunks: Vec<(usize, usize)>,
    cache: Option<Vec<Transitions>>,
}

impl WmData {
    /// The chunks of `logs`; kept in memory if their rows total at most `cache_rows`.
    pub fn new(logs: Vec<LogInfo>, cache_rows: usize) -> Result<Self, WmError> {
        let chunks: Vec<(usize, usize)> =
            logs.iter().enumerate().flat_map(|(l, log)| (0..log.chunks.len()).map(move |c| (l, c))).collect();
        let rows: usize = logs.iter().map(|l| l.rows).sum();
        let mut data = Self { logs, chunks, cache: None };
        if rows <= cache_rows {
            let all = (0..data.chunks.len()).map(|i| data.read(i)).collect::<Result<Vec<_>, _>>()?;
            data.cache = Some(all);
        }
        Ok(data)
    }

    /// Data already in memory, one set of consecutive transitions per chunk.
    pub fn from_transitions(sets: Vec<Transitions>) -> Self {
        Self { logs: Vec::new(), chunks: (0..sets.len()).map(|i| (i, 0)).collect(), cache: Some(sets) }
    }

    fn read(&self, i: usize) -> Result<Transitions, WmError> {
        let (l, c) = self.chunks[i];
        self.logs[l].read_chunk(c)
    }

    /// Chunk `i`'s transitions.
    pub fn chunk(&self, i: usize) -> Result<Cow<'_, Transitions>, WmError> {
        match &self.cache {
            Some(c) => Ok(Cow::Borrowed(&c[i])),
            None => Ok(Cow::Owned(self.read(i)?)),
        }
    }

    pub fn rows(&self) -> usize {
        match &self.cache {
            Some(c) => c.iter().map(Transitions::rows).sum(),
            None => self.logs.iter().map(|l| l.rows).sum(),
        }
    }
}

/// The training and held-out windows of one chunk: the windows shuffled with a seed of the
/// chunk, the first ⌊fraction · ⌊n / batch⌋⌋ batches held out.
pub fn split_windows(
    t: &Transitions,
    horizon: usize,
    config: &WmConfig,
    chunk: usize,
) -> (Vec<Window>, Vec<Window>) {
    let mut w = t.windows(horizon);
    Shuffler::new(config.seed ^ (chunk as u64).wrapping_mul(0x2545_F491_4F6C_DD1D)).shuffle(&mut w);
    let held = ((config.holdout_fraction * (w.len() / config.batch) as f64).floor() as usize) * config.batch;
    let train = w.split_off(held);
    (train, w)
}

/// The host tensors of a batch of windows.
pub fn window_batch(t: &Transitions, windows: &[Window], device: &Device) -> WindowBatch {
    let (d, a, n) = (t.state_dim, t.action_dim, t.rows());
    let b = windows.len();
    let h = windows[0].mask.len();
    let mut state = Vec::with_capacity(b * d);
    let mut actions = vec![vec![0.0f32; b * a]; h];
    let mut targets = vec![vec![0.0f32; b * d]; h];
    let mut masks = vec![vec![0.0f32; b]; h];
    for (i, w) in windows.iter().enumerate() {
        state.extend_from_slice(t.state_row(w.start));
        for k in 0..h {
            let r = w.start + k * t.envs;
            if w.mask[k] > 0.0 && r < n {
                actions[k][i * a..(i + 1) * a].copy_from_slice(t.action_row(r));
                targets[k][i * d..(i + 1) * d].copy_from_slice(t.next_state_row(r));
                masks[k][i] = 1.0;
            } else if k > 0 {
                // Keep stepping with the last action (the step is masked).
                let prev = actions[k - 1][i * a..(i + 1) * a].to_vec();
                actions[k][i * a..(i + 1) * a].copy_from_slice(&prev);
            }
        }
    }
    let t2 = |x: Vec<f32>, c: usize| Tensor::from_data(TensorData::new(x, [b, c]), device);
    WindowBatch {
        state: t2(state, d),
        actions: actions.into_iter().map(|x| t2(x, a)).collect(),
        targets: targets.into_iter().map(|x| t2(x, d)).collect(),
        masks: masks.into_iter().map(|x| t2(x, 1)).collect(),
    }
}

/// Running mean and variance (Chan et al.'s parallel update).
#[derive(Clone, Debug)]
struct Moments {
    n: f64,
    mean: Vec<f64>,
    m2: Vec<f64>,
}

impl Moments {
    fn new(dim: usize) -> Self {
        Self { n: 0.0, mean: vec![0.0; dim], m2: vec![0.0; dim] }
    }
    fn push(&mut self, x: impl Iterator<Item = f64>) {
        self.n += 1.0;
        for (i, v) in x.enumerate() {
            let d = v - self.mean[i];
            self.mean[i] += d / self.n;
            self.m2[i] += d * (v - self.mean[i]);
        }
    }
    fn std(&self, eps: f64) -> Vec<f32> {
        self.m2.iter().map(|m| ((m / self.n.max(1.0)).sqrt() + eps) as f32).collect()
    }
    fn mean(&self) -> Vec<f32> {
        self.mean.iter().map(|&m| m as f32).collect()
    }
}

/// Fit the statistics (docs/wm.md, "Training") on the training rows of `data` (finite rows only):
/// the z-score of `[state, action]` (std + eps) and the scale of the mean output: the state delta
/// for the ensemble, an inverse-dynamics estimate of the residual force on up to `scale_rows` rows
/// for the physics model.
pub fn fit_scaling(
    data: &WmData,
    config: &WmConfig,
    dims: WmDims,
    spec: Option<&KnownModel>,
) -> Result<Scaling, WmError> {
    let mut input = Moments::new(dims.state + dims.action);
    let out_dim = if config.model == ModelKind::Physics { dims.force } else { dims.state };
    let mut output = Moments::new(out_dim);
    let mut sampled = 0usize;
    for i in 0..data.chunks.len() {
        let t = data.chunk(i)?;
        let rows: Vec<usize> = (0..t.rows()).filter(|&r| t.finite[r]).collect();
        for &r in &rows {
            input.push(t.state_row(r).iter().chain(t.action_row(r)).map(|&x| x as f64));
        }
        match config.model {
            ModelKind::Ensemble => {
                for &r in &rows {
                    output.push(t.next_state_row(r).iter().zip(t.state_row(r)).map(|(a, b)| (a - b) as f64));
                }
            }
            ModelKind::Physics => {
                let step = spec.expect("physics spec");
                let take = config.scale_rows.saturating_sub(sampled).min(rows.len());
                let stride = (rows.len() / take.max(1)).max(1);
                let picked: Vec<usize> = rows.iter().step_by(stride).take(take).copied().collect();
                let widen = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<_>>();
                let forces: Vec<Vec<f64>> = picked
                    .par_iter()
                    .filter_map(|&r| {
                        step.force_estimate(
                            &widen(t.state_row(r)),
                            &widen(t.action_row(r)),
                            &widen(t.next_state_row(r)),
                        )
                        .ok()
                        .filter(|f| f.iter().all(|x| x.is_finite()))
                    })
                    .collect();
                sampled += picked.len();
                for f in forces {
                    output.push(f.into_iter());
                }
            }
        }
    }
    if input.n < 1.0 {
        return Err(WmError::Data("the training data hold no finite transition".into()));
    }
    Ok(Scaling {
        input_mean: input.mean(),
        input_std: input.std(config.zscore_eps),
        output_mean: output.mean(),
        output_std: output.std(config.zscore_eps),
    })
}

/// One epoch's record in `metrics.jsonl`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct EpochRecord {
    /// Epochs trained (0: the model before training).
    pub epoch: usize,
    /// Mean training NLL over the epoch's batches (none before training).
    pub train_nll: Option<f64>,
    /// Held-out NLL and MSE (normalized space, masked, mean over the H steps), per member.
    pub holdout_nll: f64,
    pub holdout_mse: Vec<f64>,
    /// Held-out MSE of each of the H steps (member mean).
    pub holdout_mse_steps: Vec<f64>,
    pub batches: usize,
    pub seconds: f64,
    /// Gradient steps per second over the epoch.
    pub steps_per_s: f64,
    /// Windows skipped for non-finite values.
    pub nonfinite_rows: usize,
}

/// Held-out evaluation of a model.
#[derive(Clone, Debug)]
pub struct Holdout {
    pub nll: f64,
    pub mse: Vec<f64>,
    pub mse_steps: Vec<f64>,
    pub windows: usize,
}

/// What training did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TrainSummary {
    pub epochs: usize,
    pub stopped_early: bool,
    pub best_holdout_mse: Vec<f64>,
    pub elites: Vec<usize>,
    pub train_windows: usize,
    pub holdout_windows: usize,
    pub nonfinite_rows: usize,
}

/// Where early stopping stands after an epoch: what a checkpoint keeps so a resumed `fit`
/// continues with the next epoch as if it had not stopped (same shuffles, same patience).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitProgress {
    /// The last finished epoch (0: only the initial evaluation).
    pub epoch: usize,
    /// Each member's best held-out MSE so far (none before its first finite one).
    pub best: Vec<Option<f64>>,
    /// Epochs since the last improvement.
    pub since: usize,
    /// The shuffle generator's state (`Shuffler::state`).
    pub shuffler: u64,
    pub stopped_early: bool,
}

/// What `Trainer::fit_from` hands to its callback after every epoch: the current model, the
/// early-stopping state, each member's best parameters and the optimizer's state.
pub struct FitState<'a> {
    pub model: &'a WorldModel,
    pub progress: FitProgress,
    best_nets: &'a [Option<crate::nn::Mlp>],
    trainer_opt: &'a Optimizer,
}

impl FitState<'_> {
    /// The networks with each member at its best parameters so far (the current ones where a
    /// member has none yet).
    pub fn best_net(&self) -> super::model::WmNet {
        let mut net = self.model.net.clone();
        for (m, b) in self.best_nets.iter().enumerate() {
            if let Some(b) = b {
                net.members[m] = b.clone();
            }
        }
        net
    }

    pub fn optimizer(&self) -> burn::optim::OptimizerRecord {
        self.trainer_opt.record()
    }
}

/// A `fit` to continue: the progress and best parameters a checkpoint saved (the optimizer's
/// state goes to `Trainer::load_optimizer`).
pub struct FitResume {
    pub progress: FitProgress,
    pub best_net: super::model::WmNet,
}

/// Where the parameters train: burn's Adam over the autodiff graph, or the fused host path
/// (`wm::host`), which holds the parameters and moments itself between `Trainer::sync` calls.
enum Optimizer {
    Burn(ModuleOptimizer),
    Host(Box<HostWm>),
}

impl Optimizer {
    /// burn's optimizer record (the host path writes the same layout).
    fn record(&self) -> burn::optim::OptimizerRecord {
        match self {
            Self::Burn(o) => o.to_record(),
            Self::Host(h) => h.optimizer_record(),
        }
    }
}

/// A world model with its optimizer.
pub struct Trainer {
    /// The model. On the host path its networks are brought up to date by `sync` (which `fit`
    /// and `fit_from` call before every evaluation and at the end); after `step` alone, call it
    /// before reading the networks.
    pub model: WorldModel,
    opt: Optimizer,
    /// The device the model trains on (burn's autodiff device, or the plain CPU device on the
    /// host path, which builds no graph), and its plain device (evaluation).
    pub device: Device,
    pub plain: Device,
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

impl Trainer {
    /// A trainer for `model` on `device`: the fused host path where `device` is the CPU backend
    /// (flex), `WmConfig::fused` is set and the model is one the host path trains
    /// (`wm::host::host_trainable`); burn's autodiff on `device` otherwise.
    pub fn new(model: WorldModel, device: &Device) -> Self {
        let plain = device.clone();
        if model.config.fused && *device == Device::flex() && host_trainable(&model) {
            let model = model.valid_on(device);
            let host = HostWm::new(&model.net);
            return Self { model, opt: Optimizer::Host(Box::new(host)), device: plain.clone(), plain };
        }
        let device = device.clone().autodiff();
        let model = model.to_device(&device);
        Self { model, opt: Optimizer::Burn(AdamConfig::new().init()), device, plain }
    }

    /// Whether the steps take the fused host path.
    pub fn is_host(&self) -> bool {
        matches!(self.opt, Optimizer::Host(_))
    }

    /// Bring `model`'s networks up to date with the host path's parameters (nothing to do on
    /// burn's path).
    pub fn sync(&mut self) {
        if let Optimizer::Host(h) = &self.opt {
            self.model.net = h.write_back(self.model.net.clone());
        }
    }

    /// `net` on this trainer's device, trainable there (burn's path) or plain (the host path).
    fn adopt(&self, net: super::model::WmNet) -> super::model::WmNet {
        match self.opt {
            Optimizer::Burn(_) => net.fork(&self.device).train(),
            Optimizer::Host(_) => net.valid().fork(&self.device),
        }
    }

    /// The optimizer's state as burn's record (the same file whichever path trained).
    pub fn optimizer_record(&self) -> burn::optim::OptimizerRecord {
        self.opt.record()
    }

    /// Restore the optimizer's state (moments, step count) from a checkpoint (burn's record,
    /// whichever path wrote it).
    pub fn load_optimizer(&mut self, record: burn::optim::OptimizerRecord) -> Result<(), WmError> {
        match &mut self.opt {
            Optimizer::Burn(o) => {
                let opt = std::mem::replace(o, AdamConfig::new().init());
                *o = opt.load_record(record);
                Ok(())
            }
            Optimizer::Host(h) => h.load_optimizer(record),
        }
    }

    /// One gradient step on `batch`; returns the NLL. A non-finite loss is an error and leaves
    /// the parameters as they were.
    pub fn step(&mut self, batch: &WindowBatch) -> Result<f64, WmError> {
        let finite = |nll: f64| {
            if nll.is_finite() {
                Ok(nll)
            } else {
                Err(WmError::Numeric(format!("world-model loss is {nll} (non-finite); training stopped")))
            }
        };
        match &mut self.opt {
            Optimizer::Host(h) => finite(h.step(&self.model, &HostWindows::of(batch))?),
            Optimizer::Burn(opt) => {
                let loss = self.model.loss(batch)?;
                let nll = finite(scalar(loss.nll.clone().detach()))?;
                let mut grads = loss.total.backward();
                let g = GradientsParams::from_module(&mut grads, &self.model.net);
                self.model.net = opt.step(self.model.config.lr, self.model.net.clone(), g);
                Ok(nll)
            }
        }
    }

    /// The held-out NLL and MSE over `windows` of every chunk (`held[i]` for chunk i).
    pub fn holdout(&self, data: &WmData, held: &[Vec<Window>]) -> Result<Holdout, WmError> {
        let model = self.model.for_prediction(&self.plain);
        let members = model.net.members.len();
        let h = model.config.horizon;
        let (mut nll, mut mse, mut steps, mut count) = (0.0, vec![0.0; members], vec![0.0; h], 0usize);
        for (i, w) in held.iter().enumerate() {
            if w.is_empty() {
                continue;
            }
            let t = data.chunk(i)?;
            for b in w.chunks(model.config.batch) {
                let batch = window_batch(&t, b, &self.plain);
                let loss = model.loss(&batch)?;
                let n = b.len() as f64;
                nll += scalar(loss.nll.detach()) * n;
                for (m, x) in loss.mse_members.into_iter().enumerate() {
                    mse[m] += scalar(x.detach()) * n;
                }
                for (k, x) in loss.mse_steps.into_iter().enumerate() {
                    steps[k] += scalar(x.detach()) * n;
                }
                count += b.len();
            }
        }
        let c = count.max(1) as f64;
        Ok(Holdout {
            nll: nll / c,
            mse: mse.into_iter().map(|x| x / c).collect(),
            mse_steps: steps.into_iter().map(|x| x / c).collect(),
            windows: count,
        })
    }

    /// Train on `data` until early stopping (or `max_epochs`), calling `on_epoch` after every
    /// epoch (metrics, progress, checkpoints). Each member's best parameters are restored at
    /// the end; the ensemble's elites are its best members on the held-out MSE. With no
    /// held-out windows (under 5 batches of data) the training MSE decides instead.
    pub fn fit(
        &mut self,
        data: &WmData,
        mut on_epoch: impl FnMut(&EpochRecord, &WorldModel) -> Result<(), WmError>,
    ) -> Result<TrainSummary, WmError> {
        self.fit_from(data, None, |r, s| on_epoch(r, s.model))
    }

    /// `fit`, continued from a checkpoint's `resume` when given (the epochs after its last
    /// one, with its shuffle state, patience count and best members), calling `on_epoch` with
    /// everything a checkpoint needs to continue again.
    pub fn fit_from(
        &mut self,
        data: &WmData,
        resume: Option<FitResume>,
        mut on_epoch: impl FnMut(&EpochRecord, &FitState<'_>) -> Result<(), WmError>,
    ) -> Result<TrainSummary, WmError> {
        let cfg = self.model.config.clone();
        let mut splits = Vec::with_capacity(data.chunks.len());
        let mut nonfinite = 0;
        for i in 0..data.chunks.len() {
            let t = data.chunk(i)?;
            nonfinite += t.nonfinite_rows();
            splits.push(split_windows(&t, cfg.horizon, &cfg, i));
        }
        let held: Vec<Vec<Window>> = splits.iter().map(|s| s.1.clone()).collect();
        let train_windows: usize = splits.iter().map(|s| s.0.len()).sum();
        let holdout_windows: usize = held.iter().map(Vec::len).sum();
        if train_windows < cfg.batch {
            return Err(WmError::Data(format!(
                "{train_windows} training windows of {} steps, fewer than one batch of {}",
                cfg.horizon, cfg.batch
            )));
        }
        let members = self.model.net.members.len();
        let mut best = vec![f64::INFINITY; members];
        let mut best_nets: Vec<Option<crate::nn::Mlp>> = vec![None; members];
        let mut since = 0usize;
        let mut rng = Shuffler::new(cfg.seed);
        let mut epochs = 0;
        let mut stopped_early = false;
        let mut first = 0;
        if let Some(r) = resume {
            let p = r.progress;
            if p.best.len() != members || r.best_net.members.len() != members {
                return Err(WmError::Data(format!(
                    "the checkpoint's progress has {} members, the model {members}",
                    p.best.len()
                )));
            }
            let best_members = self.adopt(r.best_net).members;
            for (m, (b, net)) in p.best.iter().zip(best_members).enumerate() {
                if let Some(b) = b {
                    best[m] = *b;
                    best_nets[m] = Some(net);
                }
            }
            since = p.since;
            rng = Shuffler::from_state(p.shuffler);
            epochs = p.epoch;
            stopped_early = p.stopped_early;
            first = if stopped_early { cfg.max_epochs + 1 } else { p.epoch + 1 };
        }
        let eval_windows: Vec<Vec<Window>> =
            if holdout_windows > 0 { held.clone() } else { splits.iter().map(|s| s.0.clone()).collect() };
        for epoch in first..=cfg.max_epochs {
            let start = Instant::now();
            let (mut nll_sum, mut batches) = (0.0, 0usize);
            if epoch > 0 {
                let mut order: Vec<usize> = (0..data.chunks.len()).collect();
                rng.shuffle(&mut order);
                for &i in &order {
                    let t = data.chunk(i)?;
                    let mut w = splits[i].0.clone();
                    rng.shuffle(&mut w);
                    for b in w.chunks_exact(cfg.batch) {
                        let batch = window_batch(&t, b, &self.device);
                        nll_sum += self.step(&batch)?;
                        batches += 1;
                    }
                }
            }
            self.sync();
            let seconds = start.elapsed().as_secs_f64();
            let ho = self.holdout(data, &eval_windows)?;
            let record = EpochRecord {
                epoch,
                train_nll: (batches > 0).then(|| nll_sum / batches as f64),
                holdout_nll: ho.nll,
                holdout_mse: ho.mse.clone(),
                holdout_mse_steps: ho.mse_steps.clone(),
                batches,
                seconds,
                steps_per_s: batches as f64 / seconds.max(1e-9),
                nonfinite_rows: nonfinite,
            };
            let mut improved = false;
            for (m, &x) in ho.mse.iter().enumerate() {
                if x.is_finite() && (best[m].is_infinite() || (best[m] - x) / best[m] > cfg.min_improvement) {
                    best[m] = x;
                    best_nets[m] = Some(self.model.net.members[m].clone());
                    improved = true;
                }
            }
            epochs = epoch;
            since = if improved { 0 } else { since + 1 };
            stopped_early = since >= cfg.patience;
            let progress = FitProgress {
                epoch,
                best: best.iter().map(|b| b.is_finite().then_some(*b)).collect(),
                since,
                shuffler: rng.state(),
                stopped_early,
            };
            on_epoch(
                &record,
                &FitState { model: &self.model, progress, best_nets: &best_nets, trainer_opt: &self.opt },
            )?;
            if stopped_early {
                break;
            }
        }
        for (m, net) in best_nets.into_iter().enumerate() {
            if let Some(net) = net {
                self.model.net.members[m] = net;
            }
        }
        if let Optimizer::Host(h) = &mut self.opt {
            // The next fit continues from the restored members, with the moments kept (as
            // burn's optimizer keeps its state for the same parameter ids).
            h.reload(&self.model.net);
        }
        let mut rank: Vec<usize> = (0..members).collect();
        rank.sort_by(|a, b| best[*a].total_cmp(&best[*b]));
        self.model.elites = match cfg.model {
            ModelKind::Physics => vec![0],
            ModelKind::Ensemble => {
                let mut e: Vec<usize> = rank.into_iter().take(cfg.elites).collect();
                e.sort();
                e
            }
        };
        Ok(TrainSummary {
            epochs,
            stopped_early,
            best_holdout_mse: best,
            elites: self.model.elites.clone(),
            train_windows,
            holdout_windows,
            nonfinite_rows: nonfinite,
        })
    }
}
