//! The velocity updates (unconstrained, then with the constraint impulses), the contact
//! impulses and forces kept for the next step, semi-implicit Euler, the finiteness check, and
//! the stores of the step's results.

use super::emitter::Gen;
use super::rows::Row;
use super::topology::Kind;

impl Gen<'_> {
    /// `qacc_smooth = M⁻¹ force` and the unconstrained velocity `v_free{i}`.
    pub(super) fn free_velocity(&mut self, force: &[String]) {
        let all: Vec<usize> = (0..self.t.nv).collect();
        self.section("unconstrained velocity");
        self.solve("qacc_smooth", &all, &|i| force[i].clone(), true);
        for i in 0..self.t.nv {
            self.line(format!("let v_free{i} = v{i} + sim_dt * qacc_smooth{i};"));
        }
    }

    /// `v = v_free + M⁻¹ Jᵀ λ`, the step's acceleration, and the impulses (warm start of the
    /// next step) and world contact forces.
    pub(super) fn constrained_velocity(&mut self, rows: &[Row]) {
        let t = self.t;
        let nv = t.nv;
        let all: Vec<usize> = (0..nv).collect();
        self.section("constrained velocity v = v_free + M⁻¹ Jᵀ λ");
        let jtl: Vec<String> = (0..nv)
            .map(|i| {
                let terms: Vec<String> = (0..rows.len())
                    .filter(|&r| rows[r].support.contains(&i))
                    .map(|r| format!("row{r}_jac{i} * row{r}_impulse"))
                    .collect();
                if terms.is_empty() { "0.0".to_string() } else { terms.join(" + ") }
            })
            .collect();
        self.solve("dv_constraint", &all, &|i| jtl[i].clone(), true);
        for i in 0..nv {
            self.line(format!("v{i} = v_free{i} + dv_constraint{i};"));
            self.line(format!("qacc{i} = (v{i} - v_prev{i}) / sim_dt;"));
        }
        if self.report_residual {
            self.residual(&jtl);
        }
        self.section("contact impulses and forces");
        for c in 0..t.contact_body.len() {
            let (r0, r1, r2) = (3 * c, 3 * c + 1, 3 * c + 2);
            self.line(format!("contact{c}_impulse0 = row{r0}_impulse;"));
            self.line(format!("contact{c}_impulse1 = row{r1}_impulse;"));
            self.line(format!("contact{c}_impulse2 = row{r2}_impulse;"));
            self.line(format!(
                "contact{c}_force = (contact{c}_normal * row{r0}_impulse + contact{c}_tangent1 * row{r1}_impulse + contact{c}_tangent2 * row{r2}_impulse) / sim_dt;"
            ));
        }
    }

    /// The substep's residual generalized force, what the known physics (M, C + G and the PD
    /// actuation) leaves out: `Jᵀλ / sim_dt − c ⊙ v`, the constraint impulses (contacts, joint
    /// limits) and the implicit damping and friction loss at the new velocity, so that
    /// `(M + armature)(v − v_prev) / sim_dt = τ − (C + G) + residual` holds exactly
    /// (docs/wm.md). Stored as `residual[(substep · NV + dof) · N + env]`.
    fn residual(&mut self, jtl: &[String]) {
        let t = self.t;
        self.section("residual generalized force (contacts, limits, damping, friction loss)");
        for (i, impulse) in jtl.iter().enumerate() {
            let passive = t
                .actuated
                .iter()
                .position(|&(b, _)| t.v_index[b] == i)
                .map_or(String::new(), |k| format!(" - actuator{k}_damping_eff * v{i}"));
            self.line(format!(
                "residual[(substep * NV + {i}u) * n_envs + env_id] = ({impulse}) / sim_dt{passive};"
            ));
        }
    }

    /// Semi-implicit Euler with the constrained velocity (the free joint's orientation by the
    /// body-frame angular velocity), then the rollback of an env whose state is not finite.
    pub(super) fn integrate_positions(&mut self) {
        let t = self.t;
        self.section("semi-implicit Euler");
        self.position_update("sim_dt");
        self.section("finiteness check: roll back and stop the env");
        let mut checks: Vec<String> = (0..t.nq).map(|i| format!("finite_below(q{i}, 1e6)")).collect();
        checks.extend((0..t.nv).map(|i| format!("finite_below(v{i}, params.max_speed)")));
        self.open(format!("if (!({})) {{", checks.join(" && ")));
        for i in 0..t.nq {
            self.line(format!("q{i} = q_prev{i};"));
        }
        for i in 0..t.nv {
            self.line(format!("v{i} = v_prev{i};"));
        }
        self.line("ok = false;");
        self.line("break;");
        self.close();
    }

    /// `q ← q ⊕ h v` for every joint, `h` a WGSL expression: the free joint's position by its
    /// world velocity and its orientation by the body-frame rate (exact exponential map).
    pub(super) fn position_update(&mut self, h: &str) {
        let t = self.t;
        for b in 0..t.nb() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            if t.kind[b] == Kind::Free {
                for k in 0..3 {
                    self.line(format!("q{} += {h} * v{};", qi + k, vi + k));
                }
                self.open("{");
                self.line(format!(
                    "let quat_next = quat_integrate_body(vec4<f32>(q{}, q{}, q{}, q{}), vec3<f32>(v{}, v{}, v{}), {h});",
                    qi + 3,
                    qi + 4,
                    qi + 5,
                    qi + 6,
                    vi + 3,
                    vi + 4,
                    vi + 5
                ));
                for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
                    self.line(format!("q{} = quat_next.{c};", qi + 3 + k));
                }
                self.close();
            } else {
                self.line(format!("q{qi} += {h} * v{vi};"));
            }
        }
    }

    /// Stores of the state and the outputs after the last substep.
    pub(super) fn epilogue(&mut self) {
        let t = self.t;
        self.section("stores");
        for i in 0..t.nq {
            self.line(format!("state[{i}u * n_envs + env_id] = q{i};"));
        }
        for i in 0..t.nv {
            self.line(format!("state[{}u * n_envs + env_id] = v{i};", t.nq + i));
            self.line(format!("aux[aux_idx(A_QACC + {i}u)] = qacc{i};"));
        }
        for k in 0..t.actuated.len() {
            self.line(format!("aux[aux_idx(A_ACT + {k}u)] = actuator{k}_force;"));
        }
        for c in 0..t.contact_body.len() {
            for (k, e) in ["x", "y", "z"].iter().enumerate() {
                self.line(format!("aux[aux_idx(A_CFORCE + {}u)] = contact{c}_force.{e};", 3 * c + k));
                self.line(format!("aux[aux_idx(A_LAMBDA + {}u)] = contact{c}_impulse{k};", 3 * c + k));
            }
        }
        self.line("if (!ok) {");
        self.line("    aux[aux_idx(A_STATUS)] = 1.0;");
        self.line("}");
    }
}
