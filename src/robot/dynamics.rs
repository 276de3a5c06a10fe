//! CPU f64 reference dynamics: forward kinematics, CRBA, RNEA, forward dynamics, contact-point
//! Jacobians, energy and centroidal momentum. The oracle for every GPU kernel.
//!
//! Coordinates (docs/conventions.md): `q = [p_world (3), quat wxyz (4), q_j]`,
//! `v = [v_world (3), ω_body (3), q̇_j]` for a floating base. Body velocities are spatial motion
//! vectors `[ω; v]` in body coordinates (see `spatial.rs`). Generalized forces of the base are a
//! world-frame force and a body-frame torque about the base origin, as MuJoCo's free joint.

use glam::{DMat3, DVec3};

use super::model::{JointKind, RobotModel};
use super::spatial::{Force, Motion, Pose, RigidInertia, axis_angle, quat_from_wxyz};

/// A dense row-major `n × n` matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseMatrix {
    pub n: usize,
    pub data: Vec<f64>,
}

impl DenseMatrix {
    pub fn zeros(n: usize) -> Self {
        Self { n, data: vec![0.0; n * n] }
    }
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.n + c]
    }
    pub fn set(&mut self, r: usize, c: usize, x: f64) {
        self.data[r * self.n + c] = x;
    }
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n).map(|r| (0..self.n).map(|c| self.get(r, c) * x[c]).sum()).collect()
    }
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.data.chunks(self.n).map(|r| r.to_vec()).collect()
    }

    /// In-place Cholesky `A = L Lᵀ` (lower triangle holds L). `None` if not positive definite.
    pub fn cholesky(&self) -> Option<DenseMatrix> {
        let n = self.n;
        let mut l = DenseMatrix::zeros(n);
        for j in 0..n {
            let mut d = self.get(j, j);
            for k in 0..j {
                d -= l.get(j, k) * l.get(j, k);
            }
            if !(d > 0.0) {
                return None;
            }
            let djj = d.sqrt();
            l.set(j, j, djj);
            for i in j + 1..n {
                let mut s = self.get(i, j);
                for k in 0..j {
                    s -= l.get(i, k) * l.get(j, k);
                }
                l.set(i, j, s / djj);
            }
        }
        Some(l)
    }

    /// Solve `L Lᵀ x = b` given the Cholesky factor `self = L` (rows of L read contiguously:
    /// forward substitution by dot products, back substitution by row updates).
    pub fn cholesky_solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut y = b.to_vec();
        for i in 0..n {
            let row = &self.data[i * n..i * n + i + 1];
            let s: f64 = row[..i].iter().zip(&y[..i]).map(|(l, x)| l * x).sum();
            y[i] = (y[i] - s) / row[i];
        }
        for i in (0..n).rev() {
            let row = &self.data[i * n..i * n + i + 1];
            let xi = y[i] / row[i];
            y[i] = xi;
            for (yk, l) in y[..i].iter_mut().zip(&row[..i]) {
                *yk -= l * xi;
            }
        }
        y
    }
}

/// The motion subspace columns of body `b`'s joint, in body coordinates.
fn joint_columns(model: &RobotModel, b: usize, q: &[f64]) -> Vec<Motion> {
    let body = &model.bodies[b];
    match body.joint {
        JointKind::Free => {
            let rt = base_rotation(q, body.q_index).transpose();
            let mut cols = Vec::with_capacity(6);
            for k in 0..3 {
                cols.push(Motion::new(DVec3::ZERO, rt * DVec3::AXES[k]));
            }
            for k in 0..3 {
                cols.push(Motion::new(DVec3::AXES[k], DVec3::ZERO));
            }
            cols
        }
        JointKind::Revolute | JointKind::Continuous => vec![Motion::new(body.axis, DVec3::ZERO)],
        JointKind::Prismatic => vec![Motion::new(DVec3::ZERO, body.axis)],
    }
}

fn base_rotation(q: &[f64], qi: usize) -> DMat3 {
    DMat3::from_quat(quat_from_wxyz([q[qi + 3], q[qi + 4], q[qi + 5], q[qi + 6]]).normalize())
}

/// `parent_from_body` of body `b` at configuration `q` (world_from_base for the free root).
pub fn joint_pose(model: &RobotModel, b: usize, q: &[f64]) -> Pose {
    let body = &model.bodies[b];
    let qi = body.q_index;
    match body.joint {
        JointKind::Free => Pose::new(base_rotation(q, qi), DVec3::new(q[qi], q[qi + 1], q[qi + 2])),
        JointKind::Revolute | JointKind::Continuous => {
            body.joint_origin.compose(&Pose::new(axis_angle(body.axis, q[qi]), DVec3::ZERO))
        }
        JointKind::Prismatic => body.joint_origin.compose(&Pose::new(DMat3::IDENTITY, body.axis * q[qi])),
    }
}

fn dofs(v: &[f64], b: &super::model::Body) -> Vec<f64> {
    v[b.v_index..b.v_index + b.joint.nv()].to_vec()
}

fn combine(cols: &[Motion], x: &[f64]) -> Motion {
    cols.iter().zip(x).fold(Motion::ZERO, |acc, (c, &s)| acc + c.scale(s))
}

/// Poses and velocities of every body.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// `parent_from_body` (world for bodies attached to the world).
    pub parent_from_body: Vec<Pose>,
    pub world_from_body: Vec<Pose>,
    /// Spatial velocity of each body in body coordinates (zero when no `v` was given).
    pub body_velocity: Vec<Motion>,
}

impl Kinematics {
    /// World position of a point given in body `b` coordinates.
    pub fn point_position(&self, b: usize, p_body: DVec3) -> DVec3 {
        self.world_from_body[b].transform_point(p_body)
    }

    /// World velocity of a point fixed in body `b` (given in body coordinates).
    pub fn point_velocity(&self, b: usize, p_body: DVec3) -> DVec3 {
        let v = self.body_velocity[b];
        self.world_from_body[b].rot * (v.lin + v.ang.cross(p_body))
    }

    /// World position of each contact point of the model.
    pub fn contact_positions(&self, model: &RobotModel) -> Vec<DVec3> {
        model.contacts.iter().map(|c| self.point_position(c.body, DVec3::from_array(c.pos))).collect()
    }
}

/// Forward kinematics at `q` (and body velocities at `v`, when given).
pub fn forward_kinematics(model: &RobotModel, q: &[f64], v: Option<&[f64]>) -> Kinematics {
    let n = model.bodies.len();
    let mut parent_from_body = Vec::with_capacity(n);
    let mut world_from_body: Vec<Pose> = Vec::with_capacity(n);
    let mut body_velocity = Vec::with_capacity(n);
    for (i, body) in model.bodies.iter().enumerate() {
        let x = joint_pose(model, i, q);
        let (w_parent, v_parent) = match body.parent {
            Some(p) => (world_from_body[p], body_velocity[p]),
            None => (Pose::IDENTITY, Motion::ZERO),
        };
        world_from_body.push(w_parent.compose(&x));
        let vel = match v {
            Some(v) => x.motion_to_child(v_parent) + combine(&joint_columns(model, i, q), &dofs(v, body)),
            None => Motion::ZERO,
        };
        parent_from_body.push(x);
        body_velocity.push(vel);
    }
    Kinematics { parent_from_body, world_from_body, body_velocity }
}

/// Inverse dynamics (RNEA): `τ = M(q) q̈ + C(q, q̇) + G(q)` for gravity `gravity` (world frame).
pub fn rnea(model: &RobotModel, q: &[f64], v: &[f64], qacc: &[f64], gravity: DVec3) -> Vec<f64> {
    let n = model.bodies.len();
    let kin = forward_kinematics(model, q, Some(v));
    // The world accelerates upward at -g: gravity enters as a base acceleration.
    let a_world = Motion::new(DVec3::ZERO, -gravity);
    let mut acc: Vec<Motion> = Vec::with_capacity(n);
    let mut force: Vec<Force> = Vec::with_capacity(n);
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &kin.parent_from_body[i];
        let cols = joint_columns(model, i, q);
        let qd = dofs(v, body);
        let a_parent = match body.parent {
            Some(p) => acc[p],
            None => a_world,
        };
        let vel = kin.body_velocity[i];
        let mut a = x.motion_to_child(a_parent) + combine(&cols, &dofs(qacc, body));
        a = a + match body.joint {
            // d/dt of the free joint's columns: S contains Rᵀ, whose rate is -[ω]× Rᵀ.
            JointKind::Free => {
                let v_world = DVec3::new(qd[0], qd[1], qd[2]);
                let omega = DVec3::new(qd[3], qd[4], qd[5]);
                let rt = base_rotation(q, body.q_index).transpose();
                Motion::new(DVec3::ZERO, -omega.cross(rt * v_world))
            }
            _ => vel.cross_motion(combine(&cols, &qd)),
        };
        let inertia = &body.inertia;
        let f = inertia.mul_motion(a) + vel.cross_force(inertia.mul_motion(vel));
        acc.push(a);
        force.push(f);
    }
    let mut tau = vec![0.0; model.nv];
    for i in (0..n).rev() {
        let body = &model.bodies[i];
        for (k, c) in joint_columns(model, i, q).iter().enumerate() {
            tau[body.v_index + k] = c.dot(force[i]);
        }
        if let Some(p) = body.parent {
            let fp = kin.parent_from_body[i].force_to_parent(force[i]);
            force[p] = force[p] + fp;
        }
    }
    tau
}

/// Bias forces `C(q, q̇) + G(q)` (RNEA with q̈ = 0).
pub fn bias_forces(model: &RobotModel, q: &[f64], v: &[f64], gravity: DVec3) -> Vec<f64> {
    rnea(model, q, v, &vec![0.0; model.nv], gravity)
}

/// Joint-space mass matrix by the composite-rigid-body algorithm (armature not included).
pub fn mass_matrix(model: &RobotModel, q: &[f64]) -> DenseMatrix {
    let n = model.bodies.len();
    let kin = forward_kinematics(model, q, None);
    let mut composite: Vec<RigidInertia> = model.bodies.iter().map(|b| b.inertia).collect();
    for i in (0..n).rev() {
        if let Some(p) = model.bodies[i].parent {
            let c = composite[i].to_parent(&kin.parent_from_body[i]);
            composite[p] = composite[p].add(&c);
        }
    }
    let cols: Vec<Vec<Motion>> = (0..n).map(|i| joint_columns(model, i, q)).collect();
    let mut m = DenseMatrix::zeros(model.nv);
    for i in 0..n {
        let vi = model.bodies[i].v_index;
        for (a, s) in cols[i].iter().enumerate() {
            let mut f = composite[i].mul_motion(*s);
            for (b, s2) in cols[i].iter().enumerate() {
                m.set(vi + a, vi + b, s2.dot(f));
            }
            let mut j = i;
            while let Some(p) = model.bodies[j].parent {
                f = kin.parent_from_body[j].force_to_parent(f);
                j = p;
                let vj = model.bodies[j].v_index;
                for (b, s2) in cols[j].iter().enumerate() {
                    let x = s2.dot(f);
                    m.set(vi + a, vj + b, x);
                    m.set(vj + b, vi + a, x);
                }
            }
        }
    }
    m
}

/// `M(q)` with each actuated dof's armature added to the diagonal (what forward dynamics inverts).
pub fn mass_matrix_with_armature(model: &RobotModel, q: &[f64]) -> DenseMatrix {
    let mut m = mass_matrix(model, q);
    for (d, a) in model.dof_armature().iter().enumerate() {
        let x = m.get(d, d) + a;
        m.set(d, d, x);
    }
    m
}

/// Forward dynamics `q̈ = (M + armature)⁻¹ (τ − C − G)` by Cholesky. `None` if M is not SPD.
pub fn forward_dynamics(
    model: &RobotModel,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: DVec3,
) -> Option<Vec<f64>> {
    let m = mass_matrix_with_armature(model, q);
    let bias = bias_forces(model, q, v, gravity);
    let rhs: Vec<f64> = tau.iter().zip(&bias).map(|(t, b)| t - b).collect();
    Some(m.cholesky()?.cholesky_solve(&rhs))
}

/// The 3 × nv Jacobian (rows x, y, z) of the world velocity of a point fixed in body `b`.
pub fn point_jacobian(model: &RobotModel, q: &[f64], b: usize, p_body: DVec3) -> [Vec<f64>; 3] {
    let kin = forward_kinematics(model, q, None);
    let p_world = kin.point_position(b, p_body);
    let mut jac = [vec![0.0; model.nv], vec![0.0; model.nv], vec![0.0; model.nv]];
    let mut j = Some(b);
    while let Some(k) = j {
        let body = &model.bodies[k];
        for (c, s) in joint_columns(model, k, q).iter().enumerate() {
            let m = kin.world_from_body[k].motion_to_parent(*s);
            let vel = m.lin + m.ang.cross(p_world);
            for r in 0..3 {
                jac[r][body.v_index + c] = vel[r];
            }
        }
        j = body.parent;
    }
    jac
}

/// Kinetic energy `Σ ½ vᵢᵀ Iᵢ vᵢ` from the body velocities.
pub fn kinetic_energy(model: &RobotModel, q: &[f64], v: &[f64]) -> f64 {
    let kin = forward_kinematics(model, q, Some(v));
    model.bodies.iter().zip(&kin.body_velocity).map(|(b, vel)| b.inertia.kinetic_energy(*vel)).sum()
}

/// Potential energy `−Σ mᵢ g · cᵢ` (zero at the world origin).
pub fn potential_energy(model: &RobotModel, q: &[f64], gravity: DVec3) -> f64 {
    let kin = forward_kinematics(model, q, None);
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| -b.inertia.mass * gravity.dot(kin.point_position(i, b.inertia.com)))
        .sum()
}

/// Centre of mass, linear momentum and angular momentum about the centre of mass (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentroidalMomentum {
    pub mass: f64,
    pub com: DVec3,
    pub com_velocity: DVec3,
    pub linear: DVec3,
    pub angular: DVec3,
}

pub fn centroidal_momentum(model: &RobotModel, q: &[f64], v: &[f64]) -> CentroidalMomentum {
    let kin = forward_kinematics(model, q, Some(v));
    let mut mass = 0.0;
    let mut mc = DVec3::ZERO;
    let mut linear = DVec3::ZERO;
    let mut parts = Vec::with_capacity(model.bodies.len());
    for (i, b) in model.bodies.iter().enumerate() {
        let w = &kin.world_from_body[i];
        let c = w.transform_point(b.inertia.com);
        let vc = kin.point_velocity(i, b.inertia.com);
        let omega = w.rot * kin.body_velocity[i].ang;
        let iw = w.rot * b.inertia.inertia_com * w.rot.transpose();
        mass += b.inertia.mass;
        mc += c * b.inertia.mass;
        linear += vc * b.inertia.mass;
        parts.push((b.inertia.mass, c, vc, iw * omega));
    }
    let com = if mass > 0.0 { mc / mass } else { DVec3::ZERO };
    let angular = parts.iter().map(|(m, c, vc, spin)| *spin + (*c - com).cross(*vc * *m)).sum();
    CentroidalMomentum {
        mass,
        com,
        com_velocity: if mass > 0.0 { linear / mass } else { DVec3::ZERO },
        linear,
        angular,
    }
}

/// `q̇` from `v`: base position rate is `v_world`, quaternion rate is `½ q ⊗ (0, ω_body)`.
pub fn qdot(model: &RobotModel, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; model.nq];
    for b in &model.bodies {
        let (qi, vi) = (b.q_index, b.v_index);
        match b.joint {
            JointKind::Free => {
                out[qi..qi + 3].copy_from_slice(&v[vi..vi + 3]);
                let quat = quat_from_wxyz([q[qi + 3], q[qi + 4], q[qi + 5], q[qi + 6]]);
                let w = glam::DQuat::from_xyzw(v[vi + 3], v[vi + 4], v[vi + 5], 0.0);
                let d = quat * w;
                out[qi + 3] = 0.5 * d.w;
                out[qi + 4] = 0.5 * d.x;
                out[qi + 5] = 0.5 * d.y;
                out[qi + 6] = 0.5 * d.z;
            }
            _ => out[qi] = v[vi],
        }
    }
    out
}

/// The position half of a semi-implicit Euler step, in place: `q ← q ⊕ h v` (base position by
/// `v_world`, base quaternion by the exact exponential map of `ω_body`, joints by `q̇`).
pub fn integrate_positions(model: &RobotModel, q: &mut [f64], v: &[f64], h: f64) {
    for b in &model.bodies {
        let (qi, vi) = (b.q_index, b.v_index);
        if b.joint == JointKind::Free {
            for k in 0..3 {
                q[qi + k] += h * v[vi + k];
            }
            let qn = crate::robot::spatial::quat_integrate_body(
                [q[qi + 3], q[qi + 4], q[qi + 5], q[qi + 6]],
                DVec3::new(v[vi + 3], v[vi + 4], v[vi + 5]),
                h,
            );
            q[qi + 3..qi + 7].copy_from_slice(&qn);
        } else {
            q[qi] += h * v[vi];
        }
    }
}

/// Renormalize the base quaternion of `q` in place.
pub fn normalize_q(model: &RobotModel, q: &mut [f64]) {
    if model.floating() {
        let n = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in &mut q[3..7] {
            *x /= n;
        }
    }
}
