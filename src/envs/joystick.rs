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
use crate::sim::codegen::{Topology, kinematics_wgsl};
use crate::sim::{Simulator, Terrain};

use super::EnvError;
use super::task::{CommandMode, GeomShape, TaskConfig, Termination};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct TaskParams {
    pub num_envs: u32,
    pub variant: u32,
    pub episode_length: u32,
    pub seed: u32,
    pub flags: u32,
    pub row: u32,
    pub obs_dim: u32,
    pub priv_dim: u32,
    pub terrain_kind: u32,
    pub hf_nx: u32,
    pub hf_ny: u32,
    pub hf_cell: f32,
    pub ctrl_dt: f32,
    pub resample_steps: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub hf_origin: [f32; 4],
    pub gravity: [f32; 4],
    pub home_pos: [f32; 4],
    pub home_quat: [f32; 4],
    pub fixed_command: [f32; 4],
    pub command_range: [f32; 4],
    pub gait: [f32; 4],
    pub push: [f32; 4],
    pub noise: [f32; 4],
    pub reward: [f32; 4],
    pub dr_friction: [f32; 4],
    pub dr_mass: [f32; 4],
    pub dr_gain: [f32; 4],
    pub dr_misc: [f32; 4],
    pub reset: [f32; 4],
    pub reset2: [f32; 4],
    pub foot_box: [f32; 4],
    pub foot_box_offset: [f32; 4],
    pub strict: [f32; 4],
    pub pg0: [f32; 4],
    pub pg1: [f32; 4],
    pub pg2: [f32; 4],
    pub pg3: [f32; 4],
}
gpu_struct!(TaskParams {
    num_envs,
    variant,
    episode_length,
    seed,
    flags,
    row,
    obs_dim,
    priv_dim,
    terrain_kind,
    hf_nx,
    hf_ny,
    hf_cell,
    ctrl_dt,
    resample_steps,
    _pad0,
    _pad1,
    hf_origin,
    gravity,
    home_pos,
    home_quat,
    fixed_command,
    command_range,
    gait,
    push,
    noise,
    reward,
    dr_friction,
    dr_mass,
    dr_gain,
    dr_misc,
    reset,
    reset2,
    foot_box,
    foot_box_offset,
    strict,
    pg0,
    pg1,
    pg2,
    pg3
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

pub const FRAME_IMU: u32 = 0;
pub const FRAME_LEFT_FOOT: u32 = 1;
pub const FRAME_RIGHT_FOOT: u32 = 2;
pub const FRAME_LEFT_CONTACT: u32 = 3;
pub const FRAME_RIGHT_CONTACT: u32 = 4;
pub const FRAME_TORSO: u32 = 5;
pub const FRAME_GEOM: u32 = 6;

/// Task-state slots per env (as the shader's T_* constants); counters are u32 bit patterns.
pub const T_STEP: usize = 0;
pub const T_CMD: usize = 2;
pub const T_FREQ: usize = 5;
pub const T_PHASE: usize = 6;
pub const T_PUSH_INTERVAL: usize = 8;
pub const T_AIR: usize = 10;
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

fn v4(a: [f64; 3], w: f64) -> [f32; 4] {
    [a[0] as f32, a[1] as f32, a[2] as f32, w as f32]
}

fn pair(a: [f64; 2], b: [f64; 2]) -> [f32; 4] {
    [a[0] as f32, a[1] as f32, b[0] as f32, b[1] as f32]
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
    let mut flags = 0;
    for (on, f) in [
        (config.noise, FLAG_NOISE),
        (config.push, FLAG_PUSH),
        (config.domain_randomization, FLAG_DR),
        (config.termination == Termination::Strict, FLAG_STRICT),
        (config.command == CommandMode::Fixed, FLAG_FIXED_COMMAND),
    ] {
        if on {
            flags |= f;
        }
    }
    let r = &config.randomization;
    let q = &home.q;
    let pg = if config.variant.is_playground() { Some(config.playground()?) } else { None };
    Ok(TaskParams {
        num_envs: num_envs as u32,
        variant: config.variant.code(),
        episode_length: config.episode_length,
        seed: 0,
        flags,
        row: (obs + privileged + wm) as u32,
        obs_dim: obs as u32,
        priv_dim: privileged as u32,
        terrain_kind: kind,
        hf_nx: nx,
        hf_ny: ny,
        hf_cell: cell,
        ctrl_dt: ctrl_dt as f32,
        resample_steps: config.resample_steps,
        _pad0: 0,
        _pad1: 0,
        hf_origin: [origin[0], origin[1], origin[2], 0.0],
        gravity: v4(gravity, 0.0),
        home_pos: v4([q[0], q[1], q[2]], 0.0),
        home_quat: [q[3] as f32, q[4] as f32, q[5] as f32, q[6] as f32],
        fixed_command: v4(config.fixed_command, 0.0),
        command_range: v4(config.command_range, config.zero_command_probability),
        gait: pair(config.gait_frequency, [0.0, 0.0]),
        push: pair(config.push_interval_s, config.push_magnitude),
        noise: config.noise_scales.map(|x| x as f32),
        reward: [
            config.tracking_sigma as f32,
            config.base_height_target as f32,
            config.swing_period as f32,
            config.foot_distance_min as f32,
        ],
        dr_friction: pair(r.floor_friction, r.frictionloss_scale),
        dr_mass: pair(r.link_mass_scale, r.trunk_added_mass),
        dr_gain: pair(r.kp_scale, r.damping_scale),
        dr_misc: pair(r.armature_scale, r.ankle_damping_scale),
        reset: pair([config.reset_xy, config.reset_yaw], config.reset_joint_scale),
        reset2: [
            config.reset_base_velocity as f32,
            r.initial_joint_offset as f32,
            config.nominal_friction as f32,
            0.0,
        ],
        foot_box: v4(config.foot_box_half, 0.0),
        foot_box_offset: v4(config.foot_box_offset, 0.0),
        strict: config.strict_bounds.map(|x| x as f32),
        pg0: pg.map_or([0.0; 4], |p| {
            [
                p.max_foot_height as f32,
                p.air_time_range[0] as f32,
                p.air_time_range[1] as f32,
                p.stand_still_threshold as f32,
            ]
        }),
        pg1: pg.map_or([0.0; 4], |p| {
            [
                p.max_contact_force as f32,
                p.hip_deviation_threshold as f32,
                p.linvel_noise as f32,
                p.reward_clip.unwrap_or(-1.0) as f32,
            ]
        }),
        pg2: pg.and_then(|p| p.orientation_target).map_or([0.0; 4], |t| v4(t, 1.0)),
        pg3: pg.map_or([0.0; 4], |p| {
            [p.soft_limit_factor as f32, p.freeze_phase_without_command as u32 as f32, 0.0, 0.0]
        }),
    })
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
    /// The include replaced by the task's constants and the forward kinematics generated for
    /// the model's frames (`generated`).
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

    /// The generated include: `VARIANT`, `TASK_FLAGS`, `NTERM`, `FRAME_TORSO_SLOT`, the forward
    /// kinematics `env_kinematics()` of the task's frames, the per-foot contact forces and the
    /// sensor-pair overlap tests, every frame index a constant.
    pub fn generated(
        topology: &Topology,
        config: &TaskConfig,
        set: &FrameSet,
        params: &TaskParams,
    ) -> Result<String, EnvError> {
        let roles = set.roles();
        let mut out = format!(
            "const VARIANT: u32 = {}u;\nconst TASK_FLAGS: u32 = {}u;\nconst NTERM: u32 = {}u;\nconst FRAME_TORSO_SLOT: u32 = {}u;\n",
            params.variant,
            params.flags & !FLAG_FORCE_RESET,
            config.terms().len(),
            set.torso
        );
        out += &kinematics_wgsl(topology, &set.bodies, &touch_groups(&roles));
        // Contact c is frame 3 + c (model order, as the simulator's contact-force slots).
        for (side, role) in [("left", FRAME_LEFT_CONTACT), ("right", FRAME_RIGHT_CONTACT)] {
            let mut e = String::from("vec3<f32>(0.0)");
            for (c, _) in roles.iter().skip(3).enumerate().filter(|(_, r)| **r == role) {
                e += &format!(" + contact_force({c}u)");
            }
            out += &format!("fn foot_force_{side}() -> vec3<f32> {{\n    return {e};\n}}\n");
        }
        let (pairs_c, pairs_t) = match &config.playground {
            Some(pg) if config.variant.is_playground() => {
                let index = |n: &str| pg.geoms.iter().position(|g| g.name == n).expect("validated");
                let test = |pair: &[String; 2]| -> Result<String, EnvError> {
                    let (a, b) = (index(&pair[0]), index(&pair[1]));
                    let (fa, fb) = (set.geoms[a], set.geoms[b]);
                    let boxed = |f: usize| format!("kin_pos[{f}], kin_rot[{f}], frames[{f}].extent.xyz");
                    let capsule = |f: usize| {
                        format!(
                            "kin_pos[{f}], kin_pos[{f}] + kin_rot[{f}] * frames[{f}].extent.xyz, frames[{f}].extent.w"
                        )
                    };
                    match (&pg.geoms[a].shape, &pg.geoms[b].shape) {
                        (GeomShape::Box { .. }, GeomShape::Box { .. }) => {
                            Ok(format!("boxes_overlap({}, {})", boxed(fa), boxed(fb)))
                        }
                        (GeomShape::Capsule { .. }, GeomShape::Capsule { .. }) => {
                            Ok(format!("capsules_overlap({}, {})", capsule(fa), capsule(fb)))
                        }
                        _ => Err(EnvError::Config(format!(
                            "task `{}`: sensor pair {pair:?}: only box-box and capsule-capsule pairs are supported",
                            config.name
                        ))),
                    }
                };
                let join = |pairs: &[[String; 2]]| -> Result<String, EnvError> {
                    let tests = pairs.iter().map(test).collect::<Result<Vec<_>, _>>()?;
                    Ok(if tests.is_empty() { "false".into() } else { tests.join(" || ") })
                };
                (join(&pg.collision_pairs)?, join(&pg.termination_pairs)?)
            }
            _ => ("false".into(), "false".into()),
        };
        out += &format!("fn sensor_collision() -> bool {{\n    return {pairs_c};\n}}\n");
        out += &format!("fn sensor_contact_termination() -> bool {{\n    return {pairs_t};\n}}\n");
        Ok(out)
    }

    /// The kernel source for a model, its task, its sensor frames and the task's parameters.
    pub fn source(
        sim: &Simulator,
        config: &TaskConfig,
        set: &FrameSet,
        params: &TaskParams,
    ) -> Result<String, EnvError> {
        let consts = sim.buffers.sizes.wgsl();
        let kin = Self::generated(&sim.buffers.topology, config, set, params)?;
        Ok(compose_with(Self::SHADER, &|p| match p {
            "sim/model_sizes.wgsl" => Some(consts.clone()),
            Self::GENERATED => Some(kin.clone()),
            _ => raw(p).map(str::to_string),
        })?)
    }

    pub fn new(
        ctx: &GpuContext,
        sim: &Simulator,
        config: &TaskConfig,
        set: &FrameSet,
        params: &TaskParams,
        params_buf: &wgpu::Buffer,
        b: &TaskBuffers<'_>,
    ) -> Result<Self, EnvError> {
        let source = Self::source(sim, config, set, params)?;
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
