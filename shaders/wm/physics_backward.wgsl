// World-model physics step, backward (issue 11): invocation i writes the vector-Jacobian
// product of the step at row i, given grad_in[i] = dL/d(next row i): dL/d state, action, force
// (M and b held constant, as the f64 reference src/wm/step.rs). The body, `wm_sample()`, is
// generated per robot and row layout (src/sim/codegen/wm.rs).
// Bindings (group 0), tensors row-major [batch, width]; the tensor bindings are read_write
// because burn pools tensors in shared buffers (one buffer may hold an input and the output):
//   0 params    uniform  WmParams
//   1 bodies    storage read  array<BodyParams>
//   2 state_in  storage rw    array<f32>  [batch, D]
//   3 action_in storage rw    array<f32>  [batch, NU]
//   4 force_in  storage rw    array<f32>  [batch, NV]
//   5 grad_in   storage rw    array<f32>  [batch, D]
//   6 g_state   storage rw    array<f32>  [batch, D]
//   7 g_action  storage rw    array<f32>  [batch, NU]
//   8 g_force   storage rw    array<f32>  [batch, NV]
//!include common/quat.wgsl
//!include common/model_types.wgsl
//!include common/spatial.wgsl
//!include wm/vjp.wgsl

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
@group(0) @binding(5) var<storage, read_write> grad_in: array<f32>;
@group(0) @binding(6) var<storage, read_write> g_state: array<f32>;
@group(0) @binding(7) var<storage, read_write> g_action: array<f32>;
@group(0) @binding(8) var<storage, read_write> g_force: array<f32>;

//!include wm/step_generated.wgsl

@compute @workgroup_size(64)
fn wm_physics_backward(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.batch) {
        return;
    }
    wm_sample(gid.x);
}
