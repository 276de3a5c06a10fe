// StepPhysics: advance every env by `params.substeps` physics steps of `sim_dt` (one control step)
// in one dispatch; the env's state stays in registers between substeps. Invocation `env`
// simulates env `env`: forward kinematics, RNEA bias, CRBA + tree-sparse LTDL, PD actuation
// with implicit joint damping and smooth friction loss, and a velocity-level soft-constraint
// solver (projected Gauss-Seidel on the Delassus matrix J M^-1 J^T of contact normal + 2
// tangent rows with an elliptic Coulomb cone and of violated joint-limit rows, MuJoCo-style
// reference accelerations and regularization), then semi-implicit Euler. docs/contact.md.
// The body of the step, `step_env()`, is generated for the model's kinematic tree when the
// pipeline is created (src/sim/codegen/): every loop over bodies, dofs and rows unrolled, so
// that all per-env scratch lives in registers instead of dynamically indexed arrays.
// Bindings (group 0):
//   0 params     uniform SimParams
//   1 bodies     storage read  array<BodyParams>     the model, shared by all envs
//   2 dofs       storage read  array<DofParams>      actuated joints (action order)
//   3 contacts   storage read  array<ContactParams>  contact spheres
//   4 terrain    storage read  array<f32>            heightfield samples (row-major, y then x)
//   5 env_params storage read  array<f32>            [NPARAM][num_envs] randomized parameters
//   6 state      storage rw    array<f32>            [NQ + NV][num_envs]: q then v
//   7 ctrl       storage read  array<f32>            [NU][num_envs] PD position targets
//   8 aux        storage rw    array<f32>            [NAUX][num_envs]: status, qacc, actuator
//                                                    force, contact force (world), warm-start impulses
//   9 residual   storage rw    array<f32>            [substeps][NV][num_envs] residual generalized
//                                                    force of each substep, written only when the
//                                                    step is generated with report_residual (else 1 element)
// Buffers are component-major (`x[i * num_envs + env]`) so neighbouring invocations touch
// neighbouring addresses. An env whose status is non-zero is not stepped until it is reset.
//!include sim/model_sizes.wgsl
//!include common/quat.wgsl
//!include common/model_types.wgsl
//!include common/spatial.wgsl
//!include common/terrain.wgsl
//!include common/sim_slots.wgsl

struct SimParams {
    num_envs: u32,
    substeps: u32,
    solver_iterations: u32,
    terrain_kind: u32,
    gravity: vec4<f32>,
    sim_dt: f32,
    timeconst: f32,
    dampratio: f32,
    impedance: f32,
    hf_nx: u32,
    hf_ny: u32,
    hf_cell: f32,
    max_speed: f32,
    // heightfield origin (x, y of sample [0, 0]), plane / base height (z)
    hf_origin: vec4<f32>,
    // impedance of the friction (tangent) rows
    friction_impedance: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> bodies: array<BodyParams>;
@group(0) @binding(2) var<storage, read> dofs: array<DofParams>;
@group(0) @binding(3) var<storage, read> contacts: array<ContactParams>;
@group(0) @binding(4) var<storage, read> terrain: array<f32>;
@group(0) @binding(5) var<storage, read> env_params: array<f32>;
@group(0) @binding(6) var<storage, read_write> state: array<f32>;
@group(0) @binding(7) var<storage, read> ctrl: array<f32>;
@group(0) @binding(8) var<storage, read_write> aux: array<f32>;
@group(0) @binding(9) var<storage, read_write> residual: array<f32>;

const WORKGROUP_SIZE: u32 = 64u;


// Velocity scale of the smooth friction-loss law (rad/s or m/s).
const FRICTION_VEL: f32 = 0.05;

var<private> env_id: u32;

fn ep(slot: u32) -> f32 {
    return env_params[slot * params.num_envs + env_id];
}

fn aux_idx(slot: u32) -> u32 {
    return slot * params.num_envs + env_id;
}

// Terrain height and unit normal under (x, y).
fn terrain_height(x: f32, y: f32) -> vec4<f32> {
    return terrain_at(params.terrain_kind, params.hf_nx, params.hf_ny, params.hf_cell, params.hf_origin, x, y);
}

//!include sim/step_generated.wgsl

@compute @workgroup_size(WORKGROUP_SIZE)
fn step_physics(@builtin(global_invocation_id) gid: vec3<u32>) {
    env_id = gid.x;
    if (env_id >= params.num_envs) {
        return;
    }
    if (aux[aux_idx(A_STATUS)] != 0.0) {
        return;
    }
    step_env();
}
