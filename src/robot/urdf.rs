//! URDF → `RobotModel` tree: topological order, fixed-joint merging, inertia checks.

use std::collections::HashMap;

use glam::{DMat3, DVec3};

use super::ModelError;
use super::model::{Body, Collision, Frame, JointKind, RobotModel, Shape};
use super::spatial::{Pose, RigidInertia, is_positive_definite};

/// Name of the root link that makes a model fixed-base (the usual URDF convention).
pub const WORLD_LINK: &str = "world";

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    Pose::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

/// Inertia of one URDF link in its own link frame; `None` when the link has no `<inertial>`
/// (urdf-rs reads a missing element as zero mass and zero inertia: the two are the same body).
fn link_inertia(file: &str, link: &urdf_rs::Link) -> Result<Option<RigidInertia>, ModelError> {
    let i = &link.inertial;
    let bad = |what: String| ModelError::BadInertia { file: file.into(), link: link.name.clone(), what };
    let m = i.mass.value;
    let t = &i.inertia;
    let vals = [m, t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(bad("non-finite mass or inertia".into()));
    }
    if m < 0.0 {
        return Err(bad(format!("negative mass {m}")));
    }
    let inertia = DMat3::from_cols_array(&[t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz]);
    if m == 0.0 {
        if vals.iter().all(|v| *v == 0.0) {
            return Ok(None);
        }
        return Err(bad("zero mass with a non-zero rotational inertia".into()));
    }
    if !is_positive_definite(&inertia) {
        return Err(bad(format!(
            "rotational inertia is not positive definite (ixx {} iyy {} izz {} ixy {} ixz {} iyz {})",
            t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz
        )));
    }
    let origin = pose_of(&i.origin);
    Ok(Some(RigidInertia {
        mass: m,
        com: origin.trans,
        inertia_com: origin.rot * inertia * origin.rot.transpose(),
    }))
}

fn shape_of(g: &urdf_rs::Geometry) -> Option<Shape> {
    match g {
        urdf_rs::Geometry::Box { size } => Some(Shape::Box { size: size.0 }),
        urdf_rs::Geometry::Cylinder { radius, length } => {
            Some(Shape::Cylinder { radius: *radius, length: *length })
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            Some(Shape::Capsule { radius: *radius, length: *length })
        }
        urdf_rs::Geometry::Sphere { radius } => Some(Shape::Sphere { radius: *radius }),
        // Meshes are not part of lift's mesh-free models.
        urdf_rs::Geometry::Mesh { .. } => None,
    }
}

/// Parse URDF text (`file` is used in error messages) into a tree with fixed joints merged.
/// The result has no actuators, contacts or keyframes yet: the sidecar adds those.
pub fn model_from_urdf_str(file: &str, text: &str) -> Result<RobotModel, ModelError> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| ModelError::Urdf { file: file.into(), what: crate::io::one_line(&e.to_string()) })?;
    build_tree(file, &robot)
}

/// Read and parse a URDF file.
pub fn model_from_urdf_file(path: &std::path::Path) -> Result<RobotModel, ModelError> {
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|source| ModelError::Io { file: file.clone(), source })?;
    model_from_urdf_str(&file, &text)
}

/// Where a URDF link ended up: the body it belongs to (`None` = the static world) and its pose
/// in that body's frame (in the world frame for static links).
#[derive(Clone, Copy)]
struct Placement {
    body: Option<usize>,
    body_from_link: Pose,
}

fn build_tree(file: &str, robot: &urdf_rs::Robot) -> Result<RobotModel, ModelError> {
    // Names end up in messages, lookups and JSON output: no line breaks or other controls.
    let names =
        robot.links.iter().map(|l| ("link", &l.name)).chain(robot.joints.iter().flat_map(|j| {
            [("joint", &j.name), ("parent link", &j.parent.link), ("child link", &j.child.link)]
        }));
    for (what, name) in names {
        if name.chars().any(char::is_control) {
            let what = format!(
                "{what} name {} contains a control character",
                crate::io::one_line(&format!("{name:?}"))
            );
            return Err(ModelError::Urdf { file: file.into(), what });
        }
    }
    let mut link_ids: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_ids.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateLink { file: file.into(), link: l.name.clone() });
        }
    }
    // Child lists in declaration order; each link has at most one parent joint.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(ModelError::DuplicateJoint { file: file.into(), joint: j.name.clone() });
        }
        let lookup = |name: &str, role: &'static str| {
            link_ids.get(name).copied().ok_or_else(|| ModelError::UnknownLink {
                file: file.into(),
                joint: j.name.clone(),
                role,
                link: name.to_string(),
            })
        };
        let p = lookup(&j.parent.link, "parent")?;
        let c = lookup(&j.child.link, "child")?;
        if let Some(prev) = parent_joint[c] {
            return Err(ModelError::TwoParents {
                file: file.into(),
                link: j.child.link.clone(),
                first: robot.joints[prev].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&i| parent_joint[i].is_none()).collect();
    if roots.is_empty() {
        let links = robot.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", ");
        return Err(ModelError::Cycle { file: file.into(), links });
    }
    if roots.len() > 1 {
        let links = roots.iter().map(|&i| robot.links[i].name.as_str()).collect::<Vec<_>>().join(", ");
        return Err(ModelError::RootCount { file: file.into(), count: roots.len(), links });
    }
    let root = roots[0];
    let root_link = &robot.links[root];
    let fixed_base = root_link.name == WORLD_LINK && link_inertia(file, root_link)?.is_none();

    let mut bodies: Vec<Body> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut placement: Vec<Option<Placement>> = vec![None; robot.links.len()];
    if fixed_base {
        placement[root] = Some(Placement { body: None, body_from_link: Pose::IDENTITY });
    } else {
        bodies.push(new_body(
            &root_link.name,
            None,
            "floating_base",
            JointKind::Free,
            Pose::IDENTITY,
            DVec3::ZERO,
        ));
        placement[root] = Some(Placement { body: Some(0), body_from_link: Pose::IDENTITY });
        attach_link(file, root_link, &mut bodies, &mut frames, 0, Pose::IDENTITY)?;
    }
    // Depth-first over joints in declaration order: parents before children, subtrees contiguous.
    let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
    let mut visited = 1usize;
    while let Some(ji) = stack.pop() {
        let j = &robot.joints[ji];
        let parent_link = link_ids[j.parent.link.as_str()];
        let child_link = link_ids[j.child.link.as_str()];
        let Some(pp) = placement[parent_link] else { unreachable!("parents are placed first") };
        let origin = pose_of(&j.origin);
        let link = &robot.links[child_link];
        visited += 1;
        let placed = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                let body_from_link = pp.body_from_link.compose(&origin);
                match pp.body {
                    Some(b) => attach_link(file, link, &mut bodies, &mut frames, b, body_from_link)?,
                    None => {} // welded to the world: static, carries no dynamics
                }
                Placement { body: pp.body, body_from_link }
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Prismatic => {
                let axis = DVec3::from_array(j.axis.xyz.0);
                if !(axis.length() > 1e-9) || !axis.is_finite() {
                    return Err(ModelError::ZeroAxis { file: file.into(), joint: j.name.clone() });
                }
                let kind = match j.joint_type {
                    urdf_rs::JointType::Revolute => JointKind::Revolute,
                    urdf_rs::JointType::Continuous => JointKind::Continuous,
                    _ => JointKind::Prismatic,
                };
                let limit = if kind == JointKind::Continuous {
                    None
                } else {
                    let (lo, hi) = (j.limit.lower, j.limit.upper);
                    if lo > hi {
                        return Err(ModelError::BadLimits {
                            file: file.into(),
                            joint: j.name.clone(),
                            lower: lo,
                            upper: hi,
                        });
                    }
                    (lo.is_finite() && hi.is_finite() && lo < hi).then_some((lo, hi))
                };
                let b = bodies.len();
                let mut body = new_body(
                    &link.name,
                    pp.body,
                    &j.name,
                    kind,
                    pp.body_from_link.compose(&origin),
                    axis.normalize(),
                );
                body.limit = limit;
                body.effort = finite_or_zero(j.limit.effort);
                body.velocity = finite_or_zero(j.limit.velocity);
                bodies.push(body);
                attach_link(file, link, &mut bodies, &mut frames, b, Pose::IDENTITY)?;
                Placement { body: Some(b), body_from_link: Pose::IDENTITY }
            }
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    file: file.into(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        placement[child_link] = Some(placed);
        stack.extend(children[child_link].iter().rev().copied());
    }
    if visited != robot.links.len() {
        let links = (0..robot.links.len())
            .filter(|&i| placement[i].is_none())
            .map(|i| robot.links[i].name.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        return Err(ModelError::Cycle { file: file.into(), links });
    }
    let (mut nq, mut nv) = (0, 0);
    for b in &mut bodies {
        b.q_index = nq;
        b.v_index = nv;
        nq += b.joint.nq();
        nv += b.joint.nv();
    }
    check_subtree_mass(file, &bodies)?;
    Ok(RobotModel {
        name: robot.name.clone(),
        source: file.into(),
        bodies,
        frames,
        contacts: Vec::new(),
        actuated: Vec::new(),
        actuators: Vec::new(),
        keyframes: Vec::new(),
        nq,
        nv,
    })
}

/// A body with no mass yet (links are attached to it afterwards) and no limits.
fn new_body(
    name: &str,
    parent: Option<usize>,
    joint_name: &str,
    joint: JointKind,
    joint_origin: Pose,
    axis: DVec3,
) -> Body {
    Body {
        name: name.to_string(),
        parent,
        joint_name: joint_name.to_string(),
        joint,
        joint_origin,
        axis,
        limit: None,
        effort: 0.0,
        velocity: 0.0,
        inertia: RigidInertia::ZERO,
        links: Vec::new(),
        massless_links: Vec::new(),
        collisions: Vec::new(),
        q_index: 0,
        v_index: 0,
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// Merge `link` into body `b` at `body_from_link`: inertia (exactly), collisions, a frame.
fn attach_link(
    file: &str,
    link: &urdf_rs::Link,
    bodies: &mut [Body],
    frames: &mut Vec<Frame>,
    b: usize,
    body_from_link: Pose,
) -> Result<(), ModelError> {
    let body = &mut bodies[b];
    match link_inertia(file, link)? {
        Some(inertia) => body.inertia = body.inertia.add(&inertia.to_parent(&body_from_link)),
        None => body.massless_links.push(link.name.clone()),
    }
    for c in &link.collision {
        if let Some(shape) = shape_of(&c.geometry) {
            body.collisions.push(Collision {
                link: link.name.clone(),
                pose: body_from_link.compose(&pose_of(&c.origin)),
                shape,
            });
        }
    }
    body.links.push(link.name.clone());
    frames.push(Frame { name: link.name.clone(), body: b, pose: body_from_link });
    Ok(())
}

/// A movable joint whose whole subtree has no mass gives a zero row in M.
fn check_subtree_mass(file: &str, bodies: &[Body]) -> Result<(), ModelError> {
    let mut sub: Vec<f64> = bodies
        .iter()
        .map(|b| b.inertia.mass + b.inertia.inertia_com.to_cols_array().iter().map(|x| x.abs()).sum::<f64>())
        .collect();
    for i in (0..bodies.len()).rev() {
        if let Some(p) = bodies[i].parent {
            sub[p] += sub[i];
        }
    }
    for (i, b) in bodies.iter().enumerate() {
        if sub[i] <= 0.0 {
            return Err(ModelError::MasslessSubtree { file: file.into(), joint: b.joint_name.clone() });
        }
    }
    Ok(())
}
