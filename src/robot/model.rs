//! `RobotModel`: the kinematic tree after fixed-joint merging, with actuator and contact data.

use glam::DVec3;
use serde::Serialize;

use super::spatial::{Pose, RigidInertia};

/// Gravity in the world frame (m/s²), z up.
pub const GRAVITY: DVec3 = DVec3::new(0.0, 0.0, -9.81);

/// The joint that connects a body to its parent (or, for the root, to the world).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Six-dof floating base: q = (p, quat wxyz), v = (v_world, ω_body).
    Free,
    /// Rotation about `axis` with position limits.
    Revolute,
    /// Rotation about `axis` without limits.
    Continuous,
    /// Translation along `axis`.
    Prismatic,
}

impl JointKind {
    pub fn nq(self) -> usize {
        if self == JointKind::Free { 7 } else { 1 }
    }
    pub fn nv(self) -> usize {
        if self == JointKind::Free { 6 } else { 1 }
    }
}

/// Collision primitive attached to a body (in body coordinates).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Shape {
    /// Full side lengths (URDF convention), not half-sizes.
    Box {
        size: [f64; 3],
    },
    /// Axis along the local z axis.
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// Axis along the local z axis; `length` excludes the caps.
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Collision {
    /// The URDF link the primitive was declared on (before merging).
    pub link: String,
    #[serde(skip)]
    pub pose: Pose,
    pub shape: Shape,
}

/// A contact point (a sphere of `radius` around `pos`) used against the terrain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactPoint {
    pub name: String,
    pub body: usize,
    /// Centre in body coordinates (m).
    pub pos: [f64; 3],
    /// Sphere radius (m); 0 for a point.
    pub radius: f64,
}

/// A named frame fixed to a body (a merged link, a site).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub name: String,
    pub body: usize,
    pub pose: Pose,
}

/// Per-joint actuation and passive parameters (from the sidecar; URDF gives limits only).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Actuator {
    /// Position gain (N·m/rad).
    pub kp: f64,
    /// Derivative gain of the PD law, inside the torque clamp (N·m·s/rad).
    pub kd: f64,
    /// Symmetric torque limit (N·m).
    pub torque_limit: f64,
    /// Velocity limit (rad/s), used by safety terminations.
    pub velocity_limit: f64,
    /// Passive viscous joint damping, outside the clamp (N·m·s/rad).
    pub damping: f64,
    /// Reflected rotor inertia added to the joint's mass-matrix diagonal (kg·m²).
    pub armature: f64,
    /// Coulomb friction loss (N·m).
    pub frictionloss: f64,
}

/// One body of the merged tree.
#[derive(Clone, Debug)]
pub struct Body {
    /// The URDF link name of the body (the child link of its joint).
    pub name: String,
    /// Parent body index; `None` for a body attached to the world (the floating root, or the
    /// first body of a fixed-base model).
    pub parent: Option<usize>,
    pub joint_name: String,
    pub joint: JointKind,
    /// `parent_from_joint` at q = 0 (URDF `<origin>`). The body frame is the joint frame.
    pub joint_origin: Pose,
    /// Joint axis, unit length, in the body (joint) frame. Unused for `Free`.
    pub axis: DVec3,
    /// Position limits (rad or m); `None` for free and continuous joints.
    pub limit: Option<(f64, f64)>,
    /// URDF effort and velocity limits (0 when absent).
    pub effort: f64,
    pub velocity: f64,
    /// Inertia in body coordinates, including every link merged into this body.
    pub inertia: RigidInertia,
    /// Links merged into this body by fixed joints (including itself first).
    pub links: Vec<String>,
    /// Links of this body that carried no `<inertial>` element (treated as massless).
    pub massless_links: Vec<String>,
    pub collisions: Vec<Collision>,
    /// First index into q and into v.
    pub q_index: usize,
    pub v_index: usize,
}

/// A standing pose and the like (`q` is full: base position, quaternion, joints in tree order).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Keyframe {
    pub name: String,
    pub q: Vec<f64>,
}

/// The robot as the CPU reference dynamics and the GPU packing see it.
#[derive(Clone, Debug)]
pub struct RobotModel {
    pub name: String,
    /// Where it was loaded from (for error messages and `lift model inspect`).
    pub source: String,
    pub bodies: Vec<Body>,
    pub frames: Vec<Frame>,
    pub contacts: Vec<ContactPoint>,
    /// Body index of each actuated joint, in actuator (action) order.
    pub actuated: Vec<usize>,
    /// Actuator parameters, parallel to `actuated`.
    pub actuators: Vec<Actuator>,
    pub keyframes: Vec<Keyframe>,
    pub nq: usize,
    pub nv: usize,
}

impl RobotModel {
    /// Whether the root body is a free-floating base.
    pub fn floating(&self) -> bool {
        self.bodies.first().is_some_and(|b| b.joint == JointKind::Free)
    }

    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name || b.links.iter().any(|l| l == name))
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.joint_name == name)
    }

    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|f| f.name == name)
    }

    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    pub fn keyframe(&self, name: &str) -> Option<&Keyframe> {
        self.keyframes.iter().find(|k| k.name == name)
    }

    /// The configuration with every joint at 0 and the base at the origin, upright.
    pub fn zero_q(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        if self.floating() {
            q[3] = 1.0;
        }
        q
    }

    /// Number of actuated joints (the action dimension).
    pub fn nu(&self) -> usize {
        self.actuated.len()
    }

    /// q index of each actuated joint, in actuator order.
    pub fn actuated_q_indices(&self) -> Vec<usize> {
        self.actuated.iter().map(|&b| self.bodies[b].q_index).collect()
    }

    /// v index of each actuated joint, in actuator order.
    pub fn actuated_v_indices(&self) -> Vec<usize> {
        self.actuated.iter().map(|&b| self.bodies[b].v_index).collect()
    }

    /// Armature per dof (0 on the floating base), used on the mass-matrix diagonal.
    pub fn dof_armature(&self) -> Vec<f64> {
        let mut a = vec![0.0; self.nv];
        for (k, &b) in self.actuated.iter().enumerate() {
            a[self.bodies[b].v_index] = self.actuators[k].armature;
        }
        a
    }
}
