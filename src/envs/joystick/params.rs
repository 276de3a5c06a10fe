//! The task kernel's uniform and per-joint / per-frame twins (`shaders/envs/joystick/types.wgsl`)
//! and how a task's settings and its robot fill them.

use bytemuck::{Pod, Zeroable};

use crate::envs::EnvError;
use crate::envs::task::TaskConfig;
use crate::gpu_struct;
use crate::robot::RobotModel;
use crate::sim::Terrain;

use super::abi::*;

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
    pub(super) fn point(offset: [f32; 4], role: u32) -> Self {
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

pub(super) fn v4(a: [f64; 3], w: f64) -> [f32; 4] {
    [a[0] as f32, a[1] as f32, a[2] as f32, w as f32]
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
    let crate::envs::Dims { obs, privileged, .. } = config.dims_for(model.nu());
    let wm = config.wm_dim_for(model.nu());
    let (kind, nx, ny, cell, origin, _) = terrain.gpu_fields();
    let r = &config.randomization;
    let q = &home.q;
    let pg = if config.variant.is_playground() { Some(config.playground()?) } else { None };
    let f = |x: f64| x as f32;
    let pgf = |get: fn(&crate::envs::task::PlaygroundConfig) -> f64| pg.map_or(0.0, |p| get(p) as f32);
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
