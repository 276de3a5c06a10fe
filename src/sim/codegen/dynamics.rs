//! Joint-space dynamics: the bias force (RNEA), the mass matrix (CRBA), the implicit passive
//! terms of the actuated joints, and the PD actuator forces.

use super::emitter::{Gen, joint_axis, mass_entry, parent_from_body_rot};
use super::topology::Kind;

impl Gen<'_> {
    /// Recursive Newton-Euler with zero joint acceleration: `bias{d}` = C(q, v) v + g(q).
    /// Gravity enters as an upward acceleration of the root.
    pub(super) fn rnea(&mut self) {
        let t = self.t;
        self.section("bias force (RNEA): forward pass");
        for b in 0..t.nb() {
            let vi = t.v_index[b];
            let axis = joint_axis(b);
            let (pa, pl) = match t.parent[b] {
                None => ("vec3<f32>(0.0)".to_string(), "-gravity".to_string()),
                Some(p) => (format!("body{p}_acc_ang"), format!("body{p}_acc_lin")),
            };
            let (ea, el) = match t.kind[b] {
                Kind::Free => (
                    String::new(),
                    format!(
                        " - cross(body{b}_vel_ang, body{b}_from_parent_rot * vec3<f32>(v{vi}, v{}, v{}))",
                        vi + 1,
                        vi + 2
                    ),
                ),
                Kind::Revolute => (
                    format!(" + cross(body{b}_vel_ang, {axis} * v{vi})"),
                    format!(" + cross(body{b}_vel_lin, {axis} * v{vi})"),
                ),
                Kind::Prismatic => (String::new(), format!(" + cross(body{b}_vel_ang, {axis} * v{vi})")),
            };
            let (mass, com, inertia) =
                (format!("body{b}_mass"), format!("body{b}_com"), format!("body{b}_inertia"));
            let (w, v) = (format!("body{b}_vel_ang"), format!("body{b}_vel_lin"));
            self.line(format!("// body {b}"));
            self.line(format!("let body{b}_acc_ang = body{b}_from_parent_rot * {pa}{ea};"));
            self.line(format!(
                "let body{b}_acc_lin = body{b}_from_parent_rot * ({pl} - cross(parent_from_body{b}_pos, {pa})){el};"
            ));
            self.line(format!(
                "let body{b}_momentum_ang = inertia_mul_ang({mass}, {com}, {inertia}, {w}, {v});"
            ));
            self.line(format!("let body{b}_momentum_lin = inertia_mul_lin({mass}, {com}, {w}, {v});"));
            self.line(format!(
                "var body{b}_force_ang = inertia_mul_ang({mass}, {com}, {inertia}, body{b}_acc_ang, body{b}_acc_lin) + cross({w}, body{b}_momentum_ang) + cross({v}, body{b}_momentum_lin);"
            ));
            self.line(format!(
                "var body{b}_force_lin = inertia_mul_lin({mass}, {com}, body{b}_acc_ang, body{b}_acc_lin) + cross({w}, body{b}_momentum_lin);"
            ));
        }
        self.section("bias force (RNEA): backward pass");
        for b in (0..t.nb()).rev() {
            self.line(format!("// body {b}"));
            for k in 0..t.kind[b].nv() {
                let d = t.v_index[b] + k;
                let e = self.col_dot(b, k, &format!("body{b}_force_ang"), &format!("body{b}_force_lin"));
                self.line(format!("let bias{d} = {e};"));
            }
            if let Some(p) = t.parent[b] {
                let rot = parent_from_body_rot(b);
                self.open("{");
                self.line(format!("let parent_force_lin = {rot} * body{b}_force_lin;"));
                self.line(format!("body{p}_force_lin += parent_force_lin;"));
                self.line(format!(
                    "body{p}_force_ang += {rot} * body{b}_force_ang + cross(parent_from_body{b}_pos, parent_force_lin);"
                ));
                self.close();
            }
        }
    }

    /// Composite rigid bodies: `subtree{b}_mass/_com/_inertia` (body coordinates), then the
    /// lower triangle of M on the dof tree's ancestor paths (`mass_matrix{i}_{j}`, i ≥ j).
    pub(super) fn crba(&mut self) {
        let t = self.t;
        self.section("mass matrix (CRBA): composite inertias");
        for b in 0..t.nb() {
            self.line(format!("var subtree{b}_mass = body{b}_mass;"));
            self.line(format!("var subtree{b}_com = body{b}_com;"));
            self.line(format!("var subtree{b}_inertia = body{b}_inertia;"));
        }
        for b in (0..t.nb()).rev() {
            let Some(p) = t.parent[b] else { continue };
            let rot = parent_from_body_rot(b);
            self.line(format!("// body {b} into body {p}"));
            self.open("{");
            self.line(format!("let child_com = parent_from_body{b}_pos + {rot} * subtree{b}_com;"));
            self.line(format!("let mass = subtree{p}_mass + subtree{b}_mass;"));
            self.line(format!(
                "let com = select(subtree{p}_com, (subtree{p}_com * subtree{p}_mass + child_com * subtree{b}_mass) / mass, mass > 0.0);"
            ));
            self.line(format!(
                "subtree{p}_inertia = subtree{p}_inertia + parallel_axis(subtree{p}_com - com, subtree{p}_mass) + {rot} * subtree{b}_inertia * body{b}_from_parent_rot + parallel_axis(child_com - com, subtree{b}_mass);"
            ));
            self.line(format!("subtree{p}_mass = mass;"));
            self.line(format!("subtree{p}_com = com;"));
            self.close();
        }
        self.section("mass matrix (CRBA): entries");
        for i in 0..t.nv {
            for j in t.path(i) {
                self.line(format!("var {}: f32;", mass_entry(i, j)));
            }
        }
        for b in 0..t.nb() {
            for a in 0..t.kind[b].nv() {
                let da = t.v_index[b] + a;
                let (sa, sl) = self.col(b, a);
                let z = || "vec3<f32>(0.0)".to_string();
                let (sa, sl) = (sa.unwrap_or_else(z), sl.unwrap_or_else(z));
                let subtree = format!("subtree{b}_mass, subtree{b}_com");
                self.line(format!("// column {da} (body {b})"));
                self.open("{");
                self.line(format!(
                    "var force_ang = inertia_mul_ang({subtree}, subtree{b}_inertia, {sa}, {sl});"
                ));
                self.line(format!("var force_lin = inertia_mul_lin({subtree}, {sa}, {sl});"));
                for k in 0..=a {
                    let e = self.col_dot(b, k, "force_ang", "force_lin");
                    self.line(format!("{} = {e};", mass_entry(da, t.v_index[b] + k)));
                }
                let mut j = b;
                while let Some(p) = t.parent[j] {
                    let rot = parent_from_body_rot(j);
                    self.line(format!("force_lin = {rot} * force_lin;"));
                    self.line(format!(
                        "force_ang = {rot} * force_ang + cross(parent_from_body{j}_pos, force_lin);"
                    ));
                    for k in 0..t.kind[p].nv() {
                        let e = self.col_dot(p, k, "force_ang", "force_lin");
                        self.line(format!("{} = {e};", mass_entry(da, t.v_index[p] + k)));
                    }
                    j = p;
                }
                self.close();
            }
        }
    }

    /// Armature, damping and smooth friction loss enter M implicitly (docs/contact.md):
    /// `actuator{k}_damping_eff` is the joint's damping coefficient at its current speed.
    pub(super) fn implicit_passive(&mut self) {
        let t = self.t;
        self.section("implicit passive terms (armature, damping, friction loss) into M");
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let d = t.v_index[b];
            self.line(format!(
                "let actuator{k}_damping_eff = actuator{k}_damping + actuator{k}_frictionloss / (abs(v{d}) + FRICTION_VEL);"
            ));
            self.line(format!(
                "{} += actuator{k}_armature + sim_dt * actuator{k}_damping_eff;",
                mass_entry(d, d)
            ));
        }
    }

    /// PD forces clamped to the torque limit (`actuator{k}_force`); returns the smooth
    /// generalized force of every dof: PD, implicit passive force, minus bias.
    pub(super) fn actuation(&mut self) -> Vec<String> {
        let t = self.t;
        self.section("actuator forces (PD, clamped)");
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            self.line(format!(
                "actuator{k}_force = clamp(actuator{k}_kp * (actuator{k}_target - q{qi}) - actuator{k}_kd * v{vi}, -actuator{k}_torque_limit, actuator{k}_torque_limit);"
            ));
        }
        let mut force: Vec<String> = (0..t.nv).map(|i| format!("-bias{i}")).collect();
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let vi = t.v_index[b];
            force[vi] = format!("{} + actuator{k}_force - actuator{k}_damping_eff * v{vi}", force[vi]);
        }
        force
    }
}
