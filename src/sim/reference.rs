//! The CPU f64 reference stepper: the kernel's algorithm (`shaders/sim/step_physics.wgsl`)
//! step for step, on `robot::dynamics`. It is the oracle of the GPU simulator's tests.

use glam::DVec3;

use crate::robot::RobotModel;
use crate::robot::dynamics::{
    bias_forces, forward_kinematics, integrate_positions, mass_matrix, point_jacobian,
};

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

/// Velocity scale of the smooth friction-loss law (rad/s or m/s), as the kernel's FRICTION_VEL.
pub const FRICTION_VEL: f64 = 0.05;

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
        let sim_dt = cfg.sim_dt;
        let nv = model.nv;
        let gravity = DVec3::from_array(cfg.gravity);
        let (q_prev, v_prev) = (self.q.clone(), self.v.clone());
        let mut m = mass_matrix(model, &self.q);
        // Armature, damping and smooth friction loss, implicitly: (M + sim_dt C) dv = sim_dt (f - C v).
        let mut damp = vec![0.0; model.nu()];
        for (k, &b) in model.actuated.iter().enumerate() {
            let d = model.bodies[b].v_index;
            let a = &model.actuators[k];
            damp[k] = a.damping * p.damping_scale[k]
                + a.frictionloss * p.frictionloss_scale[k] / (self.v[d].abs() + FRICTION_VEL);
            let x = m.get(d, d) + a.armature * p.armature_scale[k] + sim_dt * damp[k];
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
            f[body.v_index] += u - damp[k] * qd;
        }
        let acc = solve(&f);
        let vstar: Vec<f64> = self.v.iter().zip(&acc).map(|(v, a)| v + sim_dt * a).collect();

        let imp = cfg.impedance;
        let (kb, kk) = cfg.solref_gains();
        let mu = p.friction;
        // Rows: active contacts (normal, t1, t2), then violated joint limits.
        let kin = forward_kinematics(model, &self.q, None);
        let mut rows_j: Vec<Vec<f64>> = Vec::new();
        let mut target: Vec<f64> = Vec::new();
        let mut lambda: Vec<f64> = Vec::new();
        let mut contact_row: Vec<Option<(usize, [DVec3; 3])>> = Vec::new();
        for (c, cp) in model.contacts.iter().enumerate() {
            let pl = DVec3::from_array(cp.pos);
            let pw = kin.point_position(cp.body, pl);
            let (h, n) = self.terrain.height_normal(pw.x, pw.y);
            let dist = (pw.z - h) * n.z - cp.radius;
            if dist >= 0.0 {
                self.lambda[3 * c..3 * c + 3].fill(0.0);
                contact_row.push(None);
                continue;
            }
            let t1 = DVec3::Y.cross(n).normalize();
            let frame = [n, t1, n.cross(t1)];
            contact_row.push(Some((rows_j.len(), frame)));
            let jac = point_jacobian(model, &self.q, cp.body, pl);
            for (k, d) in frame.iter().enumerate() {
                let j: Vec<f64> =
                    (0..nv).map(|i| d.x * jac[0][i] + d.y * jac[1][i] + d.z * jac[2][i]).collect();
                let vrel = dot(&j, &self.v);
                target.push(if k == 0 {
                    vrel + sim_dt * (-kb * vrel - kk * dist)
                } else {
                    vrel + sim_dt * (-kb * vrel)
                });
                lambda.push(self.lambda[3 * c + k]);
                rows_j.push(j);
            }
        }
        let ncontact_rows = rows_j.len();
        for &b in &model.actuated {
            let body = &model.bodies[b];
            let Some((lo, hi)) = body.limit else { continue };
            let qv = self.q[body.q_index];
            let (dist, sign) = if qv < lo {
                (qv - lo, 1.0)
            } else if qv > hi {
                (hi - qv, -1.0)
            } else {
                continue;
            };
            let mut j = vec![0.0; nv];
            j[body.v_index] = sign;
            let vrel = sign * self.v[body.v_index];
            target.push(vrel + sim_dt * (-kb * vrel - kk * dist));
            lambda.push(0.0);
            rows_j.push(j);
        }
        let nrows = rows_j.len();
        // Delassus matrix, regularization, offsets.
        let y: Vec<Vec<f64>> = rows_j.iter().map(|j| solve(j)).collect();
        let a: Vec<Vec<f64>> =
            (0..nrows).map(|r| (0..nrows).map(|s| dot(&rows_j[s], &y[r])).collect()).collect();
        let reg: Vec<f64> = (0..nrows)
            .map(|r| {
                let d = if r < ncontact_rows && r % 3 != 0 { cfg.friction_impedance } else { imp };
                (1.0 - d) / d * a[r][r]
            })
            .collect();
        let bvec: Vec<f64> = (0..nrows).map(|r| dot(&rows_j[r], &vstar) - target[r]).collect();
        let residual = |r: usize, l: &[f64]| bvec[r] + reg[r] * l[r] + dot(&a[r], l);
        for _ in 0..cfg.solver_iterations {
            for row in contact_row.iter().flatten() {
                let r0 = row.0;
                let ln = (lambda[r0] - residual(r0, &lambda) / (a[r0][r0] + reg[r0])).max(0.0);
                lambda[r0] = ln;
                let mut lt = [0.0; 2];
                for k in 1..3 {
                    let r = r0 + k;
                    lt[k - 1] = lambda[r] - residual(r, &lambda) / (a[r][r] + reg[r]);
                }
                let lim = mu * ln;
                let mag = (lt[0] * lt[0] + lt[1] * lt[1]).sqrt();
                if mag > lim {
                    let s = lim / mag.max(1e-20);
                    lt = [lt[0] * s, lt[1] * s];
                }
                lambda[r0 + 1] = lt[0];
                lambda[r0 + 2] = lt[1];
            }
            for r in ncontact_rows..nrows {
                lambda[r] = (lambda[r] - residual(r, &lambda) / (a[r][r] + reg[r])).max(0.0);
            }
        }
        let mut jt_lambda = vec![0.0; nv];
        for (j, l) in rows_j.iter().zip(&lambda) {
            axpy(&mut jt_lambda, *l, j);
        }
        let dv = solve(&jt_lambda);
        let vel: Vec<f64> = vstar.iter().zip(&dv).map(|(a, b)| a + b).collect();
        for (c, row) in contact_row.iter().enumerate() {
            self.contact_force[c] = match row {
                Some((r0, frame)) => {
                    self.lambda[3 * c..3 * c + 3].copy_from_slice(&lambda[*r0..*r0 + 3]);
                    (frame[0] * lambda[*r0] + frame[1] * lambda[r0 + 1] + frame[2] * lambda[r0 + 2]) / sim_dt
                }
                None => DVec3::ZERO,
            };
        }
        // Semi-implicit Euler.
        for i in 0..nv {
            self.qacc[i] = (vel[i] - v_prev[i]) / sim_dt;
        }
        self.v = vel;
        integrate_positions(model, &mut self.q, &self.v, sim_dt);
        let ok = self.q.iter().all(|x| x.is_finite() && x.abs() < 1e6)
            && self.v.iter().all(|x| x.is_finite() && x.abs() < cfg.max_speed);
        if !ok {
            self.q = q_prev;
            self.v = v_prev;
        }
        ok
    }
}
