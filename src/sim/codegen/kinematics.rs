//! Forward kinematics: each body's pose in its parent and in the world, and its spatial
//! velocity in body coordinates; the task kernels' `env_kinematics()` at sensor frames.

use super::emitter::{Gen, joint_axis};
use super::topology::{Kind, Topology};

impl Gen<'_> {
    /// `parent_from_body{b}_rot/_pos`, `body{b}_from_parent_rot`, `world_from_body{b}_rot/_pos`
    /// and the body velocity `body{b}_vel_ang/_lin` (body coordinates, at the body origin).
    pub(super) fn kinematics(&mut self) {
        let t = self.t;
        self.section("forward kinematics");
        for b in 0..t.nb() {
            let (qi, vi) = (t.q_index[b], t.v_index[b]);
            let axis = joint_axis(b);
            let kind = match t.kind[b] {
                Kind::Free => "free",
                Kind::Revolute => "revolute",
                Kind::Prismatic => "prismatic",
            };
            match t.parent[b] {
                None => self.line(format!("// body {b}: {kind} joint on the world")),
                Some(p) => self.line(format!("// body {b}: {kind} joint on body {p}")),
            }
            match t.kind[b] {
                Kind::Free => {
                    self.line(format!(
                        "let parent_from_body{b}_rot = quat_to_mat(vec4<f32>(q{}, q{}, q{}, q{}));",
                        qi + 3,
                        qi + 4,
                        qi + 5,
                        qi + 6
                    ));
                    self.line(format!(
                        "let parent_from_body{b}_pos = vec3<f32>(q{qi}, q{}, q{});",
                        qi + 1,
                        qi + 2
                    ));
                }
                Kind::Revolute => {
                    self.line(format!(
                        "let parent_from_body{b}_rot = parent_from_joint{b}_rot * axis_angle_mat({axis}, q{qi});"
                    ));
                    self.line(format!("let parent_from_body{b}_pos = parent_from_joint{b}_pos;"));
                }
                Kind::Prismatic => {
                    self.line(format!("let parent_from_body{b}_rot = parent_from_joint{b}_rot;"));
                    self.line(format!(
                        "let parent_from_body{b}_pos = parent_from_joint{b}_pos + parent_from_joint{b}_rot * ({axis} * q{qi});"
                    ));
                }
            }
            self.line(format!("let body{b}_from_parent_rot = transpose(parent_from_body{b}_rot);"));
            let (w0, v0) = match t.parent[b] {
                None => {
                    self.line(format!("let world_from_body{b}_rot = parent_from_body{b}_rot;"));
                    self.line(format!("let world_from_body{b}_pos = parent_from_body{b}_pos;"));
                    (None, None)
                }
                Some(p) => {
                    self.line(format!(
                        "let world_from_body{b}_rot = world_from_body{p}_rot * parent_from_body{b}_rot;"
                    ));
                    self.line(format!(
                        "let world_from_body{b}_pos = world_from_body{p}_pos + world_from_body{p}_rot * parent_from_body{b}_pos;"
                    ));
                    (
                        Some(format!("body{b}_from_parent_rot * body{p}_vel_ang")),
                        Some(format!(
                            "body{b}_from_parent_rot * (body{p}_vel_lin - cross(parent_from_body{b}_pos, body{p}_vel_ang))"
                        )),
                    )
                }
            };
            let (wj, vj) = match t.kind[b] {
                Kind::Free => (
                    format!("vec3<f32>(v{}, v{}, v{})", vi + 3, vi + 4, vi + 5),
                    format!("body{b}_from_parent_rot * vec3<f32>(v{vi}, v{}, v{})", vi + 1, vi + 2),
                ),
                Kind::Revolute => (format!("{axis} * v{vi}"), "vec3<f32>(0.0)".into()),
                Kind::Prismatic => ("vec3<f32>(0.0)".into(), format!("{axis} * v{vi}")),
            };
            let sum = |a: Option<String>, b: String| a.map_or(b.clone(), |a| format!("{a} + {b}"));
            self.line(format!("let body{b}_vel_ang = {};", sum(w0, wj)));
            self.line(format!("let body{b}_vel_lin = {};", sum(v0, vj)));
        }
    }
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
    let mut g = Gen::new(t);
    let nf = frame_bodies.len().max(1);
    g.line(format!(
        "// Generated by src/sim/codegen/ (kinematics.rs): forward kinematics of {} bodies at {nf} frames.",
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
    g.line("let n_envs = num_envs();");
    g.load_state("let");
    g.section("joint frames");
    for b in 0..t.nb() {
        g.load_joint_frame(b);
    }
    g.kinematics();
    g.section("sensor frames");
    for (k, &b) in frame_bodies.iter().enumerate() {
        g.line(format!("// frame {k} on body {b}"));
        g.line(format!("let frame{k}_offset = frames[{k}].offset.xyz;"));
        g.line(format!("kin_pos[{k}] = world_from_body{b}_pos + world_from_body{b}_rot * frame{k}_offset;"));
        g.line(format!("kin_rot[{k}] = world_from_body{b}_rot;"));
        g.line(format!(
            "kin_vel[{k}] = world_from_body{b}_rot * (body{b}_vel_lin + cross(body{b}_vel_ang, frame{k}_offset));"
        ));
        g.line(format!("kin_avel[{k}] = world_from_body{b}_rot * body{b}_vel_ang;"));
        if let Some(Some(grp)) = touch_group.get(k) {
            g.line(format!(
                "kin_touch[{grp}] = max(kin_touch[{grp}], select(0.0, 1.0, ground_distance(kin_pos[{k}], frames[{k}].offset.w) < 0.0));"
            ));
        }
    }
    g.close();
    g.out
}
