// Loader of an imagination env (src/ft/judge.rs): invocation i decodes world-model row i of
// `next_in` into the simulator state the task kernel then scores, and row i of `state_in` into
// the task state the transition starts from. The body, `wm_load()`, is generated from the
// world model's codec when the pipeline is created (src/sim/codegen/wm.rs, `wm_load_wgsl`).
// Bindings (group 0), row-major tensors [batch, D]:
//   0 params    uniform  WmParams (src/wm/gpu.rs)
//   1 state_in  storage rw    array<f32>  [batch, D] the states transitions start from
//   2 next_in   storage rw    array<f32>  [batch, D] the states they reach
//   3 state     storage rw    array<f32>  sim state [NQ + NV][batch]
//   4 task      storage rw    array<f32>  task state [NTASK][batch]
// The row bindings are read_write: burn pools tensors in shared buffers.
//!include common/quat.wgsl

//!include wm/params.wgsl

@group(0) @binding(0) var<uniform> params: WmParams;
@group(0) @binding(1) var<storage, read_write> state_in: array<f32>;
@group(0) @binding(2) var<storage, read_write> next_in: array<f32>;
@group(0) @binding(3) var<storage, read_write> state: array<f32>;
@group(0) @binding(4) var<storage, read_write> task: array<f32>;

//!include envs/judge_generated.wgsl

@compute @workgroup_size(64)
fn judge_load(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.batch) {
        return;
    }
    wm_load(gid.x, params.batch);
}
