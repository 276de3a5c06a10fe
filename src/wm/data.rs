//! Transition logs (`lift pretrain --log-transitions`, `rl::translog`) as world-model training
//! data: one or many log directories, checked against the task and sizes the model expects, read
//! chunk by chunk (a chunk is 65,536 transitions of `.npy` files), and cut into H-step windows of
//! one env's consecutive transitions with the loss mask of the released training code (the
//! transition that ended an episode and every later one are masked). Rows with a non-finite value
//! are never trained on: they end a window like a done flag and are counted.

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::WmError;

/// The fields a world-model log must have (name, what its width must equal).
const STATE: &str = "wm_state";
const NEXT_STATE: &str = "next_wm_state";
const ACTION: &str = "action";
const TERMINATED: &str = "terminated";
const TRUNCATED: &str = "truncated";

/// One transition log directory, validated.
#[derive(Clone, Debug)]
pub struct LogInfo {
    pub dir: PathBuf,
    pub task: String,
    /// Parallel envs of the run that wrote it: consecutive transitions of one env are `envs`
    /// rows apart.
    pub envs: usize,
    pub state_dim: usize,
    pub action_dim: usize,
    /// Chunk directories and their row counts, in order.
    pub chunks: Vec<(String, usize)>,
    pub rows: usize,
}

fn bad(path: &Path, what: impl std::fmt::Display) -> WmError {
    WmError::Data(format!("{}: {}", path.display(), crate::io::one_line(&what.to_string())))
}

/// The task a log directory was written for (its manifest's `meta.task`).
pub fn log_task(dir: &Path) -> Result<String, WmError> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|e| bad(&path, format!("cannot read ({e})")))?;
    let m: Value = serde_json::from_str(&text).map_err(|e| bad(&path, format!("not valid JSON ({e})")))?;
    m.get("meta")
        .and_then(|m| m.get("task"))
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| bad(&path, "missing field `meta.task`"))
}

/// Open and validate a log directory for a world model of `task` with the given sizes.
pub fn open_log(dir: &Path, task: &str, state_dim: usize, action_dim: usize) -> Result<LogInfo, WmError> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|e| bad(&path, format!("cannot read ({e})")))?;
    let m: Value = serde_json::from_str(&text).map_err(|e| bad(&path, format!("not valid JSON ({e})")))?;
    if m.get("format").and_then(Value::as_str) != Some("lift transition log 1") {
        return Err(bad(&path, "field `format` is not \"lift transition log 1\""));
    }
    let meta = m.get("meta").ok_or_else(|| bad(&path, "missing field `meta`"))?;
    let logged_task =
        meta.get("task").and_then(Value::as_str).ok_or_else(|| bad(&path, "missing field `meta.task`"))?;
    if logged_task != task {
        return Err(bad(
            &path,
            format!("field `meta.task` is `{logged_task}`, the world model is for `{task}`"),
        ));
    }
    let envs = meta.get("envs").and_then(Value::as_u64).filter(|&e| e > 0).ok_or_else(|| {
        bad(&path, "missing or zero field `meta.envs` (needed to find each env's consecutive transitions)")
    })? as usize;
    let fields =
        m.get("fields").and_then(Value::as_array).ok_or_else(|| bad(&path, "missing field `fields`"))?;
    let dim_of = |name: &str| -> Result<usize, WmError> {
        let f =
            fields.iter().find(|f| f.get("name").and_then(Value::as_str) == Some(name)).ok_or_else(|| {
                bad(&path, format!("field `{name}` is not logged (a task with a world-model state logs it)"))
            })?;
        if f.get("dtype").and_then(Value::as_str) != Some("float32") {
            return Err(bad(&path, format!("field `{name}`: dtype must be float32")));
        }
        f.get("dim")
            .and_then(Value::as_u64)
            .map(|d| d as usize)
            .ok_or_else(|| bad(&path, format!("field `{name}`: no dim")))
    };
    for (name, want) in
        [(STATE, state_dim), (NEXT_STATE, state_dim), (ACTION, action_dim), (TERMINATED, 1), (TRUNCATED, 1)]
    {
        let d = dim_of(name)?;
        if d != want {
            return Err(bad(
                &path,
                format!("field `{name}` has {d} values per row, the world model needs {want}"),
            ));
        }
    }
    let chunks =
        m.get("chunks").and_then(Value::as_array).ok_or_else(|| bad(&path, "missing field `chunks`"))?;
    let mut out = Vec::with_capacity(chunks.len());
    for (i, c) in chunks.iter().enumerate() {
        let name = c
            .get("dir")
            .and_then(Value::as_str)
            .ok_or_else(|| bad(&path, format!("chunks[{i}]: no `dir`")))?;
        if name.contains('/') || name.contains("..") {
            return Err(bad(
                &path,
                format!("chunks[{i}]: `dir` must be a plain directory name, got `{name}`"),
            ));
        }
        let rows = c
            .get("rows")
            .and_then(Value::as_u64)
            .ok_or_else(|| bad(&path, format!("chunks[{i}]: no `rows`")))?;
        out.push((name.to_string(), rows as usize));
    }
    let rows = out.iter().map(|c| c.1).sum();
    Ok(LogInfo { dir: dir.to_path_buf(), task: task.into(), envs, state_dim, action_dim, chunks: out, rows })
}

/// Read a float32 `.npy` matrix of `rows × cols` (the writer's format 1.0, C order;
/// `rl::translog::read_npy`), checked against the manifest's shape.
pub fn read_npy(path: &Path, rows: usize, cols: usize) -> Result<Vec<f32>, WmError> {
    let bytes = std::fs::read(path).map_err(|e| bad(path, format!("cannot read ({e})")))?;
    let (r, c, data) = crate::rl::translog::read_npy(&bytes).map_err(|e| bad(path, e))?;
    if (r, c) != (rows, cols) {
        return Err(bad(path, format!("shape ({r}, {c}) differs from the manifest's ({rows}, {cols})")));
    }
    Ok(data)
}

/// The world-model fields of consecutive transitions (one chunk, or several concatenated).
#[derive(Clone, Debug, Default)]
pub struct Transitions {
    pub state_dim: usize,
    pub action_dim: usize,
    pub envs: usize,
    pub state: Vec<f32>,
    pub action: Vec<f32>,
    pub next_state: Vec<f32>,
    /// terminated or truncated.
    pub done: Vec<bool>,
    /// every value of the row is finite.
    pub finite: Vec<bool>,
}

impl Transitions {
    pub fn rows(&self) -> usize {
        self.done.len()
    }

    /// Rows with a non-finite value (never trained on).
    pub fn nonfinite_rows(&self) -> usize {
        self.finite.iter().filter(|f| !**f).count()
    }

    fn append(&mut self, other: Transitions) {
        self.state.extend(other.state);
        self.action.extend(other.action);
        self.next_state.extend(other.next_state);
        self.done.extend(other.done);
        self.finite.extend(other.finite);
    }

    /// H-step windows: for every row r whose transition is finite, the steps r, r + envs, …,
    /// r + (h − 1)·envs of the same env, with the loss mask `m_k = 1` while no earlier step of the
    /// window (this one included) ended an episode or is non-finite. A window whose first step
    /// is masked is not returned; a window that runs past the data is masked from there.
    pub fn windows(&self, h: usize) -> Vec<Window> {
        let n = self.rows();
        let mut out = Vec::new();
        for start in 0..n {
            if !self.finite[start] {
                continue;
            }
            let mut mask = vec![0.0f32; h];
            let mut alive = true;
            for (k, m) in mask.iter_mut().enumerate() {
                let r = start + k * self.envs;
                if !alive || r >= n || !self.finite[r] {
                    break;
                }
                *m = 1.0;
                // The transition that ended the episode is masked, and every later one.
                if self.done[r] {
                    *m = 0.0;
                    alive = false;
                }
            }
            if mask[0] > 0.0 {
                out.push(Window { start, mask });
            }
        }
        out
    }

    /// Rows `rows` of the state (`Field::State`), action or next state, concatenated.
    pub fn gather(&self, field: Field, rows: impl Iterator<Item = usize>) -> Vec<f32> {
        let mut out = Vec::new();
        for r in rows {
            out.extend_from_slice(match field {
                Field::State => self.state_row(r),
                Field::Action => self.action_row(r),
                Field::NextState => self.next_state_row(r),
            });
        }
        out
    }

    /// Row `r` of a field.
    pub fn state_row(&self, r: usize) -> &[f32] {
        &self.state[r * self.state_dim..(r + 1) * self.state_dim]
    }
    pub fn action_row(&self, r: usize) -> &[f32] {
        &self.action[r * self.action_dim..(r + 1) * self.action_dim]
    }
    pub fn next_state_row(&self, r: usize) -> &[f32] {
        &self.next_state[r * self.state_dim..(r + 1) * self.state_dim]
    }
}

/// A per-row field of `Transitions`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    State,
    Action,
    NextState,
}

/// One H-step training sample: its first row and the per-step loss mask.
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    pub start: usize,
    pub mask: Vec<f32>,
}

impl LogInfo {
    /// The transitions of chunk `i`.
    pub fn read_chunk(&self, i: usize) -> Result<Transitions, WmError> {
        let (name, rows) = &self.chunks[i];
        let dir = self.dir.join(name);
        let read = |field: &str, cols: usize| read_npy(&dir.join(format!("{field}.npy")), *rows, cols);
        let state = read(STATE, self.state_dim)?;
        let next_state = read(NEXT_STATE, self.state_dim)?;
        let action = read(ACTION, self.action_dim)?;
        let term = read(TERMINATED, 1)?;
        let trunc = read(TRUNCATED, 1)?;
        let (sd, ad) = (self.state_dim, self.action_dim);
        let finite = (0..*rows)
            .map(|r| {
                state[r * sd..(r + 1) * sd]
                    .iter()
                    .chain(&next_state[r * sd..(r + 1) * sd])
                    .chain(&action[r * ad..(r + 1) * ad])
                    .all(|x| x.is_finite())
            })
            .collect();
        let done = term.iter().zip(&trunc).map(|(a, b)| *a > 0.5 || *b > 0.5).collect();
        Ok(Transitions {
            state_dim: sd,
            action_dim: ad,
            envs: self.envs,
            state,
            action,
            next_state,
            done,
            finite,
        })
    }

    /// Every chunk of the log, concatenated (for logs that fit in memory; training on a large
    /// corpus goes chunk by chunk with `read_chunk`).
    pub fn read_all(&self) -> Result<Transitions, WmError> {
        let mut all = Transitions {
            state_dim: self.state_dim,
            action_dim: self.action_dim,
            envs: self.envs,
            ..Default::default()
        };
        for i in 0..self.chunks.len() {
            all.append(self.read_chunk(i)?);
        }
        Ok(all)
    }
}
