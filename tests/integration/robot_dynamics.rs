//! The CPU f64 reference dynamics against closed forms and physical invariants.

use glam::{DMat3, DQuat, DVec3};
use lift::robot::dynamics::{
    DenseMatrix, bias_forces, centroidal_momentum, forward_dynamics, forward_kinematics, kinetic_energy,
    mass_matrix, normalize_q, point_jacobian, potential_energy, qdot, rnea,
};
use lift::robot::{GRAVITY, RobotModel, model_from_urdf_file};

use crate::support::{Rng, fixture};

const G: f64 = 9.81;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn single_pendulum_matches_textbook() {
    let m = RobotModel::load_sidecar_file(&fixture("pendulum.toml")).unwrap();
    let (mass, l, i_c) = (2.0, 0.5, 0.01);
    let mut rng = Rng::new(1);
    for _ in 0..20 {
        let th = rng.uniform(-3.0, 3.0);
        let thd = rng.uniform(-5.0, 5.0);
        let mm = mass_matrix(&m, &[th]);
        assert!(close(mm.get(0, 0), i_c + mass * l * l, 1e-14));
        // No Coriolis term for one dof; gravity torque = dV/dθ with V = -m g l cos θ.
        let b = bias_forces(&m, &[th], &[thd], GRAVITY)[0];
        assert!(close(b, mass * G * l * th.sin(), 1e-13), "bias {b}");
        let ke = kinetic_energy(&m, &[th], &[thd]);
        assert!(close(ke, 0.5 * (i_c + mass * l * l) * thd * thd, 1e-14));
        let pe = potential_energy(&m, &[th], GRAVITY);
        assert!(close(pe, -mass * G * l * th.cos(), 1e-13));
    }
}

#[test]
fn double_pendulum_matches_textbook() {
    let m = model_from_urdf_file(&fixture("double_pendulum.urdf")).unwrap();
    // Link 2 carries the welded tip: its combined parameters.
    let (m1, l1, lc1, i1) = (1.5, 0.8, 0.35, 0.05);
    let m2 = 0.8;
    let lc2: f64 = (0.7 * 0.3 + 0.1 * 0.6) / 0.8;
    let i2 = 0.02 + 0.001 + 0.7 * (0.3 - lc2).powi(2) + 0.1 * (0.6 - lc2).powi(2);
    let mut rng = Rng::new(2);
    for _ in 0..20 {
        let (t1, t2) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let (d1, d2) = (rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0));
        let c2 = t2.cos();
        let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let m22 = i2 + m2 * lc2 * lc2;
        let mm = mass_matrix(&m, &[t1, t2]);
        for (r, c, want) in [(0, 0, m11), (0, 1, m12), (1, 0, m12), (1, 1, m22)] {
            assert!(close(mm.get(r, c), want, 1e-13), "M[{r}{c}] {} vs {want}", mm.get(r, c));
        }
        let h = m2 * l1 * lc2 * t2.sin();
        let g1 = m1 * G * lc1 * t1.sin() + m2 * G * (l1 * t1.sin() + lc2 * (t1 + t2).sin());
        let g2 = m2 * G * lc2 * (t1 + t2).sin();
        let b1 = -h * (2.0 * d1 * d2 + d2 * d2) + g1;
        let b2 = h * d1 * d1 + g2;
        let b = bias_forces(&m, &[t1, t2], &[d1, d2], GRAVITY);
        assert!(close(b[0], b1, 1e-12) && close(b[1], b2, 1e-12), "bias {b:?} vs [{b1}, {b2}]");
        let ke = 0.5 * (m11 * d1 * d1 + 2.0 * m12 * d1 * d2 + m22 * d2 * d2);
        assert!(close(kinetic_energy(&m, &[t1, t2], &[d1, d2]), ke, 1e-13));
    }
}

fn skew(c: DVec3) -> DMat3 {
    DMat3::from_cols(DVec3::new(0.0, c.z, -c.y), DVec3::new(-c.z, 0.0, c.x), DVec3::new(c.y, -c.x, 0.0))
}

#[test]
fn free_body_mass_matrix_is_its_spatial_inertia_in_free_joint_coordinates() {
    let m = model_from_urdf_file(&fixture("free_body.urdf")).unwrap();
    assert!(m.floating() && m.nv == 6);
    let b = m.bodies[0].inertia;
    let mut rng = Rng::new(3);
    for _ in 0..10 {
        let quat = DQuat::from_euler(
            glam::EulerRot::ZYX,
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        );
        let q = [0.3, -0.2, 1.0, quat.w, quat.x, quat.y, quat.z];
        let r = DMat3::from_quat(quat);
        // T = ½ m |v_w − R [c]× ω|² + ½ ωᵀ I_c ω, so with v = (v_w, ω_body):
        let cx = skew(b.com);
        let mvw = -(r * cx) * b.mass;
        let mww = b.inertia_com + cx.transpose() * cx * b.mass;
        let mm = mass_matrix(&m, &q);
        for i in 0..3 {
            for j in 0..3 {
                let vv = if i == j { b.mass } else { 0.0 };
                assert!(close(mm.get(i, j), vv, 1e-14));
                assert!(close(mm.get(i, 3 + j), mvw.col(j)[i], 1e-13));
                assert!(close(mm.get(3 + j, i), mvw.col(j)[i], 1e-13));
                assert!(close(mm.get(3 + i, 3 + j), mww.col(j)[i], 1e-13));
            }
        }
        // Velocity-product terms from Newton–Euler about the COM (q̈ = 0 means v̇_world = 0 and
        // ω̇_body = 0): a_com = R (ω × (ω × c)), τ_com = ω × I_c ω, moved to the body origin.
        let vw = DVec3::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
        let w = DVec3::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let v = [vw.x, vw.y, vw.z, w.x, w.y, w.z];
        let f_world = r * w.cross(w.cross(b.com)) * b.mass;
        let tau_body = w.cross(b.inertia_com * w) + b.com.cross(r.transpose() * f_world);
        let c = bias_forces(&m, &q, &v, DVec3::ZERO);
        for k in 0..3 {
            assert!(close(c[k], f_world[k], 1e-12), "coriolis force {c:?} vs {f_world}");
            assert!(close(c[3 + k], tau_body[k], 1e-12), "coriolis torque {c:?} vs {tau_body}");
        }
        // Gravity: a world-frame force m g on the base, torque of gravity about the origin in body axes.
        let bias = bias_forces(&m, &q, &[0.0; 6], GRAVITY);
        assert!(close(bias[2], b.mass * G, 1e-14) && bias[0].abs() < 1e-12 && bias[1].abs() < 1e-12);
        let torque_body = b.com.cross(r.transpose() * DVec3::new(0.0, 0.0, -b.mass * G));
        for k in 0..3 {
            assert!(close(bias[3 + k], -torque_body[k], 1e-12), "bias {bias:?}");
        }
    }
}

/// A random state of `model`: base at height ~1 m with a random orientation, joints within
/// their limits, random velocities.
fn random_state(model: &RobotModel, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let mut q = model.zero_q();
    if model.floating() {
        q[0] = rng.uniform(-1.0, 1.0);
        q[1] = rng.uniform(-1.0, 1.0);
        q[2] = rng.uniform(0.5, 1.5);
        let quat = DQuat::from_euler(
            glam::EulerRot::ZYX,
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        );
        q[3..7].copy_from_slice(&[quat.w, quat.x, quat.y, quat.z]);
    }
    for b in &model.bodies {
        if let Some((lo, hi)) = b.limit {
            q[b.q_index] = rng.uniform(lo, hi);
        }
    }
    let v = (0..model.nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
    (q, v)
}

const ROBOTS: [&str; 3] = ["t1_12dof", "t1_23dof", "g1_29dof"];

fn max_abs(m: &DenseMatrix) -> f64 {
    m.data.iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_equals_rnea_columns() {
    for name in ROBOTS {
        let model = RobotModel::load(name).unwrap();
        let mut rng = Rng::new(10);
        for _ in 0..5 {
            let (q, v) = random_state(&model, &mut rng);
            let mm = mass_matrix(&model, &q);
            let scale = max_abs(&mm);
            for i in 0..model.nv {
                for j in 0..model.nv {
                    assert!(
                        (mm.get(i, j) - mm.get(j, i)).abs() <= 1e-12 * scale,
                        "{name}: M not symmetric at {i},{j}"
                    );
                }
            }
            assert!(mm.cholesky().is_some(), "{name}: M is not positive definite");
            // Columns of M from RNEA: τ(q, v, eᵢ) − τ(q, v, 0) = M eᵢ (any v, any gravity).
            let bias = bias_forces(&model, &q, &v, GRAVITY);
            for i in 0..model.nv {
                let mut e = vec![0.0; model.nv];
                e[i] = 1.0;
                let tau = rnea(&model, &q, &v, &e, GRAVITY);
                for r in 0..model.nv {
                    let col = tau[r] - bias[r];
                    assert!(
                        (col - mm.get(r, i)).abs() <= 1e-10 * scale,
                        "{name}: M[{r},{i}] CRBA {} vs RNEA {col}",
                        mm.get(r, i)
                    );
                }
            }
        }
    }
}

#[test]
fn inverse_of_forward_dynamics_is_identity() {
    for name in ROBOTS {
        let model = RobotModel::load(name).unwrap();
        let arm = model.dof_armature();
        let mut rng = Rng::new(11);
        for _ in 0..5 {
            let (q, v) = random_state(&model, &mut rng);
            let tau: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-20.0, 20.0)).collect();
            let qacc = forward_dynamics(&model, &q, &v, &tau, GRAVITY).unwrap();
            // Forward dynamics inverts M + armature; RNEA is the rigid-body part.
            let back = rnea(&model, &q, &v, &qacc, GRAVITY);
            for i in 0..model.nv {
                let t = back[i] + arm[i] * qacc[i];
                assert!(
                    (t - tau[i]).abs() < 1e-8 * (1.0 + tau[i].abs()),
                    "{name}: dof {i}: {t} vs {}",
                    tau[i]
                );
            }
        }
    }
}

#[test]
fn kinetic_energy_from_mass_matrix_equals_sum_of_body_energies() {
    for name in ROBOTS {
        let model = RobotModel::load(name).unwrap();
        let mut rng = Rng::new(12);
        for _ in 0..5 {
            let (q, v) = random_state(&model, &mut rng);
            let mv = mass_matrix(&model, &q).mul_vec(&v);
            let quad = 0.5 * v.iter().zip(&mv).map(|(a, b)| a * b).sum::<f64>();
            let bodies = kinetic_energy(&model, &q, &v);
            assert!(close(quad, bodies, 1e-12), "{name}: ½vᵀMv {quad} vs Σ body {bodies}");
        }
    }
}

#[test]
fn gravity_forces_are_the_gradient_of_potential_energy() {
    for name in ROBOTS {
        let model = RobotModel::load(name).unwrap();
        let mut rng = Rng::new(13);
        let (q, _) = random_state(&model, &mut rng);
        let g = bias_forces(&model, &q, &vec![0.0; model.nv], GRAVITY);
        // Base: world-frame force = total weight along +z.
        assert!(close(g[2], model.total_mass() * G, 1e-12));
        // Joints: central differences of V over each joint coordinate.
        for b in model.bodies.iter().skip(1) {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[b.q_index] += h;
            qm[b.q_index] -= h;
            let d =
                (potential_energy(&model, &qp, GRAVITY) - potential_energy(&model, &qm, GRAVITY)) / (2.0 * h);
            assert!(
                (d - g[b.v_index]).abs() < 1e-6 * (1.0 + d.abs()),
                "{name} {}: dV/dq {d} vs G {}",
                b.joint_name,
                g[b.v_index]
            );
        }
    }
}

#[test]
fn contact_jacobian_maps_velocities_to_fk_point_velocities() {
    for name in ROBOTS {
        let model = RobotModel::load(name).unwrap();
        let mut rng = Rng::new(14);
        let (q, v) = random_state(&model, &mut rng);
        let kin = forward_kinematics(&model, &q, Some(&v));
        for c in &model.contacts {
            let p = DVec3::from_array(c.pos);
            let jac = point_jacobian(&model, &q, c.body, p);
            let fk = kin.point_velocity(c.body, p);
            for r in 0..3 {
                let jv: f64 = jac[r].iter().zip(&v).map(|(a, b)| a * b).sum();
                assert!(
                    (jv - fk[r]).abs() < 1e-12 * (1.0 + fk[r].abs()),
                    "{name} {}: J v {jv} vs FK {}",
                    c.name,
                    fk[r]
                );
            }
            // Finite difference of the FK position along q̇ agrees too.
            let h = 1e-7;
            let qd = qdot(&model, &q, &v);
            let mut qh: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            normalize_q(&model, &mut qh);
            let p1 = forward_kinematics(&model, &qh, None).point_position(c.body, p);
            let fd = (p1 - kin.point_position(c.body, p)) / h;
            assert!((fd - fk).length() < 1e-5 * (1.0 + fk.length()), "{name}: FD {fd} vs FK {fk}");
        }
    }
}

/// One RK4 step of the unforced dynamics in zero gravity.
fn rk4(model: &RobotModel, q: &[f64], v: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let zero = vec![0.0; model.nv];
    let f = |q: &[f64], v: &[f64]| {
        (qdot(model, q, v), forward_dynamics(model, q, v, &zero, DVec3::ZERO).unwrap())
    };
    let add = |a: &[f64], b: &[f64], s: f64| a.iter().zip(b).map(|(x, y)| x + s * y).collect::<Vec<_>>();
    let (k1q, k1v) = f(q, v);
    let (k2q, k2v) = f(&add(q, &k1q, h / 2.0), &add(v, &k1v, h / 2.0));
    let (k3q, k3v) = f(&add(q, &k2q, h / 2.0), &add(v, &k2v, h / 2.0));
    let (k4q, k4v) = f(&add(q, &k3q, h), &add(v, &k3v, h));
    let comb = |x: &[f64], a: &[f64], b: &[f64], c: &[f64], d: &[f64]| {
        (0..x.len()).map(|i| x[i] + h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i])).collect::<Vec<_>>()
    };
    let mut qn = comb(q, &k1q, &k2q, &k3q, &k4q);
    normalize_q(model, &mut qn);
    (qn, comb(v, &k1v, &k2v, &k3v, &k4v))
}

#[test]
fn free_floating_robot_conserves_momentum_and_energy_in_zero_gravity() {
    // Armature is a rotor inertia that the body energies do not count: take it out here.
    for name in ["t1_12dof", "g1_29dof"] {
        let mut model = RobotModel::load(name).unwrap();
        for a in &mut model.actuators {
            a.armature = 0.0;
        }
        let mut rng = Rng::new(15);
        let (mut q, mut v) = random_state(&model, &mut rng);
        for x in v.iter_mut() {
            *x *= 0.5;
        }
        let e0 = kinetic_energy(&model, &q, &v);
        let m0 = centroidal_momentum(&model, &q, &v);
        let (h, steps) = (1e-3, 1000); // 1 s of flailing
        for _ in 0..steps {
            (q, v) = rk4(&model, &q, &v, h);
        }
        let e1 = kinetic_energy(&model, &q, &v);
        let m1 = centroidal_momentum(&model, &q, &v);
        // Stated drift bounds for RK4 at h = 1 ms over 1 s.
        assert!((e1 - e0).abs() < 1e-6 * e0, "{name}: energy {e0} -> {e1}");
        assert!(
            (m1.linear - m0.linear).length() < 1e-9 * (1.0 + m0.linear.length()),
            "{name}: p {} -> {}",
            m0.linear,
            m1.linear
        );
        assert!(
            (m1.angular - m0.angular).length() < 1e-6 * (1.0 + m0.angular.length()),
            "{name}: L {} -> {}",
            m0.angular,
            m1.angular
        );
        // The COM moves in a straight line at constant velocity.
        let expect = m0.com + m0.com_velocity * (h * steps as f64);
        assert!((m1.com - expect).length() < 1e-8, "{name}: com {} vs {expect}", m1.com);
    }
}
