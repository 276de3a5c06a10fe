// World-model physics step, forward (docs/wm.md, "The burn operation"): invocation i maps row i
// of `state_in` under `action_in[i]` with the residual force `force_in[i]` to `out[i]`. The
// body, `wm_sample()`, is generated for the robot's tree and the task's row layout when the
// pipeline is created (src/sim/codegen/wm.rs; the f64 reference is src/wm/step.rs).
// Bindings 0-4: wm/common.wgsl; then
//   5 out       storage rw    array<f32>  [batch, D] next rows
//!include wm/common.wgsl

@group(0) @binding(5) var<storage, read_write> out: array<f32>;

//!include wm/step_generated.wgsl

@compute @workgroup_size(64)
fn wm_physics_forward(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.batch) {
        return;
    }
    wm_sample(gid.x);
}
