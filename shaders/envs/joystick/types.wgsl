// Uniform and buffer element types of the joystick task kernel (Rust twins in
// src/envs/joystick.rs, checked field by field by tests/integration/layout.rs).

struct TaskParams {
    hf_origin: vec4<f32>,
    gravity: vec4<f32>,
    // home keyframe base position (xyz)
    home_pos: vec4<f32>,
    // home keyframe base quaternion (wxyz)
    home_quat: vec4<f32>,
    // fixed command (vx, vy, wz), used with FLAG_FIXED_COMMAND
    fixed_command: vec4<f32>,
    // command half-ranges |vx|, |vy|, |wz| (w unused)
    command_range: vec4<f32>,
    // foot collision box half-sizes (xyz)
    foot_box: vec4<f32>,
    // foot collision box centre in the foot-site frame (xyz)
    foot_box_offset: vec4<f32>,
    // Playground G1 orientation target (xyz); w = 1 when set (else ‖z_xy‖²)
    orientation_target: vec4<f32>,
    num_envs: u32,
    episode_length: u32,
    seed: u32,
    // runtime bits: FLAG_FORCE_RESET
    flags: u32,
    // obs_dim + priv_dim + wm_dim: one env's record in `cur` / `next`
    row: u32,
    obs_dim: u32,
    priv_dim: u32,
    // command resampling period in control steps (0: never)
    resample_steps: u32,
    terrain_kind: u32,
    hf_nx: u32,
    hf_ny: u32,
    hf_cell: f32,
    // control period (s)
    ctrl_dt: f32,
    zero_command_probability: f32,
    tracking_sigma: f32,
    base_height_target: f32,
    swing_period: f32,
    foot_distance_min: f32,
    gait_frequency_lo: f32,
    gait_frequency_hi: f32,
    // push interval (s) and kick magnitude (m/s) ranges
    push_interval_lo: f32,
    push_interval_hi: f32,
    push_magnitude_lo: f32,
    push_magnitude_hi: f32,
    // observation noise half-widths
    noise_gravity: f32,
    noise_gyro: f32,
    noise_joint_pos: f32,
    noise_joint_vel: f32,
    // reset: base xy half-range, yaw half-range, joint scale range, base velocity half-range
    reset_xy: f32,
    reset_yaw: f32,
    reset_joint_scale_lo: f32,
    reset_joint_scale_hi: f32,
    reset_base_velocity: f32,
    // initial joint offset half-range (with domain randomization)
    initial_joint_offset: f32,
    // floor friction without domain randomization
    nominal_friction: f32,
    // domain randomization ranges
    floor_friction_lo: f32,
    floor_friction_hi: f32,
    frictionloss_scale_lo: f32,
    frictionloss_scale_hi: f32,
    link_mass_scale_lo: f32,
    link_mass_scale_hi: f32,
    trunk_added_mass_lo: f32,
    trunk_added_mass_hi: f32,
    kp_scale_lo: f32,
    kp_scale_hi: f32,
    damping_scale_lo: f32,
    damping_scale_hi: f32,
    armature_scale_lo: f32,
    armature_scale_hi: f32,
    ankle_damping_scale_lo: f32,
    ankle_damping_scale_hi: f32,
    // strict termination: height range, |world velocity| bound, |roll|, |pitch| bound
    strict_height_lo: f32,
    strict_height_hi: f32,
    strict_speed_max: f32,
    strict_tilt_max: f32,
    // Playground terms
    max_foot_height: f32,
    air_time_min: f32,
    air_time_max: f32,
    stand_still_threshold: f32,
    max_contact_force: f32,
    hip_deviation_threshold: f32,
    linvel_noise: f32,
    // reward clip upper bound (< 0: no clip)
    reward_clip: f32,
    soft_limit_factor: f32,
    // 1: hold the phase at (π, π) without a command
    freeze_phase_without_command: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct FrameParams {
    // point in its body's frame (xyz), contact sphere radius (w)
    offset: vec4<f32>,
    // sensor geoms: box half sizes, or capsule axis `to - from` (body frame) and radius (w)
    extent: vec4<f32>,
    // FRAME_* role
    role: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct JointParams {
    default_q: f32,
    lower: f32,
    upper: f32,
    torque_limit: f32,
    velocity_limit: f32,
    action_scale: f32,
    q_index: u32,
    v_index: u32,
    // 1 for ankle joints (their damping has its own randomization range)
    ankle: u32,
    // Playground pose-term weight
    pose_weight: f32,
    // JOINT_HIP_ROLL | JOINT_HIP_YAW | JOINT_KNEE
    group: u32,
    _pad0: u32,
}
