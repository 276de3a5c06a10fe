//! Constraint rows: the contact rows (normal and two tangents per contact sphere) and the
//! joint-limit rows, each with its Jacobian entries, mask, velocity and reference velocity.
//!
//! Inactive rows are masked to zero (`row{r}_mask` = 0), which leaves their impulse at 0 and
//! their Delassus row and column empty: the same solution as solving over the active rows only,
//! as the reference does.

use super::emitter::Gen;

/// A solver row: the dofs its Jacobian row can touch (ascending, closed under dof ancestors).
pub(super) struct Row {
    pub(super) support: Vec<usize>,
}

/// The three rows of a contact, in order: the row names' direction part.
const CONTACT_DIRS: [&str; 3] = ["normal", "tangent1", "tangent2"];

impl Gen<'_> {
    /// All rows, contacts first (3 per contact, normal then tangents), then the limit rows of
    /// the limited actuators in action order.
    pub(super) fn constraint_rows(&mut self) -> Vec<Row> {
        self.world_motion_columns();
        let mut rows = self.contact_rows();
        self.limit_rows(&mut rows);
        rows
    }

    /// World-frame motion columns `dof{d}_motion_ang/_lin` of the dofs on contact paths (the
    /// linear part at the origin of the dof's body).
    fn world_motion_columns(&mut self) {
        let t = self.t;
        let nv = t.nv;
        self.section("world motion columns of the dofs on contact paths");
        let mut used = vec![false; nv];
        for &b in &t.contact_body {
            for d in t.body_path(b) {
                used[d] = true;
            }
        }
        for d in (0..nv).filter(|&d| used[d]) {
            let (b, k) = t.dof_owner(d);
            let (sa, sl) = self.col(b, k);
            let sa = sa.map_or("vec3<f32>(0.0)".to_string(), |s| format!("world_from_body{b}_rot * {s}"));
            let sl = sl.map_or("vec3<f32>(0.0)".to_string(), |s| format!("world_from_body{b}_rot * {s}"));
            self.line(format!("let dof{d}_motion_ang = {sa};"));
            self.line(format!("let dof{d}_motion_lin = {sl};"));
        }
    }

    /// Contact `c`'s world point, terrain normal, signed distance and tangent basis, the point
    /// Jacobian columns `contact{c}_jac{d}`, and its three rows.
    fn contact_rows(&mut self) -> Vec<Row> {
        let t = self.t;
        let mut rows = Vec::new();
        self.section("contact rows");
        for c in 0..t.contact_body.len() {
            let b = t.contact_body[c];
            self.line(format!("// contact {c} on body {b}"));
            self.line(format!(
                "let contact{c}_pos = world_from_body{b}_pos + world_from_body{b}_rot * contact{c}_point.xyz;"
            ));
            self.line(format!(
                "let contact{c}_terrain = terrain_height(contact{c}_pos.x, contact{c}_pos.y);"
            ));
            self.line(format!("let contact{c}_normal = contact{c}_terrain.xyz;"));
            self.line(format!(
                "let contact{c}_dist = (contact{c}_pos.z - contact{c}_terrain.w) * contact{c}_normal.z - contact{c}_point.w;"
            ));
            self.line(format!("let contact{c}_active = select(0.0, 1.0, contact{c}_dist < 0.0);"));
            self.line(format!(
                "let contact{c}_tangent1 = normalize(cross(vec3<f32>(0.0, 1.0, 0.0), contact{c}_normal));"
            ));
            self.line(format!("let contact{c}_tangent2 = cross(contact{c}_normal, contact{c}_tangent1);"));
            let support = t.body_path(b);
            for &d in &support {
                let (jb, _) = t.dof_owner(d);
                self.line(format!(
                    "let contact{c}_jac{d} = dof{d}_motion_lin + cross(dof{d}_motion_ang, contact{c}_pos - world_from_body{jb}_pos);"
                ));
            }
            for (k, dir) in CONTACT_DIRS.iter().enumerate() {
                let r = 3 * c + k;
                self.line(format!("// row {r}: contact {c} {dir}"));
                self.line(format!("let row{r}_mask = contact{c}_active;"));
                for &d in &support {
                    self.line(format!(
                        "let row{r}_jac{d} = contact{c}_active * dot(contact{c}_{dir}, contact{c}_jac{d});"
                    ));
                }
                let vrel: Vec<String> = support.iter().map(|d| format!("row{r}_jac{d} * v{d}")).collect();
                self.line(format!("let row{r}_vel = {};", vrel.join(" + ")));
                if k == 0 {
                    self.line(format!(
                        "let row{r}_vel_ref = row{r}_vel + sim_dt * (-ref_damping * row{r}_vel - ref_stiffness * contact{c}_active * contact{c}_dist);"
                    ));
                } else {
                    self.line(format!(
                        "let row{r}_vel_ref = row{r}_vel + sim_dt * (-ref_damping * row{r}_vel);"
                    ));
                }
                self.line(format!("var row{r}_impulse = contact{c}_active * contact{c}_impulse{k};"));
                rows.push(Row { support: support.clone() });
            }
        }
        rows
    }

    /// One row per limited actuator: active (sign ±1) when the joint is past a limit.
    fn limit_rows(&mut self, rows: &mut Vec<Row>) {
        let t = self.t;
        self.section("joint-limit rows");
        for (k, &(b, limited)) in t.actuated.iter().enumerate() {
            if !limited {
                continue;
            }
            let r = rows.len();
            let (qi, d) = (t.q_index[b], t.v_index[b]);
            self.line(format!("// row {r}: limit of actuator {k} (dof {d})"));
            self.line(format!("let actuator{k}_lower = dofs[{k}].lower;"));
            self.line(format!("let actuator{k}_upper = dofs[{k}].upper;"));
            self.line(format!(
                "let actuator{k}_limit_sign = select(select(0.0, -1.0, q{qi} > actuator{k}_upper), 1.0, q{qi} < actuator{k}_lower);"
            ));
            self.line(format!(
                "let actuator{k}_limit_dist = select(actuator{k}_upper - q{qi}, q{qi} - actuator{k}_lower, q{qi} < actuator{k}_lower);"
            ));
            self.line(format!("let row{r}_mask = abs(actuator{k}_limit_sign);"));
            let mut support = t.path(d);
            support.sort_unstable();
            for &j in &support {
                let e = if j == d { format!("actuator{k}_limit_sign") } else { "0.0".to_string() };
                self.line(format!("let row{r}_jac{j} = {e};"));
            }
            self.line(format!("let row{r}_vel = actuator{k}_limit_sign * v{d};"));
            self.line(format!(
                "let row{r}_vel_ref = row{r}_vel + sim_dt * (-ref_damping * row{r}_vel - ref_stiffness * row{r}_mask * actuator{k}_limit_dist);"
            ));
            self.line(format!("var row{r}_impulse = 0.0;"));
            rows.push(Row { support });
        }
    }
}
