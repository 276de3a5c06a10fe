//! A run's metrics: `metrics.jsonl` (one JSON object per line, the record of truth) and, beside
//! it, TensorBoard event files with the same numbers as scalars. `lift pretrain`, `lift wm train`
//! and `lift finetune` all log through `MetricsLog`.

pub mod tensorboard;

use std::io::Write;
use std::path::{Path, PathBuf};

/// Where a run's metrics go and what its records are counted by.
#[derive(Clone, Debug)]
pub struct MetricsSpec {
    /// The run directory (`metrics.jsonl` and the event files go in it).
    pub dir: PathBuf,
    /// The record field that is TensorBoard's step (`env_steps`, `epoch`); records without it
    /// are not sent to TensorBoard.
    pub step_key: &'static str,
    /// Top-level fields that are not plotted (counters the step already says).
    pub skip: &'static [&'static str],
    /// Write TensorBoard event files too.
    pub tensorboard: bool,
    /// A resumed run: the step it continues from (earlier files' events from there on are
    /// dropped by TensorBoard).
    pub restart_at: Option<i64>,
}

/// `metrics.jsonl` opened for appending, and an event file when asked.
pub struct MetricsLog {
    out: std::fs::File,
    path: PathBuf,
    tb: Option<tensorboard::EventWriter>,
    step_key: &'static str,
    /// Fields not sent to TensorBoard: the step key and the spec's `skip`.
    skip: Vec<&'static str>,
}

impl MetricsLog {
    pub const FILE: &'static str = crate::io::RunFiles::METRICS;

    /// Open (create if missing) `spec.dir/metrics.jsonl` for appending, so a resumed run's
    /// metrics stay in one file, and start a new event file when `spec.tensorboard`. Errors
    /// name the file.
    pub fn open(spec: &MetricsSpec) -> Result<Self, (PathBuf, std::io::Error)> {
        let path = spec.dir.join(Self::FILE);
        let out = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| (path.clone(), e))?;
        let tb = if spec.tensorboard {
            Some(
                tensorboard::EventWriter::create(&spec.dir, spec.restart_at)
                    .map_err(|e| (spec.dir.clone(), e))?,
            )
        } else {
            None
        };
        let skip = std::iter::once(spec.step_key).chain(spec.skip.iter().copied()).collect();
        Ok(Self { out, path, tb, step_key: spec.step_key, skip })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The event file, when TensorBoard logging is on.
    pub fn event_file(&self) -> Option<&Path> {
        self.tb.as_ref().map(|t| t.path())
    }

    /// Append `record` as one line (one `write`, so a killed run leaves at most a torn last
    /// line, which `io::repair_jsonl` moves aside on resume), then its numbers to TensorBoard.
    pub fn append(&mut self, record: &impl serde::Serialize) -> Result<(), (PathBuf, std::io::Error)> {
        let value = serde_json::to_value(record).map_err(|e| (self.path.clone(), e.into()))?;
        let line = value.to_string() + "\n";
        self.out.write_all(line.as_bytes()).map_err(|e| (self.path.clone(), e))?;
        if let Some(tb) = &mut self.tb
            && let Some(step) = value.get(self.step_key).and_then(|s| s.as_i64())
        {
            let scalars = tensorboard::scalars_of(&value, &self.skip);
            tb.scalars(step, &scalars).map_err(|e| (tb.path().to_path_buf(), e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_reach_both_files_and_a_resume_appends_with_a_restart_marker() {
        let dir = std::env::temp_dir().join(format!("lift-logs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let spec = MetricsSpec {
            dir: dir.clone(),
            step_key: "env_steps",
            skip: &["iteration"],
            tensorboard: true,
            restart_at: None,
        };
        let mut m = MetricsLog::open(&spec).unwrap();
        m.append(&serde_json::json!({"iteration": 0, "env_steps": 4, "loss": 1.0})).unwrap();
        m.append(&serde_json::json!({"iteration": 1, "env_steps": 8, "loss": 0.5})).unwrap();
        drop(m);
        let mut m = MetricsLog::open(&MetricsSpec { restart_at: Some(8), ..spec }).unwrap();
        m.append(&serde_json::json!({"iteration": 1, "env_steps": 8, "loss": 0.75})).unwrap();
        let text = std::fs::read_to_string(dir.join(MetricsLog::FILE)).unwrap();
        assert_eq!(text.lines().count(), 3);
        let files = tensorboard::event_files(&dir).unwrap();
        assert_eq!(files.len(), 2);
        let (events, _) = tensorboard::read_events(&std::fs::read(&files[1]).unwrap());
        // version, restart at 8, the record.
        assert_eq!(events.len(), 3);
        assert_eq!(events[1].step, 8);
        match &events[2].what {
            Some(tensorboard::What::Summary(s)) => {
                assert_eq!(s.value.len(), 1, "iteration and env_steps are not plotted");
                assert_eq!((s.value[0].tag.as_str(), s.value[0].simple_value), ("loss", Some(0.75)));
            }
            other => panic!("{other:?}"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
