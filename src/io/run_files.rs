//! The files every run directory holds, whichever command made it (`lift pretrain`, `lift wm
//! train`, `lift finetune`), and the one lifecycle they share: a new run is created only where
//! none is (nothing of an existing run is overwritten); its settings are `config.json`,
//! written atomically; a checkpoint is swapped in whole (`swap_dir`) and a swap a kill
//! interrupted is finished before resuming (`recover_dir`); and before a resumed run appends
//! to `metrics.jsonl`, the records the checkpoint does not hold, with a line torn by the kill,
//! move to `metrics.rolled_back.jsonl` by one rule (`repair_metrics`).

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Errors of a run directory's files; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum RunFileError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not {what}: {detail}", path.display())]
    Parse { path: PathBuf, what: String, detail: String },
    #[error("{}: holds a run already (config.json); resume it or choose another directory", path.display())]
    Exists { path: PathBuf },
}

/// One run directory's file layout.
#[derive(Clone, Debug)]
pub struct RunFiles {
    path: PathBuf,
}

impl RunFiles {
    pub const CONFIG: &'static str = "config.json";
    pub const METRICS: &'static str = "metrics.jsonl";
    pub const METRICS_ROLLED_BACK: &'static str = "metrics.rolled_back.jsonl";
    pub const CHECKPOINT: &'static str = "checkpoint";
    /// Where a checkpoint is written before `swap_dir` puts it in place.
    pub const CHECKPOINT_TMP: &'static str = "checkpoint.tmp";

    pub fn new(path: &Path) -> Self {
        Self { path: path.to_path_buf() }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn config_path(&self) -> PathBuf {
        self.path.join(Self::CONFIG)
    }

    pub fn metrics_path(&self) -> PathBuf {
        self.path.join(Self::METRICS)
    }

    pub fn checkpoint_dir(&self) -> PathBuf {
        self.path.join(Self::CHECKPOINT)
    }

    /// Whether the directory holds a run (its `config.json`).
    pub fn holds_run(&self) -> bool {
        self.config_path().exists()
    }

    /// Refuse a directory that holds a run already; call before anything of a new run is
    /// written (and `create` checks again).
    pub fn check_free(&self) -> Result<(), RunFileError> {
        if self.holds_run() {
            return Err(RunFileError::Exists { path: self.path.clone() });
        }
        Ok(())
    }

    /// A new run here (the directory created if missing) with `config` as its `config.json`.
    pub fn create(&self, config: &impl Serialize) -> Result<(), RunFileError> {
        self.check_free()?;
        std::fs::create_dir_all(&self.path)
            .map_err(|source| RunFileError::Write { path: self.path.clone(), source })?;
        self.save_config(config)
    }

    /// Write `config.json` atomically (an interrupted write leaves the previous one).
    pub fn save_config(&self, config: &impl Serialize) -> Result<(), RunFileError> {
        let path = self.config_path();
        let text = serde_json::to_string_pretty(config).map_err(|e| RunFileError::Parse {
            path: path.clone(),
            what: "serializable".into(),
            detail: e.to_string(),
        })?;
        super::write_atomic(&path, text.as_bytes()).map_err(|source| RunFileError::Write { path, source })
    }

    /// Read `config.json` as a `T`; `what` names the kind of run in the error ("a finetuning
    /// run config").
    pub fn read_config<T: DeserializeOwned>(&self, what: &str) -> Result<T, RunFileError> {
        let path = self.config_path();
        let text = std::fs::read_to_string(&path)
            .map_err(|source| RunFileError::Read { path: path.clone(), source })?;
        serde_json::from_str(&text).map_err(|e| RunFileError::Parse {
            path,
            what: what.into(),
            detail: super::one_line(&e.to_string()),
        })
    }

    /// Finish a checkpoint swap a kill interrupted (`recover_dir`); call before resuming.
    /// Returns a notice when it repaired one.
    pub fn recover_checkpoint(&self) -> Result<Option<String>, RunFileError> {
        let tmp = self.path.join(Self::CHECKPOINT_TMP);
        let repaired = super::recover_dir(&tmp, &self.checkpoint_dir())
            .map_err(|(path, source)| RunFileError::Write { path, source })?;
        Ok(repaired
            .then(|| format!("{}: finished the checkpoint swap a kill interrupted", self.path.display())))
    }

    /// Before a resumed run appends to `metrics.jsonl`: the records whose counter `key` (the
    /// loop's own: batched step, epoch) is `next` or later, which the checkpoint rolls back,
    /// and a line torn by a kill with everything after it, move to `metrics.rolled_back.jsonl`
    /// (`repair_jsonl`), so the file's counters run 0, 1, … once and nothing written is lost.
    /// `next` 0 (a run that starts again from nothing) keeps no record. Returns a notice when
    /// anything moved.
    pub fn repair_metrics(&self, key: &str, next: u64) -> Result<Option<String>, RunFileError> {
        let path = self.metrics_path();
        let aside = self.path.join(Self::METRICS_ROLLED_BACK);
        let keep = |v: &serde_json::Value| v[key].as_u64().is_some_and(|i| i < next);
        let moved = super::repair_jsonl(&path, &aside, keep)
            .map_err(|source| RunFileError::Write { path: path.clone(), source })?;
        Ok((moved > 0).then(|| {
            format!(
                "{}: {moved} bytes past the checkpoint (or torn by a kill) moved to {}",
                path.display(),
                Self::METRICS_ROLLED_BACK
            )
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lift-runfiles-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_run_is_created_once_and_its_config_read_back() {
        let d = scratch("create");
        let f = RunFiles::new(&d);
        f.create(&serde_json::json!({ "task": "pendulum" })).unwrap();
        let v: serde_json::Value = f.read_config("a run config").unwrap();
        assert_eq!(v["task"], "pendulum");
        let e = f.create(&serde_json::json!({ "task": "other" })).unwrap_err();
        assert!(e.to_string().contains("holds a run already"), "{e}");
        let v: serde_json::Value = f.read_config("a run config").unwrap();
        assert_eq!(v["task"], "pendulum", "the refused create wrote nothing");
        std::fs::write(f.config_path(), "{ not json").unwrap();
        let e = f.read_config::<serde_json::Value>("a finetuning run config").unwrap_err().to_string();
        assert!(e.contains("config.json") && e.contains("not a finetuning run config"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn metrics_past_the_checkpoint_and_a_torn_line_move_aside() {
        let d = scratch("repair");
        std::fs::create_dir_all(&d).unwrap();
        let f = RunFiles::new(&d);
        assert_eq!(f.repair_metrics("epoch", 0).unwrap(), None, "no file: nothing to do");
        std::fs::write(f.metrics_path(), "{\"epoch\":0}\n{\"epoch\":1}\n{\"epoch\":2}\n{\"epo").unwrap();
        let notice = f.repair_metrics("epoch", 2).unwrap().expect("something moved");
        assert!(notice.contains("metrics.rolled_back.jsonl"), "{notice}");
        assert_eq!(std::fs::read_to_string(f.metrics_path()).unwrap(), "{\"epoch\":0}\n{\"epoch\":1}\n");
        let aside = std::fs::read_to_string(d.join(RunFiles::METRICS_ROLLED_BACK)).unwrap();
        assert_eq!(aside, "{\"epoch\":2}\n{\"epo\n");
        assert_eq!(f.repair_metrics("epoch", 2).unwrap(), None, "a repaired file stays");
        // A fresh start (next 0) keeps none of a killed attempt's records.
        assert!(f.repair_metrics("epoch", 0).unwrap().is_some());
        assert_eq!(std::fs::read_to_string(f.metrics_path()).unwrap(), "");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
