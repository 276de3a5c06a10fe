//! The world-model networks and their loss (docs/wm.md, "Networks and loss"): the
//! physics-informed model (one MLP predicting the residual generalized force `f̂` and a
//! log-variance per state entry; the next state is the known-physics step `wm::op`) and the
//! MBPO-style black-box ensemble (members predicting the state delta and its log-variance; the
//! elites are the members with the lowest held-out error). Both train on the same H-step
//! Gaussian NLL in the normalized state space.

use burn::module::Module;
use burn::tensor::activation::softplus;
use burn::tensor::{Device, Tensor, TensorData};

use crate::nn::Mlp;
use crate::nn::host::{HostMlp, MlpCache, Threads};

pub use super::WmDims;
use super::WmError;
use super::known::KnownModel;

/// Which model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Known physics + a residual-force network (LIFT).
    Physics,
    /// A probabilistic ensemble predicting state deltas (MBPO, the black-box baseline).
    Ensemble,
}

impl std::str::FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "physics" => Ok(Self::Physics),
            "ensemble" => Ok(Self::Ensemble),
            _ => Err(format!("unknown model `{s}` (physics or ensemble)")),
        }
    }
}

/// Every number of the world model and its training; defaults are the paper's and its released
/// code's (docs/wm.md, "Networks and loss" and "Training") and, for the ensemble, MBPO's.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WmConfig {
    pub model: ModelKind,
    /// Hidden layer widths (swish).
    pub hidden: Vec<usize>,
    /// Soft clamp of the predicted log-variance.
    pub logvar_min: f64,
    pub logvar_max: f64,
    /// Loss horizon H (4 when finetuning, 1 when pretraining).
    pub horizon: usize,
    pub batch: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Per-layer L2 coefficients on the weight matrices (input layer first), ½λΣW².
    pub l2: Vec<f64>,
    /// z-score epsilon (std + eps).
    pub zscore_eps: f64,
    /// Held-out share: ⌊holdout_fraction · ⌊N / batch⌋⌋ batches.
    pub holdout_fraction: f64,
    /// Early stopping: stop after `patience` epochs without a relative improvement of the
    /// held-out MSE above `min_improvement`.
    pub patience: usize,
    pub min_improvement: f64,
    pub max_epochs: usize,
    /// Ensemble size and elites (ensemble only).
    pub members: usize,
    pub elites: usize,
    /// Rows of the data the force-scale statistics are estimated on (physics only).
    pub scale_rows: usize,
    pub seed: u64,
    /// Train on the fused host path (`wm::host`) where the device is the CPU backend and the
    /// model is one it trains (the robot physics model, the ensemble); false: burn's autodiff.
    pub fused: bool,
}

impl Default for WmConfig {
    fn default() -> Self {
        Self {
            model: ModelKind::Physics,
            hidden: vec![400; 4],
            logvar_min: -10.0,
            logvar_max: 0.5,
            horizon: 4,
            batch: 200,
            lr: 1e-3,
            l2: vec![2.5e-5, 5e-5, 7.5e-5, 7.5e-5, 1e-4],
            zscore_eps: 1e-6,
            holdout_fraction: 0.2,
            patience: 6,
            min_improvement: 0.01,
            max_epochs: 1000,
            members: 5,
            elites: 3,
            scale_rows: 20_000,
            seed: 0,
            fused: true,
        }
    }
}

impl WmConfig {
    /// Members trained (1 for the physics model).
    pub fn member_count(&self) -> usize {
        match self.model {
            ModelKind::Physics => 1,
            ModelKind::Ensemble => self.members,
        }
    }

    /// Check the settings; errors name the field.
    pub fn validate(&self) -> Result<(), WmError> {
        let bad = |what: String| Err(WmError::Config(format!("world-model config: {what}")));
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad(format!(
                "field `hidden` = {:?} needs at least one layer, none of width 0",
                self.hidden
            ));
        }
        if self.l2.len() != self.hidden.len() + 1 {
            return bad(format!(
                "field `l2` has {} coefficients, the network has {} weight matrices",
                self.l2.len(),
                self.hidden.len() + 1
            ));
        }
        if self.horizon == 0 || self.batch == 0 || self.max_epochs == 0 {
            return bad("fields `horizon`, `batch` and `max_epochs` must be at least 1".into());
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return bad(format!("field `lr` = {} must be positive", self.lr));
        }
        if self.logvar_min >= self.logvar_max {
            return bad(format!(
                "field `logvar_min` ({}) must be below `logvar_max` ({})",
                self.logvar_min, self.logvar_max
            ));
        }
        if !(0.0..1.0).contains(&self.holdout_fraction) {
            return bad(format!("field `holdout_fraction` = {} must be in [0, 1)", self.holdout_fraction));
        }
        if self.model == ModelKind::Ensemble
            && (self.members == 0 || self.elites == 0 || self.elites > self.members)
        {
            return bad(format!(
                "fields `members` ({}) and `elites` ({}) need 1 ≤ elites ≤ members",
                self.members, self.elites
            ));
        }
        Ok(())
    }
}

/// The affine statistics fitted at every training call (docs/wm.md, "Training"): the z-score of the
/// network input `[state, action]`, and the scale of its mean output (the residual force for the
/// physics model, the state delta for the ensemble): `output = mean + std ⊙ net`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scaling {
    pub input_mean: Vec<f32>,
    pub input_std: Vec<f32>,
    pub output_mean: Vec<f32>,
    pub output_std: Vec<f32>,
}

impl Scaling {
    /// Identity statistics (zero mean, unit std): a fresh model's before its first fit
    /// (`ft::fresh_model`).
    pub fn is_identity(&self) -> bool {
        let zero = |v: &[f32]| v.iter().all(|&x| x == 0.0);
        let one = |v: &[f32]| v.iter().all(|&x| x == 1.0);
        zero(&self.input_mean) && one(&self.input_std) && zero(&self.output_mean) && one(&self.output_std)
    }
}

/// The networks (one per member).
#[derive(Module, Debug)]
pub struct WmNet {
    pub members: Vec<Mlp>,
}

/// A world model: networks, statistics, the known-physics step (physics model) and the elites.
#[derive(Clone, Debug)]
pub struct WorldModel {
    pub config: WmConfig,
    pub dims: WmDims,
    pub net: WmNet,
    pub scaling: Scaling,
    pub spec: Option<KnownModel>,
    /// Members used for prediction (the elites; all members of a physics model).
    pub elites: Vec<usize>,
    /// Scaling as tensors [1, width] on the model's device.
    scaled: ScaledTensors,
    /// The members' parameters on the host, where the model predicts on the CPU backend
    /// (`for_prediction`): the networks' forward passes then run as `nn::host` products. None
    /// on every model that trains (its networks change).
    host: Option<std::sync::Arc<HostNets>>,
}

/// The members' parameters on the host and each member's forward-pass buffers (reused from one
/// prediction to the next).
#[derive(Debug)]
struct HostNets {
    members: Vec<HostMlp>,
    caches: std::sync::Mutex<Vec<MlpCache>>,
}

#[derive(Clone, Debug)]
struct ScaledTensors {
    input_mean: Tensor<2>,
    input_std: Tensor<2>,
    output_mean: Tensor<2>,
    output_std: Tensor<2>,
}

fn row_tensor(x: &[f32], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(x.to_vec(), [1, x.len()]), device)
}

impl ScaledTensors {
    fn new(s: &Scaling, device: &Device) -> Self {
        Self {
            input_mean: row_tensor(&s.input_mean, device),
            input_std: row_tensor(&s.input_std, device),
            output_mean: row_tensor(&s.output_mean, device),
            output_std: row_tensor(&s.output_std, device),
        }
    }
}

/// One step's prediction: the next state's mean and log-variance, `[batch, D]` each.
pub struct Prediction {
    pub mean: Tensor<2>,
    pub logvar: Tensor<2>,
}

/// One H-step training batch: the first states, the logged actions and next states of every
/// step, and the loss mask.
pub struct WindowBatch {
    pub state: Tensor<2>,
    /// `[H]` of `[batch, nu]`, `[batch, D]`, `[batch, 1]`.
    pub actions: Vec<Tensor<2>>,
    pub targets: Vec<Tensor<2>>,
    pub masks: Vec<Tensor<2>>,
}

/// Loss parts of one batch.
pub struct BatchLoss {
    /// NLL + L2 summed over the members (what is minimized).
    pub total: Tensor<1>,
    /// NLL, mean over the members (comparable between a model and an ensemble).
    pub nll: Tensor<1>,
    /// Masked MSE per member, averaged over the H steps, and per step (member mean).
    pub mse_members: Vec<Tensor<1>>,
    pub mse_steps: Vec<Tensor<1>>,
}

impl WorldModel {
    /// A fresh model (random weights) on `device`; `spec` is required for the physics model.
    pub fn new(
        config: WmConfig,
        dims: WmDims,
        scaling: Scaling,
        spec: Option<KnownModel>,
        device: &Device,
    ) -> Result<Self, WmError> {
        config.validate()?;
        let out = match config.model {
            ModelKind::Physics => {
                if spec.is_none() {
                    return Err(WmError::Config(
                        "the physics model needs the task's known-physics step".into(),
                    ));
                }
                dims.force
            }
            ModelKind::Ensemble => dims.state,
        };
        let check = |what: &str, got: usize, want: usize| {
            if got != want {
                return Err(WmError::Config(format!(
                    "world-model scaling: `{what}` has {got} values, {want} expected"
                )));
            }
            Ok(())
        };
        check("input_mean", scaling.input_mean.len(), dims.state + dims.action)?;
        check("input_std", scaling.input_std.len(), dims.state + dims.action)?;
        check("output_mean", scaling.output_mean.len(), out)?;
        check("output_std", scaling.output_std.len(), out)?;
        let mut sizes = vec![dims.state + dims.action];
        sizes.extend(&config.hidden);
        sizes.push(out + dims.state);
        let members = (0..config.member_count()).map(|_| Mlp::new(&sizes, device)).collect();
        let elites = match config.model {
            ModelKind::Physics => vec![0],
            ModelKind::Ensemble => (0..config.elites).collect(),
        };
        Ok(Self {
            scaled: ScaledTensors::new(&scaling, device),
            config,
            dims,
            net: WmNet { members },
            scaling,
            spec,
            elites,
            host: None,
        })
    }

    /// The model on `device` (an autodiff device to train: the networks' gradient tracking is
    /// switched on there).
    pub fn to_device(mut self, device: &Device) -> Self {
        self.net = self.net.fork(device).train();
        self.scaled = ScaledTensors::new(&self.scaling, device);
        self.host = None;
        self
    }

    /// The model without autodiff on `device` (the plain device of its training device), for
    /// evaluation and prediction.
    pub fn valid_on(&self, device: &Device) -> Self {
        let mut m = self.clone();
        m.net = self.net.valid();
        m.scaled = ScaledTensors::new(&self.scaling, device);
        m.host = None;
        m
    }

    /// `valid_on` for a model that only predicts (imagination, held-out evaluation): on the CPU
    /// backend its forward passes run on the host (`nn::host`), the same products the host
    /// training path uses. Its networks must not change afterwards.
    pub fn for_prediction(&self, device: &Device) -> Self {
        let mut m = self.valid_on(device);
        if *device == Device::flex() {
            let members: Vec<HostMlp> = m.net.members.iter().map(Mlp::to_host).collect();
            let caches = std::sync::Mutex::new(members.iter().map(|_| MlpCache::default()).collect());
            m.host = Some(std::sync::Arc::new(HostNets { members, caches }));
        }
        m
    }

    /// Replace the fitted statistics.
    pub fn set_scaling(&mut self, scaling: Scaling, device: &Device) {
        self.scaled = ScaledTensors::new(&scaling, device);
        self.scaling = scaling;
    }

    fn soft_clamp(&self, l: Tensor<2>) -> Tensor<2> {
        let (lo, hi) = (self.config.logvar_min, self.config.logvar_max);
        let l = softplus(l.neg().add_scalar(hi), 1.0).neg().add_scalar(hi);
        softplus(l.sub_scalar(lo), 1.0).add_scalar(lo)
    }

    /// One step of member `m` from normalized `state` under `action`.
    pub fn step_member(&self, m: usize, state: Tensor<2>, action: Tensor<2>) -> Result<Prediction, WmError> {
        self.step_member_with(m, state, action, true)
    }

    /// As `step_member`; `residual = false` sets the physics model's force to zero (the known
    /// physics alone).
    pub fn step_member_with(
        &self,
        m: usize,
        state: Tensor<2>,
        action: Tensor<2>,
        residual: bool,
    ) -> Result<Prediction, WmError> {
        let s = &self.scaled;
        let x = Tensor::cat(vec![state.clone(), action.clone()], 1);
        let z = (x - s.input_mean.clone()) / s.input_std.clone();
        let out = match &self.host {
            Some(host) => {
                let (rows, net) = (z.dims()[0], &host.members[m]);
                let device = z.device();
                let zv = z
                    .into_data()
                    .convert::<f32>()
                    .try_to_vec::<f32>()
                    .map_err(|e| WmError::Numeric(format!("network input: {e:?}")))?;
                let mut caches = host.caches.lock().unwrap_or_else(|p| p.into_inner());
                let y = net.forward(&zv, rows, &mut caches[m], Threads::Pool).to_vec();
                Tensor::from_data(TensorData::new(y, [rows, net.outputs()]), &device)
            }
            None => self.net.members[m].forward(z),
        };
        let d = self.dims.state;
        let head = out.dims()[1] - d;
        let logvar = self.soft_clamp(out.clone().narrow(1, head, d));
        let raw = out.narrow(1, 0, head) * s.output_std.clone() + s.output_mean.clone();
        let mean = match self.config.model {
            ModelKind::Physics => {
                let spec = self.spec.as_ref().expect("physics model has its step");
                let force = if residual { raw } else { raw.zeros_like() };
                spec.step(state, action, force)?
            }
            ModelKind::Ensemble => state + raw,
        };
        Ok(Prediction { mean, logvar })
    }

    /// The model's prediction: the physics model's member, or the mean of the elites' means
    /// (and of their log-variances) for the ensemble.
    pub fn predict(
        &self,
        state: Tensor<2>,
        action: Tensor<2>,
        residual: bool,
    ) -> Result<Prediction, WmError> {
        let mut acc: Option<Prediction> = None;
        for &m in &self.elites {
            let p = self.step_member_with(m, state.clone(), action.clone(), residual)?;
            acc = Some(match acc {
                None => p,
                Some(a) => Prediction { mean: a.mean + p.mean, logvar: a.logvar + p.logvar },
            });
        }
        let a = acc.expect("at least one elite");
        let k = self.elites.len() as f64;
        Ok(Prediction { mean: a.mean.div_scalar(k), logvar: a.logvar.div_scalar(k) })
    }

    /// The H-step loss of every member on `batch` (docs/wm.md, "Networks and loss"): each member
    /// feeds its own predicted mean back in with the logged actions, gradients through all H steps;
    /// `mean(e^{−ℓ} err²) + mean(m ℓ)` per step, averaged over the steps, plus ½λΣW² per layer.
    pub fn loss(&self, batch: &WindowBatch) -> Result<BatchLoss, WmError> {
        let h = batch.actions.len();
        let mut nll_sum: Option<Tensor<1>> = None;
        let mut l2_sum: Option<Tensor<1>> = None;
        let mut mse_members = Vec::new();
        let mut mse_steps: Vec<Option<Tensor<1>>> = vec![None; h];
        let add = |a: Option<Tensor<1>>, b: Tensor<1>| {
            Some(match a {
                None => b,
                Some(a) => a + b,
            })
        };
        for m in 0..self.net.members.len() {
            let mut s = batch.state.clone();
            let mut member_mse: Option<Tensor<1>> = None;
            for k in 0..h {
                let p = self.step_member(m, s, batch.actions[k].clone())?;
                let mask = batch.masks[k].clone();
                let err = (p.mean.clone() - batch.targets[k].clone()) * mask.clone();
                let sq = err.clone() * err;
                let nll = (sq.clone() * p.logvar.clone().neg().exp()).mean() + (p.logvar * mask).mean();
                nll_sum = add(nll_sum, nll.div_scalar(h as f64));
                let mse = sq.mean();
                member_mse = add(member_mse, mse.clone().div_scalar(h as f64));
                mse_steps[k] = add(mse_steps[k].take(), mse);
                s = p.mean;
            }
            mse_members.push(member_mse.expect("horizon ≥ 1"));
            for (w, lambda) in self.net.members[m].weights().into_iter().zip(&self.config.l2) {
                l2_sum = add(l2_sum, (w.clone() * w).sum().mul_scalar(0.5 * lambda));
            }
        }
        let nll = nll_sum.expect("members ≥ 1");
        let total = nll.clone() + l2_sum.expect("layers ≥ 1");
        let members = self.net.members.len() as f64;
        Ok(BatchLoss {
            total,
            nll: nll.div_scalar(members),
            mse_members,
            mse_steps: mse_steps.into_iter().map(|x| x.expect("step").div_scalar(members)).collect(),
        })
    }
}
