//! The topology of a robot model that the generated code depends on: parents, joint kinds,
//! q/v indices, limited actuators, contact bodies, and the dof tree's ancestor paths.

use crate::robot::{JointKind, RobotModel};

/// Topology of a model: what the generated code depends on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topology {
    pub parent: Vec<Option<usize>>,
    pub kind: Vec<Kind>,
    pub q_index: Vec<usize>,
    pub v_index: Vec<usize>,
    pub nq: usize,
    pub nv: usize,
    /// Actuated joints (action order): (body, limited).
    pub actuated: Vec<(usize, bool)>,
    /// Body of each contact point.
    pub contact_body: Vec<usize>,
}

/// Joint kind as the generator sees it (continuous joints are revolute).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Free,
    Revolute,
    Prismatic,
}

impl Kind {
    /// Velocity dofs of the joint.
    pub(super) fn nv(self) -> usize {
        if self == Kind::Free { 6 } else { 1 }
    }
}

impl Topology {
    pub fn of(model: &RobotModel) -> Self {
        Self {
            parent: model.bodies.iter().map(|b| b.parent).collect(),
            kind: model
                .bodies
                .iter()
                .map(|b| match b.joint {
                    JointKind::Free => Kind::Free,
                    JointKind::Revolute | JointKind::Continuous => Kind::Revolute,
                    JointKind::Prismatic => Kind::Prismatic,
                })
                .collect(),
            q_index: model.bodies.iter().map(|b| b.q_index).collect(),
            v_index: model.bodies.iter().map(|b| b.v_index).collect(),
            nq: model.nq,
            nv: model.nv,
            actuated: model.actuated.iter().map(|&b| (b, model.bodies[b].limit.is_some())).collect(),
            contact_body: model.contacts.iter().map(|c| c.body).collect(),
        }
    }

    pub(super) fn nb(&self) -> usize {
        self.parent.len()
    }

    /// Body owning dof `d` and the dof's column within that body's joint.
    pub(super) fn dof_owner(&self, d: usize) -> (usize, usize) {
        (0..self.nb())
            .find(|&b| d >= self.v_index[b] && d < self.v_index[b] + self.kind[b].nv())
            .map(|b| (b, d - self.v_index[b]))
            .expect("every dof belongs to a body")
    }

    /// Parent of dof `d` in the dof tree: the previous dof of its joint, else the last dof of
    /// the nearest ancestor body.
    pub(super) fn dof_parent(&self, d: usize) -> Option<usize> {
        let (b, k) = self.dof_owner(d);
        if k > 0 {
            return Some(d - 1);
        }
        self.parent[b].map(|p| self.v_index[p] + self.kind[p].nv() - 1)
    }

    /// `d` and its ancestor dofs, nearest first.
    pub(super) fn path(&self, d: usize) -> Vec<usize> {
        let mut out = vec![d];
        let mut cur = d;
        while let Some(p) = self.dof_parent(cur) {
            out.push(p);
            cur = p;
        }
        out
    }

    /// The dofs on the path from body `b` to the root, in ascending order.
    pub(super) fn body_path(&self, b: usize) -> Vec<usize> {
        let mut p = self.path(self.v_index[b] + self.kind[b].nv() - 1);
        p.sort_unstable();
        p
    }

    /// Number of solver rows the generated step uses: 3 per contact, 1 per limited joint.
    pub fn rows(&self) -> usize {
        3 * self.contact_body.len() + self.actuated.iter().filter(|a| a.1).count()
    }
}
