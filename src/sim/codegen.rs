//! WGSL generated from a robot's kinematic tree: the physics step with every loop over bodies,
//! dofs and solver rows unrolled and every index a constant.
//!
//! Why: one env per invocation keeps the step free of barriers, but dynamically indexed
//! per-invocation arrays are slow on every adapter (on lavapipe each access becomes per-lane
//! scratch traffic; on GPUs they spill to local memory). With the tree known when the pipeline
//! is created, each body pose, velocity and force, each structurally non-zero entry of the mass
//! matrix and of its `LᵀDL` factors, and each Jacobian row entry becomes a named scalar or
//! vector that the shader compiler keeps in registers. Sparsity comes for free: entries off the
//! dof tree's ancestor paths are never written (the two legs of a humanoid never couple in M),
//! and a contact row only touches the dofs on the path from its body to the root.
//!
//! Numbers (joint frames, axes, inertias, gains, limits, contact points) stay in the model
//! buffers and per-env parameters; only the topology is baked in. The algorithm is the one of
//! `sim::reference` (docs/contact.md), row for row.

use std::fmt::Write;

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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Free,
    Revolute,
    Prismatic,
}

impl Kind {
    fn nv(self) -> usize {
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

    fn nb(&self) -> usize {
        self.parent.len()
    }

    /// Body owning dof `d` and the dof's column within that body's joint.
    fn dof_owner(&self, d: usize) -> (usize, usize) {
        (0..self.nb())
            .find(|&b| d >= self.v_index[b] && d < self.v_index[b] + self.kind[b].nv())
            .map(|b| (b, d - self.v_index[b]))
            .expect("every dof belongs to a body")
    }

    /// Parent of dof `d` in the dof tree: the previous dof of its joint, else the last dof of
    /// the nearest ancestor body.
    fn dof_parent(&self, d: usize) -> Option<usize> {
        let (b, k) = self.dof_owner(d);
        if k > 0 {
            return Some(d - 1);
        }
        self.parent[b].map(|p| self.v_index[p] + self.kind[p].nv() - 1)
    }

    /// `d` and its ancestor dofs, nearest first.
    fn path(&self, d: usize) -> Vec<usize> {
        let mut out = vec![d];
        let mut cur = d;
        while let Some(p) = self.dof_parent(cur) {
            out.push(p);
            cur = p;
        }
        out
    }

    /// The dofs on the path from body `b` to the root, in ascending order.
    fn body_path(&self, b: usize) -> Vec<usize> {
        let mut p = self.path(self.v_index[b] + self.kind[b].nv() - 1);
        p.sort_unstable();
        p
    }

    /// Number of solver rows the generated step uses: 3 per contact, 1 per limited joint.
    pub fn rows(&self) -> usize {
        3 * self.contact_body.len() + self.actuated.iter().filter(|a| a.1).count()
    }
}

/// A solver row: the dofs its Jacobian row can touch (ascending, closed under dof ancestors).
struct Row {
    support: Vec<usize>,
}

struct Gen<'a> {
    t: &'a Topology,
    out: String,
    depth: usize,
}

impl Gen<'_> {
    fn line(&mut self, s: impl AsRef<str>) {
        for _ in 0..self.depth {
            self.out.push_str("    ");
        }
        self.out.push_str(s.as_ref());
        self.out.push('\n');
    }

    fn open(&mut self, s: impl AsRef<str>) {
        self.line(s);
        self.depth += 1;
    }

    fn close(&mut self) {
        self.depth -= 1;
        self.line("}");
    }

    /// Motion-subspace column `k` of body `b` (body coordinates): (angular, linear) WGSL
    /// expressions, `None` for a zero part.
    fn col(&self, b: usize, k: usize) -> (Option<String>, Option<String>) {
        const E: [&str; 3] =
            ["vec3<f32>(1.0, 0.0, 0.0)", "vec3<f32>(0.0, 1.0, 0.0)", "vec3<f32>(0.0, 0.0, 1.0)"];
        match self.t.kind[b] {
            // Linear dofs are world-frame velocities: R^T e_k in body coordinates.
            Kind::Free if k < 3 => {
                (None, Some(format!("vec3<f32>(R{b}[0][{k}], R{b}[1][{k}], R{b}[2][{k}])")))
            }
            Kind::Free => (Some(E[k - 3].to_string()), None),
            Kind::Revolute => (Some(format!("ax{b}")), None),
            Kind::Prismatic => (None, Some(format!("ax{b}"))),
        }
    }

    /// `S_k · (fa, fl)` for column `k` of body `b`.
    fn col_dot(&self, b: usize, k: usize, fa: &str, fl: &str) -> String {
        const C: [&str; 3] = ["x", "y", "z"];
        match self.t.kind[b] {
            Kind::Free if k < 3 => format!("(R{b} * {fl}).{}", C[k]),
            Kind::Free => format!("{fa}.{}", C[k - 3]),
            Kind::Revolute => format!("dot(ax{b}, {fa})"),
            Kind::Prismatic => format!("dot(ax{b}, {fl})"),
        }
    }

    fn lower(i: usize, j: usize) -> String {
        format!("M{}_{}", i.max(j), i.min(j))
    }

    /// `q{i}` and `v{i}` from env `env_id`'s slots of `state` (`n` envs), as `let` or `var`.
    fn load_state(&mut self, decl: &str) {
        let t = self.t;
        for i in 0..t.nq {
            self.line(format!("{decl} q{i} = state[{i}u * n + env_id];"));
        }
        for i in 0..t.nv {
            self.line(format!("{decl} v{i} = state[{}u * n + env_id];", t.nq + i));
        }
    }

    fn prelude(&mut self) {
        let t = self.t;
        self.line("let n = params.num_envs;");
        self.line("let sim_dt = params.sim_dt;");
        self.load_state("var");
        for b in 0..t.nb() {
            let added = if b == 0 { " + ep(P_ADDED_MASS)" } else { "" };
            self.line(format!("let ms{b} = ep(P_MASS_SCALE + {b}u);"));
            self.line(format!("let m{b} = bodies[{b}].com.w * ms{b}{added};"));
            self.line(format!("let c{b} = bodies[{b}].com.xyz;"));
            self.line(format!(
                "let I{b} = mat3x3<f32>(bodies[{b}].inertia0.xyz, bodies[{b}].inertia1.xyz, \
                 bodies[{b}].inertia2.xyz) * ms{b};"
            ));
            self.line(format!(
                "let X{b} = mat3x3<f32>(bodies[{b}].rot0.xyz, bodies[{b}].rot1.xyz, bodies[{b}].rot2.xyz);"
            ));
            self.line(format!("let jp{b} = bodies[{b}].pos.xyz;"));
            self.line(format!("let ax{b} = bodies[{b}].axis.xyz;"));
        }
        for k in 0..t.actuated.len() {
            self.line(format!("let kp{k} = dofs[{k}].kp * ep(P_KP + {k}u);"));
            self.line(format!("let kd{k} = dofs[{k}].kd * ep(P_KD + {k}u);"));
            self.line(format!("let tl{k} = dofs[{k}].torque_limit;"));
            self.line(format!("let dmp{k} = dofs[{k}].damping * ep(P_DAMPING + {k}u);"));
            self.line(format!("let arm{k} = dofs[{k}].armature * ep(P_ARMATURE + {k}u);"));
            self.line(format!("let fls{k} = dofs[{k}].frictionloss * ep(P_FRICTIONLOSS + {k}u);"));
            self.line(format!("let tgt{k} = ctrl[{k}u * n + env_id];"));
            self.line(format!("var act{k} = 0.0;"));
        }
        for c in 0..t.contact_body.len() {
            self.line(format!("let cp{c} = contacts[{c}].pos;"));
            for k in 0..3 {
                self.line(format!("var lam{c}_{k} = aux[aux_idx(A_LAMBDA + {}u)];", 3 * c + k));
            }
            self.line(format!("var cf{c} = vec3<f32>(0.0);"));
        }
        for i in 0..t.nv {
            self.line(format!("var qa{i} = 0.0;"));
        }
        self.line("let g = params.gravity.xyz;");
        self.line("let imp = params.impedance;");
        self.line("let tc = max(params.timeconst, 2.0 * sim_dt);");
        self.line("let kb = 2.0 / (imp * tc);");
        self.line("let kk = 1.0 / (imp * tc * tc * params.dampratio * params.dampratio);");
        self.line("let regn = (1.0 - imp) / imp;");
        self.line("let regt = (1.0 - params.friction_impedance) / params.friction_impedance;");
        self.line("let mu = ep(P_FRICTION);");
        self.line("var ok = true;");
    }

    fn kinematics(&mut self) {
        let t = self.t;
        for b in 0..t.nb() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            match t.kind[b] {
                Kind::Free => {
                    self.line(format!(
                        "let R{b} = quat_to_mat(vec4<f32>(q{}, q{}, q{}, q{}));",
                        qi + 3,
                        qi + 4,
                        qi + 5,
                        qi + 6
                    ));
                    self.line(format!("let p{b} = vec3<f32>(q{qi}, q{}, q{});", qi + 1, qi + 2));
                }
                Kind::Revolute => {
                    self.line(format!("let R{b} = X{b} * axis_angle_mat(ax{b}, q{qi});"));
                    self.line(format!("let p{b} = jp{b};"));
                }
                Kind::Prismatic => {
                    self.line(format!("let R{b} = X{b};"));
                    self.line(format!("let p{b} = jp{b} + X{b} * (ax{b} * q{qi});"));
                }
            }
            self.line(format!("let RT{b} = transpose(R{b});"));
            let (w0, v0) = match t.parent[b] {
                None => {
                    self.line(format!("let WR{b} = R{b};"));
                    self.line(format!("let wp{b} = p{b};"));
                    (None, None)
                }
                Some(p) => {
                    self.line(format!("let WR{b} = WR{p} * R{b};"));
                    self.line(format!("let wp{b} = wp{p} + WR{p} * p{b};"));
                    (Some(format!("RT{b} * w{p}")), Some(format!("RT{b} * (v{p}b - cross(p{b}, w{p}))")))
                }
            };
            let (wj, vj) = match t.kind[b] {
                Kind::Free => (
                    format!("vec3<f32>(v{}, v{}, v{})", vi + 3, vi + 4, vi + 5),
                    format!("RT{b} * vec3<f32>(v{vi}, v{}, v{})", vi + 1, vi + 2),
                ),
                Kind::Revolute => (format!("ax{b} * v{vi}"), "vec3<f32>(0.0)".into()),
                Kind::Prismatic => ("vec3<f32>(0.0)".into(), format!("ax{b} * v{vi}")),
            };
            let sum = |a: Option<String>, b: String| a.map_or(b.clone(), |a| format!("{a} + {b}"));
            self.line(format!("let w{b} = {};", sum(w0, wj)));
            self.line(format!("let v{b}b = {};", sum(v0, vj)));
        }
    }

    fn rnea(&mut self) {
        let t = self.t;
        for b in 0..t.nb() {
            let vi = t.v_index[b];
            let (pa, pl) = match t.parent[b] {
                None => ("vec3<f32>(0.0)".to_string(), "-g".to_string()),
                Some(p) => (format!("aa{p}"), format!("al{p}")),
            };
            let (ea, el) = match t.kind[b] {
                Kind::Free => (
                    String::new(),
                    format!(" - cross(w{b}, RT{b} * vec3<f32>(v{vi}, v{}, v{}))", vi + 1, vi + 2),
                ),
                Kind::Revolute => {
                    (format!(" + cross(w{b}, ax{b} * v{vi})"), format!(" + cross(v{b}b, ax{b} * v{vi})"))
                }
                Kind::Prismatic => (String::new(), format!(" + cross(w{b}, ax{b} * v{vi})")),
            };
            self.line(format!("let aa{b} = RT{b} * {pa}{ea};"));
            self.line(format!("let al{b} = RT{b} * ({pl} - cross(p{b}, {pa})){el};"));
            self.line(format!("let hn{b} = inertia_mul_ang(m{b}, c{b}, I{b}, w{b}, v{b}b);"));
            self.line(format!("let hf{b} = inertia_mul_lin(m{b}, c{b}, w{b}, v{b}b);"));
            self.line(format!(
                "var fa{b} = inertia_mul_ang(m{b}, c{b}, I{b}, aa{b}, al{b}) + cross(w{b}, hn{b}) + cross(v{b}b, hf{b});"
            ));
            self.line(format!("var fl{b} = inertia_mul_lin(m{b}, c{b}, aa{b}, al{b}) + cross(w{b}, hf{b});"));
        }
        for b in (0..t.nb()).rev() {
            for k in 0..t.kind[b].nv() {
                let d = t.v_index[b] + k;
                let e = self.col_dot(b, k, &format!("fa{b}"), &format!("fl{b}"));
                self.line(format!("let bias{d} = {e};"));
            }
            if let Some(p) = t.parent[b] {
                self.open("{");
                self.line(format!("let f = R{b} * fl{b};"));
                self.line(format!("fl{p} += f;"));
                self.line(format!("fa{p} += R{b} * fa{b} + cross(p{b}, f);"));
                self.close();
            }
        }
    }

    fn crba(&mut self) {
        let t = self.t;
        for b in 0..t.nb() {
            self.line(format!("var cm{b} = m{b};"));
            self.line(format!("var cc{b} = c{b};"));
            self.line(format!("var ci{b} = I{b};"));
        }
        for b in (0..t.nb()).rev() {
            let Some(p) = t.parent[b] else { continue };
            self.open("{");
            self.line(format!("let c2 = p{b} + R{b} * cc{b};"));
            self.line(format!("let m = cm{p} + cm{b};"));
            self.line(format!("let c = select(cc{p}, (cc{p} * cm{p} + c2 * cm{b}) / m, m > 0.0);"));
            self.line(format!(
                "ci{p} = ci{p} + parallel_axis(cc{p} - c, cm{p}) + R{b} * ci{b} * RT{b} + parallel_axis(c2 - c, cm{b});"
            ));
            self.line(format!("cm{p} = m;"));
            self.line(format!("cc{p} = c;"));
            self.close();
        }
        for i in 0..t.nv {
            for j in t.path(i) {
                self.line(format!("var {}: f32;", Self::lower(i, j)));
            }
        }
        for b in 0..t.nb() {
            for a in 0..t.kind[b].nv() {
                let da = t.v_index[b] + a;
                let (sa, sl) = self.col(b, a);
                let z = || "vec3<f32>(0.0)".to_string();
                let (sa, sl) = (sa.unwrap_or_else(z), sl.unwrap_or_else(z));
                self.open("{");
                self.line(format!("var fa = inertia_mul_ang(cm{b}, cc{b}, ci{b}, {sa}, {sl});"));
                self.line(format!("var fl = inertia_mul_lin(cm{b}, cc{b}, {sa}, {sl});"));
                for k in 0..=a {
                    let e = self.col_dot(b, k, "fa", "fl");
                    self.line(format!("{} = {e};", Self::lower(da, t.v_index[b] + k)));
                }
                let mut j = b;
                while let Some(p) = t.parent[j] {
                    self.line(format!("fl = R{j} * fl;"));
                    self.line(format!("fa = R{j} * fa + cross(p{j}, fl);"));
                    for k in 0..t.kind[p].nv() {
                        let e = self.col_dot(p, k, "fa", "fl");
                        self.line(format!("{} = {e};", Self::lower(da, t.v_index[p] + k)));
                    }
                    j = p;
                }
                self.close();
            }
        }
    }

    /// In-place tree-sparse `LᵀDL` of the M entries (Featherstone, RBDA §6.5); then
    /// `Mi_i` = D_i, `Mi_j` = L_ij, and `iD{i}` = 1 / D_i.
    fn factor(&mut self) {
        let t = self.t;
        for k in (0..t.nv).rev() {
            let anc = &t.path(k)[1..];
            if anc.is_empty() {
                continue;
            }
            self.open("{");
            self.line(format!("let inv = 1.0 / M{k}_{k};"));
            for &i in anc {
                self.line(format!("let a{i} = M{k}_{i} * inv;"));
                for &j in &t.path(i) {
                    self.line(format!("M{i}_{j} -= a{i} * M{k}_{j};"));
                }
                self.line(format!("M{k}_{i} = a{i};"));
            }
            self.close();
        }
        for i in 0..t.nv {
            self.line(format!("let iD{i} = 1.0 / M{i}_{i};"));
        }
    }

    /// Declare `x{tag}_{i}` for `i` in `support` (ascending, ancestor-closed) holding `rhs(i)`,
    /// then apply `L⁻ᵀ` and, when `full`, `D⁻¹` and `L⁻¹` (together: M⁻¹).
    fn solve(&mut self, tag: &str, support: &[usize], rhs: &dyn Fn(usize) -> String, full: bool) {
        let t = self.t;
        for &i in support {
            self.line(format!("var x{tag}_{i} = {};", rhs(i)));
        }
        for &i in support.iter().rev() {
            for &j in &t.path(i)[1..] {
                self.line(format!("x{tag}_{j} -= M{i}_{j} * x{tag}_{i};"));
            }
        }
        if full {
            for &i in support {
                self.line(format!("x{tag}_{i} *= iD{i};"));
            }
            for &i in support {
                for &j in &t.path(i)[1..] {
                    self.line(format!("x{tag}_{i} -= M{i}_{j} * x{tag}_{j};"));
                }
            }
        }
    }

    fn substep(&mut self) {
        let t = self.t;
        let nv = t.nv;
        let all: Vec<usize> = (0..nv).collect();
        for i in 0..t.nq {
            self.line(format!("let qp{i} = q{i};"));
        }
        for i in 0..nv {
            self.line(format!("let vp{i} = v{i};"));
        }
        self.kinematics();
        self.rnea();
        self.crba();
        // Armature, damping and smooth friction loss enter M implicitly (docs/contact.md).
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let d = t.v_index[b];
            self.line(format!("let dc{k} = dmp{k} + fls{k} / (abs(v{d}) + FRICTION_VEL);"));
            self.line(format!("M{d}_{d} += arm{k} + sim_dt * dc{k};"));
        }
        self.factor();
        // Smooth forces: PD clamped to the torque limit, implicit passive forces, minus bias.
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            self.line(format!("act{k} = clamp(kp{k} * (tgt{k} - q{qi}) - kd{k} * v{vi}, -tl{k}, tl{k});"));
        }
        let mut force: Vec<String> = (0..nv).map(|i| format!("-bias{i}")).collect();
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let vi = t.v_index[b];
            force[vi] = format!("{} + act{k} - dc{k} * v{vi}", force[vi]);
        }
        self.solve("a", &all, &|i| force[i].clone(), true);
        for i in 0..nv {
            self.line(format!("let vs{i} = v{i} + sim_dt * xa_{i};"));
        }

        // Solver rows. Inactive rows are masked to zero (mask{r} = 0), which leaves their
        // impulse at 0 and their Delassus row and column empty: the same solution as solving
        // over the active rows only, as the reference does.
        let mut rows: Vec<Row> = Vec::new();
        let nc = t.contact_body.len();
        // World-frame motion columns of the dofs on contact paths.
        let mut used = vec![false; nv];
        for &b in &t.contact_body {
            for d in t.body_path(b) {
                used[d] = true;
            }
        }
        for d in (0..nv).filter(|&d| used[d]) {
            let (b, k) = t.dof_owner(d);
            let (sa, sl) = self.col(b, k);
            let sa = sa.map_or("vec3<f32>(0.0)".to_string(), |s| format!("WR{b} * {s}"));
            let sl = sl.map_or("vec3<f32>(0.0)".to_string(), |s| format!("WR{b} * {s}"));
            self.line(format!("let swa{d} = {sa};"));
            self.line(format!("let swl{d} = {sl};"));
        }
        for c in 0..nc {
            let b = t.contact_body[c];
            self.line(format!("let pw{c} = wp{b} + WR{b} * cp{c}.xyz;"));
            self.line(format!("let th{c} = terrain_height(pw{c}.x, pw{c}.y);"));
            self.line(format!("let n{c} = th{c}.xyz;"));
            self.line(format!("let dist{c} = (pw{c}.z - th{c}.w) * n{c}.z - cp{c}.w;"));
            self.line(format!("let mk{c} = select(0.0, 1.0, dist{c} < 0.0);"));
            self.line(format!("let t1{c} = normalize(cross(vec3<f32>(0.0, 1.0, 0.0), n{c}));"));
            self.line(format!("let t2{c} = cross(n{c}, t1{c});"));
            let support = t.body_path(b);
            for &d in &support {
                let (jb, _) = t.dof_owner(d);
                self.line(format!("let pv{c}_{d} = swl{d} + cross(swa{d}, pw{c} - wp{jb});"));
            }
            for (k, dir) in ["n", "t1", "t2"].iter().enumerate() {
                let r = 3 * c + k;
                self.line(format!("let mask{r} = mk{c};"));
                for &d in &support {
                    self.line(format!("let J{r}_{d} = mk{c} * dot({dir}{c}, pv{c}_{d});"));
                }
                let vrel: Vec<String> = support.iter().map(|d| format!("J{r}_{d} * v{d}")).collect();
                self.line(format!("let vr{r} = {};", vrel.join(" + ")));
                if k == 0 {
                    self.line(format!("let tg{r} = vr{r} + sim_dt * (-kb * vr{r} - kk * mk{c} * dist{c});"));
                } else {
                    self.line(format!("let tg{r} = vr{r} + sim_dt * (-kb * vr{r});"));
                }
                self.line(format!("var l{r} = mk{c} * lam{c}_{k};"));
                rows.push(Row { support: support.clone() });
            }
        }
        for (k, &(b, limited)) in t.actuated.iter().enumerate() {
            if !limited {
                continue;
            }
            let r = rows.len();
            let (qi, d) = (t.q_index[b], t.v_index[b]);
            self.line(format!("let lo{k} = dofs[{k}].lower;"));
            self.line(format!("let hi{k} = dofs[{k}].upper;"));
            self.line(format!("let sg{k} = select(select(0.0, -1.0, q{qi} > hi{k}), 1.0, q{qi} < lo{k});"));
            self.line(format!("let ld{k} = select(hi{k} - q{qi}, q{qi} - lo{k}, q{qi} < lo{k});"));
            self.line(format!("let mask{r} = abs(sg{k});"));
            let mut support = t.path(d);
            support.sort_unstable();
            for &j in &support {
                let e = if j == d { format!("sg{k}") } else { "0.0".to_string() };
                self.line(format!("let J{r}_{j} = {e};"));
            }
            self.line(format!("let vr{r} = sg{k} * v{d};"));
            self.line(format!("let tg{r} = vr{r} + sim_dt * (-kb * vr{r} - kk * mask{r} * ld{k});"));
            self.line(format!("var l{r} = 0.0;"));
            rows.push(Row { support });
        }
        let nrows = rows.len();
        // z_r = L^-T J_r^T, zd_r = D^-1 z_r: A = Z^T D^-1 Z.
        for (r, row) in rows.iter().enumerate() {
            self.solve(&format!("z{r}"), &row.support, &|i| format!("J{r}_{i}"), false);
            for &i in &row.support {
                self.line(format!("let zd{r}_{i} = xz{r}_{i} * iD{i};"));
            }
        }
        for r in 0..nrows {
            for s in r..nrows {
                let terms: Vec<String> = rows[r]
                    .support
                    .iter()
                    .filter(|i| rows[s].support.contains(i))
                    .map(|i| format!("zd{r}_{i} * xz{s}_{i}"))
                    .collect();
                let e = if terms.is_empty() { "0.0".to_string() } else { terms.join(" + ") };
                self.line(format!("let A{r}_{s} = {e};"));
            }
            let reg = if r < 3 * nc && r % 3 != 0 { "regt" } else { "regn" };
            // Diagonal with regularization, and its masked inverse.
            self.line(format!("let Ad{r} = A{r}_{r} * (1.0 + {reg});"));
            self.line(format!("let iden{r} = mask{r} / (Ad{r} + 1.0 - mask{r});"));
            let jv: Vec<String> = rows[r].support.iter().map(|d| format!("J{r}_{d} * vs{d}")).collect();
            self.line(format!("let b{r} = {} - tg{r};", jv.join(" + ")));
        }
        let a = |r: usize, s: usize| {
            if r == s { format!("Ad{r}") } else { format!("A{}_{}", r.min(s), r.max(s)) }
        };
        let res = |r: usize| {
            let terms: Vec<String> = (0..nrows).map(|s| format!("{} * l{s}", a(r, s))).collect();
            format!("b{r} + {}", terms.join(" + "))
        };
        // Projected Gauss-Seidel, warm-started: contacts as blocks (normal, then both tangents
        // projected on the elliptic cone |lambda_t| <= mu lambda_n), then the limit rows.
        if nrows > 0 {
            self.open("for (var it = 0u; it < params.solver_iterations; it++) {");
            for c in 0..nc {
                let (r0, r1, r2) = (3 * c, 3 * c + 1, 3 * c + 2);
                self.line(format!("l{r0} = max(0.0, l{r0} - ({}) * iden{r0});", res(r0)));
                self.open("{");
                self.line(format!(
                    "var lt = vec2<f32>(l{r1} - ({}) * iden{r1}, l{r2} - ({}) * iden{r2});",
                    res(r1),
                    res(r2)
                ));
                self.line(format!("let lim = mu * l{r0};"));
                self.line("let mag = length(lt);");
                self.line("lt = select(lt, lt * (lim / max(mag, 1e-20)), mag > lim);");
                self.line(format!("l{r1} = lt.x;"));
                self.line(format!("l{r2} = lt.y;"));
                self.close();
            }
            for r in 3 * nc..nrows {
                self.line(format!("l{r} = max(0.0, l{r} - ({}) * iden{r});", res(r)));
            }
            self.close();
        }
        // v = v* + M^-1 J^T lambda.
        let jtl: Vec<String> = (0..nv)
            .map(|i| {
                let terms: Vec<String> = (0..nrows)
                    .filter(|&r| rows[r].support.contains(&i))
                    .map(|r| format!("J{r}_{i} * l{r}"))
                    .collect();
                if terms.is_empty() { "0.0".to_string() } else { terms.join(" + ") }
            })
            .collect();
        self.solve("c", &all, &|i| jtl[i].clone(), true);
        for i in 0..nv {
            self.line(format!("v{i} = vs{i} + xc_{i};"));
            self.line(format!("qa{i} = (v{i} - vp{i}) / sim_dt;"));
        }
        for c in 0..nc {
            let (r0, r1, r2) = (3 * c, 3 * c + 1, 3 * c + 2);
            self.line(format!("lam{c}_0 = l{r0};"));
            self.line(format!("lam{c}_1 = l{r1};"));
            self.line(format!("lam{c}_2 = l{r2};"));
            self.line(format!("cf{c} = (n{c} * l{r0} + t1{c} * l{r1} + t2{c} * l{r2}) / sim_dt;"));
        }
        // Semi-implicit Euler with the constrained velocity.
        for b in 0..t.nb() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            if t.kind[b] == Kind::Free {
                for k in 0..3 {
                    self.line(format!("q{} += sim_dt * v{};", qi + k, vi + k));
                }
                self.open("{");
                self.line(format!(
                    "let qn = quat_integrate_body(vec4<f32>(q{}, q{}, q{}, q{}), vec3<f32>(v{}, v{}, v{}), sim_dt);",
                    qi + 3,
                    qi + 4,
                    qi + 5,
                    qi + 6,
                    vi + 3,
                    vi + 4,
                    vi + 5
                ));
                for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
                    self.line(format!("q{} = qn.{c};", qi + 3 + k));
                }
                self.close();
            } else {
                self.line(format!("q{qi} += sim_dt * v{vi};"));
            }
        }
        let mut checks: Vec<String> = (0..t.nq).map(|i| format!("finite_below(q{i}, 1e6)")).collect();
        checks.extend((0..nv).map(|i| format!("finite_below(v{i}, params.max_speed)")));
        self.open(format!("if (!({})) {{", checks.join(" && ")));
        for i in 0..t.nq {
            self.line(format!("q{i} = qp{i};"));
        }
        for i in 0..nv {
            self.line(format!("v{i} = vp{i};"));
        }
        self.line("ok = false;");
        self.line("break;");
        self.close();
    }

    fn epilogue(&mut self) {
        let t = self.t;
        for i in 0..t.nq {
            self.line(format!("state[{i}u * n + env_id] = q{i};"));
        }
        for i in 0..t.nv {
            self.line(format!("state[{}u * n + env_id] = v{i};", t.nq + i));
            self.line(format!("aux[aux_idx(A_QACC + {i}u)] = qa{i};"));
        }
        for k in 0..t.actuated.len() {
            self.line(format!("aux[aux_idx(A_ACT + {k}u)] = act{k};"));
        }
        for c in 0..t.contact_body.len() {
            for (k, e) in ["x", "y", "z"].iter().enumerate() {
                self.line(format!("aux[aux_idx(A_CFORCE + {}u)] = cf{c}.{e};", 3 * c + k));
                self.line(format!("aux[aux_idx(A_LAMBDA + {}u)] = lam{c}_{k};", 3 * c + k));
            }
        }
        self.line("if (!ok) {");
        self.line("    aux[aux_idx(A_STATUS)] = 1.0;");
        self.line("}");
    }
}

/// The WGSL function `step_env()`: `params.substeps` physics steps of env `env_id`, reading
/// and writing its slices of `state` and `aux` (see shaders/sim/step_physics.wgsl).
pub fn step_env_wgsl(t: &Topology) -> String {
    let mut g = Gen { t, out: String::new(), depth: 0 };
    let _ = writeln!(
        g.out,
        "// Generated by src/sim/codegen.rs for a tree of {} bodies, {} dofs, {} solver rows.",
        t.nb(),
        t.nv,
        t.rows()
    );
    g.open("fn step_env() {");
    g.prelude();
    g.open("for (var s = 0u; s < params.substeps; s++) {");
    g.substep();
    g.close();
    g.epilogue();
    g.close();
    g.out
}

/// The WGSL function `env_kinematics()` for the task kernels: loads env `env_id`'s q and v
/// from `state` and writes, for each frame k (a point fixed to body `frame_bodies[k]` at offset
/// `frames[k].offset.xyz` in body coordinates), its world position `kin_pos[k]`, the body's
/// world rotation `kin_rot[k]` (world_from_body), the point's world linear velocity
/// `kin_vel[k]` and the body's world angular velocity `kin_avel[k]`. The includer provides
/// `num_envs()`, the `state`, `bodies` and `frames` bindings.
///
/// Frames with `touch_group[k] = Some(g)` are contact spheres (radius `frames[k].offset.w`):
/// `kin_touch[g]` is 1 when any sphere of group g is below the ground, by the includer's
/// `fn ground_distance(p: vec3<f32>, radius: f32) -> f32`. Everything is indexed by constants,
/// so the shader compiler keeps it in registers.
pub fn kinematics_wgsl(t: &Topology, frame_bodies: &[usize], touch_group: &[Option<usize>]) -> String {
    let mut g = Gen { t, out: String::new(), depth: 0 };
    let nf = frame_bodies.len().max(1);
    g.line(format!(
        "// Generated by src/sim/codegen.rs: forward kinematics of {} bodies at {nf} frames.",
        t.nb()
    ));
    g.line(format!("const NFRAME: u32 = {nf}u;"));
    for (name, ty) in
        [("pos", "vec3<f32>"), ("rot", "mat3x3<f32>"), ("vel", "vec3<f32>"), ("avel", "vec3<f32>")]
    {
        g.line(format!("var<private> kin_{name}: array<{ty}, NFRAME>;"));
    }
    let ng = touch_group.iter().flatten().max().map_or(1, |m| m + 1);
    g.line(format!("const NTOUCH: u32 = {ng}u;"));
    g.line("var<private> kin_touch: array<f32, NTOUCH>;");
    g.open("fn env_kinematics() {");
    for k in 0..ng {
        g.line(format!("kin_touch[{k}] = 0.0;"));
    }
    g.line("let n = num_envs();");
    g.load_state("let");
    for b in 0..t.nb() {
        g.line(format!(
            "let X{b} = mat3x3<f32>(bodies[{b}].rot0.xyz, bodies[{b}].rot1.xyz, bodies[{b}].rot2.xyz);"
        ));
        g.line(format!("let jp{b} = bodies[{b}].pos.xyz;"));
        g.line(format!("let ax{b} = bodies[{b}].axis.xyz;"));
    }
    g.kinematics();
    for (k, &b) in frame_bodies.iter().enumerate() {
        g.line(format!("let off{k} = frames[{k}].offset.xyz;"));
        g.line(format!("kin_pos[{k}] = wp{b} + WR{b} * off{k};"));
        g.line(format!("kin_rot[{k}] = WR{b};"));
        g.line(format!("kin_vel[{k}] = WR{b} * (v{b}b + cross(w{b}, off{k}));"));
        g.line(format!("kin_avel[{k}] = WR{b} * w{b};"));
        if let Some(Some(grp)) = touch_group.get(k) {
            g.line(format!(
                "kin_touch[{grp}] = max(kin_touch[{grp}], select(0.0, 1.0, ground_distance(kin_pos[{k}], frames[{k}].offset.w) < 0.0));"
            ));
        }
    }
    g.close();
    g.out
}
