// IntegrateQuat: batched body-frame quaternion integration, q_i <- normalize(q_i * exp(w_i sim_dt/2)),
// repeated `steps` times per dispatch.
// Bindings (group 0):
//   0 params  : uniform IntegrateQuatParams (count, steps, sim_dt)
//   1 omegas  : storage read       array<vec4<f32>>  body-frame angular velocity (xyz, w unused)
//   2 quats   : storage read_write array<vec4<f32>>  quaternions (w, x, y, z), updated in place
// Invocation i handles element i; invocations with i >= count do nothing.
//!include common/quat.wgsl

struct IntegrateQuatParams {
    count: u32,
    steps: u32,
    sim_dt: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: IntegrateQuatParams;
@group(0) @binding(1) var<storage, read> omegas: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> quats: array<vec4<f32>>;

const WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn integrate_quat(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= params.count) {
        return;
    }
    let w = omegas[i].xyz;
    var q = quats[i];
    for (var s = 0u; s < params.steps; s = s + 1u) {
        q = quat_integrate_body(q, w, params.sim_dt);
    }
    quats[i] = q;
}
