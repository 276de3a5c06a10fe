//! The data bridge to a robot (docs/finetune.md, "Bridge protocol"): real transitions arrive as
//! batch directories another process drops into `DIR/inbox/`, and each new policy is published
//! to `DIR/policy/` for it to pick up. `Bridge` is the `Collector` that reads them; `play` is a
//! robot side built on a simulated target (what the tests and `lift bridge robot` run).
//!
//! Layout of DIR:
//! - `policy.json`: `{"format": "lift bridge policy 1", "version": V, "epoch": E, "dir": "policy/NNNNNN"}`,
//!   replaced atomically after `policy/NNNNNN/checkpoint/` (the SAC checkpoint format) is
//!   complete;
//! - `inbox/NAME/`: one batch: `batch.json` (`{"format": "lift bridge batch 1", "task": T,
//!   "rows": N, "policy_version": V, "dims": {obs, privileged, action, wm}}`) and one float32
//!   `.npy` [N, dim] per field (obs, privileged, wm, action, reward, next_obs, next_privileged,
//!   next_wm, terminated, truncated); written under a name starting with `.` and renamed when
//!   complete; read in name order;
//! - `used/NAME/`: batches whose rows are in a saved checkpoint (moved there by lift).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::gpu::GpuContext;
use crate::rl::{Learner, TrainConfig, checkpoint};

use super::FtError;
use super::buffer::{RealRow, RowDims};
use super::collect::Collector;
use super::store::{read_rows, write_rows};

const POLICY_FORMAT: &str = "lift bridge policy 1";
const BATCH_FORMAT: &str = "lift bridge batch 1";

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct PolicyRecord {
    pub format: String,
    pub version: u64,
    pub epoch: usize,
    pub dir: String,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchRecord {
    pub format: String,
    pub task: String,
    pub rows: usize,
    pub policy_version: u64,
    pub dims: RowDims,
}

fn bad(path: &Path, what: impl std::fmt::Display) -> FtError {
    FtError::Config(format!("bridge {}: {what}", path.display()))
}

/// Publish `learner` as policy `version` (after `epoch` epochs) in `dir`.
pub fn publish(
    dir: &Path,
    task: &str,
    learner: &Learner,
    train: &TrainConfig,
    version: u64,
    epoch: usize,
    dims: RowDims,
) -> Result<(), FtError> {
    let rel = format!("policy/{version:06}");
    let st = checkpoint::state(task, dims.learner(), train, epoch, 0);
    checkpoint::save(&dir.join(&rel), learner, &st).map_err(crate::rl::RlError::from)?;
    let rec = PolicyRecord { format: POLICY_FORMAT.into(), version, epoch, dir: rel };
    let path = dir.join("policy.json");
    crate::io::write_atomic(&path, serde_json::to_string_pretty(&rec).expect("json").as_bytes())
        .map_err(|e| bad(&path, e))
}

/// The published policy record, if any.
pub fn current_policy(dir: &Path) -> Result<Option<PolicyRecord>, FtError> {
    let path = dir.join("policy.json");
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(None) };
    let rec: PolicyRecord =
        serde_json::from_str(&text).map_err(|e| bad(&path, format!("not a policy record: {e}")))?;
    if rec.format != POLICY_FORMAT {
        return Err(bad(&path, format!("field `format` is `{}`, expected `{POLICY_FORMAT}`", rec.format)));
    }
    Ok(Some(rec))
}

/// Write one batch of `rows` into `dir/inbox/NAME` (complete before it appears).
pub fn write_batch(
    dir: &Path,
    name: &str,
    task: &str,
    version: u64,
    dims: RowDims,
    rows: &[RealRow],
) -> Result<(), FtError> {
    let inbox = dir.join("inbox");
    let tmp = inbox.join(format!(".{name}"));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| bad(&tmp, e))?;
    let refs: Vec<&RealRow> = rows.iter().collect();
    write_rows(&tmp, &refs, dims)?;
    let rec = BatchRecord {
        format: BATCH_FORMAT.into(),
        task: task.into(),
        rows: rows.len(),
        policy_version: version,
        dims,
    };
    let path = tmp.join("batch.json");
    std::fs::write(&path, serde_json::to_string_pretty(&rec).expect("json")).map_err(|e| bad(&path, e))?;
    std::fs::rename(&tmp, inbox.join(name)).map_err(|e| bad(&inbox.join(name), e))
}

/// The collector reading the inbox.
pub struct Bridge {
    pub dir: PathBuf,
    pub task: String,
    pub dims: RowDims,
    /// Batches read into the env buffer (moved to `used/` by `archive` once saved).
    pub consumed: Vec<String>,
    pub timeout: Duration,
    returns: Vec<f64>,
    episode_return: f64,
}

impl Bridge {
    /// A bridge in `dir` (created with its `inbox/` and `used/`) for `task` rows of `dims`;
    /// `consumed` are batches already in a saved env buffer (a resumed run): still in the inbox,
    /// they are archived, not read again.
    pub fn new(
        dir: &Path,
        task: &str,
        dims: RowDims,
        consumed: Vec<String>,
        timeout: Duration,
    ) -> Result<Self, FtError> {
        for sub in ["inbox", "used"] {
            std::fs::create_dir_all(dir.join(sub)).map_err(|e| bad(&dir.join(sub), e))?;
        }
        let mut b = Self {
            dir: dir.to_path_buf(),
            task: task.into(),
            dims,
            consumed,
            timeout,
            returns: Vec::new(),
            episode_return: 0.0,
        };
        b.archive()?;
        Ok(b)
    }

    /// Complete batches in the inbox not read yet, in name order.
    fn pending(&self) -> Result<Vec<String>, FtError> {
        let inbox = self.dir.join("inbox");
        let mut names: Vec<String> = std::fs::read_dir(&inbox)
            .map_err(|e| bad(&inbox, e))?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir())
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| !n.starts_with('.') && !self.consumed.contains(n))
            .collect();
        names.sort();
        Ok(names)
    }

    fn read_batch(&self, name: &str) -> Result<Vec<RealRow>, FtError> {
        let dir = self.dir.join("inbox").join(name);
        let path = dir.join("batch.json");
        let text = std::fs::read_to_string(&path).map_err(|e| bad(&path, format!("cannot read ({e})")))?;
        let rec: BatchRecord =
            serde_json::from_str(&text).map_err(|e| bad(&path, format!("not a batch record: {e}")))?;
        if rec.format != BATCH_FORMAT {
            return Err(bad(&path, format!("field `format` is `{}`, expected `{BATCH_FORMAT}`", rec.format)));
        }
        if rec.task != self.task {
            return Err(bad(
                &path,
                format!("field `task` is `{}`, the run finetunes `{}`", rec.task, self.task),
            ));
        }
        if rec.dims != self.dims {
            return Err(bad(
                &path,
                format!("field `dims` is {:?}, the run's rows are {:?}", rec.dims, self.dims),
            ));
        }
        if rec.rows == 0 {
            return Err(bad(&path, "field `rows` is 0"));
        }
        let rows = read_rows(&dir, rec.rows, self.dims)?;
        if let Some(r) = rows.iter().position(|r| !r.finite()) {
            return Err(bad(&dir, format!("row {r} holds a non-finite value")));
        }
        Ok(rows)
    }

    /// Move the consumed batches still in the inbox to `used/` (call after a checkpoint holds
    /// their rows).
    pub fn archive(&mut self) -> Result<(), FtError> {
        for name in &self.consumed {
            let (from, to) = (self.dir.join("inbox").join(name), self.dir.join("used").join(name));
            if from.exists() {
                std::fs::rename(&from, &to).map_err(|e| bad(&from, e))?;
            }
        }
        Ok(())
    }
}

impl Collector for Bridge {
    fn dims(&self) -> RowDims {
        self.dims
    }

    /// Whole batches until at least `steps` rows arrived (waiting up to `timeout`); the
    /// robot acts with the published policy, not `learner`.
    fn collect(
        &mut self,
        _ctx: &GpuContext,
        _learner: &Learner,
        steps: usize,
        _stochastic: bool,
    ) -> Result<Vec<RealRow>, FtError> {
        let t0 = Instant::now();
        let mut out = Vec::new();
        while out.len() < steps {
            let names = self.pending()?;
            if names.is_empty() {
                if t0.elapsed() > self.timeout {
                    return Err(bad(
                        &self.dir.join("inbox"),
                        format!(
                            "{} of {steps} transitions arrived within {:.0} s (is the robot side running?)",
                            out.len(),
                            self.timeout.as_secs_f64()
                        ),
                    ));
                }
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
            for name in names {
                let rows = self.read_batch(&name)?;
                for r in &rows {
                    self.episode_return += r.reward as f64;
                    if r.terminated || r.truncated {
                        self.returns.push(self.episode_return);
                        self.episode_return = 0.0;
                    }
                }
                out.extend(rows);
                self.consumed.push(name);
                if out.len() >= steps {
                    break;
                }
            }
        }
        Ok(out)
    }

    fn finished_returns(&self) -> &[f64] {
        &self.returns
    }

    fn consumed(&self) -> &[String] {
        &self.consumed
    }

    fn saved(&mut self) -> Result<(), FtError> {
        self.archive()
    }
}

/// The robot side on a simulated target: act with the latest published policy (deterministic)
/// in `collector`'s env and drop `batches` batches of `rows` transitions into the inbox,
/// waiting up to `timeout` for the first policy. Returns the batches written.
#[allow(clippy::too_many_arguments)]
pub fn play<C: Collector>(
    ctx: &GpuContext,
    dir: &Path,
    task: &str,
    collector: &mut C,
    device: &burn::tensor::Device,
    rows: usize,
    batches: usize,
    timeout: Duration,
) -> Result<usize, FtError> {
    let dims = collector.dims();
    std::fs::create_dir_all(dir.join("inbox")).map_err(|e| bad(&dir.join("inbox"), e))?;
    let t0 = Instant::now();
    let mut loaded: Option<(u64, Learner)> = None;
    for b in 0..batches {
        loop {
            match current_policy(dir)? {
                Some(rec) if loaded.as_ref().is_none_or(|(v, _)| *v != rec.version) => {
                    let (l, _) = checkpoint::load(&dir.join(&rec.dir), dims.learner(), device)
                        .map_err(crate::rl::RlError::from)?;
                    loaded = Some((rec.version, l));
                    break;
                }
                Some(_) => break,
                None if t0.elapsed() > timeout => {
                    return Err(bad(
                        &dir.join("policy.json"),
                        format!("no policy published within {:.0} s", timeout.as_secs_f64()),
                    ));
                }
                None => std::thread::sleep(Duration::from_millis(50)),
            }
        }
        let (version, learner) = loaded.as_ref().expect("loaded above");
        let out = collector.collect(ctx, learner, rows, false)?;
        write_batch(dir, &format!("batch_{b:06}"), task, *version, dims, &out)?;
    }
    Ok(batches)
}
