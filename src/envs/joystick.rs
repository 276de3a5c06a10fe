//! Host side of `shaders/envs/joystick.wgsl` (every joystick task: the T1 low-dim pretraining
//! and finetune variants and Playground's T1/G1): the uniform and per-joint / per-frame twins,
//! the task-specific generated include, and the two kernels (`pre_step`, `post_step`) with their
//! bind group over one `VecEnv`'s buffers.

use bytemuck::{Pod, Zeroable};

use crate::gpu::layout::KernelInfo;
use crate::gpu::shader::{compose_with, raw};
use crate::gpu::{Binding, ComputeKernel, GpuBuffer, GpuContext, workgroups_for};
use crate::gpu_struct;
use crate::robot::RobotModel;
use crate::sim::codegen::Topology;
use crate::sim::{ModelSizes, Simulator, Terrain};

use super::EnvError;
use super::joystick_include::task_include;
use super::task::{CommandMode, GeomShape, TaskConfig, Termination};

/// The task kernel's uniform (twin of `TaskParams` in `shaders/envs/joystick/types.wgsl`; every
/// field is documented there).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct TaskParams {
    pub hf_origin: [f32; 4],
    pub gravity: [f32; 4],
    pub home_pos: [f32; 4],
    pub home_quat: [f32; 4],
    pub fixed_command: [f32; 4],
    pub command_range: [f32; 4],
    pub foot_box: [f32; 4],
    pub foot_box_offset: [f32; 4],
    pub orientation_target: [f32; 4],
    pub num_envs: u32,
    pub episode_length: u32,
    pub seed: u32,
    pub flags: u32,
    pub row: u32,
    pub obs_dim: u32,
    pub priv_dim: u32,
    pub resample_steps: u32,
    pub terrain_kind: u32,
    pub hf_nx: u32,
    pub hf_ny: u32,
    pub hf_cell: f32,
    pub ctrl_dt: f32,
    pub zero_command_probability: f32,
    pub tracking_sigma: f32,
    pub base_height_target: f32,
    pub swing_period: f32,
    pub foot_distance_min: f32,
    pub gait_frequency_lo: f32,
    pub gait_frequency_hi: f32,
    pub push_interval_lo: f32,
    pub push_interval_hi: f32,
    pub push_magnitude_lo: f32,
    pub push_magnitude_hi: f32,
    pub noise_gravity: f32,
    pub noise_gyro: f32,
    pub noise_joint_pos: f32,
    pub noise_joint_vel: f32,
    pub reset_xy: f32,
    pub reset_yaw: f32,
    pub reset_joint_scale_lo: f32,
    pub reset_joint_scale_hi: f32,
    pub reset_base_velocity: f32,
    pub initial_joint_offset: f32,
    pub nominal_friction: f32,
    pub floor_friction_lo: f32,
    pub floor_friction_hi: f32,
    pub frictionloss_scale_lo: f32,
    pub frictionloss_scale_hi: f32,
    pub link_mass_scale_lo: f32,
    pub link_mass_scale_hi: f32,
    pub trunk_added_mass_lo: f32,
    pub trunk_added_mass_hi: f32,
    pub kp_scale_lo: f32,
    pub kp_scale_hi: f32,
    pub damping_scale_lo: f32,
    pub damping_scale_hi: f32,
    pub armature_scale_lo: f32,
    pub armature_scale_hi: f32,
    pub ankle_damping_scale_lo: f32,
    pub ankle_damping_scale_hi: f32,
    pub strict_height_lo: f32,
    pub strict_height_hi: f32,
    pub strict_speed_max: f32,
    pub strict_tilt_max: f32,
    pub max_foot_height: f32,
    pub air_time_min: f32,
    pub air_time_max: f32,
    pub stand_still_threshold: f32,
    pub max_contact_force: f32,
    pub hip_deviation_threshold: f32,
    pub linvel_noise: f32,
    pub reward_clip: f32,
    pub soft_limit_factor: f32,
    pub freeze_phase_without_command: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}
gpu_struct!(TaskParams {
    hf_origin,
    gravity,
    home_pos,
    home_quat,
    fixed_command,
    command_range,
    foot_box,
    foot_box_offset,
    orientation_target,
    num_envs,
    episode_length,
    seed,
    flags,
    row,
    obs_dim,
    priv_dim,
    resample_steps,
    terrain_kind,
    hf_nx,
    hf_ny,
    hf_cell,
    ctrl_dt,
    zero_command_probability,
    tracking_sigma,
    base_height_target,
    swing_period,
    foot_distance_min,
    gait_frequency_lo,
    gait_frequency_hi,
    push_interval_lo,
    push_interval_hi,
    push_magnitude_lo,
    push_magnitude_hi,
    noise_gravity,
    noise_gyro,
    noise_joint_pos,
    noise_joint_vel,
    reset_xy,
    reset_yaw,
    reset_joint_scale_lo,
    reset_joint_scale_hi,
    reset_base_velocity,
    initial_joint_offset,
    nominal_friction,
    floor_friction_lo,
    floor_friction_hi,
    frictionloss_scale_lo,
    frictionloss_scale_hi,
    link_mass_scale_lo,
    link_mass_scale_hi,
    trunk_added_mass_lo,
    trunk_added_mass_hi,
    kp_scale_lo,
    kp_scale_hi,
    damping_scale_lo,
    damping_scale_hi,
    armature_scale_lo,
    armature_scale_hi,
    ankle_damping_scale_lo,
    ankle_damping_scale_hi,
    strict_height_lo,
    strict_height_hi,
    strict_speed_max,
    strict_tilt_max,
    max_foot_height,
    air_time_min,
    air_time_max,
    stand_still_threshold,
    max_contact_force,
    hip_deviation_threshold,
    linvel_noise,
    reward_clip,
    soft_limit_factor,
    freeze_phase_without_command,
    _pad0,
    _pad1,
    _pad2
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameParams {
    pub offset: [f32; 4],
    /// Sensor geoms: box half sizes, or capsule `to - from` (body frame) and radius.
    pub extent: [f32; 4],
    pub role: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}
gpu_struct!(FrameParams { offset, extent, role, _pad0, _pad1, _pad2 });

impl FrameParams {
    fn point(offset: [f32; 4], role: u32) -> Self {
        Self { offset, extent: [0.0; 4], role, _pad0: 0, _pad1: 0, _pad2: 0 }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct JointParams {
    pub default_q: f32,
    pub lower: f32,
    pub upper: f32,
    pub torque_limit: f32,
    pub velocity_limit: f32,
    pub action_scale: f32,
    pub q_index: u32,
    pub v_index: u32,
    pub ankle: u32,
    /// Weight of the joint in the Playground `pose` term.
    pub pose_weight: f32,
    /// JOINT_HIP_ROLL | JOINT_HIP_YAW | JOINT_KNEE bits (Playground joint-deviation terms).
    pub group: u32,
    pub _pad0: u32,
}
gpu_struct!(JointParams {
    default_q,
    lower,
    upper,
    torque_limit,
    velocity_limit,
    action_scale,
    q_index,
    v_index,
    ankle,
    pose_weight,
    group,
    _pad0
});

pub const JOINT_HIP_ROLL: u32 = 1;
pub const JOINT_HIP_YAW: u32 = 2;
pub const JOINT_KNEE: u32 = 4;

pub const FLAG_NOISE: u32 = 1;
pub const FLAG_PUSH: u32 = 2;
pub const FLAG_DR: u32 = 4;
pub const FLAG_STRICT: u32 = 8;
pub const FLAG_FIXED_COMMAND: u32 = 16;
pub const FLAG_FORCE_RESET: u32 = 32;
/// Compile-time: PD targets clipped to the joint range (`TaskConfig::clip_target`).
pub const FLAG_CLIP_TARGET: u32 = 128;
/// Runtime flag of an imagination env (`envs::judge`): score what the buffers hold, no reset.
pub const FLAG_JUDGE: u32 = 64;

pub const FRAME_IMU: u32 = 0;
pub const FRAME_LEFT_FOOT: u32 = 1;
pub const FRAME_RIGHT_FOOT: u32 = 2;
pub const FRAME_LEFT_CONTACT: u32 = 3;
pub const FRAME_RIGHT_CONTACT: u32 = 4;
pub const FRAME_TORSO: u32 = 5;
pub const FRAME_GEOM: u32 = 6;

/// Task-state slots per env, [slot][N] in the `task` buffer (counters are u32 bit patterns).
/// The kernel's `T_*` constants are generated from `task_slot_table`.
pub const T_STEP: usize = 0;
pub const T_CMD_STEP: usize = 1;
pub const T_CMD: usize = 2;
pub const T_FREQ: usize = 5;
pub const T_PHASE: usize = 6;
pub const T_PUSH_INTERVAL: usize = 8;
pub const T_PUSH_STEP: usize = 9;
pub const T_AIR: usize = 10;
pub const T_COUNTER: usize = 12;
pub const T_LAST_ACT: usize = 13;
/// After the last actions: the Playground tasks' last foot contacts (2) and swing peaks (2).
pub fn t_last_contact(nu: usize) -> usize {
    T_LAST_ACT + nu
}
pub fn t_swing_peak(nu: usize) -> usize {
    T_LAST_ACT + nu + 2
}

pub fn task_slots(nu: usize) -> usize {
    T_LAST_ACT + nu + 4
}

/// Every task-state slot with its kernel name, in order (the generated `T_*` constants and
/// `NTASK`); a unit test checks the slots are contiguous.
pub fn task_slot_table(nu: usize) -> Vec<(&'static str, usize, usize)> {
    vec![
        ("T_STEP", T_STEP, 1),
        ("T_CMD_STEP", T_CMD_STEP, 1),
        ("T_CMD", T_CMD, 3),
        ("T_FREQ", T_FREQ, 1),
        ("T_PHASE", T_PHASE, 2),
        ("T_PUSH_INTERVAL", T_PUSH_INTERVAL, 1),
        ("T_PUSH_STEP", T_PUSH_STEP, 1),
        ("T_AIR", T_AIR, 2),
        ("T_COUNTER", T_COUNTER, 1),
        ("T_LAST_ACT", T_LAST_ACT, nu),
        ("T_LAST_CONTACT", t_last_contact(nu), 2),
        ("T_SWING_PEAK", t_swing_peak(nu), 2),
    ]
}

fn v4(a: [f64; 3], w: f64) -> [f32; 4] {
    [a[0] as f32, a[1] as f32, a[2] as f32, w as f32]
}

/// The sensor frames of a joystick task in kernel slot order: imu, left and right foot sites,
/// every contact point (role left/right by the foot body it hangs on), then for the Playground
/// tasks the torso site and one frame per sensor geom.
pub struct FrameSet {
    pub bodies: Vec<usize>,
    pub params: Vec<FrameParams>,
    /// Slot of the torso frame (the imu slot 0 for the low-dim tasks).
    pub torso: usize,
    /// Slot of each configured sensor geom, config order.
    pub geoms: Vec<usize>,
}

impl FrameSet {
    pub fn roles(&self) -> Vec<u32> {
        self.params.iter().map(|f| f.role).collect()
    }
}

pub fn frames(model: &RobotModel, config: &TaskConfig) -> Result<FrameSet, EnvError> {
    let site = |name: &str| {
        model.frame(name).ok_or_else(|| {
            EnvError::Config(format!(
                "robot `{}`: task `{}` needs a site named `{name}` ([[site]])",
                model.name, config.name
            ))
        })
    };
    let pg = if config.variant.is_playground() { Some(config.playground()?) } else { None };
    let imu_name = pg.map_or("imu", |p| p.imu_site.as_str());
    let (imu, lf, rf) = (site(imu_name)?, site("left_foot")?, site("right_foot")?);
    if model.bodies[imu.body].parent.is_some() {
        return Err(EnvError::Config(format!(
            "robot `{}`: site `{imu_name}` must be on the floating root body (the accelerometer uses the base acceleration)",
            model.name
        )));
    }
    let mut set = FrameSet { bodies: Vec::new(), params: Vec::new(), torso: 0, geoms: Vec::new() };
    for (f, role) in [(imu, FRAME_IMU), (lf, FRAME_LEFT_FOOT), (rf, FRAME_RIGHT_FOOT)] {
        set.bodies.push(f.body);
        set.params.push(FrameParams::point(v4(f.pose.trans.to_array(), 0.0), role));
    }
    for c in &model.contacts {
        let role = if c.body == lf.body {
            FRAME_LEFT_CONTACT
        } else if c.body == rf.body {
            FRAME_RIGHT_CONTACT
        } else {
            return Err(EnvError::Config(format!(
                "robot `{}`: contact `{}` is on neither foot (the task's foot contacts)",
                model.name, c.name
            )));
        };
        set.bodies.push(c.body);
        set.params.push(FrameParams::point(v4(c.pos, c.radius), role));
    }
    let Some(pg) = pg else { return Ok(set) };
    let torso = site(&pg.torso_site)?;
    set.torso = set.bodies.len();
    set.bodies.push(torso.body);
    set.params.push(FrameParams::point(v4(torso.pose.trans.to_array(), 0.0), FRAME_TORSO));
    for (i, g) in pg.geoms.iter().enumerate() {
        let link = model.frame(&g.link).ok_or_else(|| {
            EnvError::Config(format!(
                "task `{}`: playground.geoms[{i}] (`{}`): robot `{}` has no link `{}`",
                config.name, g.name, model.name, g.link
            ))
        })?;
        let (offset, extent) = match &g.shape {
            GeomShape::Box { half, pos } => {
                if !link.pose.rot.abs_diff_eq(glam::DMat3::IDENTITY, 1e-9) {
                    return Err(EnvError::Config(format!(
                        "task `{}`: playground.geoms[{i}] (`{}`): box on link `{}`, which is merged into body `{}` with a rotation; boxes need the body's axes",
                        config.name, g.name, g.link, model.bodies[link.body].name
                    )));
                }
                let c = link.pose.transform_point(glam::DVec3::from_array(*pos));
                (v4(c.to_array(), 0.0), v4(*half, 0.0))
            }
            GeomShape::Capsule { from, to, radius } => {
                let a = link.pose.transform_point(glam::DVec3::from_array(*from));
                let b = link.pose.transform_point(glam::DVec3::from_array(*to));
                (v4(a.to_array(), 0.0), v4((b - a).to_array(), *radius))
            }
        };
        set.geoms.push(set.bodies.len());
        set.bodies.push(link.body);
        set.params.push(FrameParams { offset, extent, role: FRAME_GEOM, _pad0: 0, _pad1: 0, _pad2: 0 });
    }
    Ok(set)
}

/// Contact groups of the generated kinematics: 0 left foot, 1 right foot (by frame role).
pub fn touch_groups(roles: &[u32]) -> Vec<Option<usize>> {
    roles
        .iter()
        .map(|&r| match r {
            FRAME_LEFT_CONTACT => Some(0),
            FRAME_RIGHT_CONTACT => Some(1),
            _ => None,
        })
        .collect()
}

/// Per-joint task constants, action order; errors name the config field and joint.
pub fn joint_params(
    model: &RobotModel,
    config: &TaskConfig,
    default_q: &[f64],
) -> Result<Vec<JointParams>, EnvError> {
    let nu = model.nu();
    let mut weights = vec![1.0; nu];
    let mut groups = vec![0u32; nu];
    if config.variant.is_playground() {
        let pg = config.playground()?;
        if !pg.pose_weights.is_empty() {
            if pg.pose_weights.len() != nu {
                return Err(EnvError::Config(format!(
                    "task `{}`: playground.pose_weights has {} values, robot `{}` has {nu} actuated joints",
                    config.name,
                    pg.pose_weights.len(),
                    model.name
                )));
            }
            weights.clone_from(&pg.pose_weights);
        }
        for (field, names, bit) in [
            ("hip_roll_joints", &pg.hip_roll_joints, JOINT_HIP_ROLL),
            ("hip_yaw_joints", &pg.hip_yaw_joints, JOINT_HIP_YAW),
            ("knee_joints", &pg.knee_joints, JOINT_KNEE),
        ] {
            for n in names {
                let k = model.actuated.iter().position(|&b| model.bodies[b].joint_name == *n).ok_or_else(
                    || {
                        EnvError::Config(format!(
                            "task `{}`: playground.{field}: robot `{}` has no actuated joint `{n}`",
                            config.name, model.name
                        ))
                    },
                )?;
                groups[k] |= bit;
            }
        }
    }
    Ok(model
        .actuated
        .iter()
        .zip(&model.actuators)
        .enumerate()
        .map(|(k, (&b, a))| {
            let body = &model.bodies[b];
            let (lower, upper) = body.limit.unwrap_or((-1e3, 1e3));
            JointParams {
                default_q: default_q[k] as f32,
                lower: lower as f32,
                upper: upper as f32,
                torque_limit: a.torque_limit as f32,
                velocity_limit: a.velocity_limit as f32,
                action_scale: config.action_scale as f32,
                q_index: body.q_index as u32,
                v_index: body.v_index as u32,
                ankle: body.joint_name.to_ascii_lowercase().contains("ankle") as u32,
                pose_weight: weights[k] as f32,
                group: groups[k],
                _pad0: 0,
            }
        })
        .collect())
}

/// The uniform for `config` (seed and force-reset are set per submit).
pub fn task_params(
    config: &TaskConfig,
    model: &RobotModel,
    terrain: &Terrain,
    num_envs: usize,
    ctrl_dt: f64,
    gravity: [f64; 3],
) -> Result<TaskParams, EnvError> {
    let home = model.keyframe(&config.keyframe).ok_or_else(|| {
        EnvError::Config(format!(
            "robot `{}`: task `{}` needs a `{}` keyframe (field keyframe)",
            model.name, config.name, config.keyframe
        ))
    })?;
    let (obs, privileged, wm) = config.dims_for(model.nu());
    let (kind, nx, ny, cell, origin, _) = terrain.gpu_fields();
    let r = &config.randomization;
    let q = &home.q;
    let pg = if config.variant.is_playground() { Some(config.playground()?) } else { None };
    let f = |x: f64| x as f32;
    let pgf = |get: fn(&super::task::PlaygroundConfig) -> f64| pg.map_or(0.0, |p| get(p) as f32);
    Ok(TaskParams {
        hf_origin: [origin[0], origin[1], origin[2], 0.0],
        gravity: v4(gravity, 0.0),
        home_pos: v4([q[0], q[1], q[2]], 0.0),
        home_quat: [q[3] as f32, q[4] as f32, q[5] as f32, q[6] as f32],
        fixed_command: v4(config.fixed_command, 0.0),
        command_range: v4(config.command_range, 0.0),
        foot_box: v4(config.foot_box_half, 0.0),
        foot_box_offset: v4(config.foot_box_offset, 0.0),
        orientation_target: pg.and_then(|p| p.orientation_target).map_or([0.0; 4], |t| v4(t, 1.0)),
        num_envs: num_envs as u32,
        episode_length: config.episode_length,
        seed: 0,
        flags: 0,
        row: (obs + privileged + wm) as u32,
        obs_dim: obs as u32,
        priv_dim: privileged as u32,
        resample_steps: config.resample_steps,
        terrain_kind: kind,
        hf_nx: nx,
        hf_ny: ny,
        hf_cell: cell,
        ctrl_dt: f(ctrl_dt),
        zero_command_probability: f(config.zero_command_probability),
        tracking_sigma: f(config.tracking_sigma),
        base_height_target: f(config.base_height_target),
        swing_period: f(config.swing_period),
        foot_distance_min: f(config.foot_distance_min),
        gait_frequency_lo: f(config.gait_frequency[0]),
        gait_frequency_hi: f(config.gait_frequency[1]),
        push_interval_lo: f(config.push_interval_s[0]),
        push_interval_hi: f(config.push_interval_s[1]),
        push_magnitude_lo: f(config.push_magnitude[0]),
        push_magnitude_hi: f(config.push_magnitude[1]),
        noise_gravity: f(config.noise_scales[0]),
        noise_gyro: f(config.noise_scales[1]),
        noise_joint_pos: f(config.noise_scales[2]),
        noise_joint_vel: f(config.noise_scales[3]),
        reset_xy: f(config.reset_xy),
        reset_yaw: f(config.reset_yaw),
        reset_joint_scale_lo: f(config.reset_joint_scale[0]),
        reset_joint_scale_hi: f(config.reset_joint_scale[1]),
        reset_base_velocity: f(config.reset_base_velocity),
        initial_joint_offset: f(r.initial_joint_offset),
        nominal_friction: f(config.nominal_friction),
        floor_friction_lo: f(r.floor_friction[0]),
        floor_friction_hi: f(r.floor_friction[1]),
        frictionloss_scale_lo: f(r.frictionloss_scale[0]),
        frictionloss_scale_hi: f(r.frictionloss_scale[1]),
        link_mass_scale_lo: f(r.link_mass_scale[0]),
        link_mass_scale_hi: f(r.link_mass_scale[1]),
        trunk_added_mass_lo: f(r.trunk_added_mass[0]),
        trunk_added_mass_hi: f(r.trunk_added_mass[1]),
        kp_scale_lo: f(r.kp_scale[0]),
        kp_scale_hi: f(r.kp_scale[1]),
        damping_scale_lo: f(r.damping_scale[0]),
        damping_scale_hi: f(r.damping_scale[1]),
        armature_scale_lo: f(r.armature_scale[0]),
        armature_scale_hi: f(r.armature_scale[1]),
        ankle_damping_scale_lo: f(r.ankle_damping_scale[0]),
        ankle_damping_scale_hi: f(r.ankle_damping_scale[1]),
        strict_height_lo: f(config.strict_bounds[0]),
        strict_height_hi: f(config.strict_bounds[1]),
        strict_speed_max: f(config.strict_bounds[2]),
        strict_tilt_max: f(config.strict_bounds[3]),
        max_foot_height: pgf(|p| p.max_foot_height),
        air_time_min: pgf(|p| p.air_time_range[0]),
        air_time_max: pgf(|p| p.air_time_range[1]),
        stand_still_threshold: pgf(|p| p.stand_still_threshold),
        max_contact_force: pgf(|p| p.max_contact_force),
        hip_deviation_threshold: pgf(|p| p.hip_deviation_threshold),
        linvel_noise: pgf(|p| p.linvel_noise),
        reward_clip: pgf(|p| p.reward_clip.unwrap_or(-1.0)),
        soft_limit_factor: pgf(|p| p.soft_limit_factor),
        freeze_phase_without_command: pg.is_some_and(|p| p.freeze_phase_without_command) as u32,
        _pad0: 0,
        _pad1: 0,
        _pad2: 0,
    })
}

/// The compile-time feature bits of a task (`TASK_FLAGS` of the generated include).
pub fn task_flags(config: &TaskConfig) -> u32 {
    [
        (config.noise, FLAG_NOISE),
        (config.push, FLAG_PUSH),
        (config.domain_randomization, FLAG_DR),
        (config.termination == Termination::Strict, FLAG_STRICT),
        (config.command == CommandMode::Fixed, FLAG_FIXED_COMMAND),
        (config.clip_target, FLAG_CLIP_TARGET),
    ]
    .into_iter()
    .filter(|(on, _)| *on)
    .fold(0, |acc, (_, f)| acc | f)
}

/// The device buffers of one `VecEnv` that the task kernels bind (besides the simulator's).
pub struct TaskBuffers<'a> {
    pub frames: &'a GpuBuffer<FrameParams>,
    pub joints: &'a GpuBuffer<JointParams>,
    pub task: &'a GpuBuffer<f32>,
    pub actions: &'a GpuBuffer<f32>,
    pub cur: &'a GpuBuffer<f32>,
    pub next: &'a GpuBuffer<f32>,
    pub rdone: &'a GpuBuffer<f32>,
    pub terms: &'a GpuBuffer<f32>,
    pub scales: &'a GpuBuffer<f32>,
}

/// `pre_step` and `post_step` with their bind groups (built once).
pub struct JoystickKernels {
    pre: ComputeKernel,
    post: ComputeKernel,
    pre_group: wgpu::BindGroup,
    post_group: wgpu::BindGroup,
    num_envs: usize,
}

impl JoystickKernels {
    pub const WORKGROUP_SIZE: u32 = 64;
    pub const SHADER: &'static str = "envs/joystick.wgsl";
    /// The include replaced by the task's generated constants, kinematics and variant files
    /// (`joystick_include::task_include`).
    pub const GENERATED: &'static str = "envs/task_generated.wgsl";

    pub fn infos() -> Vec<KernelInfo> {
        ["pre_step", "post_step"]
            .into_iter()
            .map(|entry| KernelInfo {
                shader: Self::SHADER,
                entry,
                workgroup_size: [Self::WORKGROUP_SIZE, 1, 1],
            })
            .collect()
    }

    /// The kernel source for a model (its sizes and topology), its task and its sensor frames.
    pub fn source(
        sizes: &ModelSizes,
        topology: &Topology,
        config: &TaskConfig,
        set: &FrameSet,
    ) -> Result<String, EnvError> {
        let consts = sizes.wgsl();
        let include = task_include(topology, config, set, sizes.nu)?;
        Ok(compose_with(Self::SHADER, &|p| match p {
            "sim/model_sizes.wgsl" => Some(consts.clone()),
            Self::GENERATED => Some(include.clone()),
            _ => raw(p).map(str::to_string),
        })?)
    }

    /// The kernel source of `config` on `model`, on the CPU (`lift sim wgsl --task`).
    pub fn source_for(model: &RobotModel, config: &TaskConfig) -> Result<String, EnvError> {
        config.validate()?;
        let set = frames(model, config)?;
        Self::source(&ModelSizes::of(model), &Topology::of(model), config, &set)
    }

    pub fn new(
        ctx: &GpuContext,
        sim: &Simulator,
        config: &TaskConfig,
        set: &FrameSet,
        params_buf: &wgpu::Buffer,
        b: &TaskBuffers<'_>,
    ) -> Result<Self, EnvError> {
        let source = Self::source(&sim.buffers.sizes, &sim.buffers.topology, config, set)?;
        use Binding::{ReadOnly as R, ReadWrite as W, Uniform as U};
        let layout = [U, R, R, R, R, W, W, W, W, W, R, W, W, W, W, R];
        let pre = ComputeKernel::from_source(ctx, Self::SHADER, &source, "pre_step", &layout)?;
        let post = ComputeKernel::from_source(ctx, Self::SHADER, &source, "post_step", &layout)?;
        let st = &sim.state;
        let buffers = [
            params_buf,
            sim.buffers.bodies.raw(),
            b.frames.raw(),
            b.joints.raw(),
            sim.kernel.terrain_buffer().raw(),
            st.state.raw(),
            st.ctrl.raw(),
            st.env_params.raw(),
            st.aux.raw(),
            b.task.raw(),
            b.actions.raw(),
            b.cur.raw(),
            b.next.raw(),
            b.rdone.raw(),
            b.terms.raw(),
            b.scales.raw(),
        ];
        let pre_group = pre.bind_group(ctx, &buffers)?;
        let post_group = post.bind_group(ctx, &buffers)?;
        Ok(Self { pre, post, pre_group, post_group, num_envs: st.num_envs })
    }

    pub fn encode_pre(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.pre.dispatch(pass, &self.pre_group, workgroups_for(self.num_envs, Self::WORKGROUP_SIZE));
    }

    pub fn encode_post(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.post.dispatch(pass, &self.post_group, workgroups_for(self.num_envs, Self::WORKGROUP_SIZE));
    }
}
