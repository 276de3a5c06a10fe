// Task kernels of the joystick tasks (docs/tasks.md, TASKS_REFERENCE.md §1-3): variant 0
// T1LowDimJoystick (pretraining, Playground layout), variant 1 T1LowDimSimFinetune (normalized
// layouts with the world-model state), variant 2 Playground T1Joystick (23-DoF), variant 3
// Playground G1Joystick (29-DoF). One invocation per env.
//   pre_step:  actions -> PD targets (default pose + scale * clamp(a, -1, 1)), pushes.
//   post_step: sensors from the generated forward kinematics, the reward terms, termination
//              and truncation, the observation of the reached state, then auto-reset of
//              finished envs (domain randomization, command, gait, state). Row `cur` is the
//              observation to act on (the reached state's, or the reset one for a finished
//              episode); row `final` holds a finished episode's last observation (written only
//              for finished envs). With FORCE_RESET every env is reset.
// Bindings (group 0):
//   0 tp        uniform TaskParams
//   1 bodies    storage read  array<BodyParams>   the sim model
//   2 frames    storage read  array<FrameParams>  sensor points (imu, foot sites, contacts)
//   3 joints    storage read  array<JointParams>  actuated joints (action order)
//   4 terrain   storage read  array<f32>          heightfield samples
//   5 state     storage rw    array<f32>          sim state [NQ + NV][N]
//   6 ctrl      storage rw    array<f32>          PD targets [NU][N]
//   7 env_params storage rw   array<f32>          sim randomized parameters [NPARAM][N]
//   8 aux       storage rw    array<f32>          sim outputs [NAUX][N]
//   9 task      storage rw    array<f32>          task state [NTASK][N] (counters as u32 bits)
//  10 actions   storage read  array<f32>          [N][NU], row-major (a burn tensor's layout)
//  11 cur       storage rw    array<f32>          [N][ROW]: obs | privileged | wm state to act on
//  12 next      storage rw    array<f32>          [N][ROW]: the same of a finished episode's last state
//  13 rdone     storage rw    array<f32>          [N][3]: reward, terminated, truncated
//  14 terms     storage rw    array<f32>          [N][NTERM] unscaled reward terms
//  15 scales    storage read  array<f32>          [NTERM] reward scales
//!include sim/model_sizes.wgsl
//!include common/quat.wgsl
//!include common/model_types.wgsl
//!include common/spatial.wgsl
//!include common/terrain.wgsl
//!include common/rng.wgsl
//!include common/sim_slots.wgsl

struct TaskParams {
    num_envs: u32,
    variant: u32,
    episode_length: u32,
    seed: u32,
    flags: u32,
    row: u32,
    obs_dim: u32,
    priv_dim: u32,
    terrain_kind: u32,
    hf_nx: u32,
    hf_ny: u32,
    hf_cell: f32,
    ctrl_dt: f32,
    resample_steps: u32,
    _pad0: u32,
    _pad1: u32,
    hf_origin: vec4<f32>,
    gravity: vec4<f32>,
    // home keyframe base position (xyz)
    home_pos: vec4<f32>,
    // home keyframe base quaternion (wxyz)
    home_quat: vec4<f32>,
    // fixed command (vx, vy, wz), used with FIXED_COMMAND
    fixed_command: vec4<f32>,
    // command ranges |vx|, |vy|, |wz| and the probability of an all-zero command
    command_range: vec4<f32>,
    // gait frequency lo, hi (Hz)
    gait: vec4<f32>,
    // push interval lo, hi (s), kick magnitude lo, hi (m/s)
    push: vec4<f32>,
    // noise half-widths: gravity, gyro, joint angle, joint velocity
    noise: vec4<f32>,
    // tracking sigma, base-height target, swing period, minimum foot distance
    reward: vec4<f32>,
    // floor friction lo, hi; friction-loss scale lo, hi
    dr_friction: vec4<f32>,
    // link mass scale lo, hi; trunk added mass lo, hi (kg)
    dr_mass: vec4<f32>,
    // kp scale lo, hi; damping scale lo, hi
    dr_gain: vec4<f32>,
    // armature scale lo, hi; ankle damping scale lo, hi
    dr_misc: vec4<f32>,
    // reset: base xy half-range, yaw half-range, joint scale lo, hi
    reset: vec4<f32>,
    // reset: base velocity half-range, initial joint offset half-range (with DR), nominal friction, -
    reset2: vec4<f32>,
    // foot collision box half-sizes (xyz)
    foot_box: vec4<f32>,
    // foot collision box centre in the foot-site frame (xyz)
    foot_box_offset: vec4<f32>,
    // strict termination: height lo, hi, |world velocity| max, |roll|, |pitch| max
    strict: vec4<f32>,
    // Playground: max foot height, air-time threshold, air-time cap, stand-still threshold
    pg0: vec4<f32>,
    // Playground: max contact force, hip-deviation threshold, linvel noise, reward clip (< 0: none)
    pg1: vec4<f32>,
    // Playground: orientation target (xyz), w = 1 when set (else ‖z_xy‖²)
    pg2: vec4<f32>,
    // Playground: soft joint-limit factor, freeze the phase without a command (1), -, -
    pg3: vec4<f32>,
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

@group(0) @binding(0) var<uniform> tp: TaskParams;
@group(0) @binding(1) var<storage, read> bodies: array<BodyParams>;
@group(0) @binding(2) var<storage, read> frames: array<FrameParams>;
@group(0) @binding(3) var<storage, read> joints: array<JointParams>;
@group(0) @binding(4) var<storage, read> terrain: array<f32>;
@group(0) @binding(5) var<storage, read_write> state: array<f32>;
@group(0) @binding(6) var<storage, read_write> ctrl: array<f32>;
@group(0) @binding(7) var<storage, read_write> env_params: array<f32>;
@group(0) @binding(8) var<storage, read_write> aux: array<f32>;
@group(0) @binding(9) var<storage, read_write> task: array<f32>;
@group(0) @binding(10) var<storage, read> actions: array<f32>;
@group(0) @binding(11) var<storage, read_write> cur: array<f32>;
@group(0) @binding(12) var<storage, read_write> next: array<f32>;
@group(0) @binding(13) var<storage, read_write> rdone: array<f32>;
@group(0) @binding(14) var<storage, read_write> terms: array<f32>;
@group(0) @binding(15) var<storage, read> scales: array<f32>;

const WORKGROUP_SIZE: u32 = 64u;
const PI: f32 = 3.14159265358979;

// flags (TASK_FLAGS bits, compile time; FORCE_RESET is a runtime bit of tp.flags)
const NOISE: u32 = 1u;
const PUSH: u32 = 2u;
const DOMAIN_RANDOMIZATION: u32 = 4u;
const STRICT_TERMINATION: u32 = 8u;
const FIXED_COMMAND: u32 = 16u;
const FORCE_RESET: u32 = 32u;

// frame roles (and fixed frame slots: 0 imu, 1 left foot site, 2 right foot site, then contacts)
const FRAME_IMU: u32 = 0u;
const FRAME_LEFT_FOOT: u32 = 1u;
const FRAME_RIGHT_FOOT: u32 = 2u;
const FRAME_LEFT_CONTACT: u32 = 3u;
const FRAME_RIGHT_CONTACT: u32 = 4u;
const FRAME_TORSO: u32 = 5u;
const FRAME_GEOM: u32 = 6u;

// joint groups
const JOINT_HIP_ROLL: u32 = 1u;
const JOINT_HIP_YAW: u32 = 2u;
const JOINT_KNEE: u32 = 4u;


// task state slots
const T_STEP: u32 = 0u;
const T_CMD_STEP: u32 = 1u;
const T_CMD: u32 = 2u;
const T_FREQ: u32 = 5u;
const T_PHASE: u32 = 6u;
const T_PUSH_INTERVAL: u32 = 8u;
const T_PUSH_STEP: u32 = 9u;
const T_AIR: u32 = 10u;
const T_COUNTER: u32 = 12u;
const T_LAST_ACT: u32 = 13u;
// Playground: last foot contacts, swing peaks
const T_LAST_CONTACT: u32 = 13u + NU;
const T_SWING_PEAK: u32 = 15u + NU;
const NTASK: u32 = 17u + NU;

var<private> env_id: u32;
// 0: observations go to `next` (a finished episode's final row), 1: to `cur`.
var<private> obs_target: u32;
// RNG stream counter within one invocation.
var<private> stream: u32;

// Generated per task at pipeline creation (src/envs/joystick.rs): VARIANT (0 joystick, 1 sim
// finetune, 2 Playground T1, 3 Playground G1), TASK_FLAGS (NOISE | PUSH |
// DOMAIN_RANDOMIZATION | STRICT_TERMINATION | FIXED_COMMAND), NTERM, FRAME_TORSO_SLOT, the
// model's forward kinematics `env_kinematics()` (src/sim/codegen.rs), `foot_force_left/right()`
// and the sensor-pair tests `sensor_collision()`, `sensor_contact_termination()`. Constants
// rather than uniforms: the compiler drops the code of other variants and disabled features.
//!include envs/task_generated.wgsl

fn num_envs() -> u32 {
    return tp.num_envs;
}

fn ti(slot: u32) -> u32 {
    return slot * tp.num_envs + env_id;
}

fn tget(slot: u32) -> f32 {
    return task[ti(slot)];
}

fn tset(slot: u32, x: f32) {
    task[ti(slot)] = x;
}

fn tget_u(slot: u32) -> u32 {
    return bitcast<u32>(task[ti(slot)]);
}

fn tset_u(slot: u32, x: u32) {
    task[ti(slot)] = bitcast<f32>(x);
}

fn si(i: u32) -> u32 {
    return i * tp.num_envs + env_id;
}

// Joint angle and velocity of actuated joint k. (Read from the state buffer: private arrays
// indexed by a loop counter would be per-invocation scratch memory, which lavapipe makes
// expensive to even set up.)
fn jq(k: u32) -> f32 {
    return state[si(joints[k].q_index)];
}

fn jqd(k: u32) -> f32 {
    return state[si(NQ + joints[k].v_index)];
}

fn finite_or_zero(x: f32) -> f32 {
    return select(0.0, x, x == x && abs(x) < 3.0e38);
}

fn action(k: u32) -> f32 {
    return clamp(finite_or_zero(actions[env_id * NU + k]), -1.0, 1.0);
}

// Four fresh uniforms in [0, 1) for this env and control step.
fn rand4() -> vec4<f32> {
    let u = rng_uniform4(vec4<u32>(env_id, tget_u(T_COUNTER), tp.seed, stream));
    stream += 1u;
    return u;
}

fn uni(u: f32, lo: f32, hi: f32) -> f32 {
    return lo + (hi - lo) * u;
}

// Truncating-fmod angle wrap of the released code: correct for x >= -pi.
fn wrap(x: f32) -> f32 {
    return (x + PI) % (2.0 * PI) - PI;
}

fn put(i: u32, x: f32) {
    let idx = env_id * tp.row + i;
    if (obs_target == 0u) {
        next[idx] = finite_or_zero(x);
    } else {
        cur[idx] = finite_or_zero(x);
    }
}

// The same value at index i of the actor, privileged and world-model blocks (finetune layouts).
fn put3(i: u32, x: f32) {
    put(i, x);
    put(tp.obs_dim + i, x);
    put(tp.obs_dim + tp.priv_dim + i, x);
}

// Normalization of the finetune layouts: 2 (x - lo) / (hi - lo) - 1.
fn nrm(x: f32, lo: f32, hi: f32) -> f32 {
    return 2.0 * (x - lo) / (hi - lo) - 1.0;
}

// Sensors of the current state (after env_kinematics()).
struct Sensors {
    rot: mat3x3<f32>,
    gb: vec3<f32>,
    gyro: vec3<f32>,
    vb: vec3<f32>,
    acc: vec3<f32>,
    wworld: vec3<f32>,
    height: f32,
    quat: vec4<f32>,
    contact: vec2<f32>,
}

fn sensors() -> Sensors {
    var s: Sensors;
    let r = kin_rot[FRAME_IMU];
    let rt = transpose(r);
    s.rot = r;
    s.gb = rt * vec3<f32>(0.0, 0.0, -1.0);
    s.gyro = rt * kin_avel[FRAME_IMU];
    s.vb = rt * kin_vel[FRAME_IMU];
    s.wworld = kin_avel[FRAME_IMU];
    // Accelerometer at the IMU point of the root body: base-origin acceleration (world),
    // plus the angular terms of the offset, minus gravity, in the IMU frame.
    let off = frames[FRAME_IMU].offset.xyz;
    let a0 = vec3<f32>(aux[si(A_QACC)], aux[si(A_QACC + 1u)], aux[si(A_QACC + 2u)]);
    let alpha = vec3<f32>(aux[si(A_QACC + 3u)], aux[si(A_QACC + 4u)], aux[si(A_QACC + 5u)]);
    let w = rt * kin_avel[FRAME_IMU];
    let a_imu = a0 + r * (cross(alpha, off) + cross(w, cross(w, off)));
    s.acc = rt * (a_imu - tp.gravity.xyz);
    s.height = state[si(2u)];
    s.quat = vec4<f32>(state[si(3u)], state[si(4u)], state[si(5u)], state[si(6u)]);
    let c = vec2<f32>(kin_touch[0], kin_touch[1]);
    s.contact = c;
    return s;
}

// Signed distance of a contact sphere to the terrain (negative: touching), as the simulator's.
fn ground_distance(p: vec3<f32>, radius: f32) -> f32 {
    let th = terrain_at(tp.terrain_kind, tp.hf_nx, tp.hf_ny, tp.hf_cell, tp.hf_origin, p.x, p.y);
    return (p.z - th.w) * th.z - radius;
}

fn yaw_of(r: mat3x3<f32>) -> f32 {
    return atan2(r[0][1], r[0][0]);
}

fn roll_of(r: mat3x3<f32>) -> f32 {
    return atan2(r[1][2], r[2][2]);
}

// Separating-axis overlap test of two oriented boxes (centre, rotation, half sizes).
fn boxes_overlap(ca: vec3<f32>, ra: mat3x3<f32>, ha: vec3<f32>, cb: vec3<f32>, rb: mat3x3<f32>, hb: vec3<f32>) -> bool {
    let t = cb - ca;
    for (var k = 0u; k < 15u; k++) {
        var axis: vec3<f32>;
        if (k < 3u) {
            axis = ra[k];
        } else if (k < 6u) {
            axis = rb[k - 3u];
        } else {
            axis = cross(ra[(k - 6u) / 3u], rb[(k - 6u) % 3u]);
        }
        if (dot(axis, axis) < 1e-10) {
            continue;
        }
        let pa = ha.x * abs(dot(ra[0], axis)) + ha.y * abs(dot(ra[1], axis)) + ha.z * abs(dot(ra[2], axis));
        let pb = hb.x * abs(dot(rb[0], axis)) + hb.y * abs(dot(rb[1], axis)) + hb.z * abs(dot(rb[2], axis));
        if (abs(dot(t, axis)) > pa + pb) {
            return false;
        }
    }
    return true;
}

// Closest distance between segments p0-p1 and q0-q1 (clamped parameters).
fn segment_distance(p0: vec3<f32>, p1: vec3<f32>, q0: vec3<f32>, q1: vec3<f32>) -> f32 {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    var sp = 0.0;
    var tq = 0.0;
    if (a <= 1e-12 && e <= 1e-12) {
        return length(r);
    }
    if (a <= 1e-12) {
        tq = clamp(f / e, 0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if (e <= 1e-12) {
            sp = clamp(-c / a, 0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let den = a * e - b * b;
            if (den > 1e-12) {
                sp = clamp((b * f - c * e) / den, 0.0, 1.0);
            }
            tq = (b * sp + f) / e;
            if (tq < 0.0) {
                tq = 0.0;
                sp = clamp(-c / a, 0.0, 1.0);
            } else if (tq > 1.0) {
                tq = 1.0;
                sp = clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return length((p0 + d1 * sp) - (q0 + d2 * tq));
}

// Do two capsules (segment ends, radius) overlap?
fn capsules_overlap(a0: vec3<f32>, a1: vec3<f32>, ra: f32, b0: vec3<f32>, b1: vec3<f32>, rb: f32) -> bool {
    return segment_distance(a0, a1, b0, b1) < ra + rb;
}

// Contact force (world, N) of contact point c, from the simulator's last substep.
fn contact_force(c: u32) -> vec3<f32> {
    return vec3<f32>(aux[si(A_CFORCE + 3u * c)], aux[si(A_CFORCE + 3u * c + 1u)], aux[si(A_CFORCE + 3u * c + 2u)]);
}

fn command() -> vec3<f32> {
    return vec3<f32>(tget(T_CMD), tget(T_CMD + 1u), tget(T_CMD + 2u));
}

// Playground T1/G1 rows (TASKS_REFERENCE.md §3): actor = v, gyro, gravity, command, q - q0,
// qd, last action, (cos φL, cos φR, sin φL, sin φR); privileged = the actor row noise-free, then
// gyro, accelerometer, gravity, v, world ω, q - q0, qd, height, τ, contacts, foot velocities,
// air times.
fn write_observation_pg(s: Sensors, noisy: bool) {
    let c = command();
    var nz = vec4<f32>(0.0);
    var nv = 0.0;
    if (noisy) {
        nz = tp.noise;
        nv = tp.pg1.z;
    }
    let n0 = rand4() * 2.0 - 1.0;
    let n1 = rand4() * 2.0 - 1.0;
    let n2 = rand4() * 2.0 - 1.0;
    let vb_n = s.vb + nv * n0.xyz;
    let gyro_n = s.gyro + nz.y * vec3<f32>(n0.w, n1.x, n1.y);
    let gb_n = s.gb + nz.x * vec3<f32>(n1.z, n1.w, n2.x);
    let pb = tp.obs_dim;
    for (var k = 0u; k < 3u; k++) {
        put(k, vb_n[k]);
        put(3u + k, gyro_n[k]);
        put(6u + k, gb_n[k]);
        put(9u + k, c[k]);
        put(pb + k, s.vb[k]);
        put(pb + 3u + k, s.gyro[k]);
        put(pb + 6u + k, s.gb[k]);
        put(pb + 9u + k, c[k]);
    }
    let a = tp.obs_dim;
    for (var k = 0u; k < NU; k++) {
        let u = rand4() * 2.0 - 1.0;
        let dq = jq(k) - joints[k].default_q;
        let qd = jqd(k);
        let la = tget(T_LAST_ACT + k);
        put(12u + k, dq + nz.z * u.x);
        put(12u + NU + k, qd + nz.w * u.y);
        put(12u + 2u * NU + k, la);
        put(pb + 12u + k, dq);
        put(pb + 12u + NU + k, qd);
        put(pb + 12u + 2u * NU + k, la);
        put(pb + a + 15u + k, dq);
        put(pb + a + 15u + NU + k, qd);
        put(pb + a + 16u + 2u * NU + k, aux[si(A_ACT + k)]);
    }
    let ph = vec2<f32>(tget(T_PHASE), tget(T_PHASE + 1u));
    let feats = vec4<f32>(cos(ph.x), cos(ph.y), sin(ph.x), sin(ph.y));
    for (var k = 0u; k < 4u; k++) {
        put(12u + 3u * NU + k, feats[k]);
        put(pb + 12u + 3u * NU + k, feats[k]);
    }
    let vl = kin_vel[FRAME_LEFT_FOOT];
    let vr = kin_vel[FRAME_RIGHT_FOOT];
    let e = pb + a + 16u + 3u * NU;
    for (var k = 0u; k < 3u; k++) {
        put(pb + a + k, s.gyro[k]);
        put(pb + a + 3u + k, s.acc[k]);
        put(pb + a + 6u + k, s.gb[k]);
        put(pb + a + 9u + k, s.vb[k]);
        put(pb + a + 12u + k, s.wworld[k]);
        put(e + 2u + k, vl[k]);
        put(e + 5u + k, vr[k]);
    }
    put(pb + a + 15u + 2u * NU, s.height);
    put(e, s.contact.x);
    put(e + 1u, s.contact.y);
    put(e + 8u, tget(T_AIR));
    put(e + 9u, tget(T_AIR + 1u));
}

// Observation rows (into `next` or `cur` per obs_target) of the current state and task state.
fn write_observation(s: Sensors, noisy: bool) {
    if (VARIANT >= 2u) {
        write_observation_pg(s, noisy);
        return;
    }
    let c = command();
    let moving = select(0.0, 1.0, length(c) > 0.01);
    if (VARIANT == 0u) {
        var nz = vec4<f32>(0.0);
        if (noisy) {
            nz = tp.noise;
        }
        // Actor state (47): noisy; privileged (109) starts with the same 47 noise-free.
        var n0 = rand4() * 2.0 - 1.0;
        var n1 = rand4() * 2.0 - 1.0;
        let gb_n = s.gb + nz.x * n0.xyz;
        let gyro_n = s.gyro + nz.y * vec3<f32>(n0.w, n1.x, n1.y);
        let phase = vec2<f32>(cos(tget(T_PHASE)), sin(tget(T_PHASE))) * moving;
        let pb = tp.obs_dim;
        for (var k = 0u; k < 3u; k++) {
            put(k, gb_n[k]);
            put(3u + k, gyro_n[k]);
            put(6u + k, c[k]);
            put(pb + k, s.gb[k]);
            put(pb + 3u + k, s.gyro[k]);
            put(pb + 6u + k, c[k]);
        }
        put(9u, phase.x);
        put(10u, phase.y);
        put(pb + 9u, phase.x);
        put(pb + 10u, phase.y);
        for (var k = 0u; k < NU; k++) {
            let u = rand4() * 2.0 - 1.0;
            let dq = jq(k) - joints[k].default_q;
            let qd = jqd(k);
            let la = tget(T_LAST_ACT + k);
            put(11u + k, dq + nz.z * u.x);
            put(11u + NU + k, 0.1 * (qd + nz.w * u.y));
            put(11u + 2u * NU + k, la);
            put(pb + 11u + k, dq);
            put(pb + 11u + NU + k, 0.1 * qd);
            put(pb + 11u + 2u * NU + k, la);
            // 62:74 q - q0, 74:86 qd, 87:99 actuator force
            put(pb + 62u + k, dq);
            put(pb + 74u + k, qd);
            put(pb + 87u + k, aux[si(A_ACT + k)]);
        }
        let vl = kin_vel[FRAME_LEFT_FOOT];
        let vr = kin_vel[FRAME_RIGHT_FOOT];
        for (var k = 0u; k < 3u; k++) {
            put(pb + 47u + k, s.gyro[k]);
            put(pb + 50u + k, s.acc[k]);
            put(pb + 53u + k, s.gb[k]);
            put(pb + 56u + k, s.vb[k]);
            put(pb + 59u + k, s.wworld[k]);
            put(pb + 101u + k, vl[k]);
            put(pb + 104u + k, vr[k]);
        }
        put(pb + 86u, s.height);
        put(pb + 99u, s.contact.x);
        put(pb + 100u, s.contact.y);
        put(pb + 107u, tget(T_AIR));
        put(pb + 108u, tget(T_AIR + 1u));
    } else {
        // Finetune layouts: actor 47, privileged 55 = actor + quat + vb + height, wm 57 =
        // actor + quat + vb (other z bounds) + height + gait process + frequency.
        let f = tget(T_FREQ);
        let p = tget(T_PHASE);
        let gate = select(0.0, 1.0, f > 1e-8) * moving;
        let pb = tp.obs_dim;
        let wb = tp.obs_dim + tp.priv_dim;
        for (var i = 0u; i < 3u; i++) {
            put3(i, s.gb[i]);
            put3(3u + i, nrm(s.gyro[i], -1.5, 1.5));
            put3(30u + i, c[i]);
        }
        for (var k = 0u; k < NU; k++) {
            put3(6u + k, nrm(jq(k), joints[k].lower - 0.25, joints[k].upper + 0.25));
            put3(18u + k, nrm(jqd(k), -20.0, 20.0));
            put3(35u + k, tget(T_LAST_ACT + k));
        }
        put3(33u, cos(2.0 * PI * p) * gate);
        put3(34u, sin(2.0 * PI * p) * gate);
        for (var k = 0u; k < 4u; k++) {
            put(pb + 47u + k, s.quat[k]);
            put(wb + 47u + k, s.quat[k]);
        }
        put(pb + 51u, nrm(s.vb.x, -0.2, 2.5));
        put(pb + 52u, nrm(s.vb.y, -0.5, 0.5));
        put(pb + 53u, nrm(s.vb.z, -0.5, 1.0));
        put(pb + 54u, nrm(s.height, 0.0, 0.8));
        put(wb + 51u, nrm(s.vb.x, -0.2, 2.5));
        put(wb + 52u, nrm(s.vb.y, -0.5, 0.5));
        put(wb + 53u, nrm(s.vb.z, -0.5, 0.5));
        put(wb + 54u, nrm(s.height, 0.0, 0.8));
        put(wb + 55u, nrm(p, 0.0, 1.0));
        put(wb + 56u, nrm(f, 1.0, 2.0));
    }
}

// Weighted sum of the reward terms of the current reward_terms() call.
var<private> reward_total: f32;

// Record unscaled term i (for logging) and add its weighted value to the total. Called with
// constant indices only: a private array indexed by a loop counter would be scratch memory.
fn term(i: u32, x: f32) {
    let v = finite_or_zero(x);
    terms[env_id * NTERM + i] = v;
    reward_total += scales[i] * v;
}

// Reward terms (unscaled) of the reached state, TASKS_REFERENCE.md §1 (variant 0) and §2.
fn reward_terms(s: Sensors) -> f32 {
    reward_total = 0.0;
    let c = command();
    let sigma = tp.reward.x;
    let moving = select(0.0, 1.0, length(c) > 0.01);
    term(0u, 1.0);
    term(1u, exp(-(c.x - s.vb.x) * (c.x - s.vb.x) / sigma));
    term(2u, exp(-(c.y - s.vb.y) * (c.y - s.vb.y) / sigma));
    term(3u, exp(-(c.z - s.gyro.z) * (c.z - s.gyro.z) / sigma));
    let half = 0.5 * tp.reward.z;
    let no_contact = vec2<f32>(1.0) - s.contact;
    if (VARIANT == 0u) {
        let g = (tget(T_PHASE) + PI) % (2.0 * PI) / (2.0 * PI);
        term(4u, (select(0.0, no_contact.x, abs(g - 0.25) < half) + select(0.0, no_contact.y, abs(g - 0.75) < half)) * moving);
        term(5u, (s.height - tp.reward.y) * (s.height - tp.reward.y));
    } else {
        let p = tget(T_PHASE);
        let gate = select(0.0, 1.0, tget(T_FREQ) > 1e-8);
        term(4u, (select(0.0, no_contact.x, abs(p - 0.25) < half) + select(0.0, no_contact.y, abs(p - 0.75) < half)) * gate);
        term(5u, exp(-0.1 * abs(s.height - tp.reward.y)));
    }
    let up = s.rot[2];
    term(6u, up.x * up.x + up.y * up.y);
    var torques = 0.0;
    var tired = 0.0;
    var power = 0.0;
    var dof_vel = 0.0;
    var dof_acc = 0.0;
    var action_rate = 0.0;
    var limits = 0.0;
    for (var k = 0u; k < NU; k++) {
        let tau = aux[si(A_ACT + k)];
        let qd = jqd(k);
        let qdd = aux[si(A_QACC + joints[k].v_index)];
        torques += tau * tau;
        let x = clamp(abs(tau) / joints[k].torque_limit, 0.0, 1.0);
        tired += x * x;
        power += max(qd * tau, 0.0);
        dof_vel += qd * qd;
        dof_acc += qdd * qdd;
        let da = action(k) - tget(T_LAST_ACT + k);
        action_rate += da * da;
        let mid = 0.5 * (joints[k].lower + joints[k].upper);
        let rng = joints[k].upper - joints[k].lower;
        let q = jq(k);
        limits += select(0.0, 1.0, q < mid - 0.475 * rng || q > mid + 0.475 * rng);
    }
    var root_acc = 0.0;
    for (var i = 0u; i < 6u; i++) {
        let a = aux[si(A_QACC + i)];
        root_acc += a * a;
    }
    term(7u, torques);
    term(8u, tired);
    term(9u, power);
    term(10u, s.vb.z * s.vb.z);
    term(11u, s.gyro.x * s.gyro.x + s.gyro.y * s.gyro.y);
    term(12u, dof_vel);
    term(13u, dof_acc);
    term(14u, root_acc);
    term(15u, action_rate);
    term(16u, limits);
    let rl = kin_rot[FRAME_LEFT_FOOT];
    let rr = kin_rot[FRAME_RIGHT_FOOT];
    let pl = kin_pos[FRAME_LEFT_FOOT];
    let pr = kin_pos[FRAME_RIGHT_FOOT];
    let bo = tp.foot_box_offset.xyz;
    let hb = tp.foot_box.xyz;
    term(17u, select(0.0, 1.0, boxes_overlap(pl + rl * bo, rl, hb, pr + rr * bo, rr, hb)));
    let vl = kin_vel[FRAME_LEFT_FOOT];
    let vr = kin_vel[FRAME_RIGHT_FOOT];
    term(18u, s.contact.x * dot(vl, vl) + s.contact.y * dot(vr, vr));
    let roll_l = roll_of(rl);
    let roll_r = roll_of(rr);
    term(19u, roll_l * roll_l + roll_r * roll_r);
    let yaw_l = yaw_of(rl);
    let yaw_r = yaw_of(rr);
    let yaw_b = yaw_of(s.rot);
    let yd = wrap(yaw_r - yaw_l);
    term(20u, yd * yd);
    let ym = wrap(yaw_b - 0.5 * (yaw_l + yaw_r));
    term(21u, ym * ym);
    let d = abs(cos(yaw_b) * (pl.y - pr.y) - sin(yaw_b) * (pl.x - pr.x));
    term(22u, clamp(tp.reward.w - d, 0.0, 0.1));
    return reward_total;
}

// Swing-foot height target of Playground's gait (cubic Bezier up over the first half of the
// cycle x = (φ + π) / 2π, down over the second).
fn foot_height_target(phi: f32, h: f32) -> f32 {
    let x = (phi + PI) / (2.0 * PI);
    if (x <= 0.5) {
        let t = 2.0 * x;
        return h * (t * t * t + 3.0 * t * t * (1.0 - t));
    }
    let t = 2.0 * x - 1.0;
    return h * (1.0 - (t * t * t + 3.0 * t * t * (1.0 - t)));
}

// Playground T1/G1 reward terms (unscaled, PLAYGROUND_TERMS order) of the reached state; `first`
// marks a foot's first contact, `air` the air times after this step's increment, `peak` the
// swing peaks, TASKS_REFERENCE.md §3.
fn reward_terms_pg(s: Sensors, done: bool, first: vec2<f32>, air: vec2<f32>, peak: vec2<f32>) -> f32 {
    reward_total = 0.0;
    let c = command();
    let cn = length(c);
    let sigma = tp.reward.x;
    let g1 = VARIANT == 3u;
    // World velocity of the IMU point; the torso frame (G1's torso, T1's trunk).
    let vworld = kin_vel[FRAME_IMU];
    let torso_v = kin_vel[FRAME_TORSO_SLOT];
    let torso_w = kin_avel[FRAME_TORSO_SLOT];
    let dv = c.xy - s.vb.xy;
    term(0u, exp(-dot(dv, dv) / sigma));
    term(1u, exp(-(c.z - s.gyro.z) * (c.z - s.gyro.z) / sigma));
    if (g1) {
        term(2u, vworld.z * vworld.z + torso_v.z * torso_v.z);
        term(3u, torso_w.x * torso_w.x + torso_w.y * torso_w.y);
    } else {
        term(2u, s.vb.z * s.vb.z);
        term(3u, s.gyro.x * s.gyro.x + s.gyro.y * s.gyro.y);
    }
    let up = kin_rot[FRAME_TORSO_SLOT][2];
    if (tp.pg2.w > 0.5) {
        let d = up - tp.pg2.xyz;
        term(4u, dot(d, d));
    } else {
        term(4u, up.x * up.x + up.y * up.y);
    }
    term(5u, (s.height - tp.reward.y) * (s.height - tp.reward.y));
    var torques = 0.0;
    var action_rate = 0.0;
    var energy = 0.0;
    var dof_acc = 0.0;
    var dof_vel = 0.0;
    var dev_all = 0.0;
    var hip = 0.0;
    var knee = 0.0;
    var limits = 0.0;
    var pose = 0.0;
    let soft = tp.pg3.x;
    let hip_gate = select(0.0, 1.0, abs(c.y) > tp.pg1.y);
    let roll_w = select(1.0, 0.0, c.y > tp.pg1.y);
    for (var k = 0u; k < NU; k++) {
        let tau = aux[si(A_ACT + k)];
        let qd = jqd(k);
        let qdd = aux[si(A_QACC + joints[k].v_index)];
        let q = jq(k);
        let dq = q - joints[k].default_q;
        torques += abs(tau);
        let da = action(k) - tget(T_LAST_ACT + k);
        action_rate += da * da;
        energy += abs(qd * tau);
        dof_acc += qdd * qdd;
        dof_vel += qd * qd;
        dev_all += abs(dq);
        let grp = joints[k].group;
        if ((grp & (JOINT_HIP_ROLL | JOINT_HIP_YAW)) != 0u) {
            if (g1) {
                hip += abs(dq) * select(1.0, roll_w, (grp & JOINT_HIP_ROLL) != 0u);
            } else {
                hip += abs(dq) * hip_gate;
            }
        }
        if ((grp & JOINT_KNEE) != 0u) {
            knee += abs(dq);
        }
        let mid = 0.5 * (joints[k].lower + joints[k].upper);
        let half = 0.5 * soft * (joints[k].upper - joints[k].lower);
        limits += max(mid - half - q, 0.0) + max(q - mid - half, 0.0);
        pose += joints[k].pose_weight * dq * dq;
    }
    term(6u, torques);
    term(7u, action_rate);
    term(8u, energy);
    term(9u, dof_acc);
    term(10u, dof_vel);
    term(11u, length(vworld.xy) * (s.contact.x + s.contact.y));
    let pl = kin_pos[FRAME_LEFT_FOOT];
    let pr = kin_pos[FRAME_RIGHT_FOOT];
    let vl = kin_vel[FRAME_LEFT_FOOT];
    let vr = kin_vel[FRAME_RIGHT_FOOT];
    let hmax = tp.pg0.x;
    term(12u, abs(pl.z - hmax) * sqrt(length(vl.xy)) + abs(pr.z - hmax) * sqrt(length(vr.xy)));
    let el = peak.x / hmax - 1.0;
    let er = peak.y / hmax - 1.0;
    term(13u, el * el * first.x + er * er * first.y);
    let cap = tp.pg0.z - tp.pg0.y;
    var air_r = min((air.x - tp.pg0.y) * first.x, cap) + min((air.y - tp.pg0.y) * first.y, cap);
    if (!g1) {
        air_r *= select(0.0, 1.0, cn > 0.1);
    }
    term(14u, air_r);
    let zl = pl.z - foot_height_target(tget(T_PHASE), hmax);
    let zr = pr.z - foot_height_target(tget(T_PHASE + 1u), hmax);
    var fp = exp(-(zl * zl + zr * zr) / 0.01);
    if (g1) {
        let moving = length(vworld.xy) > 0.1 || abs(s.wworld.z) > 0.1 || cn > 0.01;
        fp *= select(0.0, 1.0, moving);
    }
    term(15u, fp);
    term(16u, 1.0);
    term(17u, select(0.0, 1.0, done));
    term(18u, dev_all * select(0.0, 1.0, cn < tp.pg0.w));
    term(19u, select(0.0, 1.0, sensor_collision()));
    let fl = abs(dot(foot_force_left(), kin_rot[FRAME_LEFT_FOOT][2]));
    let fr = abs(dot(foot_force_right(), kin_rot[FRAME_RIGHT_FOOT][2]));
    term(20u, max(fl - tp.pg1.x, 0.0) + max(fr - tp.pg1.x, 0.0));
    term(21u, hip);
    term(22u, knee);
    term(23u, limits);
    term(24u, pose);
    let yaw_b = yaw_of(s.rot);
    let d = abs(cos(yaw_b) * (pl.y - pr.y) - sin(yaw_b) * (pl.x - pr.x));
    term(25u, clamp(tp.reward.w - d, 0.0, 0.1));
    return reward_total;
}

// ZYX Euler roll and pitch of the (unnormalized) base quaternion, as the released is_done.
fn roll_pitch(q: vec4<f32>) -> vec2<f32> {
    let w = q.x; let x = q.y; let y = q.z; let z = q.w;
    let roll = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let pitch = asin(clamp(2.0 * (w * y - z * x), -1.0, 1.0));
    return vec2<f32>(roll, pitch);
}

fn terminated(s: Sensors) -> bool {
    let failed = aux[si(A_STATUS)] != 0.0;
    var done = failed || s.rot[2].z < 0.0;
    if (VARIANT >= 2u) {
        // Playground: the torso up-vector, and the contact pairs that end an episode.
        done = failed || kin_rot[FRAME_TORSO_SLOT][2].z < 0.0 || sensor_contact_termination();
    }
    if ((TASK_FLAGS & STRICT_TERMINATION) != 0u) {
        let h = s.height;
        var healthy = h > tp.strict.x && h < tp.strict.y;
        let vw = s.rot * s.vb;
        let ww = s.rot * s.gyro;
        healthy = healthy && all(abs(vw) < vec3<f32>(tp.strict.z)) && all(abs(ww) < vec3<f32>(tp.strict.z));
        let rp = roll_pitch(s.quat);
        healthy = healthy && abs(rp.x) < tp.strict.w && abs(rp.y) < tp.strict.w;
        for (var k = 0u; k < NU; k++) {
            let q = jq(k);
            healthy = healthy && q > 1.5 * joints[k].lower && q < 1.5 * joints[k].upper;
            healthy = healthy && abs(jqd(k)) < 4.0 * joints[k].velocity_limit;
        }
        done = done || !healthy;
    }
    return done;
}

fn sample_command() {
    var c = tp.fixed_command.xyz;
    if ((TASK_FLAGS & FIXED_COMMAND) == 0u) {
        let u = rand4();
        c = vec3<f32>(uni(u.x, -1.0, 1.0), uni(u.y, -1.0, 1.0), uni(u.z, -1.0, 1.0)) * tp.command_range.xyz;
        if (u.w < tp.command_range.w) {
            c = vec3<f32>(0.0);
        }
    }
    tset(T_CMD, c.x);
    tset(T_CMD + 1u, c.y);
    tset(T_CMD + 2u, c.z);
}

// A fresh episode for env_id: randomized parameters, command, gait, state.
fn reset_env() {
    let n = tp.num_envs;
    let dr = (TASK_FLAGS & DOMAIN_RANDOMIZATION) != 0u;
    // Domain randomization (sim parameter slots), nominal without DR.
    var friction = tp.reset2.z;
    var added = 0.0;
    if (dr) {
        let u = rand4();
        friction = uni(u.x, tp.dr_friction.x, tp.dr_friction.y);
        added = uni(u.y, tp.dr_mass.z, tp.dr_mass.w);
    }
    env_params[P_FRICTION * n + env_id] = friction;
    env_params[P_ADDED_MASS * n + env_id] = added;
    for (var b = 0u; b < NB; b++) {
        var s = 1.0;
        if (dr) {
            s = uni(rand4().x, tp.dr_mass.x, tp.dr_mass.y);
        }
        env_params[(P_MASS_SCALE + b) * n + env_id] = s;
    }
    for (var k = 0u; k < NU; k++) {
        var u = vec4<f32>(0.5);
        if (dr) {
            u = rand4();
        }
        var kp = 1.0;
        var damp = 1.0;
        var arm = 1.0;
        var fl = 1.0;
        if (dr) {
            kp = uni(u.x, tp.dr_gain.x, tp.dr_gain.y);
            damp = uni(u.y, tp.dr_gain.z, tp.dr_gain.w);
            if (joints[k].ankle != 0u) {
                damp = uni(u.y, tp.dr_misc.z, tp.dr_misc.w);
            }
            arm = uni(u.z, tp.dr_misc.x, tp.dr_misc.y);
            fl = uni(u.w, tp.dr_friction.z, tp.dr_friction.w);
        }
        env_params[(P_KP + k) * n + env_id] = kp;
        env_params[(P_KD + k) * n + env_id] = 1.0;
        env_params[(P_DAMPING + k) * n + env_id] = damp;
        env_params[(P_ARMATURE + k) * n + env_id] = arm;
        env_params[(P_FRICTIONLOSS + k) * n + env_id] = fl;
    }
    // Base pose and velocity.
    let u0 = rand4();
    let x = tp.home_pos.x + uni(u0.x, -tp.reset.x, tp.reset.x);
    let y = tp.home_pos.y + uni(u0.y, -tp.reset.x, tp.reset.x);
    let yaw = uni(u0.z, -tp.reset.y, tp.reset.y);
    let ground = terrain_at(tp.terrain_kind, tp.hf_nx, tp.hf_ny, tp.hf_cell, tp.hf_origin, x, y).w;
    let qyaw = vec4<f32>(cos(0.5 * yaw), 0.0, 0.0, sin(0.5 * yaw));
    let quat = quat_mul(qyaw, tp.home_quat);
    state[si(0u)] = x;
    state[si(1u)] = y;
    state[si(2u)] = tp.home_pos.z + ground;
    state[si(3u)] = quat.x;
    state[si(4u)] = quat.y;
    state[si(5u)] = quat.z;
    state[si(6u)] = quat.w;
    let u1 = rand4();
    let u2 = rand4();
    let bv = tp.reset2.x;
    state[si(NQ)] = uni(u1.x, -bv, bv);
    state[si(NQ + 1u)] = uni(u1.y, -bv, bv);
    state[si(NQ + 2u)] = uni(u1.z, -bv, bv);
    state[si(NQ + 3u)] = uni(u1.w, -bv, bv);
    state[si(NQ + 4u)] = uni(u2.x, -bv, bv);
    state[si(NQ + 5u)] = uni(u2.y, -bv, bv);
    for (var i = 6u; i < NV; i++) {
        state[si(NQ + i)] = 0.0;
    }
    for (var k = 0u; k < NU; k++) {
        let u = rand4();
        var q = joints[k].default_q * uni(u.x, tp.reset.z, tp.reset.w);
        if (dr) {
            q += uni(u.y, -tp.reset2.y, tp.reset2.y);
        }
        state[si(joints[k].q_index)] = q;
        ctrl[k * n + env_id] = q;
    }
    // Simulator outputs and warm start.
    for (var i = 0u; i < NAUX; i++) {
        aux[si(i)] = 0.0;
    }
    // Task state.
    tset_u(T_STEP, 0u);
    tset_u(T_CMD_STEP, 0u);
    sample_command();
    let ug = rand4();
    var f = uni(ug.x, tp.gait.x, tp.gait.y);
    if (VARIANT != 1u) {
        tset(T_PHASE, 0.0);
        tset(T_PHASE + 1u, PI);
    } else {
        if (length(command()) < 0.01) {
            f = 0.0;
        }
        tset(T_PHASE, 0.0);
        tset(T_PHASE + 1u, 0.0);
    }
    tset(T_FREQ, f);
    tset_u(T_PUSH_INTERVAL, max(1u, u32(round(uni(ug.y, tp.push.x, tp.push.y) / tp.ctrl_dt))));
    tset(T_AIR, 0.0);
    tset(T_AIR + 1u, 0.0);
    for (var k = 0u; k < NU; k++) {
        tset(T_LAST_ACT + k, 0.0);
    }
    for (var k = 0u; k < 4u; k++) {
        tset(T_LAST_CONTACT + k, 0.0);
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn pre_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    env_id = gid.x;
    if (env_id >= tp.num_envs) {
        return;
    }
    let n = tp.num_envs;
    for (var k = 0u; k < NU; k++) {
        ctrl[k * n + env_id] = joints[k].default_q + joints[k].action_scale * action(k);
    }
    if ((TASK_FLAGS & PUSH) != 0u) {
        let ps = tget_u(T_PUSH_STEP);
        if ((ps + 1u) % tget_u(T_PUSH_INTERVAL) == 0u) {
            stream = 100u;
            let u = rand4();
            let theta = 2.0 * PI * u.x;
            let m = uni(u.y, tp.push.z, tp.push.w);
            state[si(NQ)] += m * cos(theta);
            state[si(NQ + 1u)] += m * sin(theta);
        }
        tset_u(T_PUSH_STEP, ps + 1u);
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn post_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    env_id = gid.x;
    if (env_id >= tp.num_envs) {
        return;
    }
    stream = 0u;
    let noisy = (TASK_FLAGS & NOISE) != 0u;
    // One loop with a single call site of each large routine keeps the compiled kernel small:
    // phase 0 scores the reached state; phase 2 resets, phase 1 observes the reset state.
    var phase = 0u;
    if ((tp.flags & FORCE_RESET) != 0u) {
        tset_u(T_PUSH_STEP, 0u);
        for (var i = 0u; i < 3u; i++) {
            rdone[env_id * 3u + i] = 0.0;
        }
        for (var i = 0u; i < NTERM; i++) {
            terms[env_id * NTERM + i] = 0.0;
        }
        phase = 2u;
    }
    loop {
        if (phase == 2u) {
            reset_env();
            phase = 1u;
        }
        env_kinematics();
        let s = sensors();
        var done = false;
        var air = vec2<f32>(0.0);
        var step = 0u;
        if (phase == 0u) {
            // Air time accumulates before the observation, then clears on contact.
            let air0 = vec2<f32>(tget(T_AIR), tget(T_AIR + 1u));
            air = air0 + vec2<f32>(tp.ctrl_dt);
            tset(T_AIR, air.x);
            tset(T_AIR + 1u, air.y);
            if (VARIANT == 1u) {
                // Booster-Gym clock, advanced before the observation and reward.
                tset(T_PHASE, (tget(T_PHASE) + tget(T_FREQ) * tp.ctrl_dt) % 1.0);
            }
            let term = terminated(s);
            var reward = 0.0;
            if (VARIANT >= 2u) {
                // First contact: touching now or last step, after time in the air.
                let filt = max(s.contact, vec2<f32>(tget(T_LAST_CONTACT), tget(T_LAST_CONTACT + 1u)));
                let first = select(vec2<f32>(0.0), filt, air0 > vec2<f32>(0.0));
                let peak = max(vec2<f32>(tget(T_SWING_PEAK), tget(T_SWING_PEAK + 1u)),
                    vec2<f32>(kin_pos[FRAME_LEFT_FOOT].z, kin_pos[FRAME_RIGHT_FOOT].z));
                tset(T_SWING_PEAK, peak.x * (1.0 - s.contact.x));
                tset(T_SWING_PEAK + 1u, peak.y * (1.0 - s.contact.y));
                tset(T_LAST_CONTACT, s.contact.x);
                tset(T_LAST_CONTACT + 1u, s.contact.y);
                reward = reward_terms_pg(s, term, first, air, peak) * tp.ctrl_dt;
                if (tp.pg1.w >= 0.0) {
                    reward = clamp(reward, 0.0, tp.pg1.w);
                }
            } else {
                reward = clamp(reward_terms(s) * tp.ctrl_dt, 0.0, 1e4);
            }
            step = tget_u(T_STEP) + 1u;
            let trunc = !term && step >= tp.episode_length;
            done = term || trunc;
            rdone[env_id * 3u] = finite_or_zero(reward);
            rdone[env_id * 3u + 1u] = select(0.0, 1.0, term);
            rdone[env_id * 3u + 2u] = select(0.0, 1.0, trunc);
            // The pretraining layout shows a_{t-1} in its action slot (the released code builds
            // the observation before updating last_act); the finetune layout shows a_t.
            if (VARIANT == 1u) {
                for (var k = 0u; k < NU; k++) {
                    tset(T_LAST_ACT + k, action(k));
                }
            }
            obs_target = select(1u, 0u, done);
        } else {
            obs_target = 1u;
        }
        write_observation(s, noisy);
        if (phase == 0u) {
            // Task-state updates after the observation (a finished env is reset below).
            tset_u(T_STEP, step);
            tset(T_AIR, air.x * (1.0 - s.contact.x));
            tset(T_AIR + 1u, air.y * (1.0 - s.contact.y));
            if (VARIANT != 1u) {
                for (var k = 0u; k < NU; k++) {
                    tset(T_LAST_ACT + k, action(k));
                }
                let f = tget(T_FREQ);
                var ph = vec2<f32>(wrap(tget(T_PHASE) + 2.0 * PI * f * tp.ctrl_dt), wrap(tget(T_PHASE + 1u) + 2.0 * PI * f * tp.ctrl_dt));
                let freeze = VARIANT == 0u || tp.pg3.y > 0.5;
                if (freeze && length(command()) <= 0.01) {
                    ph = vec2<f32>(PI, PI);
                }
                tset(T_PHASE, ph.x);
                tset(T_PHASE + 1u, ph.y);
            }
            if (tp.resample_steps > 0u) {
                let cs = tget_u(T_CMD_STEP) + 1u;
                if (cs > tp.resample_steps) {
                    sample_command();
                    tset_u(T_CMD_STEP, 0u);
                } else {
                    tset_u(T_CMD_STEP, cs);
                }
            }
        }
        if (done) {
            phase = 2u;
            continue;
        }
        break;
    }
    tset_u(T_COUNTER, tget_u(T_COUNTER) + 1u);
}
