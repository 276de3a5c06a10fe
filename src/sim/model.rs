//! `ModelBuffers`: a `RobotModel` packed for the GPU (f32, read-only, shared by all envs), and the
//! model sizes the kernels are specialised for.

use bytemuck::{Pod, Zeroable};

use crate::gpu::{GpuBuffer, GpuContext, GpuError};
use crate::gpu_struct;
use crate::robot::{JointKind, RobotModel};

use super::codegen::Topology;

pub const KIND_FREE: u32 = 0;
pub const KIND_REVOLUTE: u32 = 1;
pub const KIND_PRISMATIC: u32 = 2;
pub const NONE: u32 = u32::MAX;

/// One body of the tree (twin of `BodyParams` in `shaders/common/model_types.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct BodyParams {
    /// `parent_from_joint` rotation at q = 0, columns (w unused).
    pub rot0: [f32; 4],
    pub rot1: [f32; 4],
    pub rot2: [f32; 4],
    /// `parent_from_joint` translation (m).
    pub pos: [f32; 4],
    /// Joint axis, body frame.
    pub axis: [f32; 4],
    /// Centre of mass (m, body frame) and mass (kg) in w.
    pub com: [f32; 4],
    /// Rotational inertia about the centre of mass (kg·m², body frame), columns.
    pub inertia0: [f32; 4],
    pub inertia1: [f32; 4],
    pub inertia2: [f32; 4],
    pub parent: u32,
    pub kind: u32,
    pub q_index: u32,
    pub v_index: u32,
    /// Parent of this body's first dof in the dof tree (`NONE` at the root).
    pub dof_parent: u32,
    pub nv: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}
gpu_struct!(BodyParams {
    rot0,
    rot1,
    rot2,
    pos,
    axis,
    com,
    inertia0,
    inertia1,
    inertia2,
    parent,
    kind,
    q_index,
    v_index,
    dof_parent,
    nv,
    _pad0,
    _pad1
});

/// One actuated joint, in action order (twin of `DofParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct DofParams {
    pub kp: f32,
    pub kd: f32,
    pub torque_limit: f32,
    pub damping: f32,
    pub armature: f32,
    pub frictionloss: f32,
    pub lower: f32,
    pub upper: f32,
    pub q_index: u32,
    pub v_index: u32,
    pub limited: u32,
    pub _pad: u32,
}
gpu_struct!(DofParams {
    kp,
    kd,
    torque_limit,
    damping,
    armature,
    frictionloss,
    lower,
    upper,
    q_index,
    v_index,
    limited,
    _pad
});

/// One contact sphere (twin of `ContactParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ContactParams {
    /// Centre in the body frame (m), radius (m) in w.
    pub pos: [f32; 4],
    pub body: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}
gpu_struct!(ContactParams { pos, body, _pad0, _pad1, _pad2 });

/// Sizes a model's kernels are specialised for (WGSL constants of `sim/model_sizes.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelSizes {
    pub nb: usize,
    pub nq: usize,
    pub nv: usize,
    pub nu: usize,
    pub nc: usize,
}

impl ModelSizes {
    pub fn of(model: &RobotModel) -> Self {
        Self { nb: model.bodies.len(), nq: model.nq, nv: model.nv, nu: model.nu(), nc: model.contacts.len() }
    }
    /// Solver rows: 3 per contact, one limit row per actuated joint.
    /// f32 slots of per-env randomized parameters (see [`EnvParam`](super::EnvParam)).
    pub fn nparam(&self) -> usize {
        2 + self.nb + 5 * self.nu
    }
    /// f32 slots of per-env outputs: status, qacc, actuator force, contact force, warm impulses.
    pub fn naux(&self) -> usize {
        1 + self.nv + self.nu + 6 * self.nc
    }
    /// The WGSL that replaces `shaders/sim/model_sizes.wgsl` for this model.
    pub fn wgsl(&self) -> String {
        format!(
            "const NB: u32 = {}u;\nconst NQ: u32 = {}u;\nconst NV: u32 = {}u;\nconst NU: u32 = {}u;\n\
             const NC: u32 = {}u;\nconst NPARAM: u32 = {}u;\nconst NAUX: u32 = {}u;\n",
            self.nb,
            self.nq,
            self.nv,
            self.nu,
            self.nc,
            self.nparam(),
            self.naux()
        )
    }
}

fn v4(v: glam::DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

/// The packed model on the GPU.
pub struct ModelBuffers {
    pub sizes: ModelSizes,
    /// The tree the step kernel is generated for (src/sim/codegen.rs).
    pub topology: Topology,
    pub bodies: GpuBuffer<BodyParams>,
    pub dofs: GpuBuffer<DofParams>,
    pub contacts: GpuBuffer<ContactParams>,
}

impl ModelBuffers {
    /// The host-side packing (also used by tests).
    pub fn pack(model: &RobotModel) -> (Vec<BodyParams>, Vec<DofParams>, Vec<ContactParams>) {
        let bodies = model
            .bodies
            .iter()
            .map(|b| {
                let r = b.joint_origin.rot;
                let i = b.inertia.inertia_com;
                let dof_parent = match b.parent {
                    Some(p) => {
                        let pb = &model.bodies[p];
                        (pb.v_index + pb.joint.nv() - 1) as u32
                    }
                    None => NONE,
                };
                BodyParams {
                    rot0: v4(r.x_axis, 0.0),
                    rot1: v4(r.y_axis, 0.0),
                    rot2: v4(r.z_axis, 0.0),
                    pos: v4(b.joint_origin.trans, 0.0),
                    axis: v4(b.axis, 0.0),
                    com: v4(b.inertia.com, b.inertia.mass),
                    inertia0: v4(i.x_axis, 0.0),
                    inertia1: v4(i.y_axis, 0.0),
                    inertia2: v4(i.z_axis, 0.0),
                    parent: b.parent.map_or(NONE, |p| p as u32),
                    kind: match b.joint {
                        JointKind::Free => KIND_FREE,
                        JointKind::Revolute | JointKind::Continuous => KIND_REVOLUTE,
                        JointKind::Prismatic => KIND_PRISMATIC,
                    },
                    q_index: b.q_index as u32,
                    v_index: b.v_index as u32,
                    dof_parent,
                    nv: b.joint.nv() as u32,
                    _pad0: 0,
                    _pad1: 0,
                }
            })
            .collect();
        let mut dofs: Vec<DofParams> = model
            .actuated
            .iter()
            .zip(&model.actuators)
            .map(|(&b, a)| {
                let body = &model.bodies[b];
                let (lower, upper, limited) = match body.limit {
                    Some((lo, hi)) => (lo as f32, hi as f32, 1),
                    None => (0.0, 0.0, 0),
                };
                DofParams {
                    kp: a.kp as f32,
                    kd: a.kd as f32,
                    torque_limit: a.torque_limit as f32,
                    damping: a.damping as f32,
                    armature: a.armature as f32,
                    frictionloss: a.frictionloss as f32,
                    lower,
                    upper,
                    q_index: body.q_index as u32,
                    v_index: body.v_index as u32,
                    limited,
                    _pad: 0,
                }
            })
            .collect();
        let mut contacts: Vec<ContactParams> = model
            .contacts
            .iter()
            .map(|c| ContactParams {
                pos: [c.pos[0] as f32, c.pos[1] as f32, c.pos[2] as f32, c.radius as f32],
                body: c.body as u32,
                _pad0: 0,
                _pad1: 0,
                _pad2: 0,
            })
            .collect();
        // Storage buffers cannot be empty: pad with an inert element the kernels never index.
        if dofs.is_empty() {
            dofs.push(DofParams::zeroed());
        }
        if contacts.is_empty() {
            contacts.push(ContactParams::zeroed());
        }
        (bodies, dofs, contacts)
    }

    pub fn new(ctx: &GpuContext, model: &RobotModel) -> Result<Self, GpuError> {
        let (bodies, dofs, contacts) = Self::pack(model);
        Ok(Self {
            sizes: ModelSizes::of(model),
            topology: Topology::of(model),
            bodies: GpuBuffer::from_slice(ctx, "model bodies", &bodies)?,
            dofs: GpuBuffer::from_slice(ctx, "model dofs", &dofs)?,
            contacts: GpuBuffer::from_slice(ctx, "model contacts", &contacts)?,
        })
    }
}
