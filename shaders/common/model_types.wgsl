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
