//! Finetuning targets as configuration (docs/finetune.md, "Humanoid targets as files"): a named,
//! file-defined change of a task and its simulator settings. A humanoid target file holds `name`,
//! `description`, `base_task` (the preset it changes), `speed` (the fixed forward command, m/s),
//! and `[task]` and `[sim]` tables merged into the preset's `TaskConfig` and its default
//! `SimConfig` exactly as a `--config` file's are (an unknown key is an error naming the file and
//! the key). A pendulum target (`[pendulum]`) is `ft::pendulum::PendulumTarget`. Shipped targets
//! live in `assets/targets/` and are embedded.

use std::path::Path;

use crate::envs::pendulum::PendulumEnv;
use crate::envs::{BatchEnv, TaskConfig, VecEnv};
use crate::gpu::GpuContext;
use crate::rl::apply_table;
use crate::sim::SimConfig;

use super::FtError;
use super::pendulum::PendulumTarget;

/// The shipped humanoid targets: (name, file text).
pub const HUMANOID_TARGETS: [(&str, &str); 1] =
    [("t1-sim-to-sim", include_str!("../../assets/targets/t1-sim-to-sim.toml"))];

/// A humanoid target: the task and simulator settings the target env runs with.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HumanoidTarget {
    pub name: String,
    pub description: String,
    /// The preset the target changes (a policy and world model of it finetune here).
    pub base_task: String,
    /// The task as the target runs it (its `name` stays the base task's).
    pub task: TaskConfig,
    /// The task the evaluation envs run: `task` with the file's `[eval]` table, which may only
    /// set the reset spread (`EVAL_KEYS`), so that evaluation episodes start apart in a target
    /// whose own episodes all start from one state. None (no `[eval]`, or a run recorded before
    /// the table existed): evaluation runs `task`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_task: Option<TaskConfig>,
    pub sim: SimConfig,
}

/// The keys a target's `[eval]` table may set: the reset spread of the evaluation episodes.
pub const EVAL_KEYS: [&str; 4] = ["reset_xy", "reset_yaw", "reset_joint_scale", "reset_base_velocity"];

/// Any target (as a finetuning run's config.json records it: `{"humanoid": {…}}` or
/// `{"pendulum": {…}}`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    Pendulum(PendulumTarget),
    Humanoid(HumanoidTarget),
}

impl HumanoidTarget {
    /// Parse a target file's text; errors name `file` and the key.
    pub fn parse(text: &str, file: &str) -> Result<Self, FtError> {
        let bad = |what: String| FtError::Config(format!("target {file}: {what}"));
        let mut table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| bad(crate::io::toml_error(text, &e)))?;
        let mut string = |key: &str, required: bool| -> Result<String, FtError> {
            match table.remove(key) {
                Some(toml::Value::String(s)) => Ok(s),
                None if !required => Ok(String::new()),
                None => Err(bad(format!("missing key `{key}`"))),
                Some(v) => Err(bad(format!("`{key}` must be a string, got {v}"))),
            }
        };
        let name = string("name", true)?;
        let description = string("description", false)?;
        let base_task = string("base_task", true)?;
        let speed = match table.remove("speed") {
            None => None,
            Some(toml::Value::Float(x)) => Some(x),
            Some(toml::Value::Integer(x)) => Some(x as f64),
            Some(v) => return Err(bad(format!("`speed` must be a number (m/s), got {v}"))),
        };
        let mut section = |key: &str| -> Result<Option<toml::Table>, FtError> {
            match table.remove(key) {
                None => Ok(None),
                Some(toml::Value::Table(t)) => Ok(Some(t)),
                Some(_) => Err(bad(format!("`{key}` must be a table ([{key}])"))),
            }
        };
        let (task_patch, sim_patch, eval_patch) = (section("task")?, section("sim")?, section("eval")?);
        if let Some(k) = table.keys().next() {
            return Err(bad(format!(
                "unknown key `{k}` (expected name, description, base_task, speed, [task], [sim], [eval])"
            )));
        }
        if let Some(k) = eval_patch.iter().flat_map(|p| p.keys()).find(|k| !EVAL_KEYS.contains(&k.as_str())) {
            return Err(bad(format!(
                "[eval]: `{k}` is not a reset-spread key (the evaluation envs may only start apart: {})",
                EVAL_KEYS.join(", ")
            )));
        }
        let base = TaskConfig::preset(&base_task).map_err(|e| bad(format!("base_task: {e}")))?;
        let mut task = match &task_patch {
            Some(p) => apply_table(&base, p, "task").map_err(bad)?,
            None => base,
        };
        task.name = base_task.clone();
        let eval_task = match &eval_patch {
            Some(p) => Some(apply_table(&task, p, "eval").map_err(bad)?),
            None => None,
        };
        let sim_base = VecEnv::default_sim(&task);
        let sim = match &sim_patch {
            Some(p) => apply_table(&sim_base, p, "sim").map_err(bad)?,
            None => sim_base,
        };
        let mut t = Self { name, description, base_task, task, eval_task, sim };
        if let Some(v) = speed {
            t = t.with_speed(v).map_err(|e| bad(e.to_string()))?;
        }
        t.task.validate().map_err(|e| bad(format!("[task]: {e}")))?;
        if let Some(e) = &t.eval_task {
            e.validate().map_err(|e| bad(format!("[eval]: {e}")))?;
        }
        t.sim.validate().map_err(|e| bad(format!("[sim]: {e}")))?;
        Ok(t)
    }

    /// The target with the fixed forward command `(speed, 0, 0)` (its evaluation's too).
    pub fn with_speed(mut self, speed: f64) -> Result<Self, FtError> {
        self.task = self.task.with_forward_command(speed).map_err(FtError::Config)?;
        if let Some(e) = self.eval_task.take() {
            self.eval_task = Some(e.with_forward_command(speed).map_err(FtError::Config)?);
        }
        Ok(self)
    }

    /// The task the evaluation envs run (`eval_task`, else `task`).
    pub fn evaluation_task(&self) -> TaskConfig {
        self.eval_task.clone().unwrap_or_else(|| self.task.clone())
    }

    /// The commanded forward speed.
    pub fn speed(&self) -> f64 {
        self.task.fixed_command[0]
    }
}

impl Target {
    /// A shipped target by name, or a target TOML file (a `[pendulum]` table makes it a
    /// pendulum target).
    pub fn load(name_or_path: &str) -> Result<Self, FtError> {
        if let Some((_, text)) = HUMANOID_TARGETS.iter().find(|(n, _)| *n == name_or_path) {
            let file = format!("assets/targets/{name_or_path}.toml");
            return Ok(Self::Humanoid(HumanoidTarget::parse(text, &file)?));
        }
        if super::pendulum::TARGETS.iter().any(|(n, _)| *n == name_or_path) {
            return Ok(Self::Pendulum(PendulumTarget::load(name_or_path)?));
        }
        let path = Path::new(name_or_path);
        let text = std::fs::read_to_string(path).map_err(|e| {
            let names: Vec<&str> =
                HUMANOID_TARGETS.iter().chain(super::pendulum::TARGETS.iter()).map(|t| t.0).collect();
            FtError::Config(format!(
                "target `{name_or_path}`: not a shipped target ({}) and not a readable file ({e})",
                names.join(", ")
            ))
        })?;
        let file = path.display().to_string();
        let is_pendulum = text.parse::<toml::Table>().map(|t| t.contains_key("pendulum")).unwrap_or(false);
        if is_pendulum {
            Ok(Self::Pendulum(PendulumTarget::parse(&text, &file)?))
        } else {
            Ok(Self::Humanoid(HumanoidTarget::parse(&text, &file)?))
        }
    }

    pub fn name(&self) -> &str {
        match self {
            Self::Pendulum(t) => &t.name,
            Self::Humanoid(t) => &t.name,
        }
    }

    /// The task whose policies and world models finetune here.
    pub fn policy_task(&self) -> &str {
        match self {
            Self::Pendulum(_) => "pendulum",
            Self::Humanoid(t) => &t.base_task,
        }
    }

    /// The target with the fixed forward command `(speed, 0, 0)` when `speed` is given (a
    /// humanoid target's evaluation too); a pendulum target has no command to set.
    pub fn with_speed(self, speed: Option<f64>) -> Result<Self, FtError> {
        let Some(v) = speed else { return Ok(self) };
        let field = |what: String| FtError::from(crate::io::FieldError::new("speed", None, what));
        match self {
            Self::Pendulum(_) => Err(field("the pendulum target has no velocity command".into())),
            Self::Humanoid(t) => Ok(Self::Humanoid(t.with_speed(v).map_err(|e| field(e.to_string()))?)),
        }
    }

    /// `n` envs of the target: of its own task (collection) or, when `evaluation`, of the task
    /// its evaluation episodes run (`HumanoidTarget::evaluation_task`).
    pub fn envs(&self, ctx: &GpuContext, n: usize, evaluation: bool) -> Result<Box<dyn BatchEnv>, FtError> {
        Ok(match self {
            Self::Pendulum(t) => Box::new(PendulumEnv::with_physics(ctx, n, &t.pendulum)?),
            Self::Humanoid(t) => {
                let task = if evaluation { t.evaluation_task() } else { t.task.clone() };
                Box::new(VecEnv::with_sim(ctx, task, t.sim.clone(), n)?)
            }
        })
    }

    /// Control steps of one episode in the target.
    pub fn episode_steps(&self) -> usize {
        match self {
            Self::Pendulum(_) => crate::envs::pendulum::EPISODE_LENGTH,
            Self::Humanoid(t) => t.task.episode_length as usize,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_sim_to_sim_target_is_the_brax_finetune_env() {
        let Target::Humanoid(t) = Target::load("t1-sim-to-sim").unwrap() else { panic!("humanoid") };
        assert_eq!(t.task.name, "t1-lowdim-sim-finetune");
        assert_eq!(t.task.robot, "t1_12dof_box");
        assert!(t.task.clip_target && !t.task.push && !t.task.noise && !t.task.domain_randomization);
        assert_eq!(t.task.fixed_command, [1.5, 0.0, 0.0]);
        assert_eq!(t.task.gait_frequency, [1.5, 1.5]);
        assert_eq!(
            (t.sim.friction, t.sim.timeconst, t.sim.dampratio, t.sim.impedance),
            (0.6, 0.02, 1.0, 0.9)
        );
        // Unchanged settings come from the preset.
        let base = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
        assert_eq!(t.task.scales, base.scales);
        assert_eq!(t.with_speed(0.6).unwrap().speed(), 0.6);
        // The target robot: explicit PD, no passive terms, armature 0.01, box-sole vertices.
        let m = crate::robot::RobotModel::load("t1_12dof_box").unwrap();
        let src = crate::robot::RobotModel::load("t1_12dof").unwrap();
        assert_eq!(m.nq, src.nq);
        for (a, s) in m.actuators.iter().zip(&src.actuators) {
            assert_eq!((a.kp, a.armature, a.damping, a.frictionloss), (s.kp, 0.01, 0.0, 0.0));
            assert_eq!(a.kd, s.damping, "Kd of the explicit PD is the source's joint damping");
        }
        assert_eq!(m.keyframe("home").unwrap().q[2], 0.72);
    }

    #[test]
    fn a_speed_sets_a_humanoid_targets_command_and_is_refused_for_the_pendulum() {
        let t = Target::load("t1-sim-to-sim").unwrap();
        assert_eq!((t.policy_task(), t.episode_steps()), ("t1-lowdim-sim-finetune", 1000));
        assert_eq!(t.clone().with_speed(None).unwrap(), t, "no speed: the file's command");
        let Target::Humanoid(h) = t.with_speed(Some(0.6)).unwrap() else { panic!("humanoid") };
        assert_eq!((h.speed(), h.evaluation_task().fixed_command[0]), (0.6, 0.6));
        let p = Target::load("pendulum-heavy").unwrap();
        assert_eq!((p.policy_task(), p.episode_steps()), ("pendulum", 200));
        match p.with_speed(Some(1.0)) {
            Err(FtError::Field(f)) => assert_eq!((f.field, f.value), ("speed", None)),
            other => panic!("a pendulum target with a speed: {other:?}"),
        }
        // The run config records a target as `{"humanoid": …}` or `{"pendulum": …}`.
        let p = Target::load("pendulum-damped").unwrap();
        let v = serde_json::to_value(&p).unwrap();
        assert!(v.get("pendulum").is_some(), "{v}");
        assert_eq!(serde_json::from_value::<Target>(v).unwrap(), p);
    }

    #[test]
    fn a_bad_target_file_names_the_file_and_key() {
        let text = "name = \"x\"\nbase_task = \"t1-lowdim-sim-finetune\"\n[task]\nrobbot = \"t1_12dof\"\n";
        let e = HumanoidTarget::parse(text, "my.toml").unwrap_err().to_string();
        assert!(e.contains("my.toml") && e.contains("robbot"), "{e}");
        let e = HumanoidTarget::parse("name = \"x\"\nbase_task = \"t1\"\nspeeed = 1\n", "my.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("my.toml") && e.contains("speeed"), "{e}");
        let text = "name = \"x\"\nbase_task = \"t1-lowdim-sim-finetune\"\n[sim]\nfriction = \"high\"\n";
        let e = HumanoidTarget::parse(text, "my.toml").unwrap_err().to_string();
        assert!(e.contains("my.toml") && e.contains("friction"), "{e}");
        let text = "name = \"x\"\nbase_task = \"t1-lowdim-sim-finetune\"\n[eval]\nrobot = \"t1_12dof\"\n";
        let e = HumanoidTarget::parse(text, "my.toml").unwrap_err().to_string();
        assert!(e.contains("my.toml") && e.contains("[eval]") && e.contains("robot"), "{e}");
        let text = "name = \"x\"\nbase_task = \"t1-lowdim-sim-finetune\"\n[eval]\nreset_xy = \"far\"\n";
        let e = HumanoidTarget::parse(text, "my.toml").unwrap_err().to_string();
        assert!(e.contains("my.toml") && e.contains("reset_xy"), "{e}");
    }

    #[test]
    fn the_evaluation_envs_start_apart_and_keep_the_targets_command() {
        let Target::Humanoid(t) = Target::load("t1-sim-to-sim").unwrap() else { panic!("humanoid") };
        let base = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
        let t = t.with_speed(1.0).unwrap();
        let (task, eval) = (&t.task, t.evaluation_task());
        // The target's own episodes all start from the home pose; its evaluation's from the
        // base task's reset spread, with everything else the target's.
        assert_eq!((task.reset_xy, task.reset_yaw, task.reset_base_velocity), (0.0, 0.0, 0.0));
        assert_eq!(task.reset_joint_scale, [1.0, 1.0]);
        assert_eq!(
            (eval.reset_xy, eval.reset_yaw, eval.reset_joint_scale, eval.reset_base_velocity),
            (base.reset_xy, base.reset_yaw, base.reset_joint_scale, base.reset_base_velocity)
        );
        let same = TaskConfig {
            reset_xy: task.reset_xy,
            reset_yaw: task.reset_yaw,
            reset_joint_scale: task.reset_joint_scale,
            reset_base_velocity: task.reset_base_velocity,
            ..eval.clone()
        };
        assert_eq!(&same, task);
        assert_eq!(eval.fixed_command, [1.0, 0.0, 0.0]);
        // A run recorded before `[eval]` existed evaluates on the target's task.
        let mut json = serde_json::to_value(&t).unwrap();
        json.as_object_mut().unwrap().remove("eval_task");
        let old: HumanoidTarget = serde_json::from_value(json).unwrap();
        assert_eq!(&old.evaluation_task(), task);
    }
}
