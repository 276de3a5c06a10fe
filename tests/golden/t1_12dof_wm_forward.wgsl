// World-model physics step, forward (docs/wm.md, "The burn operation"): invocation i maps row i
// of `state_in` under `action_in[i]` with the residual force `force_in[i]` to `out[i]`. The
// body, `wm_sample()`, is generated for the robot's tree and the task's row layout when the
// pipeline is created (src/sim/codegen/wm.rs; the f64 reference is src/wm/step.rs).
// Bindings 0-4: wm/common.wgsl; then
//   5 out       storage rw    array<f32>  [batch, D] next rows
// What both world-model step kernels share (physics_forward.wgsl, physics_backward.wgsl): the
// helpers, the batch-size uniform and the bindings of the model and the step's three inputs.
// Bindings (group 0), tensors row-major [batch, width]; the tensor bindings are read_write
// because burn pools tensors in shared buffers (one buffer may hold an input and an output):
//   0 params    uniform  WmParams
//   1 bodies    storage read  array<BodyParams>  the model (nominal)
//   2 state_in  storage rw    array<f32>  [batch, D] normalized world-model rows
//   3 action_in storage rw    array<f32>  [batch, NU]
//   4 force_in  storage rw    array<f32>  [batch, NV] residual generalized forces
// Quaternion helpers shared by every kernel.
// Storage convention: a quaternion is a vec4<f32> holding (w, x, y, z) in (.x, .y, .z, .w),
// the MuJoCo/Brax order (docs/conventions.md, "Quaternions"). `quat_*` functions take and
// return that layout.

fn quat_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    let aw = a.x; let av = a.yzw;
    let bw = b.x; let bv = b.yzw;
    return vec4<f32>(aw * bw - dot(av, bv), aw * bv + bw * av + cross(av, bv));
}

// Rotate v by the unit quaternion q (v' = q v q*).
fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let u = q.yzw;
    let t = 2.0 * cross(u, v);
    return v + q.x * t + cross(u, t);
}

// Rotate v by the inverse of the unit quaternion q.
fn quat_rotate_inv(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    return quat_rotate(vec4<f32>(q.x, -q.yzw), v);
}

fn quat_normalize(q: vec4<f32>) -> vec4<f32> {
    let n = length(q);
    if (n > 1e-20) {
        return q / n;
    }
    return vec4<f32>(1.0, 0.0, 0.0, 0.0);
}

// q <- normalize(q * exp(omega_body * sim_dt / 2)): integrate a body-frame angular velocity over sim_dt
// with the exact exponential map (MuJoCo's free-joint convention: angular velocity in the body
// frame, applied on the right).
fn quat_integrate_body(q: vec4<f32>, omega_body: vec3<f32>, sim_dt: f32) -> vec4<f32> {
    let w = length(omega_body);
    let half = 0.5 * w * sim_dt;
    var dq = vec4<f32>(1.0, 0.0, 0.0, 0.0);
    if (w > 1e-12) {
        dq = vec4<f32>(cos(half), (sin(half) / w) * omega_body);
    } else {
        // Second-order series of the same map for tiny rates (avoids 0/0).
        dq = vec4<f32>(1.0 - 0.125 * dot(omega_body, omega_body) * sim_dt * sim_dt, 0.5 * sim_dt * omega_body);
    }
    return quat_normalize(quat_mul(q, dq));
}
// Robot-model structs shared by the simulator and the world-model kernels (Rust twins in
// src/sim/model.rs). Joint kinds: 0 free, 1 revolute (also continuous), 2 prismatic.

const KIND_FREE: u32 = 0u;
const KIND_REVOLUTE: u32 = 1u;
const KIND_PRISMATIC: u32 = 2u;
const NONE: u32 = 0xffffffffu;

struct BodyParams {
    // parent_from_joint rotation at q = 0, columns.
    rot0: vec4<f32>,
    rot1: vec4<f32>,
    rot2: vec4<f32>,
    // parent_from_joint translation (xyz).
    pos: vec4<f32>,
    // joint axis in the body frame (xyz).
    axis: vec4<f32>,
    // centre of mass in the body frame (xyz), mass (w).
    com: vec4<f32>,
    // rotational inertia about the centre of mass, body frame, columns.
    inertia0: vec4<f32>,
    inertia1: vec4<f32>,
    inertia2: vec4<f32>,
    parent: u32,
    kind: u32,
    q_index: u32,
    v_index: u32,
    // parent dof of this body's first dof in the dof tree (NONE at the root).
    dof_parent: u32,
    nv: u32,
    _pad0: u32,
    _pad1: u32,
}

struct DofParams {
    kp: f32,
    kd: f32,
    torque_limit: f32,
    damping: f32,
    armature: f32,
    frictionloss: f32,
    lower: f32,
    upper: f32,
    q_index: u32,
    v_index: u32,
    limited: u32,
    _pad: u32,
}

struct ContactParams {
    // centre in the body frame (xyz), sphere radius (w).
    pos: vec4<f32>,
    body: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}
// Small rigid-body helpers shared by the model-specialised kernels (src/sim/codegen.rs).
// Conventions as docs/conventions.md: spatial vectors [angular; linear], body quantities in
// body coordinates, a spatial inertia as (mass m, centre of mass c, rotational inertia Ic about c).

fn quat_to_mat(q: vec4<f32>) -> mat3x3<f32> {
    let w = q.x; let x = q.y; let y = q.z; let z = q.w;
    return mat3x3<f32>(
        vec3<f32>(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        vec3<f32>(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        vec3<f32>(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
    );
}

// Rotation by `angle` about the unit axis `a`.
fn axis_angle_mat(a: vec3<f32>, angle: f32) -> mat3x3<f32> {
    let c = cos(angle); let s = sin(angle); let t = 1.0 - c;
    return mat3x3<f32>(
        vec3<f32>(t * a.x * a.x + c, t * a.x * a.y + s * a.z, t * a.x * a.z - s * a.y),
        vec3<f32>(t * a.x * a.y - s * a.z, t * a.y * a.y + c, t * a.y * a.z + s * a.x),
        vec3<f32>(t * a.x * a.z + s * a.y, t * a.y * a.z - s * a.x, t * a.z * a.z + c),
    );
}

// Spatial inertia (m, c, Ic) times motion (w, v): the force (n, f), angular part.
fn inertia_mul_ang(m: f32, c: vec3<f32>, ic: mat3x3<f32>, w: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return ic * w + m * cross(c, cross(w, c)) + m * cross(c, v);
}

// Linear part of the same product.
fn inertia_mul_lin(m: f32, c: vec3<f32>, w: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return m * (v - cross(c, w));
}

// Inertia of a point mass m at offset d: m (|d|² I - d dᵀ).
fn parallel_axis(d: vec3<f32>, m: f32) -> mat3x3<f32> {
    let e = dot(d, d);
    return mat3x3<f32>(
        vec3<f32>(e - d.x * d.x, -d.y * d.x, -d.z * d.x),
        vec3<f32>(-d.x * d.y, e - d.y * d.y, -d.z * d.y),
        vec3<f32>(-d.x * d.z, -d.y * d.z, e - d.z * d.z),
    ) * m;
}

// x is finite and |x| < limit.
fn finite_below(x: f32, limit: f32) -> bool {
    return x == x && abs(x) < limit;
}
// Vector-Jacobian products of the world model's step (the f64 twins are in src/wm/step.rs and
// src/wm/physics.rs). Quaternions are (w, x, y, z) in (.x, .y, .z, .w), as common/quat.wgsl.

struct RotVjp {
    gn: vec4<f32>,
    gx: vec3<f32>,
}

// y = quat_rotate(n, x) = x + 2w (u x x) + 2 u x (u x x) for n = (w, u): the gradients with
// respect to n (of this polynomial; callers' normalizations project the radial part away) and x.
fn rotate_vjp(n: vec4<f32>, x: vec3<f32>, gy: vec3<f32>) -> RotVjp {
    let w = n.x;
    let u = n.yzw;
    let gw = 2.0 * dot(cross(u, x), gy);
    let gu = 2.0 * w * cross(x, gy) + 2.0 * (gy * dot(u, x) + x * dot(u, gy) - 2.0 * u * dot(x, gy));
    return RotVjp(vec4<f32>(gw, gu), quat_rotate_inv(n, gy));
}

struct QuatVjp {
    gn: vec4<f32>,
    gw: vec3<f32>,
}

// y = normalize(n * exp(h w / 2)) (quat_integrate_body): the gradients with respect to n and w
// given gy. A series below 1e-2 rad/s keeps f32 away from the cancellation in d(sin(hs/2)/s)/ds.
fn quat_integrate_vjp(n: vec4<f32>, w: vec3<f32>, h: f32, gy: vec4<f32>) -> QuatVjp {
    let s = length(w);
    let half = 0.5 * h * s;
    var f = 0.0;
    var dfds_over_s = 0.0;
    var dw_coef = 0.0;
    if (s > 1e-2) {
        let sn = sin(half);
        let cs = cos(half);
        f = sn / s;
        dfds_over_s = (0.5 * h * cs / s - sn / (s * s)) / s;
        dw_coef = -0.5 * h * sn / s;
    } else {
        f = 0.5 * h - h * h * h * s * s / 48.0;
        dfds_over_s = -h * h * h / 24.0;
        dw_coef = -0.25 * h * h;
    }
    let delta = vec4<f32>(cos(half), f * w);
    let p = quat_mul(n, delta);
    let norm = length(p);
    let y = p / norm;
    let gp = (gy - y * dot(y, gy)) / norm;
    let gn = quat_mul(gp, vec4<f32>(delta.x, -delta.yzw));
    let gd = quat_mul(vec4<f32>(n.x, -n.yzw), gp);
    let gxyz = gd.yzw;
    let gw = gd.x * dw_coef * w + f * gxyz + dfds_over_s * dot(w, gxyz) * w;
    return QuatVjp(gn, gw);
}

// The batch-size uniform of the world-model kernels and the imagination loader (twin of
// `wm::gpu::WmParams`).
struct WmParams {
    batch: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: WmParams;
@group(0) @binding(1) var<storage, read> bodies: array<BodyParams>;
@group(0) @binding(2) var<storage, read_write> state_in: array<f32>;
@group(0) @binding(3) var<storage, read_write> action_in: array<f32>;
@group(0) @binding(4) var<storage, read_write> force_in: array<f32>;

@group(0) @binding(5) var<storage, read_write> out: array<f32>;

// Generated by src/sim/codegen/wm.rs: world-model step (Forward) of a 18-dof tree, 57-wide rows, 10 substeps.
const WM_DIM: u32 = 57u;
const WM_NU: u32 = 12u;
const WM_NV: u32 = 18u;
fn wm_sample(sample: u32) {
    let base_state = sample * WM_DIM;
    let base_action = sample * WM_NU;
    let base_force = sample * WM_NV;
    // ---- decode the row ----
    let row0 = state_in[base_state + 0u];
    let row1 = state_in[base_state + 1u];
    let row2 = state_in[base_state + 2u];
    let row3 = state_in[base_state + 3u];
    let row4 = state_in[base_state + 4u];
    let row5 = state_in[base_state + 5u];
    let row6 = state_in[base_state + 6u];
    let row7 = state_in[base_state + 7u];
    let row8 = state_in[base_state + 8u];
    let row9 = state_in[base_state + 9u];
    let row10 = state_in[base_state + 10u];
    let row11 = state_in[base_state + 11u];
    let row12 = state_in[base_state + 12u];
    let row13 = state_in[base_state + 13u];
    let row14 = state_in[base_state + 14u];
    let row15 = state_in[base_state + 15u];
    let row16 = state_in[base_state + 16u];
    let row17 = state_in[base_state + 17u];
    let row18 = state_in[base_state + 18u];
    let row19 = state_in[base_state + 19u];
    let row20 = state_in[base_state + 20u];
    let row21 = state_in[base_state + 21u];
    let row22 = state_in[base_state + 22u];
    let row23 = state_in[base_state + 23u];
    let row24 = state_in[base_state + 24u];
    let row25 = state_in[base_state + 25u];
    let row26 = state_in[base_state + 26u];
    let row27 = state_in[base_state + 27u];
    let row28 = state_in[base_state + 28u];
    let row29 = state_in[base_state + 29u];
    let row30 = state_in[base_state + 30u];
    let row31 = state_in[base_state + 31u];
    let row32 = state_in[base_state + 32u];
    let row33 = state_in[base_state + 33u];
    let row34 = state_in[base_state + 34u];
    let row35 = state_in[base_state + 35u];
    let row36 = state_in[base_state + 36u];
    let row37 = state_in[base_state + 37u];
    let row38 = state_in[base_state + 38u];
    let row39 = state_in[base_state + 39u];
    let row40 = state_in[base_state + 40u];
    let row41 = state_in[base_state + 41u];
    let row42 = state_in[base_state + 42u];
    let row43 = state_in[base_state + 43u];
    let row44 = state_in[base_state + 44u];
    let row45 = state_in[base_state + 45u];
    let row46 = state_in[base_state + 46u];
    let row47 = state_in[base_state + 47u];
    let row48 = state_in[base_state + 48u];
    let row49 = state_in[base_state + 49u];
    let row50 = state_in[base_state + 50u];
    let row51 = state_in[base_state + 51u];
    let row52 = state_in[base_state + 52u];
    let row53 = state_in[base_state + 53u];
    let row54 = state_in[base_state + 54u];
    let row55 = state_in[base_state + 55u];
    let row56 = state_in[base_state + 56u];
    let quat_raw = vec4<f32>(((row47 - 0.0) / 1.0), ((row48 - 0.0) / 1.0), ((row49 - 0.0) / 1.0), ((row50 - 0.0) / 1.0));
    let quat_norm = length(quat_raw);
    let quat_ok = quat_norm > 1e-12;
    let quat_n = select(vec4<f32>(1.0, 0.0, 0.0, 0.0), quat_raw / quat_norm, quat_ok);
    let omega_in = vec3<f32>(((row3 - 0.0) / 0.6666667), ((row4 - 0.0) / 0.6666667), ((row5 - 0.0) / 0.6666667));
    let v_imu_in = vec3<f32>(((row51 - (-0.8518519)) / 0.7407407), ((row52 - 0.0) / 2.0), ((row53 - 0.0) / 2.0));
    let imu_offset = vec3<f32>(0.0, 0.0, 0.0);
    let v_base_in = quat_rotate(quat_n, v_imu_in - cross(omega_in, imu_offset));
    let q_in0 = 0.0;
    let q_in1 = 0.0;
    let q_in2 = ((row54 - (-1.0)) / 2.5);
    let q_in3 = quat_n.x;
    let q_in4 = quat_n.y;
    let q_in5 = quat_n.z;
    let q_in6 = quat_n.w;
    let v_in0 = v_base_in.x;
    let v_in3 = omega_in.x;
    let v_in1 = v_base_in.y;
    let v_in4 = omega_in.y;
    let v_in2 = v_base_in.z;
    let v_in5 = omega_in.z;
    let q_in7 = ((row6 - 0.059431523) / 0.5167959);
    let v_in6 = ((row18 - 0.0) / 0.05);
    let q_in8 = ((row7 - (-0.53586495)) / 0.84388185);
    let v_in7 = ((row19 - 0.0) / 0.05);
    let q_in9 = ((row8 - 0.0) / 0.8);
    let v_in8 = ((row20 - 0.0) / 0.05);
    let q_in10 = ((row9 - (-0.8239437)) / 0.70422536);
    let v_in9 = ((row21 - 0.0) / 0.05);
    let q_in11 = ((row10 - 0.30232558) / 1.1627907);
    let v_in10 = ((row22 - 0.0) / 0.05);
    let q_in12 = ((row11 - 0.0) / 1.4492754);
    let v_in11 = ((row23 - 0.0) / 0.05);
    let q_in13 = ((row12 - 0.059431523) / 0.5167959);
    let v_in12 = ((row24 - 0.0) / 0.05);
    let q_in14 = ((row13 - 0.53586495) / 0.84388185);
    let v_in13 = ((row25 - 0.0) / 0.05);
    let q_in15 = ((row14 - 0.0) / 0.8);
    let v_in14 = ((row26 - 0.0) / 0.05);
    let q_in16 = ((row15 - (-0.8239437)) / 0.70422536);
    let v_in15 = ((row27 - 0.0) / 0.05);
    let q_in17 = ((row16 - 0.30232558) / 1.1627907);
    let v_in16 = ((row28 - 0.0) / 0.05);
    let q_in18 = ((row17 - 0.0) / 1.4492754);
    let v_in17 = ((row29 - 0.0) / 0.05);
    let command_in = vec3<f32>(((row30 - 0.0) / 1.0), ((row31 - 0.0) / 1.0), ((row32 - 0.0) / 1.0));
    let phase_in = ((row55 - (-1.0)) / 2.0);
    let frequency_in = ((row56 - (-3.0)) / 2.0);
    let action0 = action_in[base_action + 0u];
    let action1 = action_in[base_action + 1u];
    let action2 = action_in[base_action + 2u];
    let action3 = action_in[base_action + 3u];
    let action4 = action_in[base_action + 4u];
    let action5 = action_in[base_action + 5u];
    let action6 = action_in[base_action + 6u];
    let action7 = action_in[base_action + 7u];
    let action8 = action_in[base_action + 8u];
    let action9 = action_in[base_action + 9u];
    let action10 = action_in[base_action + 10u];
    let action11 = action_in[base_action + 11u];
    let force0 = force_in[base_force + 0u];
    let force1 = force_in[base_force + 1u];
    let force2 = force_in[base_force + 2u];
    let force3 = force_in[base_force + 3u];
    let force4 = force_in[base_force + 4u];
    let force5 = force_in[base_force + 5u];
    let force6 = force_in[base_force + 6u];
    let force7 = force_in[base_force + 7u];
    let force8 = force_in[base_force + 8u];
    let force9 = force_in[base_force + 9u];
    let force10 = force_in[base_force + 10u];
    let force11 = force_in[base_force + 11u];
    let force12 = force_in[base_force + 12u];
    let force13 = force_in[base_force + 13u];
    let force14 = force_in[base_force + 14u];
    let force15 = force_in[base_force + 15u];
    let force16 = force_in[base_force + 16u];
    let force17 = force_in[base_force + 17u];
    var q0 = q_in0;
    var q1 = q_in1;
    var q2 = q_in2;
    var q3 = q_in3;
    var q4 = q_in4;
    var q5 = q_in5;
    var q6 = q_in6;
    var q7 = q_in7;
    var q8 = q_in8;
    var q9 = q_in9;
    var q10 = q_in10;
    var q11 = q_in11;
    var q12 = q_in12;
    var q13 = q_in13;
    var q14 = q_in14;
    var q15 = q_in15;
    var q16 = q_in16;
    var q17 = q_in17;
    var q18 = q_in18;
    var v0 = v_in0;
    var v1 = v_in1;
    var v2 = v_in2;
    var v3 = v_in3;
    var v4 = v_in4;
    var v5 = v_in5;
    var v6 = v_in6;
    var v7 = v_in7;
    var v8 = v_in8;
    var v9 = v_in9;
    var v10 = v_in10;
    var v11 = v_in11;
    var v12 = v_in12;
    var v13 = v_in13;
    var v14 = v_in14;
    var v15 = v_in15;
    var v16 = v_in16;
    var v17 = v_in17;
    let gravity = vec3<f32>(0.0, 0.0, (-9.81));
    let body0_mass = bodies[0].com.w;
    let body0_com = bodies[0].com.xyz;
    let body0_inertia = mat3x3<f32>(bodies[0].inertia0.xyz, bodies[0].inertia1.xyz, bodies[0].inertia2.xyz);
    let parent_from_joint0_rot = mat3x3<f32>(bodies[0].rot0.xyz, bodies[0].rot1.xyz, bodies[0].rot2.xyz);
    let parent_from_joint0_pos = bodies[0].pos.xyz;
    let joint0_axis = bodies[0].axis.xyz;
    let body1_mass = bodies[1].com.w;
    let body1_com = bodies[1].com.xyz;
    let body1_inertia = mat3x3<f32>(bodies[1].inertia0.xyz, bodies[1].inertia1.xyz, bodies[1].inertia2.xyz);
    let parent_from_joint1_rot = mat3x3<f32>(bodies[1].rot0.xyz, bodies[1].rot1.xyz, bodies[1].rot2.xyz);
    let parent_from_joint1_pos = bodies[1].pos.xyz;
    let joint1_axis = bodies[1].axis.xyz;
    let body2_mass = bodies[2].com.w;
    let body2_com = bodies[2].com.xyz;
    let body2_inertia = mat3x3<f32>(bodies[2].inertia0.xyz, bodies[2].inertia1.xyz, bodies[2].inertia2.xyz);
    let parent_from_joint2_rot = mat3x3<f32>(bodies[2].rot0.xyz, bodies[2].rot1.xyz, bodies[2].rot2.xyz);
    let parent_from_joint2_pos = bodies[2].pos.xyz;
    let joint2_axis = bodies[2].axis.xyz;
    let body3_mass = bodies[3].com.w;
    let body3_com = bodies[3].com.xyz;
    let body3_inertia = mat3x3<f32>(bodies[3].inertia0.xyz, bodies[3].inertia1.xyz, bodies[3].inertia2.xyz);
    let parent_from_joint3_rot = mat3x3<f32>(bodies[3].rot0.xyz, bodies[3].rot1.xyz, bodies[3].rot2.xyz);
    let parent_from_joint3_pos = bodies[3].pos.xyz;
    let joint3_axis = bodies[3].axis.xyz;
    let body4_mass = bodies[4].com.w;
    let body4_com = bodies[4].com.xyz;
    let body4_inertia = mat3x3<f32>(bodies[4].inertia0.xyz, bodies[4].inertia1.xyz, bodies[4].inertia2.xyz);
    let parent_from_joint4_rot = mat3x3<f32>(bodies[4].rot0.xyz, bodies[4].rot1.xyz, bodies[4].rot2.xyz);
    let parent_from_joint4_pos = bodies[4].pos.xyz;
    let joint4_axis = bodies[4].axis.xyz;
    let body5_mass = bodies[5].com.w;
    let body5_com = bodies[5].com.xyz;
    let body5_inertia = mat3x3<f32>(bodies[5].inertia0.xyz, bodies[5].inertia1.xyz, bodies[5].inertia2.xyz);
    let parent_from_joint5_rot = mat3x3<f32>(bodies[5].rot0.xyz, bodies[5].rot1.xyz, bodies[5].rot2.xyz);
    let parent_from_joint5_pos = bodies[5].pos.xyz;
    let joint5_axis = bodies[5].axis.xyz;
    let body6_mass = bodies[6].com.w;
    let body6_com = bodies[6].com.xyz;
    let body6_inertia = mat3x3<f32>(bodies[6].inertia0.xyz, bodies[6].inertia1.xyz, bodies[6].inertia2.xyz);
    let parent_from_joint6_rot = mat3x3<f32>(bodies[6].rot0.xyz, bodies[6].rot1.xyz, bodies[6].rot2.xyz);
    let parent_from_joint6_pos = bodies[6].pos.xyz;
    let joint6_axis = bodies[6].axis.xyz;
    let body7_mass = bodies[7].com.w;
    let body7_com = bodies[7].com.xyz;
    let body7_inertia = mat3x3<f32>(bodies[7].inertia0.xyz, bodies[7].inertia1.xyz, bodies[7].inertia2.xyz);
    let parent_from_joint7_rot = mat3x3<f32>(bodies[7].rot0.xyz, bodies[7].rot1.xyz, bodies[7].rot2.xyz);
    let parent_from_joint7_pos = bodies[7].pos.xyz;
    let joint7_axis = bodies[7].axis.xyz;
    let body8_mass = bodies[8].com.w;
    let body8_com = bodies[8].com.xyz;
    let body8_inertia = mat3x3<f32>(bodies[8].inertia0.xyz, bodies[8].inertia1.xyz, bodies[8].inertia2.xyz);
    let parent_from_joint8_rot = mat3x3<f32>(bodies[8].rot0.xyz, bodies[8].rot1.xyz, bodies[8].rot2.xyz);
    let parent_from_joint8_pos = bodies[8].pos.xyz;
    let joint8_axis = bodies[8].axis.xyz;
    let body9_mass = bodies[9].com.w;
    let body9_com = bodies[9].com.xyz;
    let body9_inertia = mat3x3<f32>(bodies[9].inertia0.xyz, bodies[9].inertia1.xyz, bodies[9].inertia2.xyz);
    let parent_from_joint9_rot = mat3x3<f32>(bodies[9].rot0.xyz, bodies[9].rot1.xyz, bodies[9].rot2.xyz);
    let parent_from_joint9_pos = bodies[9].pos.xyz;
    let joint9_axis = bodies[9].axis.xyz;
    let body10_mass = bodies[10].com.w;
    let body10_com = bodies[10].com.xyz;
    let body10_inertia = mat3x3<f32>(bodies[10].inertia0.xyz, bodies[10].inertia1.xyz, bodies[10].inertia2.xyz);
    let parent_from_joint10_rot = mat3x3<f32>(bodies[10].rot0.xyz, bodies[10].rot1.xyz, bodies[10].rot2.xyz);
    let parent_from_joint10_pos = bodies[10].pos.xyz;
    let joint10_axis = bodies[10].axis.xyz;
    let body11_mass = bodies[11].com.w;
    let body11_com = bodies[11].com.xyz;
    let body11_inertia = mat3x3<f32>(bodies[11].inertia0.xyz, bodies[11].inertia1.xyz, bodies[11].inertia2.xyz);
    let parent_from_joint11_rot = mat3x3<f32>(bodies[11].rot0.xyz, bodies[11].rot1.xyz, bodies[11].rot2.xyz);
    let parent_from_joint11_pos = bodies[11].pos.xyz;
    let joint11_axis = bodies[11].axis.xyz;
    let body12_mass = bodies[12].com.w;
    let body12_com = bodies[12].com.xyz;
    let body12_inertia = mat3x3<f32>(bodies[12].inertia0.xyz, bodies[12].inertia1.xyz, bodies[12].inertia2.xyz);
    let parent_from_joint12_rot = mat3x3<f32>(bodies[12].rot0.xyz, bodies[12].rot1.xyz, bodies[12].rot2.xyz);
    let parent_from_joint12_pos = bodies[12].pos.xyz;
    let joint12_axis = bodies[12].axis.xyz;
    // ---- forward kinematics ----
    // body 0: free joint on the world
    let parent_from_body0_rot = quat_to_mat(vec4<f32>(q3, q4, q5, q6));
    let parent_from_body0_pos = vec3<f32>(q0, q1, q2);
    let body0_from_parent_rot = transpose(parent_from_body0_rot);
    let world_from_body0_rot = parent_from_body0_rot;
    let world_from_body0_pos = parent_from_body0_pos;
    let body0_vel_ang = vec3<f32>(v3, v4, v5);
    let body0_vel_lin = body0_from_parent_rot * vec3<f32>(v0, v1, v2);
    // body 1: revolute joint on body 0
    let parent_from_body1_rot = parent_from_joint1_rot * axis_angle_mat(joint1_axis, q7);
    let parent_from_body1_pos = parent_from_joint1_pos;
    let body1_from_parent_rot = transpose(parent_from_body1_rot);
    let world_from_body1_rot = world_from_body0_rot * parent_from_body1_rot;
    let world_from_body1_pos = world_from_body0_pos + world_from_body0_rot * parent_from_body1_pos;
    let body1_vel_ang = body1_from_parent_rot * body0_vel_ang + joint1_axis * v6;
    let body1_vel_lin = body1_from_parent_rot * (body0_vel_lin - cross(parent_from_body1_pos, body0_vel_ang)) + vec3<f32>(0.0);
    // body 2: revolute joint on body 1
    let parent_from_body2_rot = parent_from_joint2_rot * axis_angle_mat(joint2_axis, q8);
    let parent_from_body2_pos = parent_from_joint2_pos;
    let body2_from_parent_rot = transpose(parent_from_body2_rot);
    let world_from_body2_rot = world_from_body1_rot * parent_from_body2_rot;
    let world_from_body2_pos = world_from_body1_pos + world_from_body1_rot * parent_from_body2_pos;
    let body2_vel_ang = body2_from_parent_rot * body1_vel_ang + joint2_axis * v7;
    let body2_vel_lin = body2_from_parent_rot * (body1_vel_lin - cross(parent_from_body2_pos, body1_vel_ang)) + vec3<f32>(0.0);
    // body 3: revolute joint on body 2
    let parent_from_body3_rot = parent_from_joint3_rot * axis_angle_mat(joint3_axis, q9);
    let parent_from_body3_pos = parent_from_joint3_pos;
    let body3_from_parent_rot = transpose(parent_from_body3_rot);
    let world_from_body3_rot = world_from_body2_rot * parent_from_body3_rot;
    let world_from_body3_pos = world_from_body2_pos + world_from_body2_rot * parent_from_body3_pos;
    let body3_vel_ang = body3_from_parent_rot * body2_vel_ang + joint3_axis * v8;
    let body3_vel_lin = body3_from_parent_rot * (body2_vel_lin - cross(parent_from_body3_pos, body2_vel_ang)) + vec3<f32>(0.0);
    // body 4: revolute joint on body 3
    let parent_from_body4_rot = parent_from_joint4_rot * axis_angle_mat(joint4_axis, q10);
    let parent_from_body4_pos = parent_from_joint4_pos;
    let body4_from_parent_rot = transpose(parent_from_body4_rot);
    let world_from_body4_rot = world_from_body3_rot * parent_from_body4_rot;
    let world_from_body4_pos = world_from_body3_pos + world_from_body3_rot * parent_from_body4_pos;
    let body4_vel_ang = body4_from_parent_rot * body3_vel_ang + joint4_axis * v9;
    let body4_vel_lin = body4_from_parent_rot * (body3_vel_lin - cross(parent_from_body4_pos, body3_vel_ang)) + vec3<f32>(0.0);
    // body 5: revolute joint on body 4
    let parent_from_body5_rot = parent_from_joint5_rot * axis_angle_mat(joint5_axis, q11);
    let parent_from_body5_pos = parent_from_joint5_pos;
    let body5_from_parent_rot = transpose(parent_from_body5_rot);
    let world_from_body5_rot = world_from_body4_rot * parent_from_body5_rot;
    let world_from_body5_pos = world_from_body4_pos + world_from_body4_rot * parent_from_body5_pos;
    let body5_vel_ang = body5_from_parent_rot * body4_vel_ang + joint5_axis * v10;
    let body5_vel_lin = body5_from_parent_rot * (body4_vel_lin - cross(parent_from_body5_pos, body4_vel_ang)) + vec3<f32>(0.0);
    // body 6: revolute joint on body 5
    let parent_from_body6_rot = parent_from_joint6_rot * axis_angle_mat(joint6_axis, q12);
    let parent_from_body6_pos = parent_from_joint6_pos;
    let body6_from_parent_rot = transpose(parent_from_body6_rot);
    let world_from_body6_rot = world_from_body5_rot * parent_from_body6_rot;
    let world_from_body6_pos = world_from_body5_pos + world_from_body5_rot * parent_from_body6_pos;
    let body6_vel_ang = body6_from_parent_rot * body5_vel_ang + joint6_axis * v11;
    let body6_vel_lin = body6_from_parent_rot * (body5_vel_lin - cross(parent_from_body6_pos, body5_vel_ang)) + vec3<f32>(0.0);
    // body 7: revolute joint on body 0
    let parent_from_body7_rot = parent_from_joint7_rot * axis_angle_mat(joint7_axis, q13);
    let parent_from_body7_pos = parent_from_joint7_pos;
    let body7_from_parent_rot = transpose(parent_from_body7_rot);
    let world_from_body7_rot = world_from_body0_rot * parent_from_body7_rot;
    let world_from_body7_pos = world_from_body0_pos + world_from_body0_rot * parent_from_body7_pos;
    let body7_vel_ang = body7_from_parent_rot * body0_vel_ang + joint7_axis * v12;
    let body7_vel_lin = body7_from_parent_rot * (body0_vel_lin - cross(parent_from_body7_pos, body0_vel_ang)) + vec3<f32>(0.0);
    // body 8: revolute joint on body 7
    let parent_from_body8_rot = parent_from_joint8_rot * axis_angle_mat(joint8_axis, q14);
    let parent_from_body8_pos = parent_from_joint8_pos;
    let body8_from_parent_rot = transpose(parent_from_body8_rot);
    let world_from_body8_rot = world_from_body7_rot * parent_from_body8_rot;
    let world_from_body8_pos = world_from_body7_pos + world_from_body7_rot * parent_from_body8_pos;
    let body8_vel_ang = body8_from_parent_rot * body7_vel_ang + joint8_axis * v13;
    let body8_vel_lin = body8_from_parent_rot * (body7_vel_lin - cross(parent_from_body8_pos, body7_vel_ang)) + vec3<f32>(0.0);
    // body 9: revolute joint on body 8
    let parent_from_body9_rot = parent_from_joint9_rot * axis_angle_mat(joint9_axis, q15);
    let parent_from_body9_pos = parent_from_joint9_pos;
    let body9_from_parent_rot = transpose(parent_from_body9_rot);
    let world_from_body9_rot = world_from_body8_rot * parent_from_body9_rot;
    let world_from_body9_pos = world_from_body8_pos + world_from_body8_rot * parent_from_body9_pos;
    let body9_vel_ang = body9_from_parent_rot * body8_vel_ang + joint9_axis * v14;
    let body9_vel_lin = body9_from_parent_rot * (body8_vel_lin - cross(parent_from_body9_pos, body8_vel_ang)) + vec3<f32>(0.0);
    // body 10: revolute joint on body 9
    let parent_from_body10_rot = parent_from_joint10_rot * axis_angle_mat(joint10_axis, q16);
    let parent_from_body10_pos = parent_from_joint10_pos;
    let body10_from_parent_rot = transpose(parent_from_body10_rot);
    let world_from_body10_rot = world_from_body9_rot * parent_from_body10_rot;
    let world_from_body10_pos = world_from_body9_pos + world_from_body9_rot * parent_from_body10_pos;
    let body10_vel_ang = body10_from_parent_rot * body9_vel_ang + joint10_axis * v15;
    let body10_vel_lin = body10_from_parent_rot * (body9_vel_lin - cross(parent_from_body10_pos, body9_vel_ang)) + vec3<f32>(0.0);
    // body 11: revolute joint on body 10
    let parent_from_body11_rot = parent_from_joint11_rot * axis_angle_mat(joint11_axis, q17);
    let parent_from_body11_pos = parent_from_joint11_pos;
    let body11_from_parent_rot = transpose(parent_from_body11_rot);
    let world_from_body11_rot = world_from_body10_rot * parent_from_body11_rot;
    let world_from_body11_pos = world_from_body10_pos + world_from_body10_rot * parent_from_body11_pos;
    let body11_vel_ang = body11_from_parent_rot * body10_vel_ang + joint11_axis * v16;
    let body11_vel_lin = body11_from_parent_rot * (body10_vel_lin - cross(parent_from_body11_pos, body10_vel_ang)) + vec3<f32>(0.0);
    // body 12: revolute joint on body 11
    let parent_from_body12_rot = parent_from_joint12_rot * axis_angle_mat(joint12_axis, q18);
    let parent_from_body12_pos = parent_from_joint12_pos;
    let body12_from_parent_rot = transpose(parent_from_body12_rot);
    let world_from_body12_rot = world_from_body11_rot * parent_from_body12_rot;
    let world_from_body12_pos = world_from_body11_pos + world_from_body11_rot * parent_from_body12_pos;
    let body12_vel_ang = body12_from_parent_rot * body11_vel_ang + joint12_axis * v17;
    let body12_vel_lin = body12_from_parent_rot * (body11_vel_lin - cross(parent_from_body12_pos, body11_vel_ang)) + vec3<f32>(0.0);
    // ---- bias force (RNEA): forward pass ----
    // body 0
    let body0_acc_ang = body0_from_parent_rot * vec3<f32>(0.0);
    let body0_acc_lin = body0_from_parent_rot * (-gravity - cross(parent_from_body0_pos, vec3<f32>(0.0))) - cross(body0_vel_ang, body0_from_parent_rot * vec3<f32>(v0, v1, v2));
    let body0_momentum_ang = inertia_mul_ang(body0_mass, body0_com, body0_inertia, body0_vel_ang, body0_vel_lin);
    let body0_momentum_lin = inertia_mul_lin(body0_mass, body0_com, body0_vel_ang, body0_vel_lin);
    var body0_force_ang = inertia_mul_ang(body0_mass, body0_com, body0_inertia, body0_acc_ang, body0_acc_lin) + cross(body0_vel_ang, body0_momentum_ang) + cross(body0_vel_lin, body0_momentum_lin);
    var body0_force_lin = inertia_mul_lin(body0_mass, body0_com, body0_acc_ang, body0_acc_lin) + cross(body0_vel_ang, body0_momentum_lin);
    // body 1
    let body1_acc_ang = body1_from_parent_rot * body0_acc_ang + cross(body1_vel_ang, joint1_axis * v6);
    let body1_acc_lin = body1_from_parent_rot * (body0_acc_lin - cross(parent_from_body1_pos, body0_acc_ang)) + cross(body1_vel_lin, joint1_axis * v6);
    let body1_momentum_ang = inertia_mul_ang(body1_mass, body1_com, body1_inertia, body1_vel_ang, body1_vel_lin);
    let body1_momentum_lin = inertia_mul_lin(body1_mass, body1_com, body1_vel_ang, body1_vel_lin);
    var body1_force_ang = inertia_mul_ang(body1_mass, body1_com, body1_inertia, body1_acc_ang, body1_acc_lin) + cross(body1_vel_ang, body1_momentum_ang) + cross(body1_vel_lin, body1_momentum_lin);
    var body1_force_lin = inertia_mul_lin(body1_mass, body1_com, body1_acc_ang, body1_acc_lin) + cross(body1_vel_ang, body1_momentum_lin);
    // body 2
    let body2_acc_ang = body2_from_parent_rot * body1_acc_ang + cross(body2_vel_ang, joint2_axis * v7);
    let body2_acc_lin = body2_from_parent_rot * (body1_acc_lin - cross(parent_from_body2_pos, body1_acc_ang)) + cross(body2_vel_lin, joint2_axis * v7);
    let body2_momentum_ang = inertia_mul_ang(body2_mass, body2_com, body2_inertia, body2_vel_ang, body2_vel_lin);
    let body2_momentum_lin = inertia_mul_lin(body2_mass, body2_com, body2_vel_ang, body2_vel_lin);
    var body2_force_ang = inertia_mul_ang(body2_mass, body2_com, body2_inertia, body2_acc_ang, body2_acc_lin) + cross(body2_vel_ang, body2_momentum_ang) + cross(body2_vel_lin, body2_momentum_lin);
    var body2_force_lin = inertia_mul_lin(body2_mass, body2_com, body2_acc_ang, body2_acc_lin) + cross(body2_vel_ang, body2_momentum_lin);
    // body 3
    let body3_acc_ang = body3_from_parent_rot * body2_acc_ang + cross(body3_vel_ang, joint3_axis * v8);
    let body3_acc_lin = body3_from_parent_rot * (body2_acc_lin - cross(parent_from_body3_pos, body2_acc_ang)) + cross(body3_vel_lin, joint3_axis * v8);
    let body3_momentum_ang = inertia_mul_ang(body3_mass, body3_com, body3_inertia, body3_vel_ang, body3_vel_lin);
    let body3_momentum_lin = inertia_mul_lin(body3_mass, body3_com, body3_vel_ang, body3_vel_lin);
    var body3_force_ang = inertia_mul_ang(body3_mass, body3_com, body3_inertia, body3_acc_ang, body3_acc_lin) + cross(body3_vel_ang, body3_momentum_ang) + cross(body3_vel_lin, body3_momentum_lin);
    var body3_force_lin = inertia_mul_lin(body3_mass, body3_com, body3_acc_ang, body3_acc_lin) + cross(body3_vel_ang, body3_momentum_lin);
    // body 4
    let body4_acc_ang = body4_from_parent_rot * body3_acc_ang + cross(body4_vel_ang, joint4_axis * v9);
    let body4_acc_lin = body4_from_parent_rot * (body3_acc_lin - cross(parent_from_body4_pos, body3_acc_ang)) + cross(body4_vel_lin, joint4_axis * v9);
    let body4_momentum_ang = inertia_mul_ang(body4_mass, body4_com, body4_inertia, body4_vel_ang, body4_vel_lin);
    let body4_momentum_lin = inertia_mul_lin(body4_mass, body4_com, body4_vel_ang, body4_vel_lin);
    var body4_force_ang = inertia_mul_ang(body4_mass, body4_com, body4_inertia, body4_acc_ang, body4_acc_lin) + cross(body4_vel_ang, body4_momentum_ang) + cross(body4_vel_lin, body4_momentum_lin);
    var body4_force_lin = inertia_mul_lin(body4_mass, body4_com, body4_acc_ang, body4_acc_lin) + cross(body4_vel_ang, body4_momentum_lin);
    // body 5
    let body5_acc_ang = body5_from_parent_rot * body4_acc_ang + cross(body5_vel_ang, joint5_axis * v10);
    let body5_acc_lin = body5_from_parent_rot * (body4_acc_lin - cross(parent_from_body5_pos, body4_acc_ang)) + cross(body5_vel_lin, joint5_axis * v10);
    let body5_momentum_ang = inertia_mul_ang(body5_mass, body5_com, body5_inertia, body5_vel_ang, body5_vel_lin);
    let body5_momentum_lin = inertia_mul_lin(body5_mass, body5_com, body5_vel_ang, body5_vel_lin);
    var body5_force_ang = inertia_mul_ang(body5_mass, body5_com, body5_inertia, body5_acc_ang, body5_acc_lin) + cross(body5_vel_ang, body5_momentum_ang) + cross(body5_vel_lin, body5_momentum_lin);
    var body5_force_lin = inertia_mul_lin(body5_mass, body5_com, body5_acc_ang, body5_acc_lin) + cross(body5_vel_ang, body5_momentum_lin);
    // body 6
    let body6_acc_ang = body6_from_parent_rot * body5_acc_ang + cross(body6_vel_ang, joint6_axis * v11);
    let body6_acc_lin = body6_from_parent_rot * (body5_acc_lin - cross(parent_from_body6_pos, body5_acc_ang)) + cross(body6_vel_lin, joint6_axis * v11);
    let body6_momentum_ang = inertia_mul_ang(body6_mass, body6_com, body6_inertia, body6_vel_ang, body6_vel_lin);
    let body6_momentum_lin = inertia_mul_lin(body6_mass, body6_com, body6_vel_ang, body6_vel_lin);
    var body6_force_ang = inertia_mul_ang(body6_mass, body6_com, body6_inertia, body6_acc_ang, body6_acc_lin) + cross(body6_vel_ang, body6_momentum_ang) + cross(body6_vel_lin, body6_momentum_lin);
    var body6_force_lin = inertia_mul_lin(body6_mass, body6_com, body6_acc_ang, body6_acc_lin) + cross(body6_vel_ang, body6_momentum_lin);
    // body 7
    let body7_acc_ang = body7_from_parent_rot * body0_acc_ang + cross(body7_vel_ang, joint7_axis * v12);
    let body7_acc_lin = body7_from_parent_rot * (body0_acc_lin - cross(parent_from_body7_pos, body0_acc_ang)) + cross(body7_vel_lin, joint7_axis * v12);
    let body7_momentum_ang = inertia_mul_ang(body7_mass, body7_com, body7_inertia, body7_vel_ang, body7_vel_lin);
    let body7_momentum_lin = inertia_mul_lin(body7_mass, body7_com, body7_vel_ang, body7_vel_lin);
    var body7_force_ang = inertia_mul_ang(body7_mass, body7_com, body7_inertia, body7_acc_ang, body7_acc_lin) + cross(body7_vel_ang, body7_momentum_ang) + cross(body7_vel_lin, body7_momentum_lin);
    var body7_force_lin = inertia_mul_lin(body7_mass, body7_com, body7_acc_ang, body7_acc_lin) + cross(body7_vel_ang, body7_momentum_lin);
    // body 8
    let body8_acc_ang = body8_from_parent_rot * body7_acc_ang + cross(body8_vel_ang, joint8_axis * v13);
    let body8_acc_lin = body8_from_parent_rot * (body7_acc_lin - cross(parent_from_body8_pos, body7_acc_ang)) + cross(body8_vel_lin, joint8_axis * v13);
    let body8_momentum_ang = inertia_mul_ang(body8_mass, body8_com, body8_inertia, body8_vel_ang, body8_vel_lin);
    let body8_momentum_lin = inertia_mul_lin(body8_mass, body8_com, body8_vel_ang, body8_vel_lin);
    var body8_force_ang = inertia_mul_ang(body8_mass, body8_com, body8_inertia, body8_acc_ang, body8_acc_lin) + cross(body8_vel_ang, body8_momentum_ang) + cross(body8_vel_lin, body8_momentum_lin);
    var body8_force_lin = inertia_mul_lin(body8_mass, body8_com, body8_acc_ang, body8_acc_lin) + cross(body8_vel_ang, body8_momentum_lin);
    // body 9
    let body9_acc_ang = body9_from_parent_rot * body8_acc_ang + cross(body9_vel_ang, joint9_axis * v14);
    let body9_acc_lin = body9_from_parent_rot * (body8_acc_lin - cross(parent_from_body9_pos, body8_acc_ang)) + cross(body9_vel_lin, joint9_axis * v14);
    let body9_momentum_ang = inertia_mul_ang(body9_mass, body9_com, body9_inertia, body9_vel_ang, body9_vel_lin);
    let body9_momentum_lin = inertia_mul_lin(body9_mass, body9_com, body9_vel_ang, body9_vel_lin);
    var body9_force_ang = inertia_mul_ang(body9_mass, body9_com, body9_inertia, body9_acc_ang, body9_acc_lin) + cross(body9_vel_ang, body9_momentum_ang) + cross(body9_vel_lin, body9_momentum_lin);
    var body9_force_lin = inertia_mul_lin(body9_mass, body9_com, body9_acc_ang, body9_acc_lin) + cross(body9_vel_ang, body9_momentum_lin);
    // body 10
    let body10_acc_ang = body10_from_parent_rot * body9_acc_ang + cross(body10_vel_ang, joint10_axis * v15);
    let body10_acc_lin = body10_from_parent_rot * (body9_acc_lin - cross(parent_from_body10_pos, body9_acc_ang)) + cross(body10_vel_lin, joint10_axis * v15);
    let body10_momentum_ang = inertia_mul_ang(body10_mass, body10_com, body10_inertia, body10_vel_ang, body10_vel_lin);
    let body10_momentum_lin = inertia_mul_lin(body10_mass, body10_com, body10_vel_ang, body10_vel_lin);
    var body10_force_ang = inertia_mul_ang(body10_mass, body10_com, body10_inertia, body10_acc_ang, body10_acc_lin) + cross(body10_vel_ang, body10_momentum_ang) + cross(body10_vel_lin, body10_momentum_lin);
    var body10_force_lin = inertia_mul_lin(body10_mass, body10_com, body10_acc_ang, body10_acc_lin) + cross(body10_vel_ang, body10_momentum_lin);
    // body 11
    let body11_acc_ang = body11_from_parent_rot * body10_acc_ang + cross(body11_vel_ang, joint11_axis * v16);
    let body11_acc_lin = body11_from_parent_rot * (body10_acc_lin - cross(parent_from_body11_pos, body10_acc_ang)) + cross(body11_vel_lin, joint11_axis * v16);
    let body11_momentum_ang = inertia_mul_ang(body11_mass, body11_com, body11_inertia, body11_vel_ang, body11_vel_lin);
    let body11_momentum_lin = inertia_mul_lin(body11_mass, body11_com, body11_vel_ang, body11_vel_lin);
    var body11_force_ang = inertia_mul_ang(body11_mass, body11_com, body11_inertia, body11_acc_ang, body11_acc_lin) + cross(body11_vel_ang, body11_momentum_ang) + cross(body11_vel_lin, body11_momentum_lin);
    var body11_force_lin = inertia_mul_lin(body11_mass, body11_com, body11_acc_ang, body11_acc_lin) + cross(body11_vel_ang, body11_momentum_lin);
    // body 12
    let body12_acc_ang = body12_from_parent_rot * body11_acc_ang + cross(body12_vel_ang, joint12_axis * v17);
    let body12_acc_lin = body12_from_parent_rot * (body11_acc_lin - cross(parent_from_body12_pos, body11_acc_ang)) + cross(body12_vel_lin, joint12_axis * v17);
    let body12_momentum_ang = inertia_mul_ang(body12_mass, body12_com, body12_inertia, body12_vel_ang, body12_vel_lin);
    let body12_momentum_lin = inertia_mul_lin(body12_mass, body12_com, body12_vel_ang, body12_vel_lin);
    var body12_force_ang = inertia_mul_ang(body12_mass, body12_com, body12_inertia, body12_acc_ang, body12_acc_lin) + cross(body12_vel_ang, body12_momentum_ang) + cross(body12_vel_lin, body12_momentum_lin);
    var body12_force_lin = inertia_mul_lin(body12_mass, body12_com, body12_acc_ang, body12_acc_lin) + cross(body12_vel_ang, body12_momentum_lin);
    // ---- bias force (RNEA): backward pass ----
    // body 12
    let bias17 = dot(joint12_axis, body12_force_ang);
    {
        let parent_force_lin = parent_from_body12_rot * body12_force_lin;
        body11_force_lin += parent_force_lin;
        body11_force_ang += parent_from_body12_rot * body12_force_ang + cross(parent_from_body12_pos, parent_force_lin);
    }
    // body 11
    let bias16 = dot(joint11_axis, body11_force_ang);
    {
        let parent_force_lin = parent_from_body11_rot * body11_force_lin;
        body10_force_lin += parent_force_lin;
        body10_force_ang += parent_from_body11_rot * body11_force_ang + cross(parent_from_body11_pos, parent_force_lin);
    }
    // body 10
    let bias15 = dot(joint10_axis, body10_force_ang);
    {
        let parent_force_lin = parent_from_body10_rot * body10_force_lin;
        body9_force_lin += parent_force_lin;
        body9_force_ang += parent_from_body10_rot * body10_force_ang + cross(parent_from_body10_pos, parent_force_lin);
    }
    // body 9
    let bias14 = dot(joint9_axis, body9_force_ang);
    {
        let parent_force_lin = parent_from_body9_rot * body9_force_lin;
        body8_force_lin += parent_force_lin;
        body8_force_ang += parent_from_body9_rot * body9_force_ang + cross(parent_from_body9_pos, parent_force_lin);
    }
    // body 8
    let bias13 = dot(joint8_axis, body8_force_ang);
    {
        let parent_force_lin = parent_from_body8_rot * body8_force_lin;
        body7_force_lin += parent_force_lin;
        body7_force_ang += parent_from_body8_rot * body8_force_ang + cross(parent_from_body8_pos, parent_force_lin);
    }
    // body 7
    let bias12 = dot(joint7_axis, body7_force_ang);
    {
        let parent_force_lin = parent_from_body7_rot * body7_force_lin;
        body0_force_lin += parent_force_lin;
        body0_force_ang += parent_from_body7_rot * body7_force_ang + cross(parent_from_body7_pos, parent_force_lin);
    }
    // body 6
    let bias11 = dot(joint6_axis, body6_force_ang);
    {
        let parent_force_lin = parent_from_body6_rot * body6_force_lin;
        body5_force_lin += parent_force_lin;
        body5_force_ang += parent_from_body6_rot * body6_force_ang + cross(parent_from_body6_pos, parent_force_lin);
    }
    // body 5
    let bias10 = dot(joint5_axis, body5_force_ang);
    {
        let parent_force_lin = parent_from_body5_rot * body5_force_lin;
        body4_force_lin += parent_force_lin;
        body4_force_ang += parent_from_body5_rot * body5_force_ang + cross(parent_from_body5_pos, parent_force_lin);
    }
    // body 4
    let bias9 = dot(joint4_axis, body4_force_ang);
    {
        let parent_force_lin = parent_from_body4_rot * body4_force_lin;
        body3_force_lin += parent_force_lin;
        body3_force_ang += parent_from_body4_rot * body4_force_ang + cross(parent_from_body4_pos, parent_force_lin);
    }
    // body 3
    let bias8 = dot(joint3_axis, body3_force_ang);
    {
        let parent_force_lin = parent_from_body3_rot * body3_force_lin;
        body2_force_lin += parent_force_lin;
        body2_force_ang += parent_from_body3_rot * body3_force_ang + cross(parent_from_body3_pos, parent_force_lin);
    }
    // body 2
    let bias7 = dot(joint2_axis, body2_force_ang);
    {
        let parent_force_lin = parent_from_body2_rot * body2_force_lin;
        body1_force_lin += parent_force_lin;
        body1_force_ang += parent_from_body2_rot * body2_force_ang + cross(parent_from_body2_pos, parent_force_lin);
    }
    // body 1
    let bias6 = dot(joint1_axis, body1_force_ang);
    {
        let parent_force_lin = parent_from_body1_rot * body1_force_lin;
        body0_force_lin += parent_force_lin;
        body0_force_ang += parent_from_body1_rot * body1_force_ang + cross(parent_from_body1_pos, parent_force_lin);
    }
    // body 0
    let bias0 = (parent_from_body0_rot * body0_force_lin).x;
    let bias1 = (parent_from_body0_rot * body0_force_lin).y;
    let bias2 = (parent_from_body0_rot * body0_force_lin).z;
    let bias3 = body0_force_ang.x;
    let bias4 = body0_force_ang.y;
    let bias5 = body0_force_ang.z;
    // ---- mass matrix (CRBA): composite inertias ----
    var subtree0_mass = body0_mass;
    var subtree0_com = body0_com;
    var subtree0_inertia = body0_inertia;
    var subtree1_mass = body1_mass;
    var subtree1_com = body1_com;
    var subtree1_inertia = body1_inertia;
    var subtree2_mass = body2_mass;
    var subtree2_com = body2_com;
    var subtree2_inertia = body2_inertia;
    var subtree3_mass = body3_mass;
    var subtree3_com = body3_com;
    var subtree3_inertia = body3_inertia;
    var subtree4_mass = body4_mass;
    var subtree4_com = body4_com;
    var subtree4_inertia = body4_inertia;
    var subtree5_mass = body5_mass;
    var subtree5_com = body5_com;
    var subtree5_inertia = body5_inertia;
    var subtree6_mass = body6_mass;
    var subtree6_com = body6_com;
    var subtree6_inertia = body6_inertia;
    var subtree7_mass = body7_mass;
    var subtree7_com = body7_com;
    var subtree7_inertia = body7_inertia;
    var subtree8_mass = body8_mass;
    var subtree8_com = body8_com;
    var subtree8_inertia = body8_inertia;
    var subtree9_mass = body9_mass;
    var subtree9_com = body9_com;
    var subtree9_inertia = body9_inertia;
    var subtree10_mass = body10_mass;
    var subtree10_com = body10_com;
    var subtree10_inertia = body10_inertia;
    var subtree11_mass = body11_mass;
    var subtree11_com = body11_com;
    var subtree11_inertia = body11_inertia;
    var subtree12_mass = body12_mass;
    var subtree12_com = body12_com;
    var subtree12_inertia = body12_inertia;
    // body 12 into body 11
    {
        let child_com = parent_from_body12_pos + parent_from_body12_rot * subtree12_com;
        let mass = subtree11_mass + subtree12_mass;
        let com = select(subtree11_com, (subtree11_com * subtree11_mass + child_com * subtree12_mass) / mass, mass > 0.0);
        subtree11_inertia = subtree11_inertia + parallel_axis(subtree11_com - com, subtree11_mass) + parent_from_body12_rot * subtree12_inertia * body12_from_parent_rot + parallel_axis(child_com - com, subtree12_mass);
        subtree11_mass = mass;
        subtree11_com = com;
    }
    // body 11 into body 10
    {
        let child_com = parent_from_body11_pos + parent_from_body11_rot * subtree11_com;
        let mass = subtree10_mass + subtree11_mass;
        let com = select(subtree10_com, (subtree10_com * subtree10_mass + child_com * subtree11_mass) / mass, mass > 0.0);
        subtree10_inertia = subtree10_inertia + parallel_axis(subtree10_com - com, subtree10_mass) + parent_from_body11_rot * subtree11_inertia * body11_from_parent_rot + parallel_axis(child_com - com, subtree11_mass);
        subtree10_mass = mass;
        subtree10_com = com;
    }
    // body 10 into body 9
    {
        let child_com = parent_from_body10_pos + parent_from_body10_rot * subtree10_com;
        let mass = subtree9_mass + subtree10_mass;
        let com = select(subtree9_com, (subtree9_com * subtree9_mass + child_com * subtree10_mass) / mass, mass > 0.0);
        subtree9_inertia = subtree9_inertia + parallel_axis(subtree9_com - com, subtree9_mass) + parent_from_body10_rot * subtree10_inertia * body10_from_parent_rot + parallel_axis(child_com - com, subtree10_mass);
        subtree9_mass = mass;
        subtree9_com = com;
    }
    // body 9 into body 8
    {
        let child_com = parent_from_body9_pos + parent_from_body9_rot * subtree9_com;
        let mass = subtree8_mass + subtree9_mass;
        let com = select(subtree8_com, (subtree8_com * subtree8_mass + child_com * subtree9_mass) / mass, mass > 0.0);
        subtree8_inertia = subtree8_inertia + parallel_axis(subtree8_com - com, subtree8_mass) + parent_from_body9_rot * subtree9_inertia * body9_from_parent_rot + parallel_axis(child_com - com, subtree9_mass);
        subtree8_mass = mass;
        subtree8_com = com;
    }
    // body 8 into body 7
    {
        let child_com = parent_from_body8_pos + parent_from_body8_rot * subtree8_com;
        let mass = subtree7_mass + subtree8_mass;
        let com = select(subtree7_com, (subtree7_com * subtree7_mass + child_com * subtree8_mass) / mass, mass > 0.0);
        subtree7_inertia = subtree7_inertia + parallel_axis(subtree7_com - com, subtree7_mass) + parent_from_body8_rot * subtree8_inertia * body8_from_parent_rot + parallel_axis(child_com - com, subtree8_mass);
        subtree7_mass = mass;
        subtree7_com = com;
    }
    // body 7 into body 0
    {
        let child_com = parent_from_body7_pos + parent_from_body7_rot * subtree7_com;
        let mass = subtree0_mass + subtree7_mass;
        let com = select(subtree0_com, (subtree0_com * subtree0_mass + child_com * subtree7_mass) / mass, mass > 0.0);
        subtree0_inertia = subtree0_inertia + parallel_axis(subtree0_com - com, subtree0_mass) + parent_from_body7_rot * subtree7_inertia * body7_from_parent_rot + parallel_axis(child_com - com, subtree7_mass);
        subtree0_mass = mass;
        subtree0_com = com;
    }
    // body 6 into body 5
    {
        let child_com = parent_from_body6_pos + parent_from_body6_rot * subtree6_com;
        let mass = subtree5_mass + subtree6_mass;
        let com = select(subtree5_com, (subtree5_com * subtree5_mass + child_com * subtree6_mass) / mass, mass > 0.0);
        subtree5_inertia = subtree5_inertia + parallel_axis(subtree5_com - com, subtree5_mass) + parent_from_body6_rot * subtree6_inertia * body6_from_parent_rot + parallel_axis(child_com - com, subtree6_mass);
        subtree5_mass = mass;
        subtree5_com = com;
    }
    // body 5 into body 4
    {
        let child_com = parent_from_body5_pos + parent_from_body5_rot * subtree5_com;
        let mass = subtree4_mass + subtree5_mass;
        let com = select(subtree4_com, (subtree4_com * subtree4_mass + child_com * subtree5_mass) / mass, mass > 0.0);
        subtree4_inertia = subtree4_inertia + parallel_axis(subtree4_com - com, subtree4_mass) + parent_from_body5_rot * subtree5_inertia * body5_from_parent_rot + parallel_axis(child_com - com, subtree5_mass);
        subtree4_mass = mass;
        subtree4_com = com;
    }
    // body 4 into body 3
    {
        let child_com = parent_from_body4_pos + parent_from_body4_rot * subtree4_com;
        let mass = subtree3_mass + subtree4_mass;
        let com = select(subtree3_com, (subtree3_com * subtree3_mass + child_com * subtree4_mass) / mass, mass > 0.0);
        subtree3_inertia = subtree3_inertia + parallel_axis(subtree3_com - com, subtree3_mass) + parent_from_body4_rot * subtree4_inertia * body4_from_parent_rot + parallel_axis(child_com - com, subtree4_mass);
        subtree3_mass = mass;
        subtree3_com = com;
    }
    // body 3 into body 2
    {
        let child_com = parent_from_body3_pos + parent_from_body3_rot * subtree3_com;
        let mass = subtree2_mass + subtree3_mass;
        let com = select(subtree2_com, (subtree2_com * subtree2_mass + child_com * subtree3_mass) / mass, mass > 0.0);
        subtree2_inertia = subtree2_inertia + parallel_axis(subtree2_com - com, subtree2_mass) + parent_from_body3_rot * subtree3_inertia * body3_from_parent_rot + parallel_axis(child_com - com, subtree3_mass);
        subtree2_mass = mass;
        subtree2_com = com;
    }
    // body 2 into body 1
    {
        let child_com = parent_from_body2_pos + parent_from_body2_rot * subtree2_com;
        let mass = subtree1_mass + subtree2_mass;
        let com = select(subtree1_com, (subtree1_com * subtree1_mass + child_com * subtree2_mass) / mass, mass > 0.0);
        subtree1_inertia = subtree1_inertia + parallel_axis(subtree1_com - com, subtree1_mass) + parent_from_body2_rot * subtree2_inertia * body2_from_parent_rot + parallel_axis(child_com - com, subtree2_mass);
        subtree1_mass = mass;
        subtree1_com = com;
    }
    // body 1 into body 0
    {
        let child_com = parent_from_body1_pos + parent_from_body1_rot * subtree1_com;
        let mass = subtree0_mass + subtree1_mass;
        let com = select(subtree0_com, (subtree0_com * subtree0_mass + child_com * subtree1_mass) / mass, mass > 0.0);
        subtree0_inertia = subtree0_inertia + parallel_axis(subtree0_com - com, subtree0_mass) + parent_from_body1_rot * subtree1_inertia * body1_from_parent_rot + parallel_axis(child_com - com, subtree1_mass);
        subtree0_mass = mass;
        subtree0_com = com;
    }
    // ---- mass matrix (CRBA): entries ----
    var mass_matrix0_0: f32;
    var mass_matrix1_1: f32;
    var mass_matrix1_0: f32;
    var mass_matrix2_2: f32;
    var mass_matrix2_1: f32;
    var mass_matrix2_0: f32;
    var mass_matrix3_3: f32;
    var mass_matrix3_2: f32;
    var mass_matrix3_1: f32;
    var mass_matrix3_0: f32;
    var mass_matrix4_4: f32;
    var mass_matrix4_3: f32;
    var mass_matrix4_2: f32;
    var mass_matrix4_1: f32;
    var mass_matrix4_0: f32;
    var mass_matrix5_5: f32;
    var mass_matrix5_4: f32;
    var mass_matrix5_3: f32;
    var mass_matrix5_2: f32;
    var mass_matrix5_1: f32;
    var mass_matrix5_0: f32;
    var mass_matrix6_6: f32;
    var mass_matrix6_5: f32;
    var mass_matrix6_4: f32;
    var mass_matrix6_3: f32;
    var mass_matrix6_2: f32;
    var mass_matrix6_1: f32;
    var mass_matrix6_0: f32;
    var mass_matrix7_7: f32;
    var mass_matrix7_6: f32;
    var mass_matrix7_5: f32;
    var mass_matrix7_4: f32;
    var mass_matrix7_3: f32;
    var mass_matrix7_2: f32;
    var mass_matrix7_1: f32;
    var mass_matrix7_0: f32;
    var mass_matrix8_8: f32;
    var mass_matrix8_7: f32;
    var mass_matrix8_6: f32;
    var mass_matrix8_5: f32;
    var mass_matrix8_4: f32;
    var mass_matrix8_3: f32;
    var mass_matrix8_2: f32;
    var mass_matrix8_1: f32;
    var mass_matrix8_0: f32;
    var mass_matrix9_9: f32;
    var mass_matrix9_8: f32;
    var mass_matrix9_7: f32;
    var mass_matrix9_6: f32;
    var mass_matrix9_5: f32;
    var mass_matrix9_4: f32;
    var mass_matrix9_3: f32;
    var mass_matrix9_2: f32;
    var mass_matrix9_1: f32;
    var mass_matrix9_0: f32;
    var mass_matrix10_10: f32;
    var mass_matrix10_9: f32;
    var mass_matrix10_8: f32;
    var mass_matrix10_7: f32;
    var mass_matrix10_6: f32;
    var mass_matrix10_5: f32;
    var mass_matrix10_4: f32;
    var mass_matrix10_3: f32;
    var mass_matrix10_2: f32;
    var mass_matrix10_1: f32;
    var mass_matrix10_0: f32;
    var mass_matrix11_11: f32;
    var mass_matrix11_10: f32;
    var mass_matrix11_9: f32;
    var mass_matrix11_8: f32;
    var mass_matrix11_7: f32;
    var mass_matrix11_6: f32;
    var mass_matrix11_5: f32;
    var mass_matrix11_4: f32;
    var mass_matrix11_3: f32;
    var mass_matrix11_2: f32;
    var mass_matrix11_1: f32;
    var mass_matrix11_0: f32;
    var mass_matrix12_12: f32;
    var mass_matrix12_5: f32;
    var mass_matrix12_4: f32;
    var mass_matrix12_3: f32;
    var mass_matrix12_2: f32;
    var mass_matrix12_1: f32;
    var mass_matrix12_0: f32;
    var mass_matrix13_13: f32;
    var mass_matrix13_12: f32;
    var mass_matrix13_5: f32;
    var mass_matrix13_4: f32;
    var mass_matrix13_3: f32;
    var mass_matrix13_2: f32;
    var mass_matrix13_1: f32;
    var mass_matrix13_0: f32;
    var mass_matrix14_14: f32;
    var mass_matrix14_13: f32;
    var mass_matrix14_12: f32;
    var mass_matrix14_5: f32;
    var mass_matrix14_4: f32;
    var mass_matrix14_3: f32;
    var mass_matrix14_2: f32;
    var mass_matrix14_1: f32;
    var mass_matrix14_0: f32;
    var mass_matrix15_15: f32;
    var mass_matrix15_14: f32;
    var mass_matrix15_13: f32;
    var mass_matrix15_12: f32;
    var mass_matrix15_5: f32;
    var mass_matrix15_4: f32;
    var mass_matrix15_3: f32;
    var mass_matrix15_2: f32;
    var mass_matrix15_1: f32;
    var mass_matrix15_0: f32;
    var mass_matrix16_16: f32;
    var mass_matrix16_15: f32;
    var mass_matrix16_14: f32;
    var mass_matrix16_13: f32;
    var mass_matrix16_12: f32;
    var mass_matrix16_5: f32;
    var mass_matrix16_4: f32;
    var mass_matrix16_3: f32;
    var mass_matrix16_2: f32;
    var mass_matrix16_1: f32;
    var mass_matrix16_0: f32;
    var mass_matrix17_17: f32;
    var mass_matrix17_16: f32;
    var mass_matrix17_15: f32;
    var mass_matrix17_14: f32;
    var mass_matrix17_13: f32;
    var mass_matrix17_12: f32;
    var mass_matrix17_5: f32;
    var mass_matrix17_4: f32;
    var mass_matrix17_3: f32;
    var mass_matrix17_2: f32;
    var mass_matrix17_1: f32;
    var mass_matrix17_0: f32;
    // column 0 (body 0)
    {
        var force_ang = inertia_mul_ang(subtree0_mass, subtree0_com, subtree0_inertia, vec3<f32>(0.0), vec3<f32>(parent_from_body0_rot[0][0], parent_from_body0_rot[1][0], parent_from_body0_rot[2][0]));
        var force_lin = inertia_mul_lin(subtree0_mass, subtree0_com, vec3<f32>(0.0), vec3<f32>(parent_from_body0_rot[0][0], parent_from_body0_rot[1][0], parent_from_body0_rot[2][0]));
        mass_matrix0_0 = (parent_from_body0_rot * force_lin).x;
    }
    // column 1 (body 0)
    {
        var force_ang = inertia_mul_ang(subtree0_mass, subtree0_com, subtree0_inertia, vec3<f32>(0.0), vec3<f32>(parent_from_body0_rot[0][1], parent_from_body0_rot[1][1], parent_from_body0_rot[2][1]));
        var force_lin = inertia_mul_lin(subtree0_mass, subtree0_com, vec3<f32>(0.0), vec3<f32>(parent_from_body0_rot[0][1], parent_from_body0_rot[1][1], parent_from_body0_rot[2][1]));
        mass_matrix1_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix1_1 = (parent_from_body0_rot * force_lin).y;
    }
    // column 2 (body 0)
    {
        var force_ang = inertia_mul_ang(subtree0_mass, subtree0_com, subtree0_inertia, vec3<f32>(0.0), vec3<f32>(parent_from_body0_rot[0][2], parent_from_body0_rot[1][2], parent_from_body0_rot[2][2]));
        var force_lin = inertia_mul_lin(subtree0_mass, subtree0_com, vec3<f32>(0.0), vec3<f32>(parent_from_body0_rot[0][2], parent_from_body0_rot[1][2], parent_from_body0_rot[2][2]));
        mass_matrix2_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix2_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix2_2 = (parent_from_body0_rot * force_lin).z;
    }
    // column 3 (body 0)
    {
        var force_ang = inertia_mul_ang(subtree0_mass, subtree0_com, subtree0_inertia, vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree0_mass, subtree0_com, vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0));
        mass_matrix3_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix3_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix3_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix3_3 = force_ang.x;
    }
    // column 4 (body 0)
    {
        var force_ang = inertia_mul_ang(subtree0_mass, subtree0_com, subtree0_inertia, vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree0_mass, subtree0_com, vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0));
        mass_matrix4_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix4_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix4_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix4_3 = force_ang.x;
        mass_matrix4_4 = force_ang.y;
    }
    // column 5 (body 0)
    {
        var force_ang = inertia_mul_ang(subtree0_mass, subtree0_com, subtree0_inertia, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree0_mass, subtree0_com, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0));
        mass_matrix5_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix5_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix5_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix5_3 = force_ang.x;
        mass_matrix5_4 = force_ang.y;
        mass_matrix5_5 = force_ang.z;
    }
    // column 6 (body 1)
    {
        var force_ang = inertia_mul_ang(subtree1_mass, subtree1_com, subtree1_inertia, joint1_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree1_mass, subtree1_com, joint1_axis, vec3<f32>(0.0));
        mass_matrix6_6 = dot(joint1_axis, force_ang);
        force_lin = parent_from_body1_rot * force_lin;
        force_ang = parent_from_body1_rot * force_ang + cross(parent_from_body1_pos, force_lin);
        mass_matrix6_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix6_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix6_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix6_3 = force_ang.x;
        mass_matrix6_4 = force_ang.y;
        mass_matrix6_5 = force_ang.z;
    }
    // column 7 (body 2)
    {
        var force_ang = inertia_mul_ang(subtree2_mass, subtree2_com, subtree2_inertia, joint2_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree2_mass, subtree2_com, joint2_axis, vec3<f32>(0.0));
        mass_matrix7_7 = dot(joint2_axis, force_ang);
        force_lin = parent_from_body2_rot * force_lin;
        force_ang = parent_from_body2_rot * force_ang + cross(parent_from_body2_pos, force_lin);
        mass_matrix7_6 = dot(joint1_axis, force_ang);
        force_lin = parent_from_body1_rot * force_lin;
        force_ang = parent_from_body1_rot * force_ang + cross(parent_from_body1_pos, force_lin);
        mass_matrix7_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix7_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix7_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix7_3 = force_ang.x;
        mass_matrix7_4 = force_ang.y;
        mass_matrix7_5 = force_ang.z;
    }
    // column 8 (body 3)
    {
        var force_ang = inertia_mul_ang(subtree3_mass, subtree3_com, subtree3_inertia, joint3_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree3_mass, subtree3_com, joint3_axis, vec3<f32>(0.0));
        mass_matrix8_8 = dot(joint3_axis, force_ang);
        force_lin = parent_from_body3_rot * force_lin;
        force_ang = parent_from_body3_rot * force_ang + cross(parent_from_body3_pos, force_lin);
        mass_matrix8_7 = dot(joint2_axis, force_ang);
        force_lin = parent_from_body2_rot * force_lin;
        force_ang = parent_from_body2_rot * force_ang + cross(parent_from_body2_pos, force_lin);
        mass_matrix8_6 = dot(joint1_axis, force_ang);
        force_lin = parent_from_body1_rot * force_lin;
        force_ang = parent_from_body1_rot * force_ang + cross(parent_from_body1_pos, force_lin);
        mass_matrix8_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix8_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix8_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix8_3 = force_ang.x;
        mass_matrix8_4 = force_ang.y;
        mass_matrix8_5 = force_ang.z;
    }
    // column 9 (body 4)
    {
        var force_ang = inertia_mul_ang(subtree4_mass, subtree4_com, subtree4_inertia, joint4_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree4_mass, subtree4_com, joint4_axis, vec3<f32>(0.0));
        mass_matrix9_9 = dot(joint4_axis, force_ang);
        force_lin = parent_from_body4_rot * force_lin;
        force_ang = parent_from_body4_rot * force_ang + cross(parent_from_body4_pos, force_lin);
        mass_matrix9_8 = dot(joint3_axis, force_ang);
        force_lin = parent_from_body3_rot * force_lin;
        force_ang = parent_from_body3_rot * force_ang + cross(parent_from_body3_pos, force_lin);
        mass_matrix9_7 = dot(joint2_axis, force_ang);
        force_lin = parent_from_body2_rot * force_lin;
        force_ang = parent_from_body2_rot * force_ang + cross(parent_from_body2_pos, force_lin);
        mass_matrix9_6 = dot(joint1_axis, force_ang);
        force_lin = parent_from_body1_rot * force_lin;
        force_ang = parent_from_body1_rot * force_ang + cross(parent_from_body1_pos, force_lin);
        mass_matrix9_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix9_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix9_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix9_3 = force_ang.x;
        mass_matrix9_4 = force_ang.y;
        mass_matrix9_5 = force_ang.z;
    }
    // column 10 (body 5)
    {
        var force_ang = inertia_mul_ang(subtree5_mass, subtree5_com, subtree5_inertia, joint5_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree5_mass, subtree5_com, joint5_axis, vec3<f32>(0.0));
        mass_matrix10_10 = dot(joint5_axis, force_ang);
        force_lin = parent_from_body5_rot * force_lin;
        force_ang = parent_from_body5_rot * force_ang + cross(parent_from_body5_pos, force_lin);
        mass_matrix10_9 = dot(joint4_axis, force_ang);
        force_lin = parent_from_body4_rot * force_lin;
        force_ang = parent_from_body4_rot * force_ang + cross(parent_from_body4_pos, force_lin);
        mass_matrix10_8 = dot(joint3_axis, force_ang);
        force_lin = parent_from_body3_rot * force_lin;
        force_ang = parent_from_body3_rot * force_ang + cross(parent_from_body3_pos, force_lin);
        mass_matrix10_7 = dot(joint2_axis, force_ang);
        force_lin = parent_from_body2_rot * force_lin;
        force_ang = parent_from_body2_rot * force_ang + cross(parent_from_body2_pos, force_lin);
        mass_matrix10_6 = dot(joint1_axis, force_ang);
        force_lin = parent_from_body1_rot * force_lin;
        force_ang = parent_from_body1_rot * force_ang + cross(parent_from_body1_pos, force_lin);
        mass_matrix10_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix10_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix10_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix10_3 = force_ang.x;
        mass_matrix10_4 = force_ang.y;
        mass_matrix10_5 = force_ang.z;
    }
    // column 11 (body 6)
    {
        var force_ang = inertia_mul_ang(subtree6_mass, subtree6_com, subtree6_inertia, joint6_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree6_mass, subtree6_com, joint6_axis, vec3<f32>(0.0));
        mass_matrix11_11 = dot(joint6_axis, force_ang);
        force_lin = parent_from_body6_rot * force_lin;
        force_ang = parent_from_body6_rot * force_ang + cross(parent_from_body6_pos, force_lin);
        mass_matrix11_10 = dot(joint5_axis, force_ang);
        force_lin = parent_from_body5_rot * force_lin;
        force_ang = parent_from_body5_rot * force_ang + cross(parent_from_body5_pos, force_lin);
        mass_matrix11_9 = dot(joint4_axis, force_ang);
        force_lin = parent_from_body4_rot * force_lin;
        force_ang = parent_from_body4_rot * force_ang + cross(parent_from_body4_pos, force_lin);
        mass_matrix11_8 = dot(joint3_axis, force_ang);
        force_lin = parent_from_body3_rot * force_lin;
        force_ang = parent_from_body3_rot * force_ang + cross(parent_from_body3_pos, force_lin);
        mass_matrix11_7 = dot(joint2_axis, force_ang);
        force_lin = parent_from_body2_rot * force_lin;
        force_ang = parent_from_body2_rot * force_ang + cross(parent_from_body2_pos, force_lin);
        mass_matrix11_6 = dot(joint1_axis, force_ang);
        force_lin = parent_from_body1_rot * force_lin;
        force_ang = parent_from_body1_rot * force_ang + cross(parent_from_body1_pos, force_lin);
        mass_matrix11_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix11_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix11_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix11_3 = force_ang.x;
        mass_matrix11_4 = force_ang.y;
        mass_matrix11_5 = force_ang.z;
    }
    // column 12 (body 7)
    {
        var force_ang = inertia_mul_ang(subtree7_mass, subtree7_com, subtree7_inertia, joint7_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree7_mass, subtree7_com, joint7_axis, vec3<f32>(0.0));
        mass_matrix12_12 = dot(joint7_axis, force_ang);
        force_lin = parent_from_body7_rot * force_lin;
        force_ang = parent_from_body7_rot * force_ang + cross(parent_from_body7_pos, force_lin);
        mass_matrix12_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix12_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix12_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix12_3 = force_ang.x;
        mass_matrix12_4 = force_ang.y;
        mass_matrix12_5 = force_ang.z;
    }
    // column 13 (body 8)
    {
        var force_ang = inertia_mul_ang(subtree8_mass, subtree8_com, subtree8_inertia, joint8_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree8_mass, subtree8_com, joint8_axis, vec3<f32>(0.0));
        mass_matrix13_13 = dot(joint8_axis, force_ang);
        force_lin = parent_from_body8_rot * force_lin;
        force_ang = parent_from_body8_rot * force_ang + cross(parent_from_body8_pos, force_lin);
        mass_matrix13_12 = dot(joint7_axis, force_ang);
        force_lin = parent_from_body7_rot * force_lin;
        force_ang = parent_from_body7_rot * force_ang + cross(parent_from_body7_pos, force_lin);
        mass_matrix13_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix13_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix13_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix13_3 = force_ang.x;
        mass_matrix13_4 = force_ang.y;
        mass_matrix13_5 = force_ang.z;
    }
    // column 14 (body 9)
    {
        var force_ang = inertia_mul_ang(subtree9_mass, subtree9_com, subtree9_inertia, joint9_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree9_mass, subtree9_com, joint9_axis, vec3<f32>(0.0));
        mass_matrix14_14 = dot(joint9_axis, force_ang);
        force_lin = parent_from_body9_rot * force_lin;
        force_ang = parent_from_body9_rot * force_ang + cross(parent_from_body9_pos, force_lin);
        mass_matrix14_13 = dot(joint8_axis, force_ang);
        force_lin = parent_from_body8_rot * force_lin;
        force_ang = parent_from_body8_rot * force_ang + cross(parent_from_body8_pos, force_lin);
        mass_matrix14_12 = dot(joint7_axis, force_ang);
        force_lin = parent_from_body7_rot * force_lin;
        force_ang = parent_from_body7_rot * force_ang + cross(parent_from_body7_pos, force_lin);
        mass_matrix14_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix14_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix14_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix14_3 = force_ang.x;
        mass_matrix14_4 = force_ang.y;
        mass_matrix14_5 = force_ang.z;
    }
    // column 15 (body 10)
    {
        var force_ang = inertia_mul_ang(subtree10_mass, subtree10_com, subtree10_inertia, joint10_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree10_mass, subtree10_com, joint10_axis, vec3<f32>(0.0));
        mass_matrix15_15 = dot(joint10_axis, force_ang);
        force_lin = parent_from_body10_rot * force_lin;
        force_ang = parent_from_body10_rot * force_ang + cross(parent_from_body10_pos, force_lin);
        mass_matrix15_14 = dot(joint9_axis, force_ang);
        force_lin = parent_from_body9_rot * force_lin;
        force_ang = parent_from_body9_rot * force_ang + cross(parent_from_body9_pos, force_lin);
        mass_matrix15_13 = dot(joint8_axis, force_ang);
        force_lin = parent_from_body8_rot * force_lin;
        force_ang = parent_from_body8_rot * force_ang + cross(parent_from_body8_pos, force_lin);
        mass_matrix15_12 = dot(joint7_axis, force_ang);
        force_lin = parent_from_body7_rot * force_lin;
        force_ang = parent_from_body7_rot * force_ang + cross(parent_from_body7_pos, force_lin);
        mass_matrix15_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix15_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix15_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix15_3 = force_ang.x;
        mass_matrix15_4 = force_ang.y;
        mass_matrix15_5 = force_ang.z;
    }
    // column 16 (body 11)
    {
        var force_ang = inertia_mul_ang(subtree11_mass, subtree11_com, subtree11_inertia, joint11_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree11_mass, subtree11_com, joint11_axis, vec3<f32>(0.0));
        mass_matrix16_16 = dot(joint11_axis, force_ang);
        force_lin = parent_from_body11_rot * force_lin;
        force_ang = parent_from_body11_rot * force_ang + cross(parent_from_body11_pos, force_lin);
        mass_matrix16_15 = dot(joint10_axis, force_ang);
        force_lin = parent_from_body10_rot * force_lin;
        force_ang = parent_from_body10_rot * force_ang + cross(parent_from_body10_pos, force_lin);
        mass_matrix16_14 = dot(joint9_axis, force_ang);
        force_lin = parent_from_body9_rot * force_lin;
        force_ang = parent_from_body9_rot * force_ang + cross(parent_from_body9_pos, force_lin);
        mass_matrix16_13 = dot(joint8_axis, force_ang);
        force_lin = parent_from_body8_rot * force_lin;
        force_ang = parent_from_body8_rot * force_ang + cross(parent_from_body8_pos, force_lin);
        mass_matrix16_12 = dot(joint7_axis, force_ang);
        force_lin = parent_from_body7_rot * force_lin;
        force_ang = parent_from_body7_rot * force_ang + cross(parent_from_body7_pos, force_lin);
        mass_matrix16_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix16_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix16_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix16_3 = force_ang.x;
        mass_matrix16_4 = force_ang.y;
        mass_matrix16_5 = force_ang.z;
    }
    // column 17 (body 12)
    {
        var force_ang = inertia_mul_ang(subtree12_mass, subtree12_com, subtree12_inertia, joint12_axis, vec3<f32>(0.0));
        var force_lin = inertia_mul_lin(subtree12_mass, subtree12_com, joint12_axis, vec3<f32>(0.0));
        mass_matrix17_17 = dot(joint12_axis, force_ang);
        force_lin = parent_from_body12_rot * force_lin;
        force_ang = parent_from_body12_rot * force_ang + cross(parent_from_body12_pos, force_lin);
        mass_matrix17_16 = dot(joint11_axis, force_ang);
        force_lin = parent_from_body11_rot * force_lin;
        force_ang = parent_from_body11_rot * force_ang + cross(parent_from_body11_pos, force_lin);
        mass_matrix17_15 = dot(joint10_axis, force_ang);
        force_lin = parent_from_body10_rot * force_lin;
        force_ang = parent_from_body10_rot * force_ang + cross(parent_from_body10_pos, force_lin);
        mass_matrix17_14 = dot(joint9_axis, force_ang);
        force_lin = parent_from_body9_rot * force_lin;
        force_ang = parent_from_body9_rot * force_ang + cross(parent_from_body9_pos, force_lin);
        mass_matrix17_13 = dot(joint8_axis, force_ang);
        force_lin = parent_from_body8_rot * force_lin;
        force_ang = parent_from_body8_rot * force_ang + cross(parent_from_body8_pos, force_lin);
        mass_matrix17_12 = dot(joint7_axis, force_ang);
        force_lin = parent_from_body7_rot * force_lin;
        force_ang = parent_from_body7_rot * force_ang + cross(parent_from_body7_pos, force_lin);
        mass_matrix17_0 = (parent_from_body0_rot * force_lin).x;
        mass_matrix17_1 = (parent_from_body0_rot * force_lin).y;
        mass_matrix17_2 = (parent_from_body0_rot * force_lin).z;
        mass_matrix17_3 = force_ang.x;
        mass_matrix17_4 = force_ang.y;
        mass_matrix17_5 = force_ang.z;
    }
    // ---- armature ----
    mass_matrix6_6 += 0.005;
    mass_matrix7_7 += 0.005;
    mass_matrix8_8 += 0.005;
    mass_matrix9_9 += 0.005;
    mass_matrix10_10 += 0.005;
    mass_matrix11_11 += 0.005;
    mass_matrix12_12 += 0.005;
    mass_matrix13_13 += 0.005;
    mass_matrix14_14 += 0.005;
    mass_matrix15_15 += 0.005;
    mass_matrix16_16 += 0.005;
    mass_matrix17_17 += 0.005;
    // ---- factorization M = LᵀDL (in place) ----
    // pivot 17
    {
        let inv_diag = 1.0 / mass_matrix17_17;
        let l_entry16 = mass_matrix17_16 * inv_diag;
        mass_matrix16_16 -= l_entry16 * mass_matrix17_16;
        mass_matrix16_15 -= l_entry16 * mass_matrix17_15;
        mass_matrix16_14 -= l_entry16 * mass_matrix17_14;
        mass_matrix16_13 -= l_entry16 * mass_matrix17_13;
        mass_matrix16_12 -= l_entry16 * mass_matrix17_12;
        mass_matrix16_5 -= l_entry16 * mass_matrix17_5;
        mass_matrix16_4 -= l_entry16 * mass_matrix17_4;
        mass_matrix16_3 -= l_entry16 * mass_matrix17_3;
        mass_matrix16_2 -= l_entry16 * mass_matrix17_2;
        mass_matrix16_1 -= l_entry16 * mass_matrix17_1;
        mass_matrix16_0 -= l_entry16 * mass_matrix17_0;
        mass_matrix17_16 = l_entry16;
        let l_entry15 = mass_matrix17_15 * inv_diag;
        mass_matrix15_15 -= l_entry15 * mass_matrix17_15;
        mass_matrix15_14 -= l_entry15 * mass_matrix17_14;
        mass_matrix15_13 -= l_entry15 * mass_matrix17_13;
        mass_matrix15_12 -= l_entry15 * mass_matrix17_12;
        mass_matrix15_5 -= l_entry15 * mass_matrix17_5;
        mass_matrix15_4 -= l_entry15 * mass_matrix17_4;
        mass_matrix15_3 -= l_entry15 * mass_matrix17_3;
        mass_matrix15_2 -= l_entry15 * mass_matrix17_2;
        mass_matrix15_1 -= l_entry15 * mass_matrix17_1;
        mass_matrix15_0 -= l_entry15 * mass_matrix17_0;
        mass_matrix17_15 = l_entry15;
        let l_entry14 = mass_matrix17_14 * inv_diag;
        mass_matrix14_14 -= l_entry14 * mass_matrix17_14;
        mass_matrix14_13 -= l_entry14 * mass_matrix17_13;
        mass_matrix14_12 -= l_entry14 * mass_matrix17_12;
        mass_matrix14_5 -= l_entry14 * mass_matrix17_5;
        mass_matrix14_4 -= l_entry14 * mass_matrix17_4;
        mass_matrix14_3 -= l_entry14 * mass_matrix17_3;
        mass_matrix14_2 -= l_entry14 * mass_matrix17_2;
        mass_matrix14_1 -= l_entry14 * mass_matrix17_1;
        mass_matrix14_0 -= l_entry14 * mass_matrix17_0;
        mass_matrix17_14 = l_entry14;
        let l_entry13 = mass_matrix17_13 * inv_diag;
        mass_matrix13_13 -= l_entry13 * mass_matrix17_13;
        mass_matrix13_12 -= l_entry13 * mass_matrix17_12;
        mass_matrix13_5 -= l_entry13 * mass_matrix17_5;
        mass_matrix13_4 -= l_entry13 * mass_matrix17_4;
        mass_matrix13_3 -= l_entry13 * mass_matrix17_3;
        mass_matrix13_2 -= l_entry13 * mass_matrix17_2;
        mass_matrix13_1 -= l_entry13 * mass_matrix17_1;
        mass_matrix13_0 -= l_entry13 * mass_matrix17_0;
        mass_matrix17_13 = l_entry13;
        let l_entry12 = mass_matrix17_12 * inv_diag;
        mass_matrix12_12 -= l_entry12 * mass_matrix17_12;
        mass_matrix12_5 -= l_entry12 * mass_matrix17_5;
        mass_matrix12_4 -= l_entry12 * mass_matrix17_4;
        mass_matrix12_3 -= l_entry12 * mass_matrix17_3;
        mass_matrix12_2 -= l_entry12 * mass_matrix17_2;
        mass_matrix12_1 -= l_entry12 * mass_matrix17_1;
        mass_matrix12_0 -= l_entry12 * mass_matrix17_0;
        mass_matrix17_12 = l_entry12;
        let l_entry5 = mass_matrix17_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix17_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix17_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix17_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix17_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix17_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix17_0;
        mass_matrix17_5 = l_entry5;
        let l_entry4 = mass_matrix17_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix17_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix17_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix17_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix17_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix17_0;
        mass_matrix17_4 = l_entry4;
        let l_entry3 = mass_matrix17_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix17_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix17_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix17_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix17_0;
        mass_matrix17_3 = l_entry3;
        let l_entry2 = mass_matrix17_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix17_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix17_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix17_0;
        mass_matrix17_2 = l_entry2;
        let l_entry1 = mass_matrix17_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix17_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix17_0;
        mass_matrix17_1 = l_entry1;
        let l_entry0 = mass_matrix17_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix17_0;
        mass_matrix17_0 = l_entry0;
    }
    // pivot 16
    {
        let inv_diag = 1.0 / mass_matrix16_16;
        let l_entry15 = mass_matrix16_15 * inv_diag;
        mass_matrix15_15 -= l_entry15 * mass_matrix16_15;
        mass_matrix15_14 -= l_entry15 * mass_matrix16_14;
        mass_matrix15_13 -= l_entry15 * mass_matrix16_13;
        mass_matrix15_12 -= l_entry15 * mass_matrix16_12;
        mass_matrix15_5 -= l_entry15 * mass_matrix16_5;
        mass_matrix15_4 -= l_entry15 * mass_matrix16_4;
        mass_matrix15_3 -= l_entry15 * mass_matrix16_3;
        mass_matrix15_2 -= l_entry15 * mass_matrix16_2;
        mass_matrix15_1 -= l_entry15 * mass_matrix16_1;
        mass_matrix15_0 -= l_entry15 * mass_matrix16_0;
        mass_matrix16_15 = l_entry15;
        let l_entry14 = mass_matrix16_14 * inv_diag;
        mass_matrix14_14 -= l_entry14 * mass_matrix16_14;
        mass_matrix14_13 -= l_entry14 * mass_matrix16_13;
        mass_matrix14_12 -= l_entry14 * mass_matrix16_12;
        mass_matrix14_5 -= l_entry14 * mass_matrix16_5;
        mass_matrix14_4 -= l_entry14 * mass_matrix16_4;
        mass_matrix14_3 -= l_entry14 * mass_matrix16_3;
        mass_matrix14_2 -= l_entry14 * mass_matrix16_2;
        mass_matrix14_1 -= l_entry14 * mass_matrix16_1;
        mass_matrix14_0 -= l_entry14 * mass_matrix16_0;
        mass_matrix16_14 = l_entry14;
        let l_entry13 = mass_matrix16_13 * inv_diag;
        mass_matrix13_13 -= l_entry13 * mass_matrix16_13;
        mass_matrix13_12 -= l_entry13 * mass_matrix16_12;
        mass_matrix13_5 -= l_entry13 * mass_matrix16_5;
        mass_matrix13_4 -= l_entry13 * mass_matrix16_4;
        mass_matrix13_3 -= l_entry13 * mass_matrix16_3;
        mass_matrix13_2 -= l_entry13 * mass_matrix16_2;
        mass_matrix13_1 -= l_entry13 * mass_matrix16_1;
        mass_matrix13_0 -= l_entry13 * mass_matrix16_0;
        mass_matrix16_13 = l_entry13;
        let l_entry12 = mass_matrix16_12 * inv_diag;
        mass_matrix12_12 -= l_entry12 * mass_matrix16_12;
        mass_matrix12_5 -= l_entry12 * mass_matrix16_5;
        mass_matrix12_4 -= l_entry12 * mass_matrix16_4;
        mass_matrix12_3 -= l_entry12 * mass_matrix16_3;
        mass_matrix12_2 -= l_entry12 * mass_matrix16_2;
        mass_matrix12_1 -= l_entry12 * mass_matrix16_1;
        mass_matrix12_0 -= l_entry12 * mass_matrix16_0;
        mass_matrix16_12 = l_entry12;
        let l_entry5 = mass_matrix16_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix16_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix16_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix16_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix16_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix16_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix16_0;
        mass_matrix16_5 = l_entry5;
        let l_entry4 = mass_matrix16_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix16_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix16_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix16_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix16_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix16_0;
        mass_matrix16_4 = l_entry4;
        let l_entry3 = mass_matrix16_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix16_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix16_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix16_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix16_0;
        mass_matrix16_3 = l_entry3;
        let l_entry2 = mass_matrix16_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix16_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix16_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix16_0;
        mass_matrix16_2 = l_entry2;
        let l_entry1 = mass_matrix16_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix16_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix16_0;
        mass_matrix16_1 = l_entry1;
        let l_entry0 = mass_matrix16_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix16_0;
        mass_matrix16_0 = l_entry0;
    }
    // pivot 15
    {
        let inv_diag = 1.0 / mass_matrix15_15;
        let l_entry14 = mass_matrix15_14 * inv_diag;
        mass_matrix14_14 -= l_entry14 * mass_matrix15_14;
        mass_matrix14_13 -= l_entry14 * mass_matrix15_13;
        mass_matrix14_12 -= l_entry14 * mass_matrix15_12;
        mass_matrix14_5 -= l_entry14 * mass_matrix15_5;
        mass_matrix14_4 -= l_entry14 * mass_matrix15_4;
        mass_matrix14_3 -= l_entry14 * mass_matrix15_3;
        mass_matrix14_2 -= l_entry14 * mass_matrix15_2;
        mass_matrix14_1 -= l_entry14 * mass_matrix15_1;
        mass_matrix14_0 -= l_entry14 * mass_matrix15_0;
        mass_matrix15_14 = l_entry14;
        let l_entry13 = mass_matrix15_13 * inv_diag;
        mass_matrix13_13 -= l_entry13 * mass_matrix15_13;
        mass_matrix13_12 -= l_entry13 * mass_matrix15_12;
        mass_matrix13_5 -= l_entry13 * mass_matrix15_5;
        mass_matrix13_4 -= l_entry13 * mass_matrix15_4;
        mass_matrix13_3 -= l_entry13 * mass_matrix15_3;
        mass_matrix13_2 -= l_entry13 * mass_matrix15_2;
        mass_matrix13_1 -= l_entry13 * mass_matrix15_1;
        mass_matrix13_0 -= l_entry13 * mass_matrix15_0;
        mass_matrix15_13 = l_entry13;
        let l_entry12 = mass_matrix15_12 * inv_diag;
        mass_matrix12_12 -= l_entry12 * mass_matrix15_12;
        mass_matrix12_5 -= l_entry12 * mass_matrix15_5;
        mass_matrix12_4 -= l_entry12 * mass_matrix15_4;
        mass_matrix12_3 -= l_entry12 * mass_matrix15_3;
        mass_matrix12_2 -= l_entry12 * mass_matrix15_2;
        mass_matrix12_1 -= l_entry12 * mass_matrix15_1;
        mass_matrix12_0 -= l_entry12 * mass_matrix15_0;
        mass_matrix15_12 = l_entry12;
        let l_entry5 = mass_matrix15_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix15_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix15_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix15_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix15_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix15_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix15_0;
        mass_matrix15_5 = l_entry5;
        let l_entry4 = mass_matrix15_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix15_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix15_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix15_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix15_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix15_0;
        mass_matrix15_4 = l_entry4;
        let l_entry3 = mass_matrix15_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix15_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix15_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix15_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix15_0;
        mass_matrix15_3 = l_entry3;
        let l_entry2 = mass_matrix15_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix15_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix15_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix15_0;
        mass_matrix15_2 = l_entry2;
        let l_entry1 = mass_matrix15_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix15_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix15_0;
        mass_matrix15_1 = l_entry1;
        let l_entry0 = mass_matrix15_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix15_0;
        mass_matrix15_0 = l_entry0;
    }
    // pivot 14
    {
        let inv_diag = 1.0 / mass_matrix14_14;
        let l_entry13 = mass_matrix14_13 * inv_diag;
        mass_matrix13_13 -= l_entry13 * mass_matrix14_13;
        mass_matrix13_12 -= l_entry13 * mass_matrix14_12;
        mass_matrix13_5 -= l_entry13 * mass_matrix14_5;
        mass_matrix13_4 -= l_entry13 * mass_matrix14_4;
        mass_matrix13_3 -= l_entry13 * mass_matrix14_3;
        mass_matrix13_2 -= l_entry13 * mass_matrix14_2;
        mass_matrix13_1 -= l_entry13 * mass_matrix14_1;
        mass_matrix13_0 -= l_entry13 * mass_matrix14_0;
        mass_matrix14_13 = l_entry13;
        let l_entry12 = mass_matrix14_12 * inv_diag;
        mass_matrix12_12 -= l_entry12 * mass_matrix14_12;
        mass_matrix12_5 -= l_entry12 * mass_matrix14_5;
        mass_matrix12_4 -= l_entry12 * mass_matrix14_4;
        mass_matrix12_3 -= l_entry12 * mass_matrix14_3;
        mass_matrix12_2 -= l_entry12 * mass_matrix14_2;
        mass_matrix12_1 -= l_entry12 * mass_matrix14_1;
        mass_matrix12_0 -= l_entry12 * mass_matrix14_0;
        mass_matrix14_12 = l_entry12;
        let l_entry5 = mass_matrix14_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix14_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix14_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix14_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix14_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix14_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix14_0;
        mass_matrix14_5 = l_entry5;
        let l_entry4 = mass_matrix14_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix14_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix14_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix14_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix14_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix14_0;
        mass_matrix14_4 = l_entry4;
        let l_entry3 = mass_matrix14_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix14_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix14_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix14_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix14_0;
        mass_matrix14_3 = l_entry3;
        let l_entry2 = mass_matrix14_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix14_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix14_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix14_0;
        mass_matrix14_2 = l_entry2;
        let l_entry1 = mass_matrix14_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix14_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix14_0;
        mass_matrix14_1 = l_entry1;
        let l_entry0 = mass_matrix14_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix14_0;
        mass_matrix14_0 = l_entry0;
    }
    // pivot 13
    {
        let inv_diag = 1.0 / mass_matrix13_13;
        let l_entry12 = mass_matrix13_12 * inv_diag;
        mass_matrix12_12 -= l_entry12 * mass_matrix13_12;
        mass_matrix12_5 -= l_entry12 * mass_matrix13_5;
        mass_matrix12_4 -= l_entry12 * mass_matrix13_4;
        mass_matrix12_3 -= l_entry12 * mass_matrix13_3;
        mass_matrix12_2 -= l_entry12 * mass_matrix13_2;
        mass_matrix12_1 -= l_entry12 * mass_matrix13_1;
        mass_matrix12_0 -= l_entry12 * mass_matrix13_0;
        mass_matrix13_12 = l_entry12;
        let l_entry5 = mass_matrix13_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix13_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix13_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix13_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix13_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix13_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix13_0;
        mass_matrix13_5 = l_entry5;
        let l_entry4 = mass_matrix13_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix13_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix13_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix13_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix13_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix13_0;
        mass_matrix13_4 = l_entry4;
        let l_entry3 = mass_matrix13_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix13_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix13_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix13_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix13_0;
        mass_matrix13_3 = l_entry3;
        let l_entry2 = mass_matrix13_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix13_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix13_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix13_0;
        mass_matrix13_2 = l_entry2;
        let l_entry1 = mass_matrix13_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix13_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix13_0;
        mass_matrix13_1 = l_entry1;
        let l_entry0 = mass_matrix13_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix13_0;
        mass_matrix13_0 = l_entry0;
    }
    // pivot 12
    {
        let inv_diag = 1.0 / mass_matrix12_12;
        let l_entry5 = mass_matrix12_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix12_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix12_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix12_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix12_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix12_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix12_0;
        mass_matrix12_5 = l_entry5;
        let l_entry4 = mass_matrix12_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix12_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix12_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix12_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix12_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix12_0;
        mass_matrix12_4 = l_entry4;
        let l_entry3 = mass_matrix12_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix12_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix12_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix12_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix12_0;
        mass_matrix12_3 = l_entry3;
        let l_entry2 = mass_matrix12_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix12_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix12_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix12_0;
        mass_matrix12_2 = l_entry2;
        let l_entry1 = mass_matrix12_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix12_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix12_0;
        mass_matrix12_1 = l_entry1;
        let l_entry0 = mass_matrix12_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix12_0;
        mass_matrix12_0 = l_entry0;
    }
    // pivot 11
    {
        let inv_diag = 1.0 / mass_matrix11_11;
        let l_entry10 = mass_matrix11_10 * inv_diag;
        mass_matrix10_10 -= l_entry10 * mass_matrix11_10;
        mass_matrix10_9 -= l_entry10 * mass_matrix11_9;
        mass_matrix10_8 -= l_entry10 * mass_matrix11_8;
        mass_matrix10_7 -= l_entry10 * mass_matrix11_7;
        mass_matrix10_6 -= l_entry10 * mass_matrix11_6;
        mass_matrix10_5 -= l_entry10 * mass_matrix11_5;
        mass_matrix10_4 -= l_entry10 * mass_matrix11_4;
        mass_matrix10_3 -= l_entry10 * mass_matrix11_3;
        mass_matrix10_2 -= l_entry10 * mass_matrix11_2;
        mass_matrix10_1 -= l_entry10 * mass_matrix11_1;
        mass_matrix10_0 -= l_entry10 * mass_matrix11_0;
        mass_matrix11_10 = l_entry10;
        let l_entry9 = mass_matrix11_9 * inv_diag;
        mass_matrix9_9 -= l_entry9 * mass_matrix11_9;
        mass_matrix9_8 -= l_entry9 * mass_matrix11_8;
        mass_matrix9_7 -= l_entry9 * mass_matrix11_7;
        mass_matrix9_6 -= l_entry9 * mass_matrix11_6;
        mass_matrix9_5 -= l_entry9 * mass_matrix11_5;
        mass_matrix9_4 -= l_entry9 * mass_matrix11_4;
        mass_matrix9_3 -= l_entry9 * mass_matrix11_3;
        mass_matrix9_2 -= l_entry9 * mass_matrix11_2;
        mass_matrix9_1 -= l_entry9 * mass_matrix11_1;
        mass_matrix9_0 -= l_entry9 * mass_matrix11_0;
        mass_matrix11_9 = l_entry9;
        let l_entry8 = mass_matrix11_8 * inv_diag;
        mass_matrix8_8 -= l_entry8 * mass_matrix11_8;
        mass_matrix8_7 -= l_entry8 * mass_matrix11_7;
        mass_matrix8_6 -= l_entry8 * mass_matrix11_6;
        mass_matrix8_5 -= l_entry8 * mass_matrix11_5;
        mass_matrix8_4 -= l_entry8 * mass_matrix11_4;
        mass_matrix8_3 -= l_entry8 * mass_matrix11_3;
        mass_matrix8_2 -= l_entry8 * mass_matrix11_2;
        mass_matrix8_1 -= l_entry8 * mass_matrix11_1;
        mass_matrix8_0 -= l_entry8 * mass_matrix11_0;
        mass_matrix11_8 = l_entry8;
        let l_entry7 = mass_matrix11_7 * inv_diag;
        mass_matrix7_7 -= l_entry7 * mass_matrix11_7;
        mass_matrix7_6 -= l_entry7 * mass_matrix11_6;
        mass_matrix7_5 -= l_entry7 * mass_matrix11_5;
        mass_matrix7_4 -= l_entry7 * mass_matrix11_4;
        mass_matrix7_3 -= l_entry7 * mass_matrix11_3;
        mass_matrix7_2 -= l_entry7 * mass_matrix11_2;
        mass_matrix7_1 -= l_entry7 * mass_matrix11_1;
        mass_matrix7_0 -= l_entry7 * mass_matrix11_0;
        mass_matrix11_7 = l_entry7;
        let l_entry6 = mass_matrix11_6 * inv_diag;
        mass_matrix6_6 -= l_entry6 * mass_matrix11_6;
        mass_matrix6_5 -= l_entry6 * mass_matrix11_5;
        mass_matrix6_4 -= l_entry6 * mass_matrix11_4;
        mass_matrix6_3 -= l_entry6 * mass_matrix11_3;
        mass_matrix6_2 -= l_entry6 * mass_matrix11_2;
        mass_matrix6_1 -= l_entry6 * mass_matrix11_1;
        mass_matrix6_0 -= l_entry6 * mass_matrix11_0;
        mass_matrix11_6 = l_entry6;
        let l_entry5 = mass_matrix11_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix11_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix11_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix11_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix11_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix11_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix11_0;
        mass_matrix11_5 = l_entry5;
        let l_entry4 = mass_matrix11_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix11_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix11_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix11_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix11_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix11_0;
        mass_matrix11_4 = l_entry4;
        let l_entry3 = mass_matrix11_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix11_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix11_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix11_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix11_0;
        mass_matrix11_3 = l_entry3;
        let l_entry2 = mass_matrix11_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix11_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix11_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix11_0;
        mass_matrix11_2 = l_entry2;
        let l_entry1 = mass_matrix11_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix11_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix11_0;
        mass_matrix11_1 = l_entry1;
        let l_entry0 = mass_matrix11_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix11_0;
        mass_matrix11_0 = l_entry0;
    }
    // pivot 10
    {
        let inv_diag = 1.0 / mass_matrix10_10;
        let l_entry9 = mass_matrix10_9 * inv_diag;
        mass_matrix9_9 -= l_entry9 * mass_matrix10_9;
        mass_matrix9_8 -= l_entry9 * mass_matrix10_8;
        mass_matrix9_7 -= l_entry9 * mass_matrix10_7;
        mass_matrix9_6 -= l_entry9 * mass_matrix10_6;
        mass_matrix9_5 -= l_entry9 * mass_matrix10_5;
        mass_matrix9_4 -= l_entry9 * mass_matrix10_4;
        mass_matrix9_3 -= l_entry9 * mass_matrix10_3;
        mass_matrix9_2 -= l_entry9 * mass_matrix10_2;
        mass_matrix9_1 -= l_entry9 * mass_matrix10_1;
        mass_matrix9_0 -= l_entry9 * mass_matrix10_0;
        mass_matrix10_9 = l_entry9;
        let l_entry8 = mass_matrix10_8 * inv_diag;
        mass_matrix8_8 -= l_entry8 * mass_matrix10_8;
        mass_matrix8_7 -= l_entry8 * mass_matrix10_7;
        mass_matrix8_6 -= l_entry8 * mass_matrix10_6;
        mass_matrix8_5 -= l_entry8 * mass_matrix10_5;
        mass_matrix8_4 -= l_entry8 * mass_matrix10_4;
        mass_matrix8_3 -= l_entry8 * mass_matrix10_3;
        mass_matrix8_2 -= l_entry8 * mass_matrix10_2;
        mass_matrix8_1 -= l_entry8 * mass_matrix10_1;
        mass_matrix8_0 -= l_entry8 * mass_matrix10_0;
        mass_matrix10_8 = l_entry8;
        let l_entry7 = mass_matrix10_7 * inv_diag;
        mass_matrix7_7 -= l_entry7 * mass_matrix10_7;
        mass_matrix7_6 -= l_entry7 * mass_matrix10_6;
        mass_matrix7_5 -= l_entry7 * mass_matrix10_5;
        mass_matrix7_4 -= l_entry7 * mass_matrix10_4;
        mass_matrix7_3 -= l_entry7 * mass_matrix10_3;
        mass_matrix7_2 -= l_entry7 * mass_matrix10_2;
        mass_matrix7_1 -= l_entry7 * mass_matrix10_1;
        mass_matrix7_0 -= l_entry7 * mass_matrix10_0;
        mass_matrix10_7 = l_entry7;
        let l_entry6 = mass_matrix10_6 * inv_diag;
        mass_matrix6_6 -= l_entry6 * mass_matrix10_6;
        mass_matrix6_5 -= l_entry6 * mass_matrix10_5;
        mass_matrix6_4 -= l_entry6 * mass_matrix10_4;
        mass_matrix6_3 -= l_entry6 * mass_matrix10_3;
        mass_matrix6_2 -= l_entry6 * mass_matrix10_2;
        mass_matrix6_1 -= l_entry6 * mass_matrix10_1;
        mass_matrix6_0 -= l_entry6 * mass_matrix10_0;
        mass_matrix10_6 = l_entry6;
        let l_entry5 = mass_matrix10_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix10_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix10_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix10_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix10_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix10_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix10_0;
        mass_matrix10_5 = l_entry5;
        let l_entry4 = mass_matrix10_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix10_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix10_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix10_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix10_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix10_0;
        mass_matrix10_4 = l_entry4;
        let l_entry3 = mass_matrix10_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix10_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix10_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix10_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix10_0;
        mass_matrix10_3 = l_entry3;
        let l_entry2 = mass_matrix10_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix10_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix10_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix10_0;
        mass_matrix10_2 = l_entry2;
        let l_entry1 = mass_matrix10_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix10_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix10_0;
        mass_matrix10_1 = l_entry1;
        let l_entry0 = mass_matrix10_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix10_0;
        mass_matrix10_0 = l_entry0;
    }
    // pivot 9
    {
        let inv_diag = 1.0 / mass_matrix9_9;
        let l_entry8 = mass_matrix9_8 * inv_diag;
        mass_matrix8_8 -= l_entry8 * mass_matrix9_8;
        mass_matrix8_7 -= l_entry8 * mass_matrix9_7;
        mass_matrix8_6 -= l_entry8 * mass_matrix9_6;
        mass_matrix8_5 -= l_entry8 * mass_matrix9_5;
        mass_matrix8_4 -= l_entry8 * mass_matrix9_4;
        mass_matrix8_3 -= l_entry8 * mass_matrix9_3;
        mass_matrix8_2 -= l_entry8 * mass_matrix9_2;
        mass_matrix8_1 -= l_entry8 * mass_matrix9_1;
        mass_matrix8_0 -= l_entry8 * mass_matrix9_0;
        mass_matrix9_8 = l_entry8;
        let l_entry7 = mass_matrix9_7 * inv_diag;
        mass_matrix7_7 -= l_entry7 * mass_matrix9_7;
        mass_matrix7_6 -= l_entry7 * mass_matrix9_6;
        mass_matrix7_5 -= l_entry7 * mass_matrix9_5;
        mass_matrix7_4 -= l_entry7 * mass_matrix9_4;
        mass_matrix7_3 -= l_entry7 * mass_matrix9_3;
        mass_matrix7_2 -= l_entry7 * mass_matrix9_2;
        mass_matrix7_1 -= l_entry7 * mass_matrix9_1;
        mass_matrix7_0 -= l_entry7 * mass_matrix9_0;
        mass_matrix9_7 = l_entry7;
        let l_entry6 = mass_matrix9_6 * inv_diag;
        mass_matrix6_6 -= l_entry6 * mass_matrix9_6;
        mass_matrix6_5 -= l_entry6 * mass_matrix9_5;
        mass_matrix6_4 -= l_entry6 * mass_matrix9_4;
        mass_matrix6_3 -= l_entry6 * mass_matrix9_3;
        mass_matrix6_2 -= l_entry6 * mass_matrix9_2;
        mass_matrix6_1 -= l_entry6 * mass_matrix9_1;
        mass_matrix6_0 -= l_entry6 * mass_matrix9_0;
        mass_matrix9_6 = l_entry6;
        let l_entry5 = mass_matrix9_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix9_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix9_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix9_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix9_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix9_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix9_0;
        mass_matrix9_5 = l_entry5;
        let l_entry4 = mass_matrix9_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix9_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix9_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix9_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix9_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix9_0;
        mass_matrix9_4 = l_entry4;
        let l_entry3 = mass_matrix9_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix9_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix9_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix9_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix9_0;
        mass_matrix9_3 = l_entry3;
        let l_entry2 = mass_matrix9_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix9_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix9_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix9_0;
        mass_matrix9_2 = l_entry2;
        let l_entry1 = mass_matrix9_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix9_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix9_0;
        mass_matrix9_1 = l_entry1;
        let l_entry0 = mass_matrix9_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix9_0;
        mass_matrix9_0 = l_entry0;
    }
    // pivot 8
    {
        let inv_diag = 1.0 / mass_matrix8_8;
        let l_entry7 = mass_matrix8_7 * inv_diag;
        mass_matrix7_7 -= l_entry7 * mass_matrix8_7;
        mass_matrix7_6 -= l_entry7 * mass_matrix8_6;
        mass_matrix7_5 -= l_entry7 * mass_matrix8_5;
        mass_matrix7_4 -= l_entry7 * mass_matrix8_4;
        mass_matrix7_3 -= l_entry7 * mass_matrix8_3;
        mass_matrix7_2 -= l_entry7 * mass_matrix8_2;
        mass_matrix7_1 -= l_entry7 * mass_matrix8_1;
        mass_matrix7_0 -= l_entry7 * mass_matrix8_0;
        mass_matrix8_7 = l_entry7;
        let l_entry6 = mass_matrix8_6 * inv_diag;
        mass_matrix6_6 -= l_entry6 * mass_matrix8_6;
        mass_matrix6_5 -= l_entry6 * mass_matrix8_5;
        mass_matrix6_4 -= l_entry6 * mass_matrix8_4;
        mass_matrix6_3 -= l_entry6 * mass_matrix8_3;
        mass_matrix6_2 -= l_entry6 * mass_matrix8_2;
        mass_matrix6_1 -= l_entry6 * mass_matrix8_1;
        mass_matrix6_0 -= l_entry6 * mass_matrix8_0;
        mass_matrix8_6 = l_entry6;
        let l_entry5 = mass_matrix8_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix8_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix8_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix8_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix8_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix8_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix8_0;
        mass_matrix8_5 = l_entry5;
        let l_entry4 = mass_matrix8_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix8_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix8_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix8_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix8_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix8_0;
        mass_matrix8_4 = l_entry4;
        let l_entry3 = mass_matrix8_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix8_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix8_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix8_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix8_0;
        mass_matrix8_3 = l_entry3;
        let l_entry2 = mass_matrix8_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix8_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix8_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix8_0;
        mass_matrix8_2 = l_entry2;
        let l_entry1 = mass_matrix8_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix8_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix8_0;
        mass_matrix8_1 = l_entry1;
        let l_entry0 = mass_matrix8_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix8_0;
        mass_matrix8_0 = l_entry0;
    }
    // pivot 7
    {
        let inv_diag = 1.0 / mass_matrix7_7;
        let l_entry6 = mass_matrix7_6 * inv_diag;
        mass_matrix6_6 -= l_entry6 * mass_matrix7_6;
        mass_matrix6_5 -= l_entry6 * mass_matrix7_5;
        mass_matrix6_4 -= l_entry6 * mass_matrix7_4;
        mass_matrix6_3 -= l_entry6 * mass_matrix7_3;
        mass_matrix6_2 -= l_entry6 * mass_matrix7_2;
        mass_matrix6_1 -= l_entry6 * mass_matrix7_1;
        mass_matrix6_0 -= l_entry6 * mass_matrix7_0;
        mass_matrix7_6 = l_entry6;
        let l_entry5 = mass_matrix7_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix7_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix7_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix7_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix7_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix7_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix7_0;
        mass_matrix7_5 = l_entry5;
        let l_entry4 = mass_matrix7_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix7_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix7_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix7_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix7_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix7_0;
        mass_matrix7_4 = l_entry4;
        let l_entry3 = mass_matrix7_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix7_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix7_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix7_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix7_0;
        mass_matrix7_3 = l_entry3;
        let l_entry2 = mass_matrix7_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix7_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix7_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix7_0;
        mass_matrix7_2 = l_entry2;
        let l_entry1 = mass_matrix7_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix7_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix7_0;
        mass_matrix7_1 = l_entry1;
        let l_entry0 = mass_matrix7_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix7_0;
        mass_matrix7_0 = l_entry0;
    }
    // pivot 6
    {
        let inv_diag = 1.0 / mass_matrix6_6;
        let l_entry5 = mass_matrix6_5 * inv_diag;
        mass_matrix5_5 -= l_entry5 * mass_matrix6_5;
        mass_matrix5_4 -= l_entry5 * mass_matrix6_4;
        mass_matrix5_3 -= l_entry5 * mass_matrix6_3;
        mass_matrix5_2 -= l_entry5 * mass_matrix6_2;
        mass_matrix5_1 -= l_entry5 * mass_matrix6_1;
        mass_matrix5_0 -= l_entry5 * mass_matrix6_0;
        mass_matrix6_5 = l_entry5;
        let l_entry4 = mass_matrix6_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix6_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix6_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix6_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix6_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix6_0;
        mass_matrix6_4 = l_entry4;
        let l_entry3 = mass_matrix6_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix6_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix6_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix6_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix6_0;
        mass_matrix6_3 = l_entry3;
        let l_entry2 = mass_matrix6_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix6_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix6_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix6_0;
        mass_matrix6_2 = l_entry2;
        let l_entry1 = mass_matrix6_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix6_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix6_0;
        mass_matrix6_1 = l_entry1;
        let l_entry0 = mass_matrix6_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix6_0;
        mass_matrix6_0 = l_entry0;
    }
    // pivot 5
    {
        let inv_diag = 1.0 / mass_matrix5_5;
        let l_entry4 = mass_matrix5_4 * inv_diag;
        mass_matrix4_4 -= l_entry4 * mass_matrix5_4;
        mass_matrix4_3 -= l_entry4 * mass_matrix5_3;
        mass_matrix4_2 -= l_entry4 * mass_matrix5_2;
        mass_matrix4_1 -= l_entry4 * mass_matrix5_1;
        mass_matrix4_0 -= l_entry4 * mass_matrix5_0;
        mass_matrix5_4 = l_entry4;
        let l_entry3 = mass_matrix5_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix5_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix5_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix5_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix5_0;
        mass_matrix5_3 = l_entry3;
        let l_entry2 = mass_matrix5_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix5_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix5_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix5_0;
        mass_matrix5_2 = l_entry2;
        let l_entry1 = mass_matrix5_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix5_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix5_0;
        mass_matrix5_1 = l_entry1;
        let l_entry0 = mass_matrix5_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix5_0;
        mass_matrix5_0 = l_entry0;
    }
    // pivot 4
    {
        let inv_diag = 1.0 / mass_matrix4_4;
        let l_entry3 = mass_matrix4_3 * inv_diag;
        mass_matrix3_3 -= l_entry3 * mass_matrix4_3;
        mass_matrix3_2 -= l_entry3 * mass_matrix4_2;
        mass_matrix3_1 -= l_entry3 * mass_matrix4_1;
        mass_matrix3_0 -= l_entry3 * mass_matrix4_0;
        mass_matrix4_3 = l_entry3;
        let l_entry2 = mass_matrix4_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix4_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix4_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix4_0;
        mass_matrix4_2 = l_entry2;
        let l_entry1 = mass_matrix4_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix4_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix4_0;
        mass_matrix4_1 = l_entry1;
        let l_entry0 = mass_matrix4_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix4_0;
        mass_matrix4_0 = l_entry0;
    }
    // pivot 3
    {
        let inv_diag = 1.0 / mass_matrix3_3;
        let l_entry2 = mass_matrix3_2 * inv_diag;
        mass_matrix2_2 -= l_entry2 * mass_matrix3_2;
        mass_matrix2_1 -= l_entry2 * mass_matrix3_1;
        mass_matrix2_0 -= l_entry2 * mass_matrix3_0;
        mass_matrix3_2 = l_entry2;
        let l_entry1 = mass_matrix3_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix3_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix3_0;
        mass_matrix3_1 = l_entry1;
        let l_entry0 = mass_matrix3_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix3_0;
        mass_matrix3_0 = l_entry0;
    }
    // pivot 2
    {
        let inv_diag = 1.0 / mass_matrix2_2;
        let l_entry1 = mass_matrix2_1 * inv_diag;
        mass_matrix1_1 -= l_entry1 * mass_matrix2_1;
        mass_matrix1_0 -= l_entry1 * mass_matrix2_0;
        mass_matrix2_1 = l_entry1;
        let l_entry0 = mass_matrix2_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix2_0;
        mass_matrix2_0 = l_entry0;
    }
    // pivot 1
    {
        let inv_diag = 1.0 / mass_matrix1_1;
        let l_entry0 = mass_matrix1_0 * inv_diag;
        mass_matrix0_0 -= l_entry0 * mass_matrix1_0;
        mass_matrix1_0 = l_entry0;
    }
    let inv_pivot0 = 1.0 / mass_matrix0_0;
    let inv_pivot1 = 1.0 / mass_matrix1_1;
    let inv_pivot2 = 1.0 / mass_matrix2_2;
    let inv_pivot3 = 1.0 / mass_matrix3_3;
    let inv_pivot4 = 1.0 / mass_matrix4_4;
    let inv_pivot5 = 1.0 / mass_matrix5_5;
    let inv_pivot6 = 1.0 / mass_matrix6_6;
    let inv_pivot7 = 1.0 / mass_matrix7_7;
    let inv_pivot8 = 1.0 / mass_matrix8_8;
    let inv_pivot9 = 1.0 / mass_matrix9_9;
    let inv_pivot10 = 1.0 / mass_matrix10_10;
    let inv_pivot11 = 1.0 / mass_matrix11_11;
    let inv_pivot12 = 1.0 / mass_matrix12_12;
    let inv_pivot13 = 1.0 / mass_matrix13_13;
    let inv_pivot14 = 1.0 / mass_matrix14_14;
    let inv_pivot15 = 1.0 / mass_matrix15_15;
    let inv_pivot16 = 1.0 / mass_matrix16_16;
    let inv_pivot17 = 1.0 / mass_matrix17_17;
    // ---- PD targets ----
    let target0 = (-0.2) + 1.0 * clamp(action0, -1.0, 1.0);
    let target1 = 0.0 + 1.0 * clamp(action1, -1.0, 1.0);
    let target2 = 0.0 + 1.0 * clamp(action2, -1.0, 1.0);
    let target3 = 0.4 + 1.0 * clamp(action3, -1.0, 1.0);
    let target4 = (-0.25) + 1.0 * clamp(action4, -1.0, 1.0);
    let target5 = 0.0 + 1.0 * clamp(action5, -1.0, 1.0);
    let target6 = (-0.2) + 1.0 * clamp(action6, -1.0, 1.0);
    let target7 = 0.0 + 1.0 * clamp(action7, -1.0, 1.0);
    let target8 = 0.0 + 1.0 * clamp(action8, -1.0, 1.0);
    let target9 = 0.4 + 1.0 * clamp(action9, -1.0, 1.0);
    let target10 = (-0.25) + 1.0 * clamp(action10, -1.0, 1.0);
    let target11 = 0.0 + 1.0 * clamp(action11, -1.0, 1.0);
    for (var j = 0u; j < 10u; j++) {
        {
            let tau0 = clamp(50.0 * (target0 - q7) - 0.0 * v6, -45.0, 45.0);
            let tau1 = clamp(50.0 * (target1 - q8) - 0.0 * v7, -45.0, 45.0);
            let tau2 = clamp(50.0 * (target2 - q9) - 0.0 * v8, -30.0, 30.0);
            let tau3 = clamp(50.0 * (target3 - q10) - 0.0 * v9, -65.0, 65.0);
            let tau4 = clamp(30.0 * (target4 - q11) - 0.0 * v10, -24.0, 24.0);
            let tau5 = clamp(30.0 * (target5 - q12) - 0.0 * v11, -15.0, 15.0);
            let tau6 = clamp(50.0 * (target6 - q13) - 0.0 * v12, -45.0, 45.0);
            let tau7 = clamp(50.0 * (target7 - q14) - 0.0 * v13, -45.0, 45.0);
            let tau8 = clamp(50.0 * (target8 - q15) - 0.0 * v14, -30.0, 30.0);
            let tau9 = clamp(50.0 * (target9 - q16) - 0.0 * v15, -65.0, 65.0);
            let tau10 = clamp(30.0 * (target10 - q17) - 0.0 * v16, -24.0, 24.0);
            let tau11 = clamp(30.0 * (target11 - q18) - 0.0 * v17, -15.0, 15.0);
            var qacc0 = force0 - bias0;
            var qacc1 = force1 - bias1;
            var qacc2 = force2 - bias2;
            var qacc3 = force3 - bias3;
            var qacc4 = force4 - bias4;
            var qacc5 = force5 - bias5;
            var qacc6 = force6 - bias6 + tau0;
            var qacc7 = force7 - bias7 + tau1;
            var qacc8 = force8 - bias8 + tau2;
            var qacc9 = force9 - bias9 + tau3;
            var qacc10 = force10 - bias10 + tau4;
            var qacc11 = force11 - bias11 + tau5;
            var qacc12 = force12 - bias12 + tau6;
            var qacc13 = force13 - bias13 + tau7;
            var qacc14 = force14 - bias14 + tau8;
            var qacc15 = force15 - bias15 + tau9;
            var qacc16 = force16 - bias16 + tau10;
            var qacc17 = force17 - bias17 + tau11;
            qacc16 -= mass_matrix17_16 * qacc17;
            qacc15 -= mass_matrix17_15 * qacc17;
            qacc14 -= mass_matrix17_14 * qacc17;
            qacc13 -= mass_matrix17_13 * qacc17;
            qacc12 -= mass_matrix17_12 * qacc17;
            qacc5 -= mass_matrix17_5 * qacc17;
            qacc4 -= mass_matrix17_4 * qacc17;
            qacc3 -= mass_matrix17_3 * qacc17;
            qacc2 -= mass_matrix17_2 * qacc17;
            qacc1 -= mass_matrix17_1 * qacc17;
            qacc0 -= mass_matrix17_0 * qacc17;
            qacc15 -= mass_matrix16_15 * qacc16;
            qacc14 -= mass_matrix16_14 * qacc16;
            qacc13 -= mass_matrix16_13 * qacc16;
            qacc12 -= mass_matrix16_12 * qacc16;
            qacc5 -= mass_matrix16_5 * qacc16;
            qacc4 -= mass_matrix16_4 * qacc16;
            qacc3 -= mass_matrix16_3 * qacc16;
            qacc2 -= mass_matrix16_2 * qacc16;
            qacc1 -= mass_matrix16_1 * qacc16;
            qacc0 -= mass_matrix16_0 * qacc16;
            qacc14 -= mass_matrix15_14 * qacc15;
            qacc13 -= mass_matrix15_13 * qacc15;
            qacc12 -= mass_matrix15_12 * qacc15;
            qacc5 -= mass_matrix15_5 * qacc15;
            qacc4 -= mass_matrix15_4 * qacc15;
            qacc3 -= mass_matrix15_3 * qacc15;
            qacc2 -= mass_matrix15_2 * qacc15;
            qacc1 -= mass_matrix15_1 * qacc15;
            qacc0 -= mass_matrix15_0 * qacc15;
            qacc13 -= mass_matrix14_13 * qacc14;
            qacc12 -= mass_matrix14_12 * qacc14;
            qacc5 -= mass_matrix14_5 * qacc14;
            qacc4 -= mass_matrix14_4 * qacc14;
            qacc3 -= mass_matrix14_3 * qacc14;
            qacc2 -= mass_matrix14_2 * qacc14;
            qacc1 -= mass_matrix14_1 * qacc14;
            qacc0 -= mass_matrix14_0 * qacc14;
            qacc12 -= mass_matrix13_12 * qacc13;
            qacc5 -= mass_matrix13_5 * qacc13;
            qacc4 -= mass_matrix13_4 * qacc13;
            qacc3 -= mass_matrix13_3 * qacc13;
            qacc2 -= mass_matrix13_2 * qacc13;
            qacc1 -= mass_matrix13_1 * qacc13;
            qacc0 -= mass_matrix13_0 * qacc13;
            qacc5 -= mass_matrix12_5 * qacc12;
            qacc4 -= mass_matrix12_4 * qacc12;
            qacc3 -= mass_matrix12_3 * qacc12;
            qacc2 -= mass_matrix12_2 * qacc12;
            qacc1 -= mass_matrix12_1 * qacc12;
            qacc0 -= mass_matrix12_0 * qacc12;
            qacc10 -= mass_matrix11_10 * qacc11;
            qacc9 -= mass_matrix11_9 * qacc11;
            qacc8 -= mass_matrix11_8 * qacc11;
            qacc7 -= mass_matrix11_7 * qacc11;
            qacc6 -= mass_matrix11_6 * qacc11;
            qacc5 -= mass_matrix11_5 * qacc11;
            qacc4 -= mass_matrix11_4 * qacc11;
            qacc3 -= mass_matrix11_3 * qacc11;
            qacc2 -= mass_matrix11_2 * qacc11;
            qacc1 -= mass_matrix11_1 * qacc11;
            qacc0 -= mass_matrix11_0 * qacc11;
            qacc9 -= mass_matrix10_9 * qacc10;
            qacc8 -= mass_matrix10_8 * qacc10;
            qacc7 -= mass_matrix10_7 * qacc10;
            qacc6 -= mass_matrix10_6 * qacc10;
            qacc5 -= mass_matrix10_5 * qacc10;
            qacc4 -= mass_matrix10_4 * qacc10;
            qacc3 -= mass_matrix10_3 * qacc10;
            qacc2 -= mass_matrix10_2 * qacc10;
            qacc1 -= mass_matrix10_1 * qacc10;
            qacc0 -= mass_matrix10_0 * qacc10;
            qacc8 -= mass_matrix9_8 * qacc9;
            qacc7 -= mass_matrix9_7 * qacc9;
            qacc6 -= mass_matrix9_6 * qacc9;
            qacc5 -= mass_matrix9_5 * qacc9;
            qacc4 -= mass_matrix9_4 * qacc9;
            qacc3 -= mass_matrix9_3 * qacc9;
            qacc2 -= mass_matrix9_2 * qacc9;
            qacc1 -= mass_matrix9_1 * qacc9;
            qacc0 -= mass_matrix9_0 * qacc9;
            qacc7 -= mass_matrix8_7 * qacc8;
            qacc6 -= mass_matrix8_6 * qacc8;
            qacc5 -= mass_matrix8_5 * qacc8;
            qacc4 -= mass_matrix8_4 * qacc8;
            qacc3 -= mass_matrix8_3 * qacc8;
            qacc2 -= mass_matrix8_2 * qacc8;
            qacc1 -= mass_matrix8_1 * qacc8;
            qacc0 -= mass_matrix8_0 * qacc8;
            qacc6 -= mass_matrix7_6 * qacc7;
            qacc5 -= mass_matrix7_5 * qacc7;
            qacc4 -= mass_matrix7_4 * qacc7;
            qacc3 -= mass_matrix7_3 * qacc7;
            qacc2 -= mass_matrix7_2 * qacc7;
            qacc1 -= mass_matrix7_1 * qacc7;
            qacc0 -= mass_matrix7_0 * qacc7;
            qacc5 -= mass_matrix6_5 * qacc6;
            qacc4 -= mass_matrix6_4 * qacc6;
            qacc3 -= mass_matrix6_3 * qacc6;
            qacc2 -= mass_matrix6_2 * qacc6;
            qacc1 -= mass_matrix6_1 * qacc6;
            qacc0 -= mass_matrix6_0 * qacc6;
            qacc4 -= mass_matrix5_4 * qacc5;
            qacc3 -= mass_matrix5_3 * qacc5;
            qacc2 -= mass_matrix5_2 * qacc5;
            qacc1 -= mass_matrix5_1 * qacc5;
            qacc0 -= mass_matrix5_0 * qacc5;
            qacc3 -= mass_matrix4_3 * qacc4;
            qacc2 -= mass_matrix4_2 * qacc4;
            qacc1 -= mass_matrix4_1 * qacc4;
            qacc0 -= mass_matrix4_0 * qacc4;
            qacc2 -= mass_matrix3_2 * qacc3;
            qacc1 -= mass_matrix3_1 * qacc3;
            qacc0 -= mass_matrix3_0 * qacc3;
            qacc1 -= mass_matrix2_1 * qacc2;
            qacc0 -= mass_matrix2_0 * qacc2;
            qacc0 -= mass_matrix1_0 * qacc1;
            qacc0 *= inv_pivot0;
            qacc1 *= inv_pivot1;
            qacc2 *= inv_pivot2;
            qacc3 *= inv_pivot3;
            qacc4 *= inv_pivot4;
            qacc5 *= inv_pivot5;
            qacc6 *= inv_pivot6;
            qacc7 *= inv_pivot7;
            qacc8 *= inv_pivot8;
            qacc9 *= inv_pivot9;
            qacc10 *= inv_pivot10;
            qacc11 *= inv_pivot11;
            qacc12 *= inv_pivot12;
            qacc13 *= inv_pivot13;
            qacc14 *= inv_pivot14;
            qacc15 *= inv_pivot15;
            qacc16 *= inv_pivot16;
            qacc17 *= inv_pivot17;
            qacc1 -= mass_matrix1_0 * qacc0;
            qacc2 -= mass_matrix2_1 * qacc1;
            qacc2 -= mass_matrix2_0 * qacc0;
            qacc3 -= mass_matrix3_2 * qacc2;
            qacc3 -= mass_matrix3_1 * qacc1;
            qacc3 -= mass_matrix3_0 * qacc0;
            qacc4 -= mass_matrix4_3 * qacc3;
            qacc4 -= mass_matrix4_2 * qacc2;
            qacc4 -= mass_matrix4_1 * qacc1;
            qacc4 -= mass_matrix4_0 * qacc0;
            qacc5 -= mass_matrix5_4 * qacc4;
            qacc5 -= mass_matrix5_3 * qacc3;
            qacc5 -= mass_matrix5_2 * qacc2;
            qacc5 -= mass_matrix5_1 * qacc1;
            qacc5 -= mass_matrix5_0 * qacc0;
            qacc6 -= mass_matrix6_5 * qacc5;
            qacc6 -= mass_matrix6_4 * qacc4;
            qacc6 -= mass_matrix6_3 * qacc3;
            qacc6 -= mass_matrix6_2 * qacc2;
            qacc6 -= mass_matrix6_1 * qacc1;
            qacc6 -= mass_matrix6_0 * qacc0;
            qacc7 -= mass_matrix7_6 * qacc6;
            qacc7 -= mass_matrix7_5 * qacc5;
            qacc7 -= mass_matrix7_4 * qacc4;
            qacc7 -= mass_matrix7_3 * qacc3;
            qacc7 -= mass_matrix7_2 * qacc2;
            qacc7 -= mass_matrix7_1 * qacc1;
            qacc7 -= mass_matrix7_0 * qacc0;
            qacc8 -= mass_matrix8_7 * qacc7;
            qacc8 -= mass_matrix8_6 * qacc6;
            qacc8 -= mass_matrix8_5 * qacc5;
            qacc8 -= mass_matrix8_4 * qacc4;
            qacc8 -= mass_matrix8_3 * qacc3;
            qacc8 -= mass_matrix8_2 * qacc2;
            qacc8 -= mass_matrix8_1 * qacc1;
            qacc8 -= mass_matrix8_0 * qacc0;
            qacc9 -= mass_matrix9_8 * qacc8;
            qacc9 -= mass_matrix9_7 * qacc7;
            qacc9 -= mass_matrix9_6 * qacc6;
            qacc9 -= mass_matrix9_5 * qacc5;
            qacc9 -= mass_matrix9_4 * qacc4;
            qacc9 -= mass_matrix9_3 * qacc3;
            qacc9 -= mass_matrix9_2 * qacc2;
            qacc9 -= mass_matrix9_1 * qacc1;
            qacc9 -= mass_matrix9_0 * qacc0;
            qacc10 -= mass_matrix10_9 * qacc9;
            qacc10 -= mass_matrix10_8 * qacc8;
            qacc10 -= mass_matrix10_7 * qacc7;
            qacc10 -= mass_matrix10_6 * qacc6;
            qacc10 -= mass_matrix10_5 * qacc5;
            qacc10 -= mass_matrix10_4 * qacc4;
            qacc10 -= mass_matrix10_3 * qacc3;
            qacc10 -= mass_matrix10_2 * qacc2;
            qacc10 -= mass_matrix10_1 * qacc1;
            qacc10 -= mass_matrix10_0 * qacc0;
            qacc11 -= mass_matrix11_10 * qacc10;
            qacc11 -= mass_matrix11_9 * qacc9;
            qacc11 -= mass_matrix11_8 * qacc8;
            qacc11 -= mass_matrix11_7 * qacc7;
            qacc11 -= mass_matrix11_6 * qacc6;
            qacc11 -= mass_matrix11_5 * qacc5;
            qacc11 -= mass_matrix11_4 * qacc4;
            qacc11 -= mass_matrix11_3 * qacc3;
            qacc11 -= mass_matrix11_2 * qacc2;
            qacc11 -= mass_matrix11_1 * qacc1;
            qacc11 -= mass_matrix11_0 * qacc0;
            qacc12 -= mass_matrix12_5 * qacc5;
            qacc12 -= mass_matrix12_4 * qacc4;
            qacc12 -= mass_matrix12_3 * qacc3;
            qacc12 -= mass_matrix12_2 * qacc2;
            qacc12 -= mass_matrix12_1 * qacc1;
            qacc12 -= mass_matrix12_0 * qacc0;
            qacc13 -= mass_matrix13_12 * qacc12;
            qacc13 -= mass_matrix13_5 * qacc5;
            qacc13 -= mass_matrix13_4 * qacc4;
            qacc13 -= mass_matrix13_3 * qacc3;
            qacc13 -= mass_matrix13_2 * qacc2;
            qacc13 -= mass_matrix13_1 * qacc1;
            qacc13 -= mass_matrix13_0 * qacc0;
            qacc14 -= mass_matrix14_13 * qacc13;
            qacc14 -= mass_matrix14_12 * qacc12;
            qacc14 -= mass_matrix14_5 * qacc5;
            qacc14 -= mass_matrix14_4 * qacc4;
            qacc14 -= mass_matrix14_3 * qacc3;
            qacc14 -= mass_matrix14_2 * qacc2;
            qacc14 -= mass_matrix14_1 * qacc1;
            qacc14 -= mass_matrix14_0 * qacc0;
            qacc15 -= mass_matrix15_14 * qacc14;
            qacc15 -= mass_matrix15_13 * qacc13;
            qacc15 -= mass_matrix15_12 * qacc12;
            qacc15 -= mass_matrix15_5 * qacc5;
            qacc15 -= mass_matrix15_4 * qacc4;
            qacc15 -= mass_matrix15_3 * qacc3;
            qacc15 -= mass_matrix15_2 * qacc2;
            qacc15 -= mass_matrix15_1 * qacc1;
            qacc15 -= mass_matrix15_0 * qacc0;
            qacc16 -= mass_matrix16_15 * qacc15;
            qacc16 -= mass_matrix16_14 * qacc14;
            qacc16 -= mass_matrix16_13 * qacc13;
            qacc16 -= mass_matrix16_12 * qacc12;
            qacc16 -= mass_matrix16_5 * qacc5;
            qacc16 -= mass_matrix16_4 * qacc4;
            qacc16 -= mass_matrix16_3 * qacc3;
            qacc16 -= mass_matrix16_2 * qacc2;
            qacc16 -= mass_matrix16_1 * qacc1;
            qacc16 -= mass_matrix16_0 * qacc0;
            qacc17 -= mass_matrix17_16 * qacc16;
            qacc17 -= mass_matrix17_15 * qacc15;
            qacc17 -= mass_matrix17_14 * qacc14;
            qacc17 -= mass_matrix17_13 * qacc13;
            qacc17 -= mass_matrix17_12 * qacc12;
            qacc17 -= mass_matrix17_5 * qacc5;
            qacc17 -= mass_matrix17_4 * qacc4;
            qacc17 -= mass_matrix17_3 * qacc3;
            qacc17 -= mass_matrix17_2 * qacc2;
            qacc17 -= mass_matrix17_1 * qacc1;
            qacc17 -= mass_matrix17_0 * qacc0;
            v0 += 0.002 * qacc0;
            v1 += 0.002 * qacc1;
            v2 += 0.002 * qacc2;
            v3 += 0.002 * qacc3;
            v4 += 0.002 * qacc4;
            v5 += 0.002 * qacc5;
            v6 += 0.002 * qacc6;
            v7 += 0.002 * qacc7;
            v8 += 0.002 * qacc8;
            v9 += 0.002 * qacc9;
            v10 += 0.002 * qacc10;
            v11 += 0.002 * qacc11;
            v12 += 0.002 * qacc12;
            v13 += 0.002 * qacc13;
            v14 += 0.002 * qacc14;
            v15 += 0.002 * qacc15;
            v16 += 0.002 * qacc16;
            v17 += 0.002 * qacc17;
            q0 += 0.002 * v0;
            q1 += 0.002 * v1;
            q2 += 0.002 * v2;
            {
                let quat_next = quat_integrate_body(vec4<f32>(q3, q4, q5, q6), vec3<f32>(v3, v4, v5), 0.002);
                q3 = quat_next.x;
                q4 = quat_next.y;
                q5 = quat_next.z;
                q6 = quat_next.w;
            }
            q7 += 0.002 * v6;
            q8 += 0.002 * v7;
            q9 += 0.002 * v8;
            q10 += 0.002 * v9;
            q11 += 0.002 * v10;
            q12 += 0.002 * v11;
            q13 += 0.002 * v12;
            q14 += 0.002 * v13;
            q15 += 0.002 * v14;
            q16 += 0.002 * v15;
            q17 += 0.002 * v16;
            q18 += 0.002 * v17;
        }
    }
    // ---- encode the next row ----
    let quat_out = vec4<f32>(q3, q4, q5, q6);
    let omega_out = vec3<f32>(v3, v4, v5);
    let v_lin_out = vec3<f32>(v0, v1, v2);
    let grav_out = quat_rotate_inv(quat_out, vec3<f32>(0.0, 0.0, -1.0));
    let v_imu_out = quat_rotate_inv(quat_out, v_lin_out) + cross(omega_out, imu_offset);
    let phase_out = (phase_in + frequency_in * 0.02) % 1.0;
    let gate = select(0.0, 1.0, frequency_in > 1e-8 && length(command_in) > 0.01);
    let two_pi_phase = 6.283185307179586 * phase_out;
    out[base_state + 0u] = 1.0 * (grav_out.x) + 0.0;
    out[base_state + 3u] = 0.6666667 * (omega_out.x) + 0.0;
    out[base_state + 51u] = 0.7407407 * (v_imu_out.x) + (-0.8518519);
    out[base_state + 30u] = 1.0 * (command_in.x) + 0.0;
    out[base_state + 1u] = 1.0 * (grav_out.y) + 0.0;
    out[base_state + 4u] = 0.6666667 * (omega_out.y) + 0.0;
    out[base_state + 52u] = 2.0 * (v_imu_out.y) + 0.0;
    out[base_state + 31u] = 1.0 * (command_in.y) + 0.0;
    out[base_state + 2u] = 1.0 * (grav_out.z) + 0.0;
    out[base_state + 5u] = 0.6666667 * (omega_out.z) + 0.0;
    out[base_state + 53u] = 2.0 * (v_imu_out.z) + 0.0;
    out[base_state + 32u] = 1.0 * (command_in.z) + 0.0;
    out[base_state + 47u] = 1.0 * (quat_out.x) + 0.0;
    out[base_state + 48u] = 1.0 * (quat_out.y) + 0.0;
    out[base_state + 49u] = 1.0 * (quat_out.z) + 0.0;
    out[base_state + 50u] = 1.0 * (quat_out.w) + 0.0;
    out[base_state + 6u] = 0.5167959 * (q7) + 0.059431523;
    out[base_state + 18u] = 0.05 * (v6) + 0.0;
    out[base_state + 35u] = 1.0 * (action0) + 0.0;
    out[base_state + 7u] = 0.84388185 * (q8) + (-0.53586495);
    out[base_state + 19u] = 0.05 * (v7) + 0.0;
    out[base_state + 36u] = 1.0 * (action1) + 0.0;
    out[base_state + 8u] = 0.8 * (q9) + 0.0;
    out[base_state + 20u] = 0.05 * (v8) + 0.0;
    out[base_state + 37u] = 1.0 * (action2) + 0.0;
    out[base_state + 9u] = 0.70422536 * (q10) + (-0.8239437);
    out[base_state + 21u] = 0.05 * (v9) + 0.0;
    out[base_state + 38u] = 1.0 * (action3) + 0.0;
    out[base_state + 10u] = 1.1627907 * (q11) + 0.30232558;
    out[base_state + 22u] = 0.05 * (v10) + 0.0;
    out[base_state + 39u] = 1.0 * (action4) + 0.0;
    out[base_state + 11u] = 1.4492754 * (q12) + 0.0;
    out[base_state + 23u] = 0.05 * (v11) + 0.0;
    out[base_state + 40u] = 1.0 * (action5) + 0.0;
    out[base_state + 12u] = 0.5167959 * (q13) + 0.059431523;
    out[base_state + 24u] = 0.05 * (v12) + 0.0;
    out[base_state + 41u] = 1.0 * (action6) + 0.0;
    out[base_state + 13u] = 0.84388185 * (q14) + 0.53586495;
    out[base_state + 25u] = 0.05 * (v13) + 0.0;
    out[base_state + 42u] = 1.0 * (action7) + 0.0;
    out[base_state + 14u] = 0.8 * (q15) + 0.0;
    out[base_state + 26u] = 0.05 * (v14) + 0.0;
    out[base_state + 43u] = 1.0 * (action8) + 0.0;
    out[base_state + 15u] = 0.70422536 * (q16) + (-0.8239437);
    out[base_state + 27u] = 0.05 * (v15) + 0.0;
    out[base_state + 44u] = 1.0 * (action9) + 0.0;
    out[base_state + 16u] = 1.1627907 * (q17) + 0.30232558;
    out[base_state + 28u] = 0.05 * (v16) + 0.0;
    out[base_state + 45u] = 1.0 * (action10) + 0.0;
    out[base_state + 17u] = 1.4492754 * (q18) + 0.0;
    out[base_state + 29u] = 0.05 * (v17) + 0.0;
    out[base_state + 46u] = 1.0 * (action11) + 0.0;
    out[base_state + 33u] = 1.0 * (cos(two_pi_phase) * gate) + 0.0;
    out[base_state + 34u] = 1.0 * (sin(two_pi_phase) * gate) + 0.0;
    out[base_state + 54u] = 2.5 * (q2) + (-1.0);
    out[base_state + 55u] = 2.0 * (phase_out) + (-1.0);
    out[base_state + 56u] = 2.0 * (frequency_in) + (-3.0);
}

@compute @workgroup_size(64)
fn wm_physics_forward(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.batch) {
        return;
    }
    wm_sample(gid.x);
}
