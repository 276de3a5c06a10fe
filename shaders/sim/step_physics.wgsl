// StepPhysics: advance every env by `params.substeps` physics steps of `dt` in one dispatch (the
// host sets 1 and dispatches once per physics step: see docs/contact.md). Invocation `env` simulates env `env` entirely in private memory: forward kinematics,
// RNEA bias, CRBA + tree-sparse LTDL, PD actuation with implicit joint damping and smooth
// friction loss, and a velocity-level soft-constraint solver (projected Gauss-Seidel on the
// Delassus matrix J M^-1 J^T of contact normal + 2 tangent rows with an elliptic Coulomb cone and
// of violated joint-limit rows, MuJoCo-style reference accelerations and regularization), then
// semi-implicit Euler. docs/contact.md.
// Bindings (group 0):
//   0 params     uniform SimParams
//   1 bodies     storage read  array<BodyParams>     the model, shared by all envs
//   2 dofs       storage read  array<DofParams>      actuated joints (action order)
//   3 contacts   storage read  array<ContactParams>  contact spheres
//   4 terrain    storage read  array<f32>            heightfield samples (row-major, y then x)
//   5 env_params storage read  array<f32>            [NPARAM][num_envs] randomized parameters
//   6 state      storage rw    array<f32>            [NQ + NV][num_envs]: q then v
//   7 ctrl       storage read  array<f32>            [NU][num_envs] PD position targets
//   8 aux        storage rw    array<f32>            [NAUX][num_envs]: status, qacc, actuator
//                                                    force, contact force (world), warm-start impulses
// Buffers are component-major (`x[i * num_envs + env]`) so neighbouring invocations touch
// neighbouring addresses. An env whose status is non-zero is not stepped until it is reset.
//!include sim/model_sizes.wgsl
//!include common/quat.wgsl
//!include common/model_types.wgsl
//!include common/articulated.wgsl

struct SimParams {
    num_envs: u32,
    substeps: u32,
    solver_iterations: u32,
    terrain_kind: u32,
    gravity: vec4<f32>,
    dt: f32,
    timeconst: f32,
    dampratio: f32,
    impedance: f32,
    hf_nx: u32,
    hf_ny: u32,
    hf_cell: f32,
    max_speed: f32,
    // heightfield origin (x, y of sample [0, 0]), plane / base height (z)
    hf_origin: vec4<f32>,
    // impedance of the friction (tangent) rows
    friction_impedance: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> bodies: array<BodyParams>;
@group(0) @binding(2) var<storage, read> dofs: array<DofParams>;
@group(0) @binding(3) var<storage, read> contacts: array<ContactParams>;
@group(0) @binding(4) var<storage, read> terrain: array<f32>;
@group(0) @binding(5) var<storage, read> env_params: array<f32>;
@group(0) @binding(6) var<storage, read_write> state: array<f32>;
@group(0) @binding(7) var<storage, read> ctrl: array<f32>;
@group(0) @binding(8) var<storage, read_write> aux: array<f32>;

const WORKGROUP_SIZE: u32 = 64u;

// env_params slots
const P_FRICTION: u32 = 0u;
const P_ADDED_MASS: u32 = 1u;
const P_MASS_SCALE: u32 = 2u;
const P_KP: u32 = 2u + NB;
const P_KD: u32 = 2u + NB + NU;
const P_DAMPING: u32 = 2u + NB + 2u * NU;
const P_ARMATURE: u32 = 2u + NB + 3u * NU;
const P_FRICTIONLOSS: u32 = 2u + NB + 4u * NU;
// aux slots
const A_STATUS: u32 = 0u;
const A_QACC: u32 = 1u;
const A_ACT: u32 = 1u + NV;
const A_CFORCE: u32 = 1u + NV + NU;
const A_LAMBDA: u32 = 1u + NV + NU + 3u * NC;

const TERRAIN_PLANE: u32 = 0u;
// Velocity scale of the smooth friction-loss law (rad/s or m/s).
const FRICTION_VEL: f32 = 0.05;

var<private> env_id: u32;
var<private> q_prev: array<f32, NQ>;
var<private> v_prev: array<f32, NV>;
var<private> vstar: array<f32, NV>;
var<private> act_force: array<f32, NU_A>;
var<private> damp_coef: array<f32, NU_A>;
// Solver rows (active contacts: normal + 2 tangents; violated joint limits): dense Jacobian
// row, z = L^-T J^T (so that A = J M^-1 J^T = Z^T D^-1 Z), target velocity, impulse.
var<private> row_j: array<f32, ROWS * NV>;
var<private> row_z: array<f32, ROWS * NV>;
var<private> row_a: array<f32, ROWS * ROWS>;
var<private> row_b: array<f32, ROWS>;
var<private> row_target: array<f32, ROWS>;
var<private> row_reg: array<f32, ROWS>;
var<private> row_lambda: array<f32, ROWS>;
// Per contact: first solver row (NONE when inactive), frame (normal, t1, t2), warm impulses.
var<private> contact_row: array<u32, NC_A>;
var<private> contact_frame: array<mat3x3<f32>, NC_A>;
var<private> contact_lambda: array<vec3<f32>, NC_A>;

fn ep(slot: u32) -> f32 {
    return env_params[slot * params.num_envs + env_id];
}

fn aux_idx(slot: u32) -> u32 {
    return slot * params.num_envs + env_id;
}

// Terrain height and unit normal under (x, y).
fn terrain_height(x: f32, y: f32) -> vec4<f32> {
    let base = params.hf_origin.z;
    if (params.terrain_kind == TERRAIN_PLANE) {
        return vec4<f32>(0.0, 0.0, 1.0, base);
    }
    let nx = params.hf_nx;
    let ny = params.hf_ny;
    let cell = params.hf_cell;
    let gx = clamp((x - params.hf_origin.x) / cell, 0.0, f32(nx - 1u) - 1e-4);
    let gy = clamp((y - params.hf_origin.y) / cell, 0.0, f32(ny - 1u) - 1e-4);
    let ix = u32(floor(gx));
    let iy = u32(floor(gy));
    let fx = gx - f32(ix);
    let fy = gy - f32(iy);
    let h00 = terrain[iy * nx + ix];
    let h10 = terrain[iy * nx + ix + 1u];
    let h01 = terrain[(iy + 1u) * nx + ix];
    let h11 = terrain[(iy + 1u) * nx + ix + 1u];
    let h = mix(mix(h00, h10, fx), mix(h01, h11, fx), fy);
    let dhdx = (mix(h10, h11, fy) - mix(h00, h01, fy)) / cell;
    let dhdy = (mix(h01, h11, fx) - mix(h00, h10, fx)) / cell;
    return vec4<f32>(normalize(vec3<f32>(-dhdx, -dhdy, 1.0)), base + h);
}

// Jacobian row (into row_j[r]) of the world velocity of point `pw` on body `b` along `d`.
fn point_jacobian_row(r: u32, b: u32, pw: vec3<f32>, d: vec3<f32>) {
    for (var k = 0u; k < NV; k++) {
        row_j[r * NV + k] = 0.0;
    }
    var j = b;
    loop {
        let rot = xw_rot[j];
        let arm = cross(pw - xw_pos[j], d);
        let vi = bodies[j].v_index;
        for (var k = 0u; k < bodies[j].nv; k++) {
            row_j[r * NV + vi + k] = dot(d, rot * joint_col_lin(j, k)) + dot(rot * joint_col_ang(j, k), arm);
        }
        let par = bodies[j].parent;
        if (par == NONE) {
            break;
        }
        j = par;
    }
}

fn row_dot(r: u32, x: ptr<private, array<f32, NV>>) -> f32 {
    var s = 0.0;
    for (var k = 0u; k < NV; k++) {
        s += row_j[r * NV + k] * (*x)[k];
    }
    return s;
}

// row_z[r] = L^-T row_j[r]^T (the first half of ltdl_solve).
fn finish_row(r: u32) {
    for (var k = 0u; k < NV; k++) {
        solve_buf[k] = row_j[r * NV + k];
    }
    ltdl_solve_lt();
    for (var k = 0u; k < NV; k++) {
        row_z[r * NV + k] = solve_buf[k];
    }
}

// Residual of row r: (A lambda + b)_r + R_r lambda_r.
fn residual(r: u32, nrows: u32) -> f32 {
    var w = row_b[r] + row_reg[r] * row_lambda[r];
    for (var s2 = 0u; s2 < nrows; s2++) {
        w += row_a[r * ROWS + s2] * row_lambda[s2];
    }
    return w;
}

fn unit_row(r: u32, dof: u32, sign: f32) {
    for (var k = 0u; k < NV; k++) {
        row_j[r * NV + k] = 0.0;
    }
    row_j[r * NV + dof] = sign;
}

fn all_finite() -> bool {
    var ok = true;
    for (var i = 0u; i < NQ; i++) {
        let x = qpos[i];
        ok = ok && (x == x) && abs(x) < 1e6;
    }
    for (var i = 0u; i < NV; i++) {
        let x = qvel[i];
        ok = ok && (x == x) && abs(x) < params.max_speed;
    }
    return ok;
}

// One physics step. Returns false (and leaves the previous state) if the result is not finite.
fn substep() -> bool {
    let dt = params.dt;
    let g = params.gravity.xyz;
    for (var i = 0u; i < NQ; i++) { q_prev[i] = qpos[i]; }
    for (var i = 0u; i < NV; i++) { v_prev[i] = qvel[i]; }
    forward_kinematics();
    rnea_bias(g);
    crba();
    // Armature, joint damping and friction loss enter the mass matrix implicitly (MuJoCo's Euler
    // integrates damping implicitly): (M + dt C) dv = dt (f - C v). Friction loss is a smooth
    // Coulomb law, C_fl = frictionloss / (|qd| + FRICTION_VEL), frozen over the step.
    for (var k = 0u; k < NU; k++) {
        let d = dofs[k].v_index;
        let c = dofs[k].damping * ep(P_DAMPING + k)
            + dofs[k].frictionloss * ep(P_FRICTIONLOSS + k) / (abs(qvel[d]) + FRICTION_VEL);
        damp_coef[k] = c;
        mm[d * NV + d] += dofs[k].armature * ep(P_ARMATURE + k) + dt * c;
    }
    ltdl_factor();
    // Smooth forces: PD actuation clamped to the torque limit, passive forces, minus bias.
    for (var i = 0u; i < NV; i++) { solve_buf[i] = -bias[i]; }
    for (var k = 0u; k < NU; k++) {
        let dp = dofs[k];
        let qv = qpos[dp.q_index];
        let qd = qvel[dp.v_index];
        let q_target = ctrl[k * params.num_envs + env_id];
        let u = clamp(dp.kp * ep(P_KP + k) * (q_target - qv) - dp.kd * ep(P_KD + k) * qd, -dp.torque_limit, dp.torque_limit);
        act_force[k] = u;
        solve_buf[dp.v_index] += u - damp_coef[k] * qd;
    }
    ltdl_solve();
    for (var i = 0u; i < NV; i++) { vstar[i] = qvel[i] + dt * solve_buf[i]; }

    // Constraint rows.
    let imp = params.impedance;
    let tc = max(params.timeconst, 2.0 * dt);
    let kb = 2.0 / (imp * tc);
    let kk = 1.0 / (imp * tc * tc * params.dampratio * params.dampratio);
    let mu = ep(P_FRICTION);
    var nrows = 0u;
    for (var c = 0u; c < NC; c++) {
        let b = contacts[c].body;
        let pw = xw_pos[b] + xw_rot[b] * contacts[c].pos.xyz;
        let th = terrain_height(pw.x, pw.y);
        let n = th.xyz;
        let dist = (pw.z - th.w) * n.z - contacts[c].pos.w;
        if (dist >= 0.0) {
            contact_row[c] = NONE;
            contact_lambda[c] = vec3<f32>(0.0);
            continue;
        }
        contact_row[c] = nrows;
        let t1 = normalize(cross(vec3<f32>(0.0, 1.0, 0.0), n));
        let t2 = cross(n, t1);
        contact_frame[c] = mat3x3<f32>(n, t1, t2);
        for (var k = 0u; k < 3u; k++) {
            let r = nrows + k;
            point_jacobian_row(r, b, pw, contact_frame[c][k]);
            finish_row(r);
            let vrel = row_dot(r, &qvel);
            if (k == 0u) {
                row_target[r] = vrel + dt * (-kb * vrel - kk * dist);
            } else {
                row_target[r] = vrel + dt * (-kb * vrel);
            }
            row_lambda[r] = contact_lambda[c][k];
        }
        nrows += 3u;
    }
    let ncontact_rows = nrows;
    for (var k = 0u; k < NU; k++) {
        let dp = dofs[k];
        if (dp.limited == 0u) {
            continue;
        }
        let qv = qpos[dp.q_index];
        var dist = 0.0;
        var sign = 0.0;
        if (qv < dp.lower) {
            dist = qv - dp.lower;
            sign = 1.0;
        } else if (qv > dp.upper) {
            dist = dp.upper - qv;
            sign = -1.0;
        }
        if (sign != 0.0) {
            let r = nrows;
            unit_row(r, dp.v_index, sign);
            finish_row(r);
            let vrel = sign * qvel[dp.v_index];
            row_target[r] = vrel + dt * (-kb * vrel - kk * dist);
            row_lambda[r] = 0.0;
            nrows += 1u;
        }
    }
    // Delassus matrix A = Z^T D^-1 Z, regularization R = (1 - d) / d diag(A), b = J v* - target.
    for (var r = 0u; r < nrows; r++) {
        for (var s2 = r; s2 < nrows; s2++) {
            var a = 0.0;
            for (var k = 0u; k < NV; k++) {
                a += row_z[r * NV + k] * row_z[s2 * NV + k] / mm[k * NV + k];
            }
            row_a[r * ROWS + s2] = a;
            row_a[s2 * ROWS + r] = a;
        }
        var d = imp;
        if (r < ncontact_rows && r % 3u != 0u) {
            d = params.friction_impedance;
        }
        row_reg[r] = (1.0 - d) / d * row_a[r * ROWS + r];
        row_b[r] = row_dot(r, &vstar) - row_target[r];
    }
    // Projected Gauss-Seidel on (A + R) lambda + b = 0, warm-started contact impulses:
    // contacts as blocks (normal, then both tangents projected on |lambda_t| <= mu lambda_n),
    // then the limit rows (lambda >= 0).
    for (var it = 0u; it < params.solver_iterations; it++) {
        for (var c = 0u; c < NC; c++) {
            let r0 = contact_row[c];
            if (r0 == NONE) {
                continue;
            }
            let ln = max(0.0, row_lambda[r0] - residual(r0, nrows) / (row_a[r0 * ROWS + r0] + row_reg[r0]));
            row_lambda[r0] = ln;
            var lt = vec2<f32>(0.0);
            for (var k = 1u; k < 3u; k++) {
                let r = r0 + k;
                lt[k - 1u] = row_lambda[r] - residual(r, nrows) / (row_a[r * ROWS + r] + row_reg[r]);
            }
            let lim = mu * ln;
            let mag = length(lt);
            if (mag > lim) {
                lt = lt * (lim / max(mag, 1e-20));
            }
            row_lambda[r0 + 1u] = lt.x;
            row_lambda[r0 + 2u] = lt.y;
        }
        for (var r = ncontact_rows; r < nrows; r++) {
            row_lambda[r] = max(0.0, row_lambda[r] - residual(r, nrows) / (row_a[r * ROWS + r] + row_reg[r]));
        }
    }
    // v = v* + M^-1 J^T lambda.
    for (var i = 0u; i < NV; i++) { solve_buf[i] = 0.0; }
    for (var r = 0u; r < nrows; r++) {
        let l = row_lambda[r];
        for (var i = 0u; i < NV; i++) { solve_buf[i] += row_j[r * NV + i] * l; }
    }
    ltdl_solve();
    for (var i = 0u; i < NV; i++) { qvel[i] = vstar[i] + solve_buf[i]; }
    for (var c = 0u; c < NC; c++) {
        let r0 = contact_row[c];
        if (r0 != NONE) {
            contact_lambda[c] = vec3<f32>(row_lambda[r0], row_lambda[r0 + 1u], row_lambda[r0 + 2u]);
        }
    }

    // Semi-implicit Euler with the constrained velocity.
    for (var i = 0u; i < NV; i++) {
        aux[aux_idx(A_QACC + i)] = (qvel[i] - v_prev[i]) / dt;
    }
    for (var b = 0u; b < NB; b++) {
        let qi = bodies[b].q_index;
        let vi = bodies[b].v_index;
        if (bodies[b].kind == KIND_FREE) {
            qpos[qi] += dt * qvel[vi];
            qpos[qi + 1u] += dt * qvel[vi + 1u];
            qpos[qi + 2u] += dt * qvel[vi + 2u];
            let qn = quat_integrate_body(
                vec4<f32>(qpos[qi + 3u], qpos[qi + 4u], qpos[qi + 5u], qpos[qi + 6u]),
                vec3<f32>(qvel[vi + 3u], qvel[vi + 4u], qvel[vi + 5u]), dt);
            qpos[qi + 3u] = qn.x;
            qpos[qi + 4u] = qn.y;
            qpos[qi + 5u] = qn.z;
            qpos[qi + 6u] = qn.w;
        } else {
            qpos[qi] += dt * qvel[vi];
        }
    }
    if (!all_finite()) {
        for (var i = 0u; i < NQ; i++) { qpos[i] = q_prev[i]; }
        for (var i = 0u; i < NV; i++) { qvel[i] = v_prev[i]; }
        return false;
    }
    return true;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step_physics(@builtin(global_invocation_id) gid: vec3<u32>) {
    env_id = gid.x;
    let n = params.num_envs;
    if (env_id >= n) {
        return;
    }
    if (aux[aux_idx(A_STATUS)] != 0.0) {
        return;
    }
    for (var i = 0u; i < NQ; i++) { qpos[i] = state[i * n + env_id]; }
    for (var i = 0u; i < NV; i++) { qvel[i] = state[(NQ + i) * n + env_id]; }
    load_nominal_inertias();
    for (var b = 0u; b < NB; b++) {
        let s = ep(P_MASS_SCALE + b);
        b_mass[b] *= s;
        b_inertia[b] = b_inertia[b] * s;
    }
    b_mass[0] += ep(P_ADDED_MASS);
    init_dof_parents();
    for (var c = 0u; c < NC; c++) {
        contact_row[c] = NONE;
        contact_lambda[c] = vec3<f32>(aux[aux_idx(A_LAMBDA + 3u * c)], aux[aux_idx(A_LAMBDA + 3u * c + 1u)], aux[aux_idx(A_LAMBDA + 3u * c + 2u)]);
    }
    var ok = true;
    for (var s = 0u; s < params.substeps; s++) {
        if (!substep()) {
            ok = false;
            break;
        }
    }
    for (var i = 0u; i < NQ; i++) { state[i * n + env_id] = qpos[i]; }
    for (var i = 0u; i < NV; i++) { state[(NQ + i) * n + env_id] = qvel[i]; }
    for (var k = 0u; k < NU; k++) { aux[aux_idx(A_ACT + k)] = act_force[k]; }
    let dt = params.dt;
    for (var c = 0u; c < NC; c++) {
        var f = vec3<f32>(0.0);
        if (contact_row[c] != NONE) {
            f = contact_frame[c] * contact_lambda[c] / dt;
        }
        for (var k = 0u; k < 3u; k++) {
            aux[aux_idx(A_CFORCE + 3u * c + k)] = f[k];
            aux[aux_idx(A_LAMBDA + 3u * c + k)] = contact_lambda[c][k];
        }
    }
    if (!ok) {
        aux[aux_idx(A_STATUS)] = 1.0;
    }
}
