//! The text builder every stage writes through (indented lines, `{`/`}` blocks) and the
//! expressions and names that several stages share.

use super::topology::{Kind, Topology};

/// The WGSL being generated for one topology.
pub(super) struct Gen<'a> {
    pub(super) t: &'a Topology,
    pub(super) out: String,
    depth: usize,
    /// Write each substep's residual generalized force (`StepOptions::report_residual`).
    pub(super) report_residual: bool,
}

impl<'a> Gen<'a> {
    pub(super) fn new(t: &'a Topology) -> Self {
        Self { t, out: String::new(), depth: 0, report_residual: false }
    }

    /// One line at the current indentation.
    pub(super) fn line(&mut self, s: impl AsRef<str>) {
        for _ in 0..self.depth {
            self.out.push_str("    ");
        }
        self.out.push_str(s.as_ref());
        self.out.push('\n');
    }

    /// A line that opens a block (ends with `{`): the lines after it are indented.
    pub(super) fn open(&mut self, s: impl AsRef<str>) {
        self.line(s);
        self.depth += 1;
    }

    /// Close the innermost block.
    pub(super) fn close(&mut self) {
        self.depth -= 1;
        self.line("}");
    }

    /// A section comment: `// ---- title ----`.
    pub(super) fn section(&mut self, title: &str) {
        self.line(format!("// ---- {title} ----"));
    }

    /// Motion-subspace column `k` of body `b` (body coordinates): (angular, linear) WGSL
    /// expressions, `None` for a zero part.
    pub(super) fn col(&self, b: usize, k: usize) -> (Option<String>, Option<String>) {
        const E: [&str; 3] =
            ["vec3<f32>(1.0, 0.0, 0.0)", "vec3<f32>(0.0, 1.0, 0.0)", "vec3<f32>(0.0, 0.0, 1.0)"];
        let rot = parent_from_body_rot(b);
        let axis = joint_axis(b);
        match self.t.kind[b] {
            // Linear dofs are world-frame velocities: R^T e_k in body coordinates.
            Kind::Free if k < 3 => {
                (None, Some(format!("vec3<f32>({rot}[0][{k}], {rot}[1][{k}], {rot}[2][{k}])")))
            }
            Kind::Free => (Some(E[k - 3].to_string()), None),
            Kind::Revolute => (Some(axis), None),
            Kind::Prismatic => (None, Some(axis)),
        }
    }

    /// `S_k · (force_ang, force_lin)` for column `k` of body `b`.
    pub(super) fn col_dot(&self, b: usize, k: usize, force_ang: &str, force_lin: &str) -> String {
        const C: [&str; 3] = ["x", "y", "z"];
        let axis = joint_axis(b);
        match self.t.kind[b] {
            Kind::Free if k < 3 => format!("({} * {force_lin}).{}", parent_from_body_rot(b), C[k]),
            Kind::Free => format!("{force_ang}.{}", C[k - 3]),
            Kind::Revolute => format!("dot({axis}, {force_ang})"),
            Kind::Prismatic => format!("dot({axis}, {force_lin})"),
        }
    }

    /// `q{i}` and `v{i}` from env `env_id`'s slots of `state` (`n_envs` envs), as `let` or `var`.
    pub(super) fn load_state(&mut self, decl: &str) {
        let t = self.t;
        for i in 0..t.nq {
            self.line(format!("{decl} q{i} = state[{i}u * n_envs + env_id];"));
        }
        for i in 0..t.nv {
            self.line(format!("{decl} v{i} = state[{}u * n_envs + env_id];", t.nq + i));
        }
    }

    /// The joint's fixed frame and axis from the model buffer: `parent_from_joint{b}_rot`,
    /// `parent_from_joint{b}_pos`, `joint{b}_axis`.
    pub(super) fn load_joint_frame(&mut self, b: usize) {
        self.line(format!(
            "let parent_from_joint{b}_rot = mat3x3<f32>(bodies[{b}].rot0.xyz, bodies[{b}].rot1.xyz, bodies[{b}].rot2.xyz);"
        ));
        self.line(format!("let parent_from_joint{b}_pos = bodies[{b}].pos.xyz;"));
        self.line(format!("let {} = bodies[{b}].axis.xyz;", joint_axis(b)));
    }
}

/// Rotation of body `b`'s frame in its parent's (the world's for the root).
pub(super) fn parent_from_body_rot(b: usize) -> String {
    format!("parent_from_body{b}_rot")
}

/// The joint axis of body `b` (body coordinates).
pub(super) fn joint_axis(b: usize) -> String {
    format!("joint{b}_axis")
}

/// Entry (i, j) of the lower triangle of the mass matrix; after the factorization the same
/// value holds `D_i` (i = j) or `L_ij`.
pub(super) fn mass_entry(i: usize, j: usize) -> String {
    format!("mass_matrix{}_{}", i.max(j), i.min(j))
}
