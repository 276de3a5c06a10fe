// Overlap tests of the sensor geoms (oriented boxes, capsules), as the CPU oracle's
// `envs::reference::{boxes_overlap, segment_distance}`.

// Separating-axis overlap test of two oriented boxes (centre, rotation, half sizes).
fn boxes_overlap(ca: vec3<f32>, ra: mat3x3<f32>, ha: vec3<f32>, cb: vec3<f32>, rb: mat3x3<f32>, hb: vec3<f32>) -> bool {
    let t = cb - ca;
    for (var k = 0u; k < 15u; k++) {
        var axis: vec3<f32>;
        if (k < 3u) {
            axis = ra[k];
        } else if (k < 6u) {
            axis = rb[k - 3u];
        } else {
            axis = cross(ra[(k - 6u) / 3u], rb[(k - 6u) % 3u]);
        }
        if (dot(axis, axis) < 1e-10) {
            continue;
        }
        let pa = ha.x * abs(dot(ra[0], axis)) + ha.y * abs(dot(ra[1], axis)) + ha.z * abs(dot(ra[2], axis));
        let pb = hb.x * abs(dot(rb[0], axis)) + hb.y * abs(dot(rb[1], axis)) + hb.z * abs(dot(rb[2], axis));
        if (abs(dot(t, axis)) > pa + pb) {
            return false;
        }
    }
    return true;
}

// Closest distance between segments p0-p1 and q0-q1 (clamped parameters).
fn segment_distance(p0: vec3<f32>, p1: vec3<f32>, q0: vec3<f32>, q1: vec3<f32>) -> f32 {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    var sp = 0.0;
    var tq = 0.0;
    if (a <= 1e-12 && e <= 1e-12) {
        return length(r);
    }
    if (a <= 1e-12) {
        tq = clamp(f / e, 0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if (e <= 1e-12) {
            sp = clamp(-c / a, 0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let den = a * e - b * b;
            if (den > 1e-12) {
                sp = clamp((b * f - c * e) / den, 0.0, 1.0);
            }
            tq = (b * sp + f) / e;
            if (tq < 0.0) {
                tq = 0.0;
                sp = clamp(-c / a, 0.0, 1.0);
            } else if (tq > 1.0) {
                tq = 1.0;
                sp = clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return length((p0 + d1 * sp) - (q0 + d2 * tq));
}

// Do two capsules (segment ends, radius) overlap?
fn capsules_overlap(a0: vec3<f32>, a1: vec3<f32>, ra: f32, b0: vec3<f32>, b1: vec3<f32>, rb: f32) -> bool {
    return segment_distance(a0, a1, b0, b1) < ra + rb;
}
