//! The sweep's loop (`lift sweep`): the study created on its storage (several machines may race
//! to create it), then for each trial Optuna's `ask`, the trial's override file, one `lift
//! pretrain` process, its objective from the run's metrics and Optuna's `tell` (a run that
//! fails, or never evaluates, is told as a failed trial). The search space is checked once
//! before any trial runs: every parameter, at its lower bound, must be a field a preset has.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::io::FieldError;

use super::{Objective, check_storage_url, overrides_toml};

/// A study and what each of this process's trials runs.
#[derive(Clone, Debug)]
pub struct Study {
    pub name: String,
    /// Optuna's storage: a journal file or a database URL without a password.
    pub storage: String,
    pub storage_class: Option<String>,
    /// The search space file: dotted preset fields to Optuna distributions.
    pub space: PathBuf,
    pub trials: usize,
    pub objective: Objective,
    /// The objective as the user wrote it (reported with each trial).
    pub objective_name: String,
    pub task: String,
    pub steps: usize,
    /// The override file the parameters are applied over.
    pub base_config: Option<PathBuf>,
    /// The trials' run directories go here (trial-N).
    pub out: PathBuf,
    /// The Optuna executable.
    pub optuna: String,
    pub sampler: Option<String>,
    /// More `lift pretrain` arguments for every trial.
    pub pretrain: Vec<String>,
    /// The `lift` executable the trials run.
    pub lift: PathBuf,
}

/// Errors of a sweep; a setting at fault is named by its field.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Field(#[from] FieldError),
    /// An Optuna command that ran and failed (its last stderr line), or said something that is
    /// not what it should.
    #[error("{what}: {line}")]
    Optuna { what: String, line: String },
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
}

fn field(name: &'static str, value: Option<&Path>, what: impl std::fmt::Display) -> SweepError {
    FieldError::new(name, value, what).into()
}

/// The arguments of `lift pretrain` a sweep sets itself.
pub const SET_BY_SWEEP: [&str; 5] = ["--config", "--out", "--task", "--steps", "--resume"];

impl Study {
    /// An `optuna` subcommand with the study's storage and name.
    fn optuna(&self, sub: &str) -> Command {
        let mut c = Command::new(&self.optuna);
        c.arg(sub).args(["--storage", &self.storage, "--study-name", &self.name]);
        if let Some(class) = &self.storage_class {
            c.args(["--storage-class", class]);
        }
        c
    }

    /// Run an Optuna command, returning stdout.
    fn output(&self, mut c: Command, what: &str) -> Result<String, SweepError> {
        let out = c.output().map_err(|source| match source.kind() {
            std::io::ErrorKind::NotFound => field(
                "optuna",
                Some(Path::new(&self.optuna)),
                "not found (pip install optuna, or point it at the executable)",
            ),
            _ => SweepError::Io { what: what.into(), source },
        })?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let line = err.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("failed");
            return Err(SweepError::Optuna { what: what.into(), line: line.into() });
        }
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    }

    /// The search space, checked: a non-empty JSON object of distributions whose parameters,
    /// each at its lower bound (or first choice), make a valid run of the task.
    fn checked_space(
        &self,
        base: Option<&str>,
    ) -> Result<serde_json::Map<String, serde_json::Value>, SweepError> {
        let at = |what: String| field("space", Some(&self.space), what);
        let text = std::fs::read_to_string(&self.space).map_err(|e| at(format!("cannot read: {e}")))?;
        let space: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
            .map_err(|e| at(format!("not a JSON object of distributions: {e}")))?;
        if space.is_empty() {
            return Err(at("no parameters".into()));
        }
        let probe: serde_json::Map<String, serde_json::Value> = space
            .iter()
            .map(|(k, d)| {
                let a = &d["attributes"];
                let v =
                    a.get("low").or_else(|| a["choices"].get(0)).cloned().unwrap_or(serde_json::Value::Null);
                (k.clone(), v)
            })
            .collect();
        let probe_text = overrides_toml(base, &probe).map_err(|e| field("space", None, e))?;
        let probe_path =
            PathBuf::from(format!("{} (parameters at their lower bounds)", self.space.display()));
        let o = crate::rl::Overrides::parse(&probe_path, &probe_text).map_err(|e| field("space", None, e))?;
        let req = crate::rl::RunRequest {
            task: &self.task,
            preset: None,
            overrides: Some(&o),
            envs: None,
            steps: self.steps,
            seed: 0,
            eval_every: 0,
            eval_envs: None,
        };
        crate::rl::RunConfig::new(&req, crate::gpu::TrainBackend::Flex, "probe")
            .map_err(|e| field("space", None, e))?;
        Ok(space)
    }
}

/// Run `study.trials` trials of the study, telling `on` what each is doing; returns the
/// study's name, the objective and each trial's number, parameters, value and run directory.
pub fn run(study: &Study, on: &mut dyn FnMut(String)) -> Result<serde_json::Value, SweepError> {
    check_storage_url(&study.storage).map_err(|e| field("storage", None, e))?;
    if let Some(a) = study.pretrain.iter().find(|a| SET_BY_SWEEP.contains(&a.as_str())) {
        return Err(field(
            "pretrain",
            None,
            format!("`{a}`: --config, --out, --task, --steps and --resume are set by the sweep itself"),
        ));
    }
    let base = match &study.base_config {
        Some(p) => Some(
            std::fs::read_to_string(p)
                .map_err(|e| field("base_config", Some(p), format!("cannot read: {e}")))?,
        ),
        None => None,
    };
    let space = study.checked_space(base.as_deref())?;
    std::fs::create_dir_all(&study.out).map_err(|e| field("out", Some(&study.out), e))?;
    // Machines starting on one database at once race to create the study (and, on a fresh
    // database, its tables); the loser's error clears on a retry, which finds the study.
    let mut attempt = 0;
    loop {
        let mut create = study.optuna("create-study");
        create.args(["--direction", study.objective.direction(), "--skip-if-exists"]);
        match study.output(create, "optuna create-study") {
            Ok(_) => break,
            Err(SweepError::Optuna { .. }) if attempt < 4 => {
                attempt += 1;
                std::thread::sleep(std::time::Duration::from_millis(500 * attempt));
            }
            Err(e) => return Err(e),
        }
    }
    let bad_answer = |what: &str| SweepError::Optuna { what: "optuna ask".into(), line: what.into() };
    let mut results = Vec::new();
    for _ in 0..study.trials {
        let mut ask = study.optuna("ask");
        ask.args(["--search-space", &serde_json::Value::Object(space.clone()).to_string(), "-f", "json"]);
        if let Some(s) = &study.sampler {
            ask.args(["--sampler", s]);
        }
        let asked: serde_json::Value = serde_json::from_str(study.output(ask, "optuna ask")?.trim())
            .map_err(|_| bad_answer("not a JSON trial"))?;
        let number = asked["number"].as_u64().ok_or_else(|| bad_answer("no trial number"))?;
        let params = asked["params"].as_object().cloned().unwrap_or_default();
        let dir = study.out.join(format!("trial-{number}"));
        let cfg = study.out.join(format!("trial-{number}.toml"));
        let text = overrides_toml(base.as_deref(), &params).map_err(|e| field("space", None, e))?;
        crate::io::write_atomic(&cfg, text.as_bytes())
            .map_err(|source| SweepError::Io { what: cfg.display().to_string(), source })?;
        on(format!("trial {number}: {}", serde_json::Value::Object(params.clone())));
        let status = Command::new(&study.lift)
            .arg("pretrain")
            .args(["--task", &study.task, "--steps", &study.steps.to_string()])
            .arg("--out")
            .arg(&dir)
            .arg("--config")
            .arg(&cfg)
            .args(&study.pretrain)
            .status()
            .map_err(|source| SweepError::Io { what: "lift pretrain".into(), source })?;
        let value = if status.success() { study.objective.value_of(&dir) } else { None };
        let mut tell = study.optuna("tell");
        tell.args(["--trial-number", &number.to_string()]);
        match value {
            Some(v) => tell.args(["--values", &v.to_string(), "--state", "complete"]),
            None => tell.args(["--state", "fail"]),
        };
        study.output(tell, "optuna tell")?;
        on(match value {
            Some(v) => format!("trial {number}: {} = {v}", study.objective_name),
            None => format!("trial {number}: failed ({status}); told as a failed trial"),
        });
        results.push(serde_json::json!({"trial": number, "params": params, "value": value, "run": dir}));
    }
    Ok(serde_json::json!({"study": study.name, "objective": study.objective_name, "trials": results}))
}
