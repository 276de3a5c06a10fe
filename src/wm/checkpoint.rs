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
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> WmError + '_ {
    move |e| WmError::Data(format!("{}: {e}", path.display()))
}

fn bad(path: &Path, what: impl std::fmt::Display) -> WmError {
    WmError::Data(format!("{}: {what}", path.display()))
}

pub fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoint")
}

/// Save `model` of `task` under `run_dir/checkpoint/`.
pub fn save(run_dir: &Path, task: &str, model: &WorldModel, epochs: usize) -> Result<(), WmError> {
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
    };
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
