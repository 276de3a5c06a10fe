//! What `lift sweep` needs besides Optuna: the override file of a trial (Optuna's parameters
//! are dotted paths of the preset's fields, `train.sac.lr_actor`, `task.action_scale`,
//! `envs`) and the trial's objective read from its run's `metrics.jsonl`. Optuna itself
//! (its `create-study`, `ask` and `tell` commands against a storage URL) keeps the study, samples
//! the parameters and decides; lift schedules nothing of its own. The loop of ask, run and
//! tell is `study`.

use std::path::Path;

use crate::rl::RunDir;

pub mod study;

/// What a trial is scored by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// The mean return of the final evaluation (maximize).
    FinalReturn,
    /// The best evaluation's mean return over the run (maximize).
    BestReturn,
    /// Env steps until an evaluation's mean return reaches the threshold (minimize); a run that
    /// never reaches it scores twice its env steps.
    StepsTo(f64),
}

impl std::str::FromStr for Objective {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "final-return" => Ok(Self::FinalReturn),
            "best-return" => Ok(Self::BestReturn),
            _ => match s.strip_prefix("steps-to:").map(|t| t.parse::<f64>()) {
                Some(Ok(t)) if t.is_finite() => Ok(Self::StepsTo(t)),
                _ => Err(format!(
                    "`{s}`: expected final-return, best-return or steps-to:RETURN (e.g. steps-to:-200)"
                )),
            },
        }
    }
}

impl Objective {
    /// Optuna's study direction.
    pub fn direction(self) -> &'static str {
        match self {
            Self::StepsTo(_) => "minimize",
            _ => "maximize",
        }
    }

    /// The objective of the pretraining run in `run_dir`, from its periodic evaluations
    /// (`metrics.jsonl`) and its final one (`eval.json`): None when it has no evaluation (a
    /// failed or unfinished run), which makes the trial a failed one.
    pub fn value_of(self, run_dir: &Path) -> Option<f64> {
        let text = std::fs::read_to_string(run_dir.join(crate::logs::MetricsLog::FILE)).unwrap_or_default();
        let recs: Vec<serde_json::Value> =
            text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
        let point =
            |r: &serde_json::Value| Some((r["env_steps"].as_f64()?, r["eval"]["mean_return"].as_f64()?));
        let mut evals: Vec<(f64, f64)> =
            recs.iter().filter_map(point).filter(|(_, v)| v.is_finite()).collect();
        let last = std::fs::read_to_string(run_dir.join(RunDir::FINAL_EVAL))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| point(&v))
            .filter(|(_, v)| v.is_finite());
        if let Some(l) = last
            && evals.last().is_none_or(|e| e.0 < l.0)
        {
            evals.push(l);
        }
        let total =
            recs.iter().filter_map(|r| r["env_steps"].as_f64()).chain(last.map(|l| l.0)).reduce(f64::max);
        match self {
            Self::FinalReturn => last.map(|l| l.1).or(evals.last().map(|e| e.1)),
            Self::BestReturn => evals.iter().map(|e| e.1).reduce(f64::max),
            Self::StepsTo(t) => {
                evals.first()?;
                Some(evals.iter().find(|e| e.1 >= t).map_or(2.0 * total?, |e| e.0))
            }
        }
    }
}

/// The override file of a trial: `base` (an override file's text, or none) with each of
/// `params` set at its dotted path (`train.sac.lr_actor = 3e-4` goes to `[train.sac]`).
/// Integers stay integers (Optuna's `IntDistribution`), so integer fields accept them.
pub fn overrides_toml(
    base: Option<&str>,
    params: &serde_json::Map<String, serde_json::Value>,
) -> Result<String, String> {
    let mut root: toml::Table = match base {
        Some(t) => t.parse().map_err(|e: toml::de::Error| crate::io::one_line(&e.to_string()))?,
        None => toml::Table::new(),
    };
    for (path, v) in params {
        let value = match v {
            serde_json::Value::Bool(b) => toml::Value::Boolean(*b),
            serde_json::Value::Number(n) if n.is_i64() => toml::Value::Integer(n.as_i64().unwrap()),
            serde_json::Value::Number(n) => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
            serde_json::Value::String(s) => toml::Value::String(s.clone()),
            other => return Err(format!("parameter `{path}`: {other} is not a number, string or boolean")),
        };
        let keys: Vec<&str> = path.split('.').collect();
        if keys.iter().any(|k| k.is_empty()) {
            return Err(format!("parameter `{path}`: not a dotted field path like train.sac.lr_actor"));
        }
        let mut table = &mut root;
        for k in &keys[..keys.len() - 1] {
            let entry = table.entry(k.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry.as_table_mut().ok_or_else(|| {
                format!("parameter `{path}`: `{k}` is a value in the base file, not a table")
            })?;
        }
        table.insert(keys[keys.len() - 1].to_string(), value);
    }
    toml::to_string(&root).map_err(|e| e.to_string())
}

/// A storage URL `lift sweep` may hand to `optuna` on its command line: one that holds no
/// password. A process's arguments are visible to every local user (`ps`) for as long as it
/// runs, so a database password belongs in libpq's password file (`~/.pgpass`, or the file
/// `PGPASSFILE` names) or `PGPASSWORD` in the environment, which the PostgreSQL driver reads
/// itself; the error says so without repeating the password.
pub fn check_storage_url(url: &str) -> Result<(), String> {
    let Some((scheme, rest)) = url.split_once("://") else {
        return Ok(()); // a journal file path
    };
    let authority = rest.split(['/', '?', '#']).next().unwrap_or("");
    let user_info = authority.rsplit_once('@').map(|(u, _)| u);
    let query = rest.split_once('?').map_or("", |(_, q)| q);
    let in_query =
        query.split('&').any(|kv| kv.split('=').next().is_some_and(|k| k.eq_ignore_ascii_case("password")));
    if user_info.is_some_and(|u| u.contains(':')) || in_query {
        let user = user_info.map_or("user", |u| u.split(':').next().unwrap_or("user"));
        let host = authority.rsplit_once('@').map_or(authority, |(_, h)| h);
        return Err(format!(
            "the storage URL holds a password, which every local user would see in the process list: \
             put it in a libpq password file (~/.pgpass, or the file PGPASSFILE names) or PGPASSWORD, \
             and give the URL without it ({scheme}://{user}@{host}/…)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dotted_parameters_become_nested_tables_over_the_base() {
        let params: serde_json::Map<String, serde_json::Value> = serde_json::from_str(
            r#"{"train.sac.lr_actor": 0.0003, "train.sac.batch": 256, "envs": 8, "task.noise": false}"#,
        )
        .unwrap();
        let text = overrides_toml(Some("[train]\nutd = 2\n[train.sac]\ngamma = 0.9\n"), &params).unwrap();
        let t: toml::Table = text.parse().unwrap();
        assert_eq!(t["train"]["utd"].as_integer(), Some(2));
        assert_eq!(t["train"]["sac"]["gamma"].as_float(), Some(0.9));
        assert_eq!(t["train"]["sac"]["lr_actor"].as_float(), Some(0.0003));
        assert_eq!(t["train"]["sac"]["batch"].as_integer(), Some(256));
        assert_eq!(t["envs"].as_integer(), Some(8));
        assert_eq!(t["task"]["noise"].as_bool(), Some(false));
        let bad: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(r#"{"train..x": 1}"#).unwrap();
        assert!(overrides_toml(None, &bad).unwrap_err().contains("train..x"));
        let clash: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(r#"{"envs.x": 1}"#).unwrap();
        assert!(overrides_toml(Some("envs = 4\n"), &clash).unwrap_err().contains("not a table"));
    }

    #[test]
    fn objectives_read_the_runs_evaluations() {
        let dir = std::env::temp_dir().join(format!("lift-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let m = dir.join("metrics.jsonl");
        std::fs::write(
            &m,
            "{\"env_steps\":10,\"eval\":{\"mean_return\":-5.0}}\n{\"env_steps\":20}\n\
             {\"env_steps\":30,\"eval\":{\"mean_return\":-1.0}}\n{\"env_steps\":40,\"eval\":{\"mean_return\":-2.0}}\n{\"torn",
        )
        .unwrap();
        assert_eq!(Objective::FinalReturn.value_of(&dir), Some(-2.0));
        assert_eq!(Objective::BestReturn.value_of(&dir), Some(-1.0));
        assert_eq!(Objective::StepsTo(-1.5).value_of(&dir), Some(30.0));
        assert_eq!(Objective::StepsTo(0.0).value_of(&dir), Some(80.0), "never reached: twice the steps");
        // The final evaluation (eval.json) counts, also when no metrics line holds it.
        std::fs::write(dir.join(RunDir::FINAL_EVAL), "{\"env_steps\":50,\"eval\":{\"mean_return\":0.5}}")
            .unwrap();
        assert_eq!(Objective::FinalReturn.value_of(&dir), Some(0.5));
        assert_eq!(Objective::StepsTo(0.0).value_of(&dir), Some(50.0));
        std::fs::write(&m, "{\"env_steps\":10}\n").unwrap();
        std::fs::remove_file(dir.join(RunDir::FINAL_EVAL)).unwrap();
        assert_eq!(Objective::FinalReturn.value_of(&dir), None, "no evaluation: a failed trial");
        assert_eq!("steps-to:-200".parse::<Objective>(), Ok(Objective::StepsTo(-200.0)));
        assert!("best".parse::<Objective>().unwrap_err().contains("final-return"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn storage_urls_with_a_password_are_refused_without_repeating_it() {
        for ok in [
            "runs/sweep/t1.journal",
            "postgresql://optuna@db-host/optuna",
            "sqlite:///x.db",
            "postgresql://db-host/optuna?sslmode=require",
        ] {
            assert_eq!(check_storage_url(ok), Ok(()), "{ok}");
        }
        for bad in [
            "postgresql://optuna:s3cret@db-host/optuna",
            "postgresql://db-host/optuna?user=o&password=s3cret",
        ] {
            let e = check_storage_url(bad).unwrap_err();
            assert!(!e.contains("s3cret") && e.contains("PGPASSFILE") && !e.contains('\n'), "{e}");
        }
        assert!(
            check_storage_url("postgresql://optuna:s3cret@db-host/optuna")
                .unwrap_err()
                .contains("postgresql://optuna@db-host/")
        );
    }
}
