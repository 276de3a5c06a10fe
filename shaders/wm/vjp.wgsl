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
