//! World-model checkpoints: the networks (a burnpack file) and a `state.json` with the format,
//! task, config, sizes, fitted statistics and elites. Written into `checkpoint.tmp/` and renamed
//! over `checkpoint/`, so an interrupted save leaves the previous one intact; loading checks
//! every part and names the file and field at fault.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::tensor::Device;

use super::WmError;
use super::known::KnownModel;
use super::model::{Scaling, WmConfig, WmDims, WmNet, WorldModel};

const FORMAT: &str = "lift world model 1";

/// What a checkpoint records besides the tensors.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WmState {
    pub format: String,
    pub task: String,
    pub config: WmConfig,
    pub dims: WmDims,
    pub scaling: Scaling,
    pub elites: Vec<usize>,
    pub epochs: usize,
    /// Early stopping's state when training saved the checkpoint mid-run (with `best.bpk` and
    /// `opt.bin` beside it), so `lift wm train --resume` continues the same run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub progress: Option<super::train::FitProgress>,
}

/// What a training checkpoint adds to the model: early stopping's state, each member's best
/// parameters so far and the optimizer's state.
pub struct FitCheckpoint {
    pub progress: super::train::FitProgress,
    pub best: WmNet,
    pub optimizer: burn::optim::OptimizerRecord,
}

impl FitCheckpoint {
    pub fn of(state: &super::train::FitState<'_>) -> Self {
        Self { progress: state.progress.clone(), best: state.best_net(), optimizer: state.optimizer() }
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> WmError + '_ {
    move |e| WmError::Data(format!("{}: {e}", path.display()))
}

fn bad(path: &Path, what: impl std::fmt::Display) -> WmError {
    WmError::Data(format!("{}: {}", path.display(), crate::io::one_line(&what.to_string())))
}

pub fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoint")
}

/// Save `model` of `task` under `run_dir/checkpoint/`.
pub fn save(run_dir: &Path, task: &str, model: &WorldModel, epochs: usize) -> Result<(), WmError> {
    save_fit(run_dir, task, model, epochs, None)
}

/// `save` with the training state `fit` to continue from (`load_fit`).
pub fn save_fit(
    run_dir: &Path,
    task: &str,
    model: &WorldModel,
    epochs: usize,
    fit: Option<FitCheckpoint>,
) -> Result<(), WmError> {
    let tmp = run_dir.join("checkpoint.tmp");
    let dst = checkpoint_dir(run_dir);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
    }
    std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    let net = tmp.join("net.bpk");
    model.net.clone().save_file(&net).map_err(|e| bad(&net, e))?;
    let state = WmState {
        format: FORMAT.into(),
        task: task.into(),
        config: model.config.clone(),
        dims: model.dims,
        scaling: model.scaling.clone(),
        elites: model.elites.clone(),
        epochs,
        progress: fit.as_ref().map(|f| f.progress.clone()),
    };
    if let Some(f) = fit {
        let best = tmp.join("best.bpk");
        f.best.clone().save_file(&best).map_err(|e| bad(&best, e))?;
        let opt = tmp.join("opt.bin");
        f.optimizer.save(&opt).map_err(|e| bad(&opt, e))?;
    }
    let path = tmp.join("state.json");
    let text = serde_json::to_string_pretty(&state).map_err(|e| bad(&path, e))?;
    std::fs::write(&path, text).map_err(io(&path))?;
    crate::io::swap_dir(&tmp, &dst).map_err(|(p, e)| io(&p)(e))
}

/// The state record of `run_dir`'s checkpoint, checked.
pub fn read_state(run_dir: &Path) -> Result<WmState, WmError> {
    let path = checkpoint_dir(run_dir).join("state.json");
    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
    let st: WmState = serde_json::from_str(&text)
        .map_err(|e| bad(&path, format!("not a lift world-model checkpoint: {e}")))?;
    if st.format != FORMAT {
        return Err(bad(&path, format!("field `format` is `{}`, expected `{FORMAT}`", st.format)));
    }
    st.config.validate().map_err(|e| bad(&path, format!("field `config`: {e}")))?;
    Ok(st)
}

/// Load the model of `run_dir` on `device`; `spec` is the task's step (physics model).
pub fn load(
    run_dir: &Path,
    spec: Option<KnownModel>,
    device: &Device,
) -> Result<(WorldModel, WmState), WmError> {
    let st = read_state(run_dir)?;
    let path = checkpoint_dir(run_dir).join("state.json");
    if let Some(s) = &spec {
        let want = s.dims();
        if want != st.dims {
            return Err(bad(
                &path,
                format!("field `dims` is {:?}, the task's world model has {want:?}", st.dims),
            ));
        }
    }
    let mut model = WorldModel::new(st.config.clone(), st.dims, st.scaling.clone(), spec, device)
        .map_err(|e| bad(&path, e))?;
    let members = model.net.members.len();
    if st.elites.is_empty() || st.elites.iter().any(|&e| e >= members) {
        return Err(bad(&path, format!("field `elites` {:?} does not fit {members} members", st.elites)));
    }
    let net_path = checkpoint_dir(run_dir).join("net.bpk");
    let net: WmNet = model.net.clone().try_load_file(&net_path).map_err(|e| bad(&net_path, e))?;
    model.net = net;
    model.elites = st.elites.clone();
    Ok((model, st))
}

/// The training state a checkpoint of `model`'s run saved mid-run (`save_fit`), checked
/// against `model`; `None` for a checkpoint without one (a finished or older run).
pub fn load_fit(
    run_dir: &Path,
    model: &WorldModel,
) -> Result<Option<(super::train::FitResume, burn::optim::OptimizerRecord)>, WmError> {
    let st = read_state(run_dir)?;
    let Some(progress) = st.progress else { return Ok(None) };
    let dir = checkpoint_dir(run_dir);
    if progress.best.len() != model.net.members.len() {
        let path = dir.join("state.json");
        return Err(bad(
            &path,
            format!(
                "field `progress.best` has {} members, the model {}",
                progress.best.len(),
                model.net.members.len()
            ),
        ));
    }
    let best_path = dir.join("best.bpk");
    let best_net: WmNet = model.net.clone().try_load_file(&best_path).map_err(|e| bad(&best_path, e))?;
    let opt_path = dir.join("opt.bin");
    let opt = burn::optim::OptimizerRecord::load(&opt_path).map_err(|e| bad(&opt_path, e))?;
    Ok(Some((super::train::FitResume { progress, best_net }, opt)))
}

/// Finish a checkpoint swap a kill interrupted (`io::recover_dir`); returns whether it did.
pub fn recover(run_dir: &Path) -> Result<bool, WmError> {
    crate::io::recover_dir(&run_dir.join("checkpoint.tmp"), &checkpoint_dir(run_dir))
        .map_err(|(p, e)| io(&p)(e))
}
