//! Task definitions: the T1 12-DoF joystick tasks of LIFT and Playground's T1 (23-DoF) and G1
//! (29-DoF) joystick tasks, as configuration that the task kernels read. Every number lives here,
//! none in shader literals (docs/tasks.md lists them with their sources and the deviations from the
//! released code).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::EnvError;
pub use super::variant::Variant;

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

/// The reward terms of the Playground T1/G1 joystick tasks, in the order of the per-term buffer
/// (the union of both tasks' terms; a term a task does not use has scale 0 and is still logged).
pub const PLAYGROUND_TERMS: [&str; 26] = [
    "tracking_lin_vel",
    "tracking_ang_vel",
    "lin_vel_z",
    "ang_vel_xy",
    "orientation",
    "base_height",
    "torques",
    "action_rate",
    "energy",
    "dof_acc",
    "dof_vel",
    "feet_slip",
    "feet_clearance",
    "feet_height",
    "feet_air_time",
    "feet_phase",
    "alive",
    "termination",
    "stand_still",
    "collision",
    "contact_force",
    "joint_deviation_hip",
    "joint_deviation_knee",
    "dof_pos_limits",
    "pose",
    "feet_distance",
];

/// The privileged-row entries of the velocity-tracking quantities (`TaskConfig::tracking_reader`):
/// command vx, vy, ωz, then the measured vx, vy, ωz, each with its normalization bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingReader {
    entries: [(usize, Option<[f64; 2]>); 6],
}

impl TrackingReader {
    /// (command, measured) of one privileged row.
    pub fn read(&self, row: &[f32]) -> ([f64; 3], [f64; 3]) {
        let v = self.entries.map(|(at, bounds)| {
            let y = row.get(at).copied().unwrap_or(0.0) as f64;
            match bounds {
                Some([lo, hi]) => super::layout::denormalize(y, lo, hi),
                None => y,
            }
        });
        ([v[0], v[1], v[2]], [v[3], v[4], v[5]])
    }
}

/// A shape fixed to a link, for the contact sensors of the Playground tasks (lift simulates
/// only foot-ground contact; these pairs are overlap tests, as MuJoCo's `found` sensors of
/// Playground's explicit contact pairs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum GeomShape {
    /// Box of half sizes `half` centred at `pos`, axes along the link's.
    Box { half: [f64; 3], pos: [f64; 3] },
    /// Capsule around the segment `from`-`to`.
    Capsule { from: [f64; 3], to: [f64; 3], radius: f64 },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorGeom {
    pub name: String,
    /// URDF link the shape is given in.
    pub link: String,
    pub shape: GeomShape,
}

/// What the Playground T1/G1 tasks need beyond the common fields (docs/tasks.md, "Playground
/// T1Joystick and G1Joystick").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaygroundConfig {
    /// Site of the IMU on the floating root (gyro, velocimeter, accelerometer, gravity).
    pub imu_site: String,
    /// Site whose frame gives the torso orientation and velocities (G1's torso; T1's trunk).
    pub torso_site: String,
    /// Uniform noise half-width of the base linear velocity in the actor observation.
    pub linvel_noise: f64,
    pub max_foot_height: f64,
    /// feet_air_time: air time threshold and cap, s.
    pub air_time_range: [f64; 2],
    /// stand_still applies when |command| < this.
    pub stand_still_threshold: f64,
    pub max_contact_force: f64,
    /// joint_deviation_hip: the |c_y| (T1) or c_y (G1) threshold.
    pub hip_deviation_threshold: f64,
    /// dof_pos_limits: soft range = centre ± factor · half range.
    pub soft_limit_factor: f64,
    /// orientation: ‖z_torso − target‖² (G1); `None`: ‖z_xy‖² (T1).
    pub orientation_target: Option<[f64; 3]>,
    /// Total reward clipped to [0, clip] (T1: 1e4); `None`: not clipped (G1).
    pub reward_clip: Option<f64>,
    /// Hold the gait phase at (π, π) while the command is zero (T1).
    pub freeze_phase_without_command: bool,
    /// pose: per-joint weights, action order (empty: all 1).
    pub pose_weights: Vec<f64>,
    pub hip_roll_joints: Vec<String>,
    pub hip_yaw_joints: Vec<String>,
    pub knee_joints: Vec<String>,
    pub geoms: Vec<SensorGeom>,
    /// collision term: 1 when any of these pairs overlaps.
    pub collision_pairs: Vec<[String; 2]>,
    /// The episode terminates when any of these pairs overlaps.
    pub termination_pairs: Vec<[String; 2]>,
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
    /// Fall plus the world-model safety bounds of LIFT's Brax finetune env (docs/tasks.md,
    /// "T1LowDimJoystick": strict termination).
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
    /// Keyframe of the default pose (PD targets = default + action) and the reset pose.
    pub keyframe: String,
    pub terrain: TerrainKind,
    /// Seed of the rough-terrain heightfield.
    pub terrain_seed: u64,
    /// Control steps per episode (truncation).
    pub episode_length: u32,
    /// PD target = default pose + action_scale · clamp(action, −1, 1).
    pub action_scale: f64,
    /// Clip the PD target to the joint range (the explicit PD of LIFT's Brax finetune env, the
    /// `t1-sim-to-sim` target of docs/finetune.md) (default: false).
    #[serde(default)]
    pub clip_target: bool,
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
    /// The Playground tasks' own settings (required by T1Joystick and G1Joystick).
    #[serde(default)]
    pub playground: Option<PlaygroundConfig>,
}

/// Names of the built-in tasks.
pub const TASKS: [&str; 8] = [
    "t1-lowdim-joystick",
    "t1-lowdim-joystick-rough",
    "t1-lowdim-sim-finetune",
    "t1-lowdim-sim-finetune-rough",
    "t1-joystick",
    "t1-joystick-rough",
    "g1-joystick",
    "g1-joystick-rough",
];

fn scales(pairs: &[(&str, f64)]) -> BTreeMap<String, f64> {
    pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

impl TaskConfig {
    /// The same task with every episode's command fixed at (speed, 0, 0) m/s: a finetuning
    /// target's, or an evaluation of the forward speed a policy walks at when asked for it.
    pub fn with_forward_command(mut self, speed: f64) -> Result<Self, String> {
        if !speed.is_finite() || speed.abs() > 5.0 {
            return Err(format!("speed {speed} m/s: must be finite and within ±5 m/s"));
        }
        self.command = CommandMode::Fixed;
        self.fixed_command = [speed, 0.0, 0.0];
        Ok(self)
    }

    /// A built-in task by name (`TASKS`).
    pub fn preset(name: &str) -> Result<Self, EnvError> {
        let (base, rough) = match name.strip_suffix("-rough") {
            Some(b) => (b, true),
            None => (name.strip_suffix("-flat").unwrap_or(name), false),
        };
        let mut c = match base {
            "t1-lowdim-joystick" => Self::t1_lowdim_joystick(),
            "t1-lowdim-sim-finetune" => Self::t1_lowdim_sim_finetune(),
            "t1-joystick" => Self::t1_joystick(),
            "g1-joystick" => Self::g1_joystick(),
            _ => {
                return Err(EnvError::Config(format!(
                    "unknown task `{name}`: expected one of {}",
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

    /// T1LowDimJoystick (docs/tasks.md, "T1LowDimJoystick"; the scales are the LIFT paper's
    /// pretraining reward table).
    pub fn t1_lowdim_joystick() -> Self {
        Self {
            name: "t1-lowdim-joystick".into(),
            variant: Variant::Joystick,
            robot: "t1_12dof".into(),
            keyframe: "home".into(),
            terrain: TerrainKind::Flat,
            terrain_seed: 7,
            episode_length: 1000,
            action_scale: 1.0,
            clip_target: false,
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
            playground: None,
        }
    }

    /// T1LowDimSimFinetune (docs/tasks.md, "T1LowDimSimFinetune"; the scales are the LIFT
    /// paper's finetune reward table): normalized layouts, no noise, σ 0.1, strict termination,
    /// random commands drawn at reset and kept for the episode (the released pretraining env's
    /// ranges, T1LowDimJoystick's: v_x U(−1, 1), v_y U(−0.8, 0.8), ω_z U(−1, 1), 10 % zero).
    pub fn t1_lowdim_sim_finetune() -> Self {
        Self {
            name: "t1-lowdim-sim-finetune".into(),
            variant: Variant::SimFinetune,
            noise: false,
            termination: Termination::Strict,
            command: CommandMode::Random,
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

    /// Playground T1Joystick on the 23-DoF T1 (docs/tasks.md; mujoco_playground
    /// `locomotion/t1/joystick.py` and `randomize.py`).
    pub fn t1_joystick() -> Self {
        let base = Self::t1_lowdim_joystick();
        Self {
            name: "t1-joystick".into(),
            variant: Variant::T1Joystick,
            robot: "t1_23dof".into(),
            // Upstream's position actuators inherit the joint range as their ctrlrange, which
            // MuJoCo clamps the PD target to (docs/tasks.md, "Parity").
            clip_target: true,
            gait_frequency: [1.25, 1.75],
            base_height_target: 0.665,
            randomization: Randomization {
                // Upstream draws kp x U(0.9, 1.1) and only the ankle damping x U(0.5, 2).
                kp_scale: [0.9, 1.1],
                damping_scale: [1.0, 1.0],
                ..base.randomization.clone()
            },
            scales: scales(&[
                ("tracking_lin_vel", 1.0),
                ("tracking_ang_vel", 0.5),
                ("ang_vel_xy", -0.15),
                ("orientation", -1.0),
                ("feet_air_time", 2.0),
                ("feet_slip", -0.25),
                ("feet_phase", 1.0),
                ("alive", 0.25),
                ("joint_deviation_knee", -0.1),
                ("joint_deviation_hip", -0.1),
                ("dof_pos_limits", -1.0),
                ("pose", -1.0),
                ("feet_distance", -1.0),
                ("collision", -1.0),
            ]),
            playground: Some(PlaygroundConfig {
                imu_site: "imu".into(),
                torso_site: "imu".into(),
                linvel_noise: 0.1,
                max_foot_height: 0.12,
                air_time_range: [0.2, 0.5],
                stand_still_threshold: 0.1,
                max_contact_force: 500.0,
                hip_deviation_threshold: 0.1,
                soft_limit_factor: 0.95,
                orientation_target: None,
                reward_clip: Some(1e4),
                freeze_phase_without_command: true,
                pose_weights: vec![
                    1.0, 1.0, // head
                    0.1, 1.0, 1.0, 1.0, // left arm
                    0.1, 1.0, 1.0, 1.0, // right arm
                    1.0, // waist
                    0.01, 1.0, 1.0, 0.01, 1.0, 1.0, // left leg
                    0.01, 1.0, 1.0, 0.01, 1.0, 1.0, // right leg
                ],
                hip_roll_joints: vec!["Left_Hip_Roll".into(), "Right_Hip_Roll".into()],
                hip_yaw_joints: vec!["Left_Hip_Yaw".into(), "Right_Hip_Yaw".into()],
                knee_joints: vec!["Left_Knee_Pitch".into(), "Right_Knee_Pitch".into()],
                geoms: ["left", "right"]
                    .map(|side| SensorGeom {
                        name: format!("{side}_foot"),
                        link: format!("{side}_foot_link"),
                        shape: GeomShape::Box { half: [0.1115, 0.05, 0.015], pos: [0.01, 0.0, -0.015] },
                    })
                    .to_vec(),
                collision_pairs: vec![["left_foot".into(), "right_foot".into()]],
                termination_pairs: vec![],
            }),
            ..base
        }
    }

    /// Playground G1Joystick on the 29-DoF G1 (docs/tasks.md; mujoco_playground
    /// `locomotion/g1/joystick.py` and `randomize.py`).
    pub fn g1_joystick() -> Self {
        let base = Self::t1_lowdim_joystick();
        let capsule = |name: &str, link: &str, from: [f64; 3], to: [f64; 3], radius: f64| SensorGeom {
            name: name.into(),
            link: link.into(),
            shape: GeomShape::Capsule { from, to, radius },
        };
        let mut geoms: Vec<SensorGeom> = ["left", "right"]
            .map(|side| SensorGeom {
                name: format!("{side}_foot"),
                link: format!("{side}_ankle_roll_link"),
                shape: GeomShape::Box { half: [0.09, 0.03, 0.008], pos: [0.04, 0.0, -0.029] },
            })
            .to_vec();
        for side in ["left", "right"] {
            geoms.push(capsule(
                &format!("{side}_hand"),
                &format!("{side}_wrist_yaw_link"),
                [0.05, 0.0, 0.0],
                [0.1, 0.0, 0.0],
                0.05,
            ));
            geoms.push(capsule(
                &format!("{side}_thigh"),
                &format!("{side}_hip_roll_link"),
                [0.02, 0.0, 0.0],
                [0.02, 0.0, -0.2],
                0.06,
            ));
        }
        Self {
            name: "g1-joystick".into(),
            variant: Variant::G1Joystick,
            robot: "g1_29dof".into(),
            clip_target: true,
            keyframe: "knees_bent".into(),
            action_scale: 0.5,
            push_magnitude: [0.1, 2.0],
            command_range: [1.0, 0.5, 1.0],
            gait_frequency: [1.25, 1.5],
            base_height_target: 0.5,
            randomization: Randomization {
                floor_friction: [0.4, 1.0],
                frictionloss_scale: [0.5, 2.0],
                armature_scale: [1.0, 1.05],
                link_mass_scale: [0.9, 1.1],
                trunk_added_mass: [-1.0, 1.0],
                kp_scale: [1.0, 1.0],
                damping_scale: [1.0, 1.0],
                ankle_damping_scale: [1.0, 1.0],
                initial_joint_offset: 0.05,
            },
            scales: scales(&[
                ("tracking_lin_vel", 1.0),
                ("tracking_ang_vel", 0.75),
                ("ang_vel_xy", -0.15),
                ("orientation", -2.0),
                ("feet_air_time", 2.0),
                ("feet_slip", -0.25),
                ("feet_phase", 1.0),
                ("stand_still", -1.0),
                ("termination", -100.0),
                ("collision", -0.1),
                ("contact_force", -0.01),
                ("joint_deviation_knee", -0.1),
                ("joint_deviation_hip", -0.25),
                ("dof_pos_limits", -1.0),
                ("pose", -0.1),
            ]),
            playground: Some(PlaygroundConfig {
                imu_site: "imu_pelvis".into(),
                torso_site: "imu".into(),
                linvel_noise: 0.1,
                max_foot_height: 0.15,
                air_time_range: [0.2, 0.5],
                stand_still_threshold: 0.01,
                max_contact_force: 500.0,
                hip_deviation_threshold: 0.1,
                soft_limit_factor: 0.95,
                orientation_target: Some([0.073, 0.0, 1.0]),
                reward_clip: None,
                freeze_phase_without_command: false,
                pose_weights: vec![],
                hip_roll_joints: vec!["left_hip_roll_joint".into(), "right_hip_roll_joint".into()],
                hip_yaw_joints: vec!["left_hip_yaw_joint".into(), "right_hip_yaw_joint".into()],
                knee_joints: vec!["left_knee_joint".into(), "right_knee_joint".into()],
                geoms,
                collision_pairs: vec![
                    ["left_hand".into(), "left_thigh".into()],
                    ["right_hand".into(), "right_thigh".into()],
                ],
                termination_pairs: vec![["left_foot".into(), "right_foot".into()]],
            }),
            ..base
        }
    }

    /// The terrain the task's envs stand on (flat, or the seeded rough heightfield).
    pub fn terrain_model(&self) -> crate::sim::Terrain {
        match self.terrain {
            TerrainKind::Flat => crate::sim::Terrain::default(),
            TerrainKind::Rough => crate::sim::Terrain::playground_rough(self.terrain_seed),
        }
    }

    /// The rows' widths for a robot with `nu` actuated joints (the low-dim layouts are for 12),
    /// from the layout tables (`envs::layout`).
    pub fn dims_for(&self, nu: usize) -> super::Dims {
        let [a, p, _] = super::layout::layouts(self.variant, nu);
        super::Dims::new(a.dim(), p.dim(), nu)
    }

    /// The width of the world-model state row for a robot with `nu` actuated joints.
    pub fn wm_dim_for(&self, nu: usize) -> usize {
        let [_, _, w] = super::layout::layouts(self.variant, nu);
        w.dim()
    }

    /// Actuated joints of the task's own robot (T1 23-DoF, G1 29-DoF, the 12-DoF T1 otherwise).
    pub fn robot_nu(&self) -> usize {
        match self.variant {
            Variant::T1Joystick => 23,
            Variant::G1Joystick => 29,
            _ => 12,
        }
    }

    /// The rows' widths for the task's own robot (T1 23-DoF: 85/180, G1 29-DoF: 103/216).
    pub fn dims(&self) -> super::Dims {
        self.dims_for(self.robot_nu())
    }

    /// The world-model state width for the task's own robot.
    pub fn wm_dim(&self) -> usize {
        self.wm_dim_for(self.robot_nu())
    }

    /// The names of the per-term buffer's entries.
    pub fn terms(&self) -> &'static [&'static str] {
        if self.variant.is_playground() { &PLAYGROUND_TERMS } else { &REWARD_TERMS }
    }

    /// Scales in `terms()` order; an unknown term name is an error naming it.
    pub fn scale_vector(&self) -> Result<Vec<f32>, EnvError> {
        let terms = self.terms();
        for k in self.scales.keys() {
            if !terms.contains(&k.as_str()) {
                return Err(EnvError::Config(format!(
                    "task `{}`: unknown reward term `{k}` in scales (known: {})",
                    self.name,
                    terms.join(", ")
                )));
            }
        }
        Ok(terms.iter().map(|t| self.scales.get(*t).copied().unwrap_or(0.0) as f32).collect())
    }

    /// From a privileged row (noise-free): the command (vx, vy, ωz) and the base's measured
    /// (vx, vy, ωz) in the IMU frame, for the velocity-tracking error of evaluations. For many
    /// rows, resolve the entries once with `tracking_reader`.
    pub fn tracking_from_privileged(&self, row: &[f32]) -> ([f64; 3], [f64; 3]) {
        self.tracking_reader().read(row)
    }

    /// Where the tracking quantities sit in this task's privileged row (found through the
    /// layout table once; normalized entries are mapped back when read).
    pub fn tracking_reader(&self) -> TrackingReader {
        let [_, layout, _] = super::layout::layouts(self.variant, self.robot_nu());
        let entry = |key: &str, i: usize| {
            let (at, field) = layout.field(key).expect("tracking fields are in every privileged layout");
            (at + i, field.entry_bounds(i))
        };
        // The noise-free actor copy where it has the velocimeter, else the sensor block.
        let vel = if layout.field("ACTOR_BASE_VEL").is_some() { "ACTOR_BASE_VEL" } else { "BASE_VEL" };
        TrackingReader {
            entries: [
                entry("ACTOR_COMMAND", 0),
                entry("ACTOR_COMMAND", 1),
                entry("ACTOR_COMMAND", 2),
                entry(vel, 0),
                entry(vel, 1),
                entry("ACTOR_GYRO", 2),
            ],
        }
    }

    /// The Playground settings of a T1Joystick / G1Joystick task.
    pub fn playground(&self) -> Result<&PlaygroundConfig, EnvError> {
        self.playground.as_ref().ok_or_else(|| {
            EnvError::Config(format!(
                "task `{}`: variant {:?} needs a [playground] table",
                self.name, self.variant
            ))
        })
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
        if self.variant.is_playground() {
            let pg = self.playground()?;
            let names: Vec<&str> = pg.geoms.iter().map(|g| g.name.as_str()).collect();
            for (field, pairs) in
                [("collision_pairs", &pg.collision_pairs), ("termination_pairs", &pg.termination_pairs)]
            {
                for pair in pairs {
                    for n in pair {
                        if !names.contains(&n.as_str()) {
                            return bad(
                                &format!("playground.{field}"),
                                format!(
                                    "names geom `{n}`, which is not in playground.geoms (known: {})",
                                    names.join(", ")
                                ),
                            );
                        }
                    }
                }
            }
            if !(pg.air_time_range[0] <= pg.air_time_range[1]) {
                return bad(
                    "playground.air_time_range",
                    format!("must be [lo, hi] with lo <= hi, got {:?}", pg.air_time_range),
                );
            }
            if !(pg.max_foot_height > 0.0) {
                return bad("playground.max_foot_height", "must be > 0".into());
            }
        }
        self.scale_vector().map(|_| ())
    }
}
