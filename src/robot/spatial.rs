//! Small f64 spatial-algebra kit (Featherstone's notation, see `docs/conventions.md`).
//!
//! Spatial vectors are ordered **[angular; linear]**: a motion vector is `(ω, v)` with `v` the
//! velocity of the point at the frame origin, a force vector is `(n, f)` with `n` the moment about
//! the frame origin. Poses are `parent_from_child`: `p_parent = rot * p_child + trans`.

use glam::{DMat3, DQuat, DVec3};

/// A rigid transform `parent_from_child`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rot: DMat3,
    pub trans: DVec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Self = Self { rot: DMat3::IDENTITY, trans: DVec3::ZERO };

    pub fn new(rot: DMat3, trans: DVec3) -> Self {
        Self { rot, trans }
    }

    /// URDF `<origin xyz rpy>`: rotation `Rz(yaw) Ry(pitch) Rx(roll)` (fixed-axis roll, pitch, yaw).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rot =
            DMat3::from_rotation_z(rpy[2]) * DMat3::from_rotation_y(rpy[1]) * DMat3::from_rotation_x(rpy[0]);
        Self { rot, trans: DVec3::from_array(xyz) }
    }

    /// `self * other`: if `self` is `a_from_b` and `other` is `b_from_c`, the result is `a_from_c`.
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose { rot: self.rot * other.rot, trans: self.rot * other.trans + self.trans }
    }

    pub fn inverse(&self) -> Pose {
        let rt = self.rot.transpose();
        Pose { rot: rt, trans: -(rt * self.trans) }
    }

    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rot * p + self.trans
    }

    /// A motion vector in child coordinates expressed in parent coordinates.
    pub fn motion_to_parent(&self, m: Motion) -> Motion {
        let w = self.rot * m.ang;
        Motion { ang: w, lin: self.rot * m.lin + self.trans.cross(w) }
    }

    /// A motion vector in parent coordinates expressed in child coordinates.
    pub fn motion_to_child(&self, m: Motion) -> Motion {
        let rt = self.rot.transpose();
        Motion { ang: rt * m.ang, lin: rt * (m.lin - self.trans.cross(m.ang)) }
    }

    /// A force vector in child coordinates expressed in parent coordinates.
    pub fn force_to_parent(&self, f: Force) -> Force {
        let lin = self.rot * f.lin;
        Force { ang: self.rot * f.ang + self.trans.cross(lin), lin }
    }

    /// A force vector in parent coordinates expressed in child coordinates.
    pub fn force_to_child(&self, f: Force) -> Force {
        let rt = self.rot.transpose();
        Force { ang: rt * (f.ang - self.trans.cross(f.lin)), lin: rt * f.lin }
    }
}

/// Spatial motion vector `[ω; v]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub ang: DVec3,
    pub lin: DVec3,
}

/// Spatial force vector `[n; f]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub ang: DVec3,
    pub lin: DVec3,
}

impl Motion {
    pub const ZERO: Self = Self { ang: DVec3::ZERO, lin: DVec3::ZERO };
    pub fn new(ang: DVec3, lin: DVec3) -> Self {
        Self { ang, lin }
    }
    pub fn scale(self, s: f64) -> Self {
        Self { ang: self.ang * s, lin: self.lin * s }
    }
    /// Motion cross product `self ×ₘ m`.
    pub fn cross_motion(self, m: Motion) -> Motion {
        Motion { ang: self.ang.cross(m.ang), lin: self.ang.cross(m.lin) + self.lin.cross(m.ang) }
    }
    /// Force cross product `self ×* f`.
    pub fn cross_force(self, f: Force) -> Force {
        Force { ang: self.ang.cross(f.ang) + self.lin.cross(f.lin), lin: self.ang.cross(f.lin) }
    }
    /// Power pairing `m · f`.
    pub fn dot(self, f: Force) -> f64 {
        self.ang.dot(f.ang) + self.lin.dot(f.lin)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    fn add(self, o: Motion) -> Motion {
        Motion { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }
}

impl Force {
    pub const ZERO: Self = Self { ang: DVec3::ZERO, lin: DVec3::ZERO };
    pub fn new(ang: DVec3, lin: DVec3) -> Self {
        Self { ang, lin }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    fn add(self, o: Force) -> Force {
        Force { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    fn sub(self, o: Force) -> Force {
        Force { ang: self.ang - o.ang, lin: self.lin - o.lin }
    }
}

/// Rigid-body inertia expressed in some frame: mass, centre of mass and the rotational inertia
/// about the centre of mass, both in that frame's coordinates. Sums of rigid-body inertias are
/// rigid-body inertias, so this form is closed under [`RigidInertia::add`] and transforms exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    pub mass: f64,
    pub com: DVec3,
    pub inertia_com: DMat3,
}

impl Default for RigidInertia {
    fn default() -> Self {
        Self::ZERO
    }
}

impl RigidInertia {
    pub const ZERO: Self = Self { mass: 0.0, com: DVec3::ZERO, inertia_com: DMat3::ZERO };

    /// Rotational inertia about the frame origin (parallel-axis theorem).
    pub fn inertia_origin(&self) -> DMat3 {
        self.inertia_com + parallel_axis(self.mass, self.com)
    }

    /// `I · m` for a motion vector in this frame.
    pub fn mul_motion(&self, m: Motion) -> Force {
        let h = self.com * self.mass;
        Force { ang: self.inertia_origin() * m.ang + h.cross(m.lin), lin: m.lin * self.mass - h.cross(m.ang) }
    }

    /// The same inertia expressed in the parent frame of `pose` (`parent_from_this`).
    pub fn to_parent(&self, pose: &Pose) -> RigidInertia {
        RigidInertia {
            mass: self.mass,
            com: pose.transform_point(self.com),
            inertia_com: pose.rot * self.inertia_com * pose.rot.transpose(),
        }
    }

    /// The combined inertia of two bodies expressed in the same frame.
    pub fn add(&self, o: &RigidInertia) -> RigidInertia {
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return RigidInertia {
                mass: 0.0,
                com: DVec3::ZERO,
                inertia_com: self.inertia_com + o.inertia_com,
            };
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let inertia_com = self.inertia_com
            + parallel_axis(self.mass, self.com - com)
            + o.inertia_com
            + parallel_axis(o.mass, o.com - com);
        RigidInertia { mass, com, inertia_com }
    }

    /// Kinetic energy `½ vᵀ I v` for a body velocity in this frame.
    pub fn kinetic_energy(&self, v: Motion) -> f64 {
        0.5 * v.dot(self.mul_motion(v))
    }
}

/// `m (|c|² 1 − c cᵀ)`, the inertia of a point mass `m` at `c` about the origin.
pub fn parallel_axis(m: f64, c: DVec3) -> DMat3 {
    (DMat3::IDENTITY * c.length_squared() - outer(c, c)) * m
}

pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Rotation about a unit `axis` by `angle` (right hand).
pub fn axis_angle(axis: DVec3, angle: f64) -> DMat3 {
    DMat3::from_axis_angle(axis, angle)
}

/// glam quaternion from the `[w, x, y, z]` storage order (docs/conventions.md, "Quaternions").
pub fn quat_from_wxyz(q: [f64; 4]) -> DQuat {
    DQuat::from_xyzw(q[1], q[2], q[3], q[0])
}

/// `[w, x, y, z]` storage order from a glam quaternion.
pub fn quat_to_wxyz(q: DQuat) -> [f64; 4] {
    [q.w, q.x, q.y, q.z]
}

/// `q ← normalize(q ⊗ exp(ω sim_dt / 2))`: integrate a body-frame angular velocity with the exact
/// exponential map (MuJoCo's free-joint convention). `q` is `[w, x, y, z]`.
pub fn quat_integrate_body(q: [f64; 4], omega_body: DVec3, sim_dt: f64) -> [f64; 4] {
    let w = omega_body.length();
    let dq = if w > 1e-300 {
        let half = 0.5 * w * sim_dt;
        let axis = omega_body / w;
        DQuat::from_xyzw(axis.x * half.sin(), axis.y * half.sin(), axis.z * half.sin(), half.cos())
    } else {
        DQuat::IDENTITY
    };
    quat_to_wxyz((quat_from_wxyz(q) * dq).normalize())
}

/// Whether a symmetric 3×3 matrix is positive definite (Sylvester's criterion, scale-aware).
pub fn is_positive_definite(m: &DMat3) -> bool {
    let scale = m.x_axis.x.abs().max(m.y_axis.y.abs()).max(m.z_axis.z.abs()).max(1e-300);
    let a = *m * (1.0 / scale);
    let d1 = a.x_axis.x;
    let d2 = a.x_axis.x * a.y_axis.y - a.y_axis.x * a.x_axis.y;
    let d3 = a.determinant();
    d1 > 0.0 && d2 > 0.0 && d3 > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).length() <= tol
    }

    #[test]
    fn transforms_round_trip_and_preserve_power() {
        let pose = Pose::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -0.7, 1.1]);
        let m = Motion::new(DVec3::new(0.1, 2.0, -0.3), DVec3::new(-1.0, 0.5, 0.25));
        let f = Force::new(DVec3::new(0.7, -0.1, 0.2), DVec3::new(3.0, 1.0, -2.0));
        let mp = pose.motion_to_parent(m);
        let back = pose.motion_to_child(mp);
        assert!(close(back.ang, m.ang, 1e-12) && close(back.lin, m.lin, 1e-12));
        // Power is frame independent: m·f in child = (X m)·(X* f) in parent.
        let fp = pose.force_to_parent(f);
        assert!((m.dot(f) - mp.dot(fp)).abs() < 1e-12);
        let fb = pose.force_to_child(fp);
        assert!(close(fb.ang, f.ang, 1e-12) && close(fb.lin, f.lin, 1e-12));
        // Point velocity: v(p) = v_origin + ω × p, in either frame.
        let p_child = DVec3::new(0.2, 0.1, -0.4);
        let v_child = m.lin + m.ang.cross(p_child);
        let v_parent = mp.lin + mp.ang.cross(pose.transform_point(p_child));
        assert!(close(pose.rot * v_child, v_parent, 1e-12));
    }

    #[test]
    fn inertia_transform_matches_point_masses() {
        // Two point masses: the combined inertia equals the sum of m r r terms.
        let a = RigidInertia { mass: 2.0, com: DVec3::new(1.0, 0.0, 0.0), inertia_com: DMat3::ZERO };
        let b = RigidInertia { mass: 1.0, com: DVec3::new(0.0, 2.0, 0.0), inertia_com: DMat3::ZERO };
        let s = a.add(&b);
        let expect = parallel_axis(2.0, a.com) + parallel_axis(1.0, b.com);
        assert!((s.inertia_origin() - expect).abs_diff_eq(DMat3::ZERO, 1e-12));
        let pose = Pose::from_xyz_rpy([0.1, 0.2, 0.3], [0.5, 0.1, -0.3]);
        let sp = s.to_parent(&pose);
        let ap = a.to_parent(&pose);
        let bp = b.to_parent(&pose);
        let expect_p = parallel_axis(2.0, ap.com) + parallel_axis(1.0, bp.com);
        assert!((sp.inertia_origin() - expect_p).abs_diff_eq(DMat3::ZERO, 1e-12));
        // Kinetic energy of a velocity is frame independent.
        let v = Motion::new(DVec3::new(0.3, -0.2, 0.9), DVec3::new(1.0, 0.4, -0.1));
        let vp = pose.motion_to_parent(v);
        assert!((s.kinetic_energy(v) - sp.kinetic_energy(vp)).abs() < 1e-12);
    }

    #[test]
    fn quaternion_integration_is_exact_for_constant_rate() {
        let w = DVec3::new(0.0, 0.0, 2.0);
        let mut q = [1.0, 0.0, 0.0, 0.0];
        for _ in 0..1000 {
            q = quat_integrate_body(q, w, 1e-3);
        }
        // 2 rad/s for 1 s about z: angle 2 rad.
        let expect = DQuat::from_rotation_z(2.0);
        let got = quat_from_wxyz(q);
        assert!(got.dot(expect).abs() > 1.0 - 1e-12);
    }
}
