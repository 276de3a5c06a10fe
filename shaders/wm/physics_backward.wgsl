// World-model physics step, backward (docs/wm.md, "The burn operation"): invocation i writes
// the vector-Jacobian product of the step at row i, given grad_in[i] = dL/d(next row i): dL/d
// state, action, force (M and b held constant, as the f64 reference src/wm/step.rs). The body,
// `wm_sample()`, is generated per robot and row layout (src/sim/codegen/wm.rs).
// Bindings 0-4: wm/common.wgsl; then
//   5 grad_in   storage rw    array<f32>  [batch, D]
//   6 g_state   storage rw    array<f32>  [batch, D]
//   7 g_action  storage rw    array<f32>  [batch, NU]
//   8 g_force   storage rw    array<f32>  [batch, NV]
//!include wm/common.wgsl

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
