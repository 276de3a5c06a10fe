//! The step function `step_env()`: the per-env constants and loads, the substep loop as a
//! sequence of stages, and the stores.

use super::emitter::Gen;
use super::topology::Topology;

impl Gen<'_> {
    /// Loads of the state, the model's per-body and per-actuator numbers (scaled by the env's
    /// randomized parameters), the warm-start impulses, and the solver constants.
    fn prelude(&mut self) {
        let t = self.t;
        self.line("let n_envs = params.num_envs;");
        self.line("let sim_dt = params.sim_dt;");
        self.load_state("var");
        self.section("bodies");
        for b in 0..t.nb() {
            let added = if b == 0 { " + ep(P_ADDED_MASS)" } else { "" };
            self.line(format!("let body{b}_mass_scale = ep(P_MASS_SCALE + {b}u);"));
            self.line(format!("let body{b}_mass = bodies[{b}].com.w * body{b}_mass_scale{added};"));
            self.line(format!("let body{b}_com = bodies[{b}].com.xyz;"));
            self.line(format!(
                "let body{b}_inertia = mat3x3<f32>(bodies[{b}].inertia0.xyz, bodies[{b}].inertia1.xyz, \
                 bodies[{b}].inertia2.xyz) * body{b}_mass_scale;"
            ));
            self.load_joint_frame(b);
        }
        self.section("actuators");
        for k in 0..t.actuated.len() {
            self.line(format!("let actuator{k}_kp = dofs[{k}].kp * ep(P_KP + {k}u);"));
            self.line(format!("let actuator{k}_kd = dofs[{k}].kd * ep(P_KD + {k}u);"));
            self.line(format!("let actuator{k}_torque_limit = dofs[{k}].torque_limit;"));
            self.line(format!("let actuator{k}_damping = dofs[{k}].damping * ep(P_DAMPING + {k}u);"));
            self.line(format!("let actuator{k}_armature = dofs[{k}].armature * ep(P_ARMATURE + {k}u);"));
            self.line(format!(
                "let actuator{k}_frictionloss = dofs[{k}].frictionloss * ep(P_FRICTIONLOSS + {k}u);"
            ));
            self.line(format!("let actuator{k}_target = ctrl[{k}u * n_envs + env_id];"));
            self.line(format!("var actuator{k}_force = 0.0;"));
        }
        self.section("contacts");
        for c in 0..t.contact_body.len() {
            self.line(format!("let contact{c}_point = contacts[{c}].pos;"));
            for k in 0..3 {
                self.line(format!("var contact{c}_impulse{k} = aux[aux_idx(A_LAMBDA + {}u)];", 3 * c + k));
            }
            self.line(format!("var contact{c}_force = vec3<f32>(0.0);"));
        }
        for i in 0..t.nv {
            self.line(format!("var qacc{i} = 0.0;"));
        }
        self.section("solver constants");
        self.line("let gravity = params.gravity.xyz;");
        self.line("let impedance = params.impedance;");
        self.line("let timeconst = max(params.timeconst, 2.0 * sim_dt);");
        self.line("let ref_damping = 2.0 / (impedance * timeconst);");
        self.line(
            "let ref_stiffness = 1.0 / (impedance * timeconst * timeconst * params.dampratio * params.dampratio);",
        );
        self.line("let reg_normal = (1.0 - impedance) / impedance;");
        self.line("let reg_friction = (1.0 - params.friction_impedance) / params.friction_impedance;");
        self.line("let friction = ep(P_FRICTION);");
        self.line("var ok = true;");
    }

    /// One physics step of `sim_dt`, stage by stage.
    fn substep(&mut self) {
        self.save_previous();
        self.kinematics();
        self.rnea();
        self.crba();
        self.implicit_passive();
        self.factor();
        let force = self.actuation();
        self.free_velocity(&force);
        let rows = self.constraint_rows();
        self.delassus(&rows);
        self.gauss_seidel(&rows);
        self.constrained_velocity(&rows);
        self.integrate_positions();
    }

    /// `q_prev{i}`, `v_prev{i}`: the state before the substep (for the acceleration and the
    /// rollback).
    fn save_previous(&mut self) {
        let t = self.t;
        for i in 0..t.nq {
            self.line(format!("let q_prev{i} = q{i};"));
        }
        for i in 0..t.nv {
            self.line(format!("let v_prev{i} = v{i};"));
        }
    }
}

/// What the generated step writes besides the state and the aux outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepOptions {
    /// Every substep's residual generalized force into the `residual` buffer (the world
    /// model's check against the simulator; off in training).
    pub report_residual: bool,
}

/// The WGSL function `step_env()`: `params.substeps` physics steps of env `env_id`, reading
/// and writing its slices of `state` and `aux` (see shaders/sim/step_physics.wgsl).
pub fn step_env_wgsl(t: &Topology) -> String {
    step_env_wgsl_with(t, StepOptions::default())
}

/// `step_env_wgsl` with options.
pub fn step_env_wgsl_with(t: &Topology, options: StepOptions) -> String {
    let mut g = Gen::new(t);
    g.report_residual = options.report_residual;
    g.line(format!(
        "// Generated by src/sim/codegen/ for a tree of {} bodies, {} dofs, {} solver rows.",
        t.nb(),
        t.nv,
        t.rows()
    ));
    g.line("// Names: docs/codegen.md (y_from_x transforms; body{b}_, dof{d}_, actuator{k}_, contact{c}_, row{r}_).");
    g.open("fn step_env() {");
    g.prelude();
    g.open("for (var substep = 0u; substep < params.substeps; substep++) {");
    g.substep();
    g.close();
    g.epilogue();
    g.close();
    g.out
}
