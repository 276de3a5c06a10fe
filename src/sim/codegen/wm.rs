//! The world model's known-physics step on normalized rows (docs/wm.md, "The row step"), forward
//! and vector–Jacobian product, generated from the kinematic tree with the step's own emitters
//! (kinematics, RNEA, CRBA, the tree-sparse factorization and solves). One invocation per sample:
//! decode the row into `(q, v)`, evaluate `M` (with armature) and `b = C + G` once, run the
//! substeps with `M`, `b` and `f̂` held, encode the next row. The backward pass recomputes the
//! substeps it needs (no per-substep storage) and treats `M` and `b` as constants, as the f64
//! reference `wm::RowStep::vjp` does (docs/wm.md).

use super::emitter::{Gen, mass_entry};
use super::topology::{Kind, Topology};

/// What the world-model kernel needs besides the tree, as plain numbers (the `wm` layer fills
/// it from its codec and PD law).
#[derive(Clone, Debug, PartialEq)]
pub struct WmKernelSpec {
    /// Row width and, per entry, the affine map `stored = slope · raw + zero`.
    pub dim: usize,
    pub slope: Vec<f64>,
    pub zero: Vec<f64>,
    /// Field offsets in the row.
    pub gravity: usize,
    pub gyro: usize,
    pub joint_pos: usize,
    pub joint_vel: usize,
    pub command: usize,
    pub clock: usize,
    pub action: usize,
    pub quat: usize,
    pub base_vel: usize,
    pub height: usize,
    pub gait_process: usize,
    pub gait_frequency: usize,
    /// IMU point in the root body (m), decoded base x, y.
    pub imu_offset: [f64; 3],
    pub base_xy: [f64; 2],
    pub ctrl_dt: f64,
    pub sim_dt: f64,
    pub substeps: usize,
    pub gravity_accel: [f64; 3],
    /// PD law per actuator (action order): default angle, gains, effective torque limit
    /// (torque limit and motor range), armature, and the target clip to the joint range.
    pub default_q: Vec<f64>,
    pub action_scale: f64,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub torque_limit: Vec<f64>,
    pub armature: Vec<f64>,
    pub target_clip: Option<Vec<(f64, f64)>>,
}

/// An f32 literal (negative ones parenthesized, so `a - (-1.0)` never reads as a decrement).
fn lit(x: f64) -> String {
    let s = format!("{:?}", x as f32);
    let s = if s.contains('.') || s.contains('e') { s } else { format!("{s}.0") };
    if x < 0.0 { format!("({s})") } else { s }
}

const XYZ: [&str; 3] = ["x", "y", "z"];

impl Gen<'_> {
    /// Per-body mass properties and joint frames from the `bodies` buffer (nominal model).
    fn wm_model(&mut self) {
        for b in 0..self.t.nb() {
            self.line(format!("let body{b}_mass = bodies[{b}].com.w;"));
            self.line(format!("let body{b}_com = bodies[{b}].com.xyz;"));
            self.line(format!(
                "let body{b}_inertia = mat3x3<f32>(bodies[{b}].inertia0.xyz, bodies[{b}].inertia1.xyz, bodies[{b}].inertia2.xyz);"
            ));
            self.load_joint_frame(b);
        }
    }

    /// `raw_{i}` of row entry `i`.
    fn raw(&self, s: &WmKernelSpec, i: usize) -> String {
        format!("((row{i} - {}) / {})", lit(s.zero[i]), lit(s.slope[i]))
    }

    /// Decode row `base_state` of `input` into `q_in{i}`, `v_in{i}` and the carried values.
    fn wm_decode(&mut self, s: &WmKernelSpec, input: &str) {
        let t = self.t;
        self.section("decode the row");
        for i in 0..s.dim {
            self.line(format!("let row{i} = {input}[base_state + {i}u];"));
        }
        let r = |g: &Self, at: usize, k: usize| g.raw(s, at + k);
        self.line(format!(
            "let quat_raw = vec4<f32>({}, {}, {}, {});",
            r(self, s.quat, 0),
            r(self, s.quat, 1),
            r(self, s.quat, 2),
            r(self, s.quat, 3)
        ));
        self.line("let quat_norm = length(quat_raw);");
        self.line("let quat_ok = quat_norm > 1e-12;");
        self.line("let quat_n = select(vec4<f32>(1.0, 0.0, 0.0, 0.0), quat_raw / quat_norm, quat_ok);");
        self.line(format!(
            "let omega_in = vec3<f32>({}, {}, {});",
            r(self, s.gyro, 0),
            r(self, s.gyro, 1),
            r(self, s.gyro, 2)
        ));
        self.line(format!(
            "let v_imu_in = vec3<f32>({}, {}, {});",
            r(self, s.base_vel, 0),
            r(self, s.base_vel, 1),
            r(self, s.base_vel, 2)
        ));
        let [ix, iy, iz] = s.imu_offset.map(lit);
        self.line(format!("let imu_offset = vec3<f32>({ix}, {iy}, {iz});"));
        self.line("let v_base_in = quat_rotate(quat_n, v_imu_in - cross(omega_in, imu_offset));");
        let root = (0..t.nb()).find(|&b| t.kind[b] == Kind::Free).expect("floating base");
        let (qi, vi) = (t.q_index[root], t.v_index[root]);
        self.line(format!("let q_in{qi} = {};", lit(s.base_xy[0])));
        self.line(format!("let q_in{} = {};", qi + 1, lit(s.base_xy[1])));
        self.line(format!("let q_in{} = {};", qi + 2, r(self, s.height, 0)));
        for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
            self.line(format!("let q_in{} = quat_n.{c};", qi + 3 + k));
        }
        for k in 0..3 {
            self.line(format!("let v_in{} = v_base_in.{};", vi + k, XYZ[k]));
            self.line(format!("let v_in{} = omega_in.{};", vi + 3 + k, XYZ[k]));
        }
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            self.line(format!("let q_in{} = {};", t.q_index[b], r(self, s.joint_pos, k)));
            self.line(format!("let v_in{} = {};", t.v_index[b], r(self, s.joint_vel, k)));
        }
        // Joints the row does not hold (unactuated) decode at 0, as the codec does.
        for b in 0..t.nb() {
            if t.kind[b] != Kind::Free && !t.actuated.iter().any(|a| a.0 == b) {
                self.line(format!("let q_in{} = 0.0;", t.q_index[b]));
                self.line(format!("let v_in{} = 0.0;", t.v_index[b]));
            }
        }
        self.line(format!(
            "let command_in = vec3<f32>({}, {}, {});",
            r(self, s.command, 0),
            r(self, s.command, 1),
            r(self, s.command, 2)
        ));
        self.line(format!("let phase_in = {};", r(self, s.gait_process, 0)));
        self.line(format!("let frequency_in = {};", r(self, s.gait_frequency, 0)));
    }

    /// The step's action and residual-force inputs `action{k}`, `force{i}`.
    fn wm_inputs(&mut self) {
        for k in 0..self.t.actuated.len() {
            self.line(format!("let action{k} = action_in[base_action + {k}u];"));
        }
        for i in 0..self.t.nv {
            self.line(format!("let force{i} = force_in[base_force + {i}u];"));
        }
    }

    /// `M` (with armature) and `b` at the decoded state, factored; the PD targets.
    fn wm_held(&mut self, s: &WmKernelSpec) {
        let t = self.t;
        for i in 0..t.nq {
            self.line(format!("var q{i} = q_in{i};"));
        }
        for i in 0..t.nv {
            self.line(format!("var v{i} = v_in{i};"));
        }
        let [gx, gy, gz] = s.gravity_accel.map(lit);
        self.line(format!("let gravity = vec3<f32>({gx}, {gy}, {gz});"));
        self.wm_model();
        self.kinematics();
        self.rnea();
        self.crba();
        self.section("armature");
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let d = t.v_index[b];
            self.line(format!("{} += {};", mass_entry(d, d), lit(s.armature[k])));
        }
        self.factor();
        self.section("PD targets");
        for k in 0..t.actuated.len() {
            let tgt =
                format!("{} + {} * clamp(action{k}, -1.0, 1.0)", lit(s.default_q[k]), lit(s.action_scale));
            match &s.target_clip {
                Some(r) => {
                    self.line(format!("let target{k} = clamp({tgt}, {}, {});", lit(r[k].0), lit(r[k].1)))
                }
                None => self.line(format!("let target{k} = {tgt};")),
            }
        }
    }

    /// One substep in place on `q{i}`, `v{i}` with `M`, `b` and `f̂` held.
    fn wm_substep(&mut self, s: &WmKernelSpec) {
        let t = self.t;
        let h = lit(s.sim_dt);
        self.open("{");
        let mut rhs: Vec<String> = (0..t.nv).map(|i| format!("force{i} - bias{i}")).collect();
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            let lim = lit(s.torque_limit[k]);
            self.line(format!(
                "let tau{k} = clamp({} * (target{k} - q{qi}) - {} * v{vi}, -{lim}, {lim});",
                lit(s.kp[k]),
                lit(s.kd[k])
            ));
            rhs[vi] = format!("{} + tau{k}", rhs[vi]);
        }
        let all: Vec<usize> = (0..t.nv).collect();
        self.solve("qacc", &all, &|i| rhs[i].clone(), true);
        for i in 0..t.nv {
            self.line(format!("v{i} += {h} * qacc{i};"));
        }
        self.position_update(&h);
        self.close();
    }

    fn root(&self) -> (usize, usize) {
        let t = self.t;
        let b = (0..t.nb()).find(|&b| t.kind[b] == Kind::Free).expect("floating base");
        (t.q_index[b], t.v_index[b])
    }

    /// The next row from `q{i}`, `v{i}` into `out` at `base_state`.
    fn wm_encode(&mut self, s: &WmKernelSpec) {
        let t = self.t;
        let (qi, vi) = self.root();
        self.section("encode the next row");
        self.line(format!("let quat_out = vec4<f32>(q{}, q{}, q{}, q{});", qi + 3, qi + 4, qi + 5, qi + 6));
        self.line(format!("let omega_out = vec3<f32>(v{}, v{}, v{});", vi + 3, vi + 4, vi + 5));
        self.line(format!("let v_lin_out = vec3<f32>(v{vi}, v{}, v{});", vi + 1, vi + 2));
        self.line("let grav_out = quat_rotate_inv(quat_out, vec3<f32>(0.0, 0.0, -1.0));");
        self.line("let v_imu_out = quat_rotate_inv(quat_out, v_lin_out) + cross(omega_out, imu_offset);");
        self.line(format!("let phase_out = (phase_in + frequency_in * {}) % 1.0;", lit(s.ctrl_dt)));
        self.line("let gate = select(0.0, 1.0, frequency_in > 1e-8 && length(command_in) > 0.01);");
        self.line("let two_pi_phase = 6.283185307179586 * phase_out;");
        let store = |g: &mut Self, i: usize, raw: String| {
            g.line(format!("out[base_state + {i}u] = {} * ({raw}) + {};", lit(s.slope[i]), lit(s.zero[i])));
        };
        for k in 0..3 {
            store(self, s.gravity + k, format!("grav_out.{}", XYZ[k]));
            store(self, s.gyro + k, format!("omega_out.{}", XYZ[k]));
            store(self, s.base_vel + k, format!("v_imu_out.{}", XYZ[k]));
            store(self, s.command + k, format!("command_in.{}", XYZ[k]));
        }
        for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
            store(self, s.quat + k, format!("quat_out.{c}"));
        }
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            store(self, s.joint_pos + k, format!("q{}", t.q_index[b]));
            store(self, s.joint_vel + k, format!("v{}", t.v_index[b]));
            store(self, s.action + k, format!("action{k}"));
        }
        store(self, s.clock, "cos(two_pi_phase) * gate".into());
        store(self, s.clock + 1, "sin(two_pi_phase) * gate".into());
        store(self, s.height, format!("q{}", qi + 2));
        store(self, s.gait_process, "phase_out".into());
        store(self, s.gait_frequency, "frequency_in".into());
    }

    /// Reset `q{i}`, `v{i}` to the decoded state and take `count` substeps.
    fn wm_replay(&mut self, s: &WmKernelSpec, count: &str) {
        for i in 0..self.t.nq {
            self.line(format!("q{i} = q_in{i};"));
        }
        for i in 0..self.t.nv {
            self.line(format!("v{i} = v_in{i};"));
        }
        self.open(format!("for (var j = 0u; j < {count}; j++) {{"));
        self.wm_substep(s);
        self.close();
    }

    /// The backward pass: `gq{i}`, `gv{i}` from the encode VJP, the reverse substeps, then the
    /// decode VJP into `g_state`, `g_action`, `g_force`.
    fn wm_backward(&mut self, s: &WmKernelSpec) {
        let t = self.t;
        let (qi, vi) = self.root();
        let h = lit(s.sim_dt);
        let n = s.substeps;
        // The final state.
        self.wm_replay(s, &format!("{n}u"));
        self.section("encode VJP");
        for i in 0..s.dim {
            self.line(format!("let g_out{i} = grad_in[base_state + {i}u] * {};", lit(s.slope[i])));
        }
        let g3 = |at: usize| format!("vec3<f32>(g_out{}, g_out{}, g_out{})", at, at + 1, at + 2);
        self.line(format!("let quat_out = vec4<f32>(q{}, q{}, q{}, q{});", qi + 3, qi + 4, qi + 5, qi + 6));
        self.line(format!("let v_lin_out = vec3<f32>(v{vi}, v{}, v{});", vi + 1, vi + 2));
        self.line("let quat_conj = vec4<f32>(quat_out.x, -quat_out.yzw);");
        self.line(format!("let g_grav = {};", g3(s.gravity)));
        self.line(format!("let g_bv = {};", g3(s.base_vel)));
        self.line("let rv1 = rotate_vjp(quat_conj, vec3<f32>(0.0, 0.0, -1.0), g_grav);");
        self.line("let rv2 = rotate_vjp(quat_conj, v_lin_out, g_bv);");
        self.line("let g_conj = rv1.gn + rv2.gn;");
        self.line(format!(
            "let g_quat_out = vec4<f32>(g_out{}, g_out{}, g_out{}, g_out{}) + vec4<f32>(g_conj.x, -g_conj.yzw);",
            s.quat,
            s.quat + 1,
            s.quat + 2,
            s.quat + 3
        ));
        self.line(format!("let g_omega_out = {} + cross(imu_offset, g_bv);", g3(s.gyro)));
        for i in 0..t.nq {
            self.line(format!("var gq{i} = 0.0;"));
        }
        for i in 0..t.nv {
            self.line(format!("var gv{i} = 0.0;"));
        }
        for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
            self.line(format!("gq{} = g_quat_out.{c};", qi + 3 + k));
        }
        for k in 0..3 {
            self.line(format!("gv{} = rv2.gx.{};", vi + k, XYZ[k]));
            self.line(format!("gv{} = g_omega_out.{};", vi + 3 + k, XYZ[k]));
        }
        self.line(format!("gq{} = g_out{};", qi + 2, s.height));
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            self.line(format!("gq{} += g_out{};", t.q_index[b], s.joint_pos + k));
            self.line(format!("gv{} += g_out{};", t.v_index[b], s.joint_vel + k));
        }
        self.line("let sc_phase = sin(two_pi_phase_bw);");
        self.line("let cs_phase = cos(two_pi_phase_bw);");
        self.line(format!(
            "let g_phase_out = g_out{} + 6.283185307179586 * gate_bw * (-sc_phase * g_out{} + cs_phase * g_out{});",
            s.gait_process,
            s.clock,
            s.clock + 1
        ));
        for i in 0..t.nv {
            self.line(format!("var g_force{i} = 0.0;"));
        }
        for k in 0..t.actuated.len() {
            self.line(format!("var g_target{k} = 0.0;"));
        }
        self.section("reverse substeps (M and b held)");
        self.open(format!("for (var kk = 0u; kk < {n}u; kk++) {{"));
        self.line(format!("let k = {}u - kk;", n - 1));
        // State at substep k, then v_{k+1}.
        self.wm_replay(s, "k");
        for i in 0..t.nq {
            self.line(format!("let qk{i} = q{i};"));
        }
        for i in 0..t.nv {
            self.line(format!("let vk{i} = v{i};"));
        }
        self.wm_substep(s);
        // Positions: q_{k+1} = q_k ⊕ h v_{k+1}.
        for i in 0..t.nv {
            self.line(format!("var g_v_next{i} = gv{i};"));
        }
        for b in 0..t.nb() {
            let (bq, bv) = (t.q_index[b], t.v_index[b]);
            if t.kind[b] == Kind::Free {
                for c in 0..3 {
                    self.line(format!("g_v_next{} += {h} * gq{};", bv + c, bq + c));
                }
                self.line(format!(
                    "let qv = quat_integrate_vjp(vec4<f32>(qk{}, qk{}, qk{}, qk{}), vec3<f32>(v{}, v{}, v{}), {h}, vec4<f32>(gq{}, gq{}, gq{}, gq{}));",
                    bq + 3,
                    bq + 4,
                    bq + 5,
                    bq + 6,
                    bv + 3,
                    bv + 4,
                    bv + 5,
                    bq + 3,
                    bq + 4,
                    bq + 5,
                    bq + 6
                ));
                for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
                    self.line(format!("gq{} = qv.gn.{c};", bq + 3 + k));
                }
                for c in 0..3 {
                    self.line(format!("g_v_next{} += qv.gw.{};", bv + 3 + c, XYZ[c]));
                }
            } else {
                self.line(format!("g_v_next{bv} += {h} * gq{bq};"));
            }
        }
        // Velocities: v_{k+1} = v_k + h M⁻¹ (f̂ − b + S τ(q_k, v_k)).
        let all: Vec<usize> = (0..t.nv).collect();
        self.solve("g_u", &all, &|i| format!("{h} * g_v_next{i}"), true);
        for i in 0..t.nv {
            self.line(format!("g_force{i} += g_u{i};"));
            self.line(format!("gv{i} = g_v_next{i};"));
        }
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            let (bq, bv) = (t.q_index[b], t.v_index[b]);
            let lim = lit(s.torque_limit[k]);
            self.line(format!(
                "let raw_tau{k} = {} * (target{k} - qk{bq}) - {} * vk{bv};",
                lit(s.kp[k]),
                lit(s.kd[k])
            ));
            self.open(format!("if (abs(raw_tau{k}) < {lim}) {{"));
            self.line(format!("gq{bq} -= {} * g_u{bv};", lit(s.kp[k])));
            self.line(format!("gv{bv} -= {} * g_u{bv};", lit(s.kd[k])));
            self.line(format!("g_target{k} += {} * g_u{bv};", lit(s.kp[k])));
            self.close();
        }
        self.close();
        self.section("decode VJP");
        // Action: through the targets, plus the carried action field of the next row.
        for k in 0..t.actuated.len() {
            let slope = match &s.target_clip {
                Some(r) => format!(
                    "select(0.0, {sc}, abs(action{k}) < 1.0 && target{k} > {lo} && target{k} < {hi})",
                    sc = lit(s.action_scale),
                    lo = lit(r[k].0),
                    hi = lit(r[k].1)
                ),
                None => format!("select(0.0, {}, abs(action{k}) < 1.0)", lit(s.action_scale)),
            };
            self.line(format!(
                "g_action[base_action + {k}u] = g_target{k} * {slope} + g_out{};",
                s.action + k
            ));
        }
        for i in 0..t.nv {
            self.line(format!("g_force[base_force + {i}u] = g_force{i};"));
        }
        for i in 0..s.dim {
            self.line(format!("var g_in{i} = 0.0;"));
        }
        self.line(format!("let rot_vjp = rotate_vjp(quat_n, v_imu_in - cross(omega_in, imu_offset), vec3<f32>(gv{vi}, gv{}, gv{}));", vi + 1, vi + 2));
        self.line(format!(
            "let g_n = vec4<f32>(gq{}, gq{}, gq{}, gq{}) + rot_vjp.gn;",
            qi + 3,
            qi + 4,
            qi + 5,
            qi + 6
        ));
        self.line("let g_quat_raw = select(vec4<f32>(0.0), (g_n - quat_n * dot(quat_n, g_n)) / quat_norm, quat_ok);");
        self.line(format!(
            "let g_omega_in = vec3<f32>(gv{}, gv{}, gv{}) - cross(imu_offset, rot_vjp.gx);",
            vi + 3,
            vi + 4,
            vi + 5
        ));
        for (k, c) in ["x", "y", "z", "w"].iter().enumerate() {
            self.line(format!("g_in{} += g_quat_raw.{c};", s.quat + k));
        }
        for k in 0..3 {
            self.line(format!("g_in{} += rot_vjp.gx.{};", s.base_vel + k, XYZ[k]));
            self.line(format!("g_in{} += g_omega_in.{};", s.gyro + k, XYZ[k]));
            self.line(format!("g_in{} += g_out{};", s.command + k, s.command + k));
        }
        self.line(format!("g_in{} += gq{};", s.height, qi + 2));
        for (k, &(b, _)) in t.actuated.iter().enumerate() {
            self.line(format!("g_in{} += gq{};", s.joint_pos + k, t.q_index[b]));
            self.line(format!("g_in{} += gv{};", s.joint_vel + k, t.v_index[b]));
        }
        self.line(format!("g_in{} += g_phase_out;", s.gait_process));
        self.line(format!(
            "g_in{} += g_out{} + {} * g_phase_out;",
            s.gait_frequency,
            s.gait_frequency,
            lit(s.ctrl_dt)
        ));
        for i in 0..s.dim {
            self.line(format!("g_state[base_state + {i}u] = g_in{i} / {};", lit(s.slope[i])));
        }
    }
}

/// Which pass of the step a kernel runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WmPass {
    /// `out = step(state_in, action_in, force_in)`.
    Forward,
    /// `(g_state, g_action, g_force) = VJP(grad_in)` at the same inputs.
    Backward,
}

/// The WGSL function `wm_sample(sample)` of `pass` for `t` and `s`. The includer provides the
/// bindings `state_in`, `action_in`, `force_in` (`[batch, width]` row-major), `bodies`, and
/// `out` (forward) or `grad_in`, `g_state`, `g_action`, `g_force` (backward), and the helpers of
/// `common/quat.wgsl`, `common/spatial.wgsl` and `wm/vjp.wgsl`.
pub fn wm_step_wgsl(t: &Topology, s: &WmKernelSpec, pass: WmPass) -> String {
    let mut g = Gen::new(t);
    g.line(format!(
        "// Generated by src/sim/codegen/wm.rs: world-model step ({pass:?}) of a {}-dof tree, {}-wide rows, {} substeps.",
        t.nv, s.dim, s.substeps
    ));
    g.line(format!("const WM_DIM: u32 = {}u;", s.dim));
    g.line(format!("const WM_NU: u32 = {}u;", t.actuated.len()));
    g.line(format!("const WM_NV: u32 = {}u;", t.nv));
    g.open("fn wm_sample(sample: u32) {");
    g.line("let base_state = sample * WM_DIM;");
    g.line("let base_action = sample * WM_NU;");
    g.line("let base_force = sample * WM_NV;");
    g.wm_decode(s, "state_in");
    g.wm_inputs();
    g.wm_held(s);
    match pass {
        WmPass::Backward => {
            g.line(format!("let phase_bw = (phase_in + frequency_in * {}) % 1.0;", lit(s.ctrl_dt)));
            g.line("let gate_bw = select(0.0, 1.0, frequency_in > 1e-8 && length(command_in) > 0.01);");
            g.line("let two_pi_phase_bw = 6.283185307179586 * phase_bw;");
            g.wm_backward(s);
        }
        WmPass::Forward => {
            g.open(format!("for (var j = 0u; j < {}u; j++) {{", s.substeps));
            g.wm_substep(s);
            g.close();
            g.wm_encode(s);
        }
    }
    g.close();
    g.out
}

/// Task-state slots (`[slot][N]`, `envs::joystick`'s `T_*`) that `wm_load_wgsl` writes.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSlots {
    /// Cleared: the step counter, the command-resample counter and the two air times.
    pub zero: Vec<usize>,
    /// Command (3), gait frequency, gait phase, last action (one per actuator).
    pub command: usize,
    pub frequency: usize,
    pub phase: usize,
    pub last_action: usize,
}

/// The WGSL function `wm_load(sample, n)` of an imagination env (`envs::judge`): the generalized
/// state decoded from row `sample` of `next_in` into the simulator's `state` (`[NQ + NV][n]`),
/// and from row `sample` of `state_in` the task state a transition from it starts with
/// (command, gait frequency and phase, the previous action; counters cleared). The same decode
/// as the world-model step (one source: the codec's affine maps and offsets). The includer
/// provides the bindings `state_in`, `next_in`, `state`, `task` and `common/quat.wgsl`.
pub fn wm_load_wgsl(t: &Topology, s: &WmKernelSpec, slots: &LoadSlots) -> String {
    let mut g = Gen::new(t);
    g.line(format!(
        "// Generated by src/sim/codegen/wm.rs: imagination-env loader of a {}-dof tree, {}-wide rows.",
        t.nv, s.dim
    ));
    g.line(format!("const WM_DIM: u32 = {}u;", s.dim));
    g.open("fn wm_load(sample: u32, n: u32) {");
    g.line("let base_state = sample * WM_DIM;");
    g.open("{");
    g.wm_decode(s, "next_in");
    for i in 0..t.nq {
        g.line(format!("state[{i}u * n + sample] = q_in{i};"));
    }
    for i in 0..t.nv {
        g.line(format!("state[{}u * n + sample] = v_in{i};", t.nq + i));
    }
    g.close();
    g.open("{");
    g.wm_decode(s, "state_in");
    for &z in &slots.zero {
        g.line(format!("task[{z}u * n + sample] = 0.0;"));
    }
    for k in 0..3 {
        g.line(format!("task[{}u * n + sample] = command_in.{};", slots.command + k, XYZ[k]));
    }
    g.line(format!("task[{}u * n + sample] = frequency_in;", slots.frequency));
    g.line(format!("task[{}u * n + sample] = phase_in;", slots.phase));
    for k in 0..t.actuated.len() {
        g.line(format!("task[{}u * n + sample] = {};", slots.last_action + k, g.raw(s, s.action + k)));
    }
    g.close();
    g.close();
    g.out
}
