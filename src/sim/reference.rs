//! The CPU f64 reference stepper: the kernel's algorithm (`shaders/sim/step_physics.wgsl`)
//! step for step, on `robot::dynamics`. It is the oracle of the GPU simulator's tests.

use glam::DVec3;

use crate::robot::dynamics::{bias_forces, forward_kinematics, mass_matrix, point_jacobian};
use crate::robot::spatial::quat_integrate_body;
use crate::robot::{JointKind, RobotModel};

use super::config::SimConfig;
use super::state::EnvParams;
use super::terrain::Terrain;

/// One env simulated in f64.
#[derive(Clone, Debug)]
pub struct ReferenceSim {
    /// The model with this env's mass scales and added mass applied.
    pub model: RobotModel,
    pub config: SimConfig,
    pub terrain: Terrain,
    pub params: EnvParams,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    /// PD targets, actuator order.
    pub ctrl: Vec<f64>,
    /// Warm-start impulses of the contact rows (3 per contact).
    pub lambda: Vec<f64>,
    pub qacc: Vec<f64>,
    pub actuator_force: Vec<f64>,
    pub contact_force: Vec<DVec3>,
    /// Set when a step went non-finite or out of bounds (the state is left as before the step).
    pub failed: bool,
}

#[derive(Clone, Copy, PartialEq)]
enum RowKind {
    FrictionLoss,
    Limit,
}

struct DofRow {
    kind: RowKind,
    dof: usize,
    sign: f64,
    y: Vec<f64>,
    diag: f64,
    reg: f64,
    target: f64,
    bound: f64,
    lambda: f64,
}

struct ContactRows {
    active: bool,
    frame: [DVec3; 3],
    j: [Vec<f64>; 3],
    y: [Vec<f64>; 3],
    diag: [f64; 3],
    reg: [f64; 3],
    target: [f64; 3],
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

impl ReferenceSim {
    pub fn new(model: &RobotModel, config: &SimConfig, terrain: &Terrain, params: &EnvParams) -> Self {
        let mut m = model.clone();
        for (b, body) in m.bodies.iter_mut().enumerate() {
            let s = params.mass_scale[b];
            body.inertia.mass *= s;
            body.inertia.inertia_com *= s;
        }
        if let Some(root) = m.bodies.first_mut() {
            root.inertia.mass += params.added_mass;
        }
        let q = model.zero_q();
        Self {
            q,
            v: vec![0.0; model.nv],
            ctrl: vec![0.0; model.nu()],
            lambda: vec![0.0; 3 * model.contacts.len()],
            qacc: vec![0.0; model.nv],
            actuator_force: vec![0.0; model.nu()],
            contact_force: vec![DVec3::ZERO; model.contacts.len()],
            failed: false,
            model: m,
            config: config.clone(),
            terrain: terrain.clone(),
            params: params.clone(),
        }
    }

    /// One control step (`substeps` physics steps), as one kernel dispatch does it.
    pub fn step(&mut self) {
        if self.failed {
            return;
        }
        for _ in 0..self.config.substeps {
            if !self.substep() {
                self.failed = true;
                break;
            }
        }
    }

    fn substep(&mut self) -> bool {
        let model = &self.model;
        let cfg = &self.config;
        let p = &self.params;
        let dt = cfg.dt;
        let nv = model.nv;
        let gravity = DVec3::from_array(cfg.gravity);
        let (q_prev, v_prev) = (self.q.clone(), self.v.clone());
        let mut m = mass_matrix(model, &self.q);
        for (k, &b) in model.actuated.iter().enumerate() {
            let d = model.bodies[b].v_index;
            let a = &model.actuators[k];
            let x = m.get(d, d) + a.armature * p.armature_scale[k] + dt * a.damping * p.damping_scale[k];
            m.set(d, d, x);
        }
        let chol = m.cholesky().expect("mass matrix is positive definite");
        let solve = |b: &[f64]| -> Vec<f64> { chol.cholesky_solve(b) };
        let mut f: Vec<f64> = bias_forces(model, &self.q, &self.v, gravity).iter().map(|x| -x).collect();
        for (k, &b) in model.actuated.iter().enumerate() {
            let body = &model.bodies[b];
            let a = &model.actuators[k];
            let (qv, qd) = (self.q[body.q_index], self.v[body.v_index]);
            let u = (a.kp * p.kp_scale[k] * (self.ctrl[k] - qv) - a.kd * p.kd_scale[k] * qd)
                .clamp(-a.torque_limit, a.torque_limit);
            self.actuator_force[k] = u;
            f[body.v_index] += u;
        }
        let acc = solve(&f);
        let vstar: Vec<f64> = self.v.iter().zip(&acc).map(|(v, a)| v + dt * a).collect();

        let imp = cfg.impedance;
        let (kb, kk) = cfg.solref_gains();
        let mu = p.friction;
        let reg_of = |diag: f64| (1.0 - imp) / imp * diag;
        // Contact rows.
        let kin = forward_kinematics(model, &self.q, None);
        let mut contacts = Vec::with_capacity(model.contacts.len());
        for (c, cp) in model.contacts.iter().enumerate() {
            let pl = DVec3::from_array(cp.pos);
            let pw = kin.point_position(cp.body, pl);
            let (h, n) = self.terrain.height_normal(pw.x, pw.y);
            let dist = (pw.z - h) * n.z - cp.radius;
            if dist >= 0.0 {
                for k in 0..3 {
                    self.lambda[3 * c + k] = 0.0;
                }
                contacts.push(None);
                continue;
            }
            let t1 = DVec3::Y.cross(n).normalize();
            let t2 = n.cross(t1);
            let frame = [n, t1, t2];
            let jac = point_jacobian(model, &self.q, cp.body, pl);
            let mut rows = ContactRows {
                active: true,
                frame,
                j: Default::default(),
                y: Default::default(),
                diag: [0.0; 3],
                reg: [0.0; 3],
                target: [0.0; 3],
            };
            for k in 0..3 {
                let d = frame[k];
                let j: Vec<f64> = (0..nv).map(|i| d.x * jac[0][i] + d.y * jac[1][i] + d.z * jac[2][i]).collect();
                let y = solve(&j);
                let diag = dot(&j, &y);
                let vrel = dot(&j, &self.v);
                rows.target[k] =
                    if k == 0 { vrel + dt * (-kb * vrel - kk * dist) } else { vrel + dt * (-kb * vrel) };
                rows.diag[k] = diag;
                rows.reg[k] = reg_of(diag);
                rows.j[k] = j;
                rows.y[k] = y;
            }
            contacts.push(Some(rows));
        }
        // Joint friction-loss and limit rows, in actuator order.
        let mut dof_rows: Vec<DofRow> = Vec::new();
        for (k, &b) in model.actuated.iter().enumerate() {
            let body = &model.bodies[b];
            let a = &model.actuators[k];
            let d = body.v_index;
            let mut unit = |kind: RowKind, sign: f64, target_of: &dyn Fn(f64) -> f64, bound: f64| {
                let mut e = vec![0.0; nv];
                e[d] = sign;
                let y = solve(&e);
                let diag = sign * y[d];
                let vrel = sign * self.v[d];
                dof_rows.push(DofRow {
                    kind,
                    dof: d,
                    sign,
                    y,
                    diag,
                    reg: reg_of(diag),
                    target: target_of(vrel),
                    bound,
                    lambda: 0.0,
                });
            };
            let fl = a.frictionloss * p.frictionloss_scale[k];
            if fl > 0.0 {
                unit(RowKind::FrictionLoss, 1.0, &|vr| vr + dt * (-kb * vr), fl * dt);
            }
            if let (JointKind::Revolute | JointKind::Prismatic, Some((lo, hi))) = (body.joint, body.limit) {
                let qv = self.q[body.q_index];
                if qv < lo {
                    let dist = qv - lo;
                    unit(RowKind::Limit, 1.0, &|vr| vr + dt * (-kb * vr - kk * dist), 0.0);
                } else if qv > hi {
                    let dist = hi - qv;
                    unit(RowKind::Limit, -1.0, &|vr| vr + dt * (-kb * vr - kk * dist), 0.0);
                }
            }
        }
        // Projected Gauss–Seidel in velocity form, warm-started contact impulses.
        let mut vel = vstar.clone();
        for (c, rows) in contacts.iter().enumerate() {
            if let Some(r) = rows {
                for k in 0..3 {
                    let l = self.lambda[3 * c + k];
                    if l != 0.0 {
                        axpy(&mut vel, l, &r.y[k]);
                    }
                }
            }
        }
        for _ in 0..cfg.solver_iterations {
            for (c, rows) in contacts.iter().enumerate() {
                let Some(r) = rows else { continue };
                let i0 = 3 * c;
                let wn = dot(&r.j[0], &vel) - r.target[0] + r.reg[0] * self.lambda[i0];
                let ln = (self.lambda[i0] - wn / (r.diag[0] + r.reg[0])).max(0.0);
                axpy(&mut vel, ln - self.lambda[i0], &r.y[0]);
                self.lambda[i0] = ln;
                let mut lt = [0.0; 2];
                for k in 1..3 {
                    let w = dot(&r.j[k], &vel) - r.target[k] + r.reg[k] * self.lambda[i0 + k];
                    lt[k - 1] = self.lambda[i0 + k] - w / (r.diag[k] + r.reg[k]);
                }
                let lim = mu * ln;
                let mag = (lt[0] * lt[0] + lt[1] * lt[1]).sqrt();
                if mag > lim {
                    let s = lim / mag.max(1e-20);
                    lt = [lt[0] * s, lt[1] * s];
                }
                for k in 1..3 {
                    axpy(&mut vel, lt[k - 1] - self.lambda[i0 + k], &r.y[k]);
                    self.lambda[i0 + k] = lt[k - 1];
                }
            }
            for row in dof_rows.iter_mut() {
                let w = row.sign * vel[row.dof] - row.target + row.reg * row.lambda;
                let mut l = row.lambda - w / (row.diag + row.reg);
                l = match row.kind {
                    RowKind::FrictionLoss => l.clamp(-row.bound, row.bound),
                    RowKind::Limit => l.max(0.0),
                };
                axpy(&mut vel, l - row.lambda, &row.y);
                row.lambda = l;
            }
        }
        for (c, rows) in contacts.iter().enumerate() {
            self.contact_force[c] = match rows {
                Some(r) if r.active => {
                    (r.frame[0] * self.lambda[3 * c] + r.frame[1] * self.lambda[3 * c + 1] + r.frame[2] * self.lambda[3 * c + 2]) / dt
                }
                _ => DVec3::ZERO,
            };
        }
        // Semi-implicit Euler.
        for i in 0..nv {
            self.qacc[i] = (vel[i] - v_prev[i]) / dt;
        }
        self.v = vel;
        for b in &model.bodies {
            let (qi, vi) = (b.q_index, b.v_index);
            if b.joint == JointKind::Free {
                for k in 0..3 {
                    self.q[qi + k] += dt * self.v[vi + k];
                }
                let qn = quat_integrate_body(
                    [self.q[qi + 3], self.q[qi + 4], self.q[qi + 5], self.q[qi + 6]],
                    DVec3::new(self.v[vi + 3], self.v[vi + 4], self.v[vi + 5]),
                    dt,
                );
                self.q[qi + 3..qi + 7].copy_from_slice(&qn);
            } else {
                self.q[qi] += dt * self.v[vi];
            }
        }
        let ok = self.q.iter().all(|x| x.is_finite() && x.abs() < 1e6)
            && self.v.iter().all(|x| x.is_finite() && x.abs() < cfg.max_speed);
        if !ok {
            self.q = q_prev;
            self.v = v_prev;
        }
        ok
    }
}
