// World-model physics step, forward (issue 11): invocation i maps row i of `state_in` under
// `action_in[i]` with the residual force `force_in[i]` to `out[i]`. The body, `wm_sample()`, is
// generated for the robot's tree and the task's row layout when the pipeline is created
// (src/sim/codegen/wm.rs; the f64 reference is src/wm/step.rs).
// Bindings (group 0), tensors row-major [batch, width]; the tensor bindings are read_write
// because burn pools tensors in shared buffers (one buffer may hold an input and the output):
//   0 params    uniform  WmParams   batch size
//   1 bodies    storage read  array<BodyParams>  the model (nominal)
//   2 state_in  storage rw    array<f32>  [batch, D] normalized world-model rows
//   3 action_in storage rw    array<f32>  [batch, NU]
//   4 force_in  storage rw    array<f32>  [batch, NV] residual generalized forces
//   5 out       storage rw    array<f32>  [batch, D] next rows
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
@group(0) @binding(5) var<storage, read_write> out: array<f32>;

//!include wm/step_generated.wgsl

@compute @workgroup_size(64)
fn wm_physics_forward(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.batch) {
        return;
    }
    wm_sample(gid.x);
}
