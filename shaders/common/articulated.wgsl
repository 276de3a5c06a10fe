// Articulated rigid-body routines on one robot per invocation: forward kinematics, RNEA bias
// forces, CRBA mass matrix, and the tree-sparse L^T D L factorization and solve (Featherstone,
// RBDA §6.5). Conventions as docs/conventions.md: spatial vectors [angular; linear], body
// quantities in body coordinates, q = [p, quat wxyz, q_j], v = [v_world, w_body, qd_j].
// Needs from the including kernel: constants NB, NQ, NV, NVNV (= NV*NV), the storage binding
// `bodies: array<BodyParams, NB>` (common/model_types.wgsl), and common/quat.wgsl.
// Works on the invocation's private copies below; the caller fills qpos, qvel and the body
// inertias (b_mass, b_com, b_inertia: possibly randomized) first.

var<private> qpos: array<f32, NQ>;
var<private> qvel: array<f32, NV>;
var<private> b_mass: array<f32, NB>;
var<private> b_com: array<vec3<f32>, NB>;
var<private> b_inertia: array<mat3x3<f32>, NB>;
// parent_from_body and world_from_body of each body.
var<private> xj_rot: array<mat3x3<f32>, NB>;
var<private> xj_pos: array<vec3<f32>, NB>;
var<private> xw_rot: array<mat3x3<f32>, NB>;
var<private> xw_pos: array<vec3<f32>, NB>;
// body spatial velocity (body coordinates).
var<private> vel_ang: array<vec3<f32>, NB>;
var<private> vel_lin: array<vec3<f32>, NB>;
// RNEA scratch: accelerations, then forces.
var<private> acc_ang: array<vec3<f32>, NB>;
var<private> acc_lin: array<vec3<f32>, NB>;
var<private> frc_ang: array<vec3<f32>, NB>;
var<private> frc_lin: array<vec3<f32>, NB>;
// composite inertias (mass, com, inertia about com) for CRBA.
var<private> c_mass: array<f32, NB>;
var<private> c_com: array<vec3<f32>, NB>;
var<private> c_inertia: array<mat3x3<f32>, NB>;
// mass matrix (row-major NV x NV), then its L^T D L factors in place.
var<private> mm: array<f32, NVNV>;
var<private> bias: array<f32, NV>;

fn quat_to_mat(q: vec4<f32>) -> mat3x3<f32> {
    let w = q.x; let x = q.y; let y = q.z; let z = q.w;
    return mat3x3<f32>(
        vec3<f32>(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        vec3<f32>(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        vec3<f32>(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
    );
}

fn axis_angle_mat(a: vec3<f32>, angle: f32) -> mat3x3<f32> {
    let c = cos(angle); let s = sin(angle); let t = 1.0 - c;
    return mat3x3<f32>(
        vec3<f32>(t * a.x * a.x + c, t * a.x * a.y + s * a.z, t * a.x * a.z - s * a.y),
        vec3<f32>(t * a.x * a.y - s * a.z, t * a.y * a.y + c, t * a.y * a.z + s * a.x),
        vec3<f32>(t * a.x * a.z + s * a.y, t * a.y * a.z - s * a.x, t * a.z * a.z + c),
    );
}

fn body_joint_origin(b: u32) -> mat3x3<f32> {
    return mat3x3<f32>(bodies[b].rot0.xyz, bodies[b].rot1.xyz, bodies[b].rot2.xyz);
}

// Load the nominal inertias of the model (callers may scale them afterwards).
fn load_nominal_inertias() {
    for (var b = 0u; b < NB; b++) {
        b_mass[b] = bodies[b].com.w;
        b_com[b] = bodies[b].com.xyz;
        b_inertia[b] = mat3x3<f32>(bodies[b].inertia0.xyz, bodies[b].inertia1.xyz, bodies[b].inertia2.xyz);
    }
}

// Spatial inertia (m, c, Ic) times motion (w, v): returns the force (n, f) as two vec3s.
fn inertia_mul_ang(m: f32, c: vec3<f32>, ic: mat3x3<f32>, w: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return ic * w + m * cross(c, cross(w, c)) + m * cross(c, v);
}
fn inertia_mul_lin(m: f32, c: vec3<f32>, w: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return m * (v - cross(c, w));
}

// Motion-subspace column `k` of body b's joint (body coordinates), angular part.
fn joint_col_ang(b: u32, k: u32) -> vec3<f32> {
    let kind = bodies[b].kind;
    if (kind == KIND_FREE) {
        if (k >= 3u) {
            var e = vec3<f32>(0.0);
            e[k - 3u] = 1.0;
            return e;
        }
        return vec3<f32>(0.0);
    }
    if (kind == KIND_REVOLUTE) {
        return bodies[b].axis.xyz;
    }
    return vec3<f32>(0.0);
}

fn joint_col_lin(b: u32, k: u32) -> vec3<f32> {
    let kind = bodies[b].kind;
    if (kind == KIND_FREE) {
        if (k < 3u) {
            // R^T e_k: row k of R^T is column k of R... i.e. the k-th row of R.
            let r = xj_rot[b];
            return vec3<f32>(r[0][k], r[1][k], r[2][k]);
        }
        return vec3<f32>(0.0);
    }
    if (kind == KIND_PRISMATIC) {
        return bodies[b].axis.xyz;
    }
    return vec3<f32>(0.0);
}

// Forward kinematics: joint and world poses and body velocities from qpos, qvel.
fn forward_kinematics() {
    for (var b = 0u; b < NB; b++) {
        let kind = bodies[b].kind;
        let qi = bodies[b].q_index;
        let vi = bodies[b].v_index;
        var r: mat3x3<f32>;
        var p: vec3<f32>;
        if (kind == KIND_FREE) {
            r = quat_to_mat(vec4<f32>(qpos[qi + 3u], qpos[qi + 4u], qpos[qi + 5u], qpos[qi + 6u]));
            p = vec3<f32>(qpos[qi], qpos[qi + 1u], qpos[qi + 2u]);
        } else if (kind == KIND_REVOLUTE) {
            r = body_joint_origin(b) * axis_angle_mat(bodies[b].axis.xyz, qpos[qi]);
            p = bodies[b].pos.xyz;
        } else {
            r = body_joint_origin(b);
            p = bodies[b].pos.xyz + r * (bodies[b].axis.xyz * qpos[qi]);
        }
        xj_rot[b] = r;
        xj_pos[b] = p;
        let par = bodies[b].parent;
        var w = vec3<f32>(0.0);
        var v = vec3<f32>(0.0);
        if (par == NONE) {
            xw_rot[b] = r;
            xw_pos[b] = p;
        } else {
            xw_rot[b] = xw_rot[par] * r;
            xw_pos[b] = xw_pos[par] + xw_rot[par] * p;
            let rt = transpose(r);
            w = rt * vel_ang[par];
            v = rt * (vel_lin[par] - cross(p, vel_ang[par]));
        }
        if (kind == KIND_FREE) {
            w += vec3<f32>(qvel[vi + 3u], qvel[vi + 4u], qvel[vi + 5u]);
            v += transpose(r) * vec3<f32>(qvel[vi], qvel[vi + 1u], qvel[vi + 2u]);
        } else if (kind == KIND_REVOLUTE) {
            w += bodies[b].axis.xyz * qvel[vi];
        } else {
            v += bodies[b].axis.xyz * qvel[vi];
        }
        vel_ang[b] = w;
        vel_lin[b] = v;
    }
}

// RNEA with zero joint acceleration: bias = C(q, v) + G(q) for world gravity `g`.
// Needs forward_kinematics() first.
fn rnea_bias(g: vec3<f32>) {
    for (var b = 0u; b < NB; b++) {
        let par = bodies[b].parent;
        let kind = bodies[b].kind;
        let vi = bodies[b].v_index;
        let r = xj_rot[b];
        let p = xj_pos[b];
        let rt = transpose(r);
        var pa = vec3<f32>(0.0);
        var pl = -g;
        if (par != NONE) {
            pa = acc_ang[par];
            pl = acc_lin[par];
        }
        var aa = rt * pa;
        var al = rt * (pl - cross(p, pa));
        let w = vel_ang[b];
        let v = vel_lin[b];
        if (kind == KIND_FREE) {
            let vw = vec3<f32>(qvel[vi], qvel[vi + 1u], qvel[vi + 2u]);
            al += -cross(w, rt * vw);
        } else if (kind == KIND_REVOLUTE) {
            let s = bodies[b].axis.xyz * qvel[vi];
            aa += cross(w, s);
            al += cross(v, s);
        } else {
            let s = bodies[b].axis.xyz * qvel[vi];
            al += cross(w, s);
        }
        acc_ang[b] = aa;
        acc_lin[b] = al;
        let m = b_mass[b];
        let c = b_com[b];
        let ic = b_inertia[b];
        let hn = inertia_mul_ang(m, c, ic, w, v);
        let hf = inertia_mul_lin(m, c, w, v);
        frc_ang[b] = inertia_mul_ang(m, c, ic, aa, al) + cross(w, hn) + cross(v, hf);
        frc_lin[b] = inertia_mul_lin(m, c, aa, al) + cross(w, hf);
    }
    for (var i = 0u; i < NB; i++) {
        let b = NB - 1u - i;
        let vi = bodies[b].v_index;
        let nv = bodies[b].nv;
        for (var k = 0u; k < nv; k++) {
            bias[vi + k] = dot(joint_col_ang(b, k), frc_ang[b]) + dot(joint_col_lin(b, k), frc_lin[b]);
        }
        let par = bodies[b].parent;
        if (par != NONE) {
            let r = xj_rot[b];
            let fl = r * frc_lin[b];
            frc_lin[par] += fl;
            frc_ang[par] += r * frc_ang[b] + cross(xj_pos[b], fl);
        }
    }
}

// Composite-rigid-body algorithm: mm = M(q) (both triangles). Needs forward_kinematics() first.
fn crba() {
    for (var b = 0u; b < NB; b++) {
        c_mass[b] = b_mass[b];
        c_com[b] = b_com[b];
        c_inertia[b] = b_inertia[b];
    }
    for (var i = 0u; i < NB; i++) {
        let b = NB - 1u - i;
        let par = bodies[b].parent;
        if (par != NONE) {
            // Express the composite inertia of b in the parent frame and add it there.
            let r = xj_rot[b];
            let m1 = c_mass[par];
            let m2 = c_mass[b];
            let c1 = c_com[par];
            let c2 = xj_pos[b] + r * c_com[b];
            let i2 = r * c_inertia[b] * transpose(r);
            let m = m1 + m2;
            var c = c1;
            if (m > 0.0) {
                c = (c1 * m1 + c2 * m2) / m;
            }
            let d1 = c1 - c;
            let d2 = c2 - c;
            let eye = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
            let pa1 = (eye * dot(d1, d1) - outer3(d1, d1)) * m1;
            let pa2 = (eye * dot(d2, d2) - outer3(d2, d2)) * m2;
            c_mass[par] = m;
            c_com[par] = c;
            c_inertia[par] = c_inertia[par] + pa1 + i2 + pa2;
        }
    }
    for (var k = 0u; k < NVNV; k++) {
        mm[k] = 0.0;
    }
    for (var b = 0u; b < NB; b++) {
        let vi = bodies[b].v_index;
        let nv = bodies[b].nv;
        for (var a = 0u; a < nv; a++) {
            let sa = joint_col_ang(b, a);
            let sl = joint_col_lin(b, a);
            var fa = inertia_mul_ang(c_mass[b], c_com[b], c_inertia[b], sa, sl);
            var fl = inertia_mul_lin(c_mass[b], c_com[b], sa, sl);
            for (var k = 0u; k < nv; k++) {
                mm[(vi + a) * NV + vi + k] = dot(joint_col_ang(b, k), fa) + dot(joint_col_lin(b, k), fl);
            }
            var j = b;
            loop {
                let par = bodies[j].parent;
                if (par == NONE) {
                    break;
                }
                let r = xj_rot[j];
                fl = r * fl;
                fa = r * fa + cross(xj_pos[j], fl);
                j = par;
                let vj = bodies[j].v_index;
                for (var k = 0u; k < bodies[j].nv; k++) {
                    let x = dot(joint_col_ang(j, k), fa) + dot(joint_col_lin(j, k), fl);
                    mm[(vi + a) * NV + vj + k] = x;
                    mm[(vj + k) * NV + vi + a] = x;
                }
            }
        }
    }
}

fn outer3(a: vec3<f32>, b: vec3<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(a * b.x, a * b.y, a * b.z);
}

var<private> dof_parents: array<u32, NV>;
// Right-hand side and result of ltdl_solve().
var<private> solve_buf: array<f32, NV>;

// Fill dof_parents from the model: a body's first dof hangs off its parent body's last dof,
// the free joint's six dofs form a chain.
fn init_dof_parents() {
    for (var b = 0u; b < NB; b++) {
        let vi = bodies[b].v_index;
        dof_parents[vi] = bodies[b].dof_parent;
        for (var k = 1u; k < bodies[b].nv; k++) {
            dof_parents[vi + k] = vi + k - 1u;
        }
    }
}

// Parent of dof `d` in the dof tree (the previous dof on the path to the root), or NONE.
fn dof_parent(d: u32) -> u32 {
    return dof_parents[d];
}

// In-place L^T D L factorization of mm (tree-sparse, no fill-in): afterwards mm[k][k] = D_k and
// mm[k][i] = L_ki for each ancestor dof i of k.
fn ltdl_factor() {
    for (var t = 0u; t < NV; t++) {
        let k = NV - 1u - t;
        var i = dof_parent(k);
        while (i != NONE) {
            let a = mm[k * NV + i] / mm[k * NV + k];
            var j = i;
            while (j != NONE) {
                mm[i * NV + j] -= a * mm[k * NV + j];
                j = dof_parent(j);
            }
            mm[k * NV + i] = a;
            i = dof_parent(i);
        }
    }
}

// solve_buf <- L^-T solve_buf (the first half of ltdl_solve), factors from ltdl_factor().
fn ltdl_solve_lt() {
    for (var t = 0u; t < NV; t++) {
        let i = NV - 1u - t;
        var j = dof_parent(i);
        while (j != NONE) {
            solve_buf[j] -= mm[i * NV + j] * solve_buf[i];
            j = dof_parent(j);
        }
    }
}

// solve_buf <- M^-1 solve_buf, using the factors left in mm by ltdl_factor().
fn ltdl_solve() {
    ltdl_solve_lt();
    for (var i = 0u; i < NV; i++) {
        solve_buf[i] /= mm[i * NV + i];
    }
    for (var i = 0u; i < NV; i++) {
        var j = dof_parent(i);
        while (j != NONE) {
            solve_buf[i] -= mm[i * NV + j] * solve_buf[j];
            j = dof_parent(j);
        }
    }
}
