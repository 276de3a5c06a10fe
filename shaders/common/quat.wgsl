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
