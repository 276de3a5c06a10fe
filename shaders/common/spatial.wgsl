// Small rigid-body helpers shared by the model-specialised kernels (src/sim/codegen.rs).
// Conventions as docs/conventions.md: spatial vectors [angular; linear], body quantities in
// body coordinates, a spatial inertia as (mass m, centre of mass c, rotational inertia Ic about c).

fn quat_to_mat(q: vec4<f32>) -> mat3x3<f32> {
    let w = q.x; let x = q.y; let y = q.z; let z = q.w;
    return mat3x3<f32>(
        vec3<f32>(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        vec3<f32>(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        vec3<f32>(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
    );
}

// Rotation by `angle` about the unit axis `a`.
fn axis_angle_mat(a: vec3<f32>, angle: f32) -> mat3x3<f32> {
    let c = cos(angle); let s = sin(angle); let t = 1.0 - c;
    return mat3x3<f32>(
        vec3<f32>(t * a.x * a.x + c, t * a.x * a.y + s * a.z, t * a.x * a.z - s * a.y),
        vec3<f32>(t * a.x * a.y - s * a.z, t * a.y * a.y + c, t * a.y * a.z + s * a.x),
        vec3<f32>(t * a.x * a.z + s * a.y, t * a.y * a.z - s * a.x, t * a.z * a.z + c),
    );
}

// Spatial inertia (m, c, Ic) times motion (w, v): the force (n, f), angular part.
fn inertia_mul_ang(m: f32, c: vec3<f32>, ic: mat3x3<f32>, w: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return ic * w + m * cross(c, cross(w, c)) + m * cross(c, v);
}

// Linear part of the same product.
fn inertia_mul_lin(m: f32, c: vec3<f32>, w: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return m * (v - cross(c, w));
}

// Inertia of a point mass m at offset d: m (|d|² I - d dᵀ).
fn parallel_axis(d: vec3<f32>, m: f32) -> mat3x3<f32> {
    let e = dot(d, d);
    return mat3x3<f32>(
        vec3<f32>(e - d.x * d.x, -d.y * d.x, -d.z * d.x),
        vec3<f32>(-d.x * d.y, e - d.y * d.y, -d.z * d.y),
        vec3<f32>(-d.x * d.z, -d.y * d.z, e - d.z * d.z),
    ) * m;
}

// x is finite and |x| < limit.
fn finite_below(x: f32, limit: f32) -> bool {
    return x == x && abs(x) < limit;
}
