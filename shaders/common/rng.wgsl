// Counter-based random numbers: a 4x32-bit hash of (key0, key1, key2, key3), the PCG-style 4D
// hash of Jarzynski & Olano, "Hash Functions for GPU Rendering" (JCGT 2020). No state: the
// same key gives the same numbers on every adapter, so an env's episode depends only on
// (seed, env, counter). Rust twin: src/envs/rng.rs.

fn rng_hash4(key: vec4<u32>) -> vec4<u32> {
    var v = key * 1664525u + vec4<u32>(1013904223u);
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v = v ^ (v >> vec4<u32>(16u));
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// Four uniforms in [0, 1) (24-bit resolution).
fn rng_uniform4(key: vec4<u32>) -> vec4<f32> {
    return vec4<f32>(rng_hash4(key) >> vec4<u32>(8u)) * (1.0 / 16777216.0);
}
