//! Task definitions: the T1 12-DoF joystick tasks of LIFT (TASKS_REFERENCE.md §1-2), as
//! configuration that the task kernels read. Every number lives here, none in shader literals
//! (docs/tasks.md lists them with their sources and the deviations from the released code).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::EnvError;

/// The reward terms of the T1 low-dim tasks, in the order of the per-term buffer.
pub const REWARD_TERMS: [&str; 23] = [
    "survival",
    "tracking_lin_vel_x",
    "tracking_lin_vel_y",
    "tracking_ang_vel",
    "feet_swing",
    "base_height",
    "orientation",
    "torques",
    "torque_tiredness",
    "power",
    "lin_vel_z",
    "ang_vel_xy",
    "dof_vel",
    "dof_acc",
    "root_acc",
    "action_rate",
    "dof_pos_limits",
    "collision",
    "feet_slip",
    "feet_roll",
    "feet_yaw_diff",
    "feet_yaw_mean",
    "feet_distance",
];

/// Which observation layout, gait clock and reward formulas the kernel uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// T1LowDimJoystick: Playground layout (actor 47, privileged 109), phase clock.
    Joystick,
    /// T1LowDimSimFinetune: normalized layouts (actor 47, privileged 55, world-model 57),
    /// Booster-Gym clock, simplified reward.
    SimFinetune,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerrainKind {
    Flat,
    Rough,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// Trunk up-vector z < 0, or a non-finite state (the released pretraining tasks).
    Fall,
    /// Fall plus the world-model safety bounds (TASKS_REFERENCE.md §2 "World-model / Brax
    /// termination").
    Strict,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandMode {
    /// Drawn at reset (and every `resample_steps` steps when that is > 0).
    Random,
    /// `fixed_command` for every episode.
    Fixed,
}

/// Ranges are `[lo, hi]`; scale ranges multiply the nominal value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomization {
    pub floor_friction: [f64; 2],
    pub frictionloss_scale: [f64; 2],
    pub armature_scale: [f64; 2],
    pub link_mass_scale: [f64; 2],
    /// Added to the trunk (root body) mass, kg.
    pub trunk_added_mass: [f64; 2],
    pub kp_scale: [f64; 2],
    pub damping_scale: [f64; 2],
    /// Replaces `damping_scale` for the ankle joints.
    pub ankle_damping_scale: [f64; 2],
    /// Half-range of the additive perturbation of the initial joint angles, rad.
    pub initial_joint_offset: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskConfig {
    pub name: String,
    pub variant: Variant,
    pub robot: String,
    pub terrain: TerrainKind,
    /// Seed of the rough-terrain heightfield.
    pub terrain_seed: u64,
    /// Control steps per episode (truncation).
    pub episode_length: u32,
    /// PD target = default pose + action_scale · clamp(action, −1, 1).
    pub action_scale: f64,
    pub noise: bool,
    /// Uniform noise half-widths: gravity, gyro, joint angle, joint velocity.
    pub noise_scales: [f64; 4],
    pub push: bool,
    pub push_interval_s: [f64; 2],
    pub push_magnitude: [f64; 2],
    pub domain_randomization: bool,
    pub randomization: Randomization,
    pub termination: Termination,
    /// Height lo, hi (m), |world linear and angular velocity| max, |roll| and |pitch| max (rad).
    pub strict_bounds: [f64; 4],
    pub command: CommandMode,
    pub fixed_command: [f64; 3],
    /// Half-ranges of vx, vy, ωz.
    pub command_range: [f64; 3],
    pub zero_command_probability: f64,
    /// Redraw the command when the step counter exceeds this (0: never).
    pub resample_steps: u32,
    pub gait_frequency: [f64; 2],
    pub tracking_sigma: f64,
    pub base_height_target: f64,
    pub swing_period: f64,
    pub foot_distance_min: f64,
    /// Foot collision box (both feet): half sizes and centre in the foot-site frame.
    pub foot_box_half: [f64; 3],
    pub foot_box_offset: [f64; 3],
    /// Reset: base xy half-range, yaw half-range, joint scale range, base velocity half-range.
    pub reset_xy: f64,
    pub reset_yaw: f64,
    pub reset_joint_scale: [f64; 2],
    pub reset_base_velocity: f64,
    /// Floor friction without domain randomization.
    pub nominal_friction: f64,
    /// Reward scales by term name (missing terms are 0).
    pub scales: BTreeMap<String, f64>,
}

/// Names of the built-in tasks.
pub const TASKS: [&str; 4] = [
    "t1-lowdim-joystick",
    "t1-lowdim-joystick-rough",
    "t1-lowdim-sim-finetune",
    "t1-lowdim-sim-finetune-rough",
];

fn scales(pairs: &[(&str, f64)]) -> BTreeMap<String, f64> {
    pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

impl TaskConfig {
    /// A built-in task by name (`TASKS`).
    pub fn preset(name: &str) -> Result<Self, EnvError> {
        let (base, rough) = match name.strip_suffix("-rough") {
            Some(b) => (b, true),
            None => (name.strip_suffix("-flat").unwrap_or(name), false),
        };
        let mut c = match base {
            "t1-lowdim-joystick" => Self::t1_lowdim_joystick(),
            "t1-lowdim-sim-finetune" => Self::t1_lowdim_sim_finetune(),
            _ => {
                return Err(EnvError::Config(format!(
                    "unknown task `{name}` (--task): expected one of {}",
                    TASKS.join(", ")
                )));
            }
        };
        c.name = name.to_string();
        if rough {
            c.terrain = TerrainKind::Rough;
        }
        Ok(c)
    }

    /// T1LowDimJoystick (TASKS_REFERENCE.md §1, the paper's pretraining table).
    pub fn t1_lowdim_joystick() -> Self {
        Self {
            name: "t1-lowdim-joystick".into(),
            variant: Variant::Joystick,
            robot: "t1_12dof".into(),
            terrain: TerrainKind::Flat,
            terrain_seed: 7,
            episode_length: 1000,
            action_scale: 1.0,
            noise: true,
            noise_scales: [0.05, 0.2, 0.03, 1.5],
            push: true,
            push_interval_s: [5.0, 10.0],
            push_magnitude: [0.1, 1.0],
            domain_randomization: true,
            randomization: Randomization {
                floor_friction: [0.2, 0.6],
                frictionloss_scale: [0.9, 1.1],
                armature_scale: [1.0, 1.05],
                link_mass_scale: [0.98, 1.02],
                trunk_added_mass: [-1.0, 1.0],
                kp_scale: [0.7, 1.3],
                damping_scale: [0.7, 1.3],
                ankle_damping_scale: [0.5, 2.0],
                initial_joint_offset: 0.05,
            },
            termination: Termination::Fall,
            strict_bounds: [0.3, 0.8, 10.0, 0.785],
            command: CommandMode::Random,
            fixed_command: [1.5, 0.0, 0.0],
            command_range: [1.0, 0.8, 1.0],
            zero_command_probability: 0.1,
            resample_steps: 500,
            gait_frequency: [1.0, 2.0],
            tracking_sigma: 0.25,
            base_height_target: 0.68,
            swing_period: 0.2,
            foot_distance_min: 0.2,
            foot_box_half: [0.1115, 0.05, 0.015],
            foot_box_offset: [0.01, 0.0, -0.015],
            reset_xy: 0.5,
            reset_yaw: 3.14,
            reset_joint_scale: [0.5, 1.5],
            reset_base_velocity: 0.5,
            nominal_friction: 0.6,
            scales: scales(&[
                ("survival", 0.25),
                ("tracking_lin_vel_x", 1.0),
                ("tracking_lin_vel_y", 1.0),
                ("tracking_ang_vel", 2.0),
                ("feet_swing", 3.0),
                ("base_height", -20.0),
                ("orientation", -10.0),
                ("torques", -1e-4),
                ("torque_tiredness", -5e-3),
                ("power", -1e-3),
                ("lin_vel_z", -2.0),
                ("ang_vel_xy", -0.2),
                ("dof_vel", -1e-4),
                ("dof_acc", -1e-7),
                ("root_acc", -1e-4),
                ("action_rate", -0.5),
                ("dof_pos_limits", -1.0),
                ("collision", -10.0),
                ("feet_slip", -0.1),
                ("feet_roll", -1.0),
                ("feet_yaw_diff", -1.0),
                ("feet_yaw_mean", -1.0),
                ("feet_distance", -10.0),
            ]),
        }
    }

    /// T1LowDimSimFinetune (TASKS_REFERENCE.md §2, the paper's finetune table): normalized
    /// layouts, no noise, σ 0.1, strict termination, a fixed forward command.
    pub fn t1_lowdim_sim_finetune() -> Self {
        Self {
            name: "t1-lowdim-sim-finetune".into(),
            variant: Variant::SimFinetune,
            noise: false,
            termination: Termination::Strict,
            command: CommandMode::Fixed,
            resample_steps: 0,
            tracking_sigma: 0.1,
            base_height_target: 0.65,
            scales: scales(&[
                ("survival", 0.25),
                ("tracking_lin_vel_x", 1.0),
                ("tracking_lin_vel_y", 1.0),
                ("tracking_ang_vel", 2.0),
                ("feet_swing", 3.0),
                ("base_height", 0.2),
                ("orientation", -5.0),
                ("feet_slip", -0.1),
                ("feet_roll", -1.0),
                ("feet_yaw_diff", -1.0),
                ("feet_yaw_mean", -1.0),
                ("feet_distance", -10.0),
            ]),
            ..Self::t1_lowdim_joystick()
        }
    }

    /// Observation sizes: (actor, privileged, world-model state).
    pub fn dims(&self) -> (usize, usize, usize) {
        match self.variant {
            Variant::Joystick => (47, 109, 0),
            Variant::SimFinetune => (47, 55, 57),
        }
    }

    /// Scales in `REWARD_TERMS` order; an unknown term name is an error naming it.
    pub fn scale_vector(&self) -> Result<Vec<f32>, EnvError> {
        for k in self.scales.keys() {
            if !REWARD_TERMS.contains(&k.as_str()) {
                return Err(EnvError::Config(format!(
                    "task `{}`: unknown reward term `{k}` in scales (known: {})",
                    self.name,
                    REWARD_TERMS.join(", ")
                )));
            }
        }
        Ok(REWARD_TERMS.iter().map(|t| self.scales.get(*t).copied().unwrap_or(0.0) as f32).collect())
    }

    /// Check ranges and sizes; errors name the field.
    pub fn validate(&self) -> Result<(), EnvError> {
        let bad = |field: &str, what: String| {
            Err(EnvError::Config(format!("task `{}`: {field} {what}", self.name)))
        };
        if self.episode_length == 0 {
            return bad("episode_length", "must be >= 1".into());
        }
        let r = &self.randomization;
        for (field, v) in [
            ("push_interval_s", self.push_interval_s),
            ("push_magnitude", self.push_magnitude),
            ("gait_frequency", self.gait_frequency),
            ("reset_joint_scale", self.reset_joint_scale),
            ("randomization.floor_friction", r.floor_friction),
            ("randomization.frictionloss_scale", r.frictionloss_scale),
            ("randomization.armature_scale", r.armature_scale),
            ("randomization.link_mass_scale", r.link_mass_scale),
            ("randomization.trunk_added_mass", r.trunk_added_mass),
            ("randomization.kp_scale", r.kp_scale),
            ("randomization.damping_scale", r.damping_scale),
            ("randomization.ankle_damping_scale", r.ankle_damping_scale),
        ] {
            if !(v[0].is_finite() && v[1].is_finite() && v[0] <= v[1]) {
                return bad(field, format!("must be a finite range [lo, hi] with lo <= hi, got {v:?}"));
            }
        }
        if self.push_interval_s[0] <= 0.0 {
            return bad("push_interval_s", "must be > 0".into());
        }
        if !(self.tracking_sigma > 0.0) {
            return bad("tracking_sigma", "must be > 0".into());
        }
        if !(0.0..=1.0).contains(&self.zero_command_probability) {
            return bad("zero_command_probability", "must be in [0, 1]".into());
        }
        self.scale_vector().map(|_| ())
    }
}
