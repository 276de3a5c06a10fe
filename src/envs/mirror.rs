//! Left–right mirror symmetry of a joystick task's rows, for data augmentation.
//!
//! Reflecting the world in the robot's sagittal plane (y → −y) maps a motion of a left–right
//! symmetric humanoid on flat ground to another valid motion with the same reward: polar
//! vectors (velocities, gravity, accelerations) keep x and z and negate y, axial vectors
//! (angular velocities) negate x and z, the command becomes (v_x, −v_y, −ω_z), the two legs
//! trade places, and a joint whose axis the reflection reverses (roll, yaw) changes sign. Each
//! row of a task (actor observation, privileged observation, action) is then a fixed map of
//! its stored entries, `out[i] = gain[i] · row[src[i]] + offset[i]` (the offsets undo and redo
//! the normalized layouts' `[lo, hi] → [−1, 1]` maps). The map is built from the layout tables
//! (`envs::layout`), the robot's joint names and axes, and the task's default pose, and it
//! refuses a robot or a layout it cannot mirror exactly, naming the joint or the field.

use glam::DVec3;

use crate::robot::RobotModel;

use super::EnvError;
use super::layout::{Field, Layout, Scale, layouts};
use super::task::TaskConfig;

/// One row's map: `out[i] = gain[i] · row[src[i]] + offset[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct RowMirror {
    pub src: Vec<usize>,
    pub gain: Vec<f32>,
    pub offset: Vec<f32>,
}

impl RowMirror {
    pub fn width(&self) -> usize {
        self.src.len()
    }

    /// Mirror every row of `rows` (row-major, `width()` values each) in place.
    pub fn apply(&self, rows: &mut [f32]) {
        let w = self.width();
        assert_eq!(rows.len() % w.max(1), 0, "mirror: rows of {w} values");
        let mut tmp = vec![0.0f32; w];
        for row in rows.chunks_exact_mut(w) {
            for (i, t) in tmp.iter_mut().enumerate() {
                *t = self.gain[i] * row[self.src[i]] + self.offset[i];
            }
            row.copy_from_slice(&tmp);
        }
    }

    /// The mirrored copy of `rows`.
    pub fn mirrored(&self, rows: &[f32]) -> Vec<f32> {
        let mut out = rows.to_vec();
        self.apply(&mut out);
        out
    }
}

/// The maps of a task's actor observation, privileged observation and action rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    pub obs: RowMirror,
    pub privileged: RowMirror,
    pub action: RowMirror,
}

/// Each actuated joint's mirror image: (its partner's actuator index, the sign of the angle).
pub type JointMirror = Vec<(usize, f64)>;

/// The name of the joint on the other side (`Left_Hip_Roll` ↔ `Right_Hip_Roll`,
/// `left_knee_joint` ↔ `right_knee_joint`); the name itself for a joint on the midline.
fn partner_name(name: &str) -> String {
    for (a, b) in [("Left", "Right"), ("left", "right"), ("Right", "Left"), ("right", "left")] {
        if let Some(rest) = name.strip_prefix(a) {
            return format!("{b}{rest}");
        }
    }
    name.to_string()
}

/// The reflection y → −y of an axial vector (a rotation axis).
fn reflect_axial(a: DVec3) -> DVec3 {
    DVec3::new(-a.x, a.y, -a.z)
}

/// The reflection y → −y of a polar vector (a position).
fn reflect_polar(p: DVec3) -> DVec3 {
    DVec3::new(p.x, -p.y, p.z)
}

/// The joint mirror of `model`: joints paired by name, each pair's sign from their axes in the
/// root frame at q = 0 (the reflection of one axis is the other's, or its opposite). Errors
/// name a joint without a partner, a pair whose axes or positions are not mirror images, and a
/// pair whose limits are not.
pub fn joint_mirror(model: &RobotModel) -> Result<JointMirror, String> {
    // Each body's rotation and position in the root frame at q = 0.
    let mut rot = vec![glam::DMat3::IDENTITY; model.bodies.len()];
    let mut pos = vec![DVec3::ZERO; model.bodies.len()];
    for (i, b) in model.bodies.iter().enumerate() {
        if let Some(p) = b.parent {
            rot[i] = rot[p] * b.joint_origin.rot;
            pos[i] = pos[p] + rot[p] * b.joint_origin.trans;
        }
    }
    let names: Vec<&str> = model.actuated.iter().map(|&b| model.bodies[b].joint_name.as_str()).collect();
    let mut out = Vec::with_capacity(names.len());
    for (k, &b) in model.actuated.iter().enumerate() {
        let want = partner_name(names[k]);
        let j = names.iter().position(|n| *n == want).ok_or_else(|| {
            format!("robot `{}`: joint `{}` has no mirror joint `{want}`", model.name, names[k])
        })?;
        let pb = model.actuated[j];
        let (axis, partner_axis) = (rot[b] * model.bodies[b].axis, rot[pb] * model.bodies[pb].axis);
        let sign = reflect_axial(axis).dot(partner_axis);
        let bad = |what: &str| {
            format!(
                "robot `{}`: the {what} of joints `{}` and `{want}` are not mirror images",
                model.name, names[k]
            )
        };
        if (sign.abs() - 1.0).abs() > 1e-6 {
            return Err(bad("axes"));
        }
        let sign = sign.signum();
        if (reflect_polar(pos[b]) - pos[pb]).length() > 1e-3 {
            return Err(bad("positions"));
        }
        if let (Some((lo, hi)), Some((plo, phi))) = (model.bodies[b].limit, model.bodies[pb].limit) {
            let (mlo, mhi) = if sign > 0.0 { (lo, hi) } else { (-hi, -lo) };
            if (mlo - plo).abs() > 1e-6 || (mhi - phi).abs() > 1e-6 {
                return Err(bad("limits"));
            }
        }
        out.push((j, sign));
    }
    Ok(out)
}

/// Where each raw entry of a field comes from under the mirror: (field key, entry, sign).
fn raw_rule(key: &str, len: usize, joints: &JointMirror) -> Result<Vec<(String, usize, f64)>, String> {
    let base = key.strip_prefix("ACTOR_").unwrap_or(key);
    // Entry i of the mirrored field is signs[i] times entry i of field `k` …
    let signed = |k: &str, signs: &[f64]| -> Vec<(String, usize, f64)> {
        signs.iter().enumerate().map(|(i, &s)| (k.to_string(), i, s)).collect()
    };
    let same = |signs: &[f64]| signed(key, signs);
    // … or entry order[i] of this field itself.
    let swapped = |order: &[usize]| -> Vec<(String, usize, f64)> {
        order.iter().map(|&i| (key.to_string(), i, 1.0)).collect()
    };
    let polar = [1.0, -1.0, 1.0];
    let rule = match base {
        "GRAVITY" | "BASE_VEL" | "ACCEL" => same(&polar),
        "GYRO" | "WORLD_ANG_VEL" => same(&[-1.0, 1.0, -1.0]),
        "COMMAND" => same(&[1.0, -1.0, -1.0]),
        "HEIGHT" => same(&[1.0]),
        // The base orientation (w, x, y, z): the reflected rotation turns about the reflected
        // (axial) axis by the same angle.
        "QUAT" => same(&[1.0, -1.0, 1.0, -1.0]),
        // (cos φ_L, sin φ_L) of a gait whose feet are half a period apart, and the gait
        // clock (cos 2πp, sin 2πp): the mirrored left foot is the right one, half a period on.
        "PHASE" if len == 2 => same(&[-1.0, -1.0]),
        "CLOCK" => same(&[-1.0, -1.0]),
        // (cos φ_L, cos φ_R, sin φ_L, sin φ_R): the feet trade places.
        "PHASE" if len == 4 => swapped(&[1, 0, 3, 2]),
        "CONTACT" | "AIR_TIME" => swapped(&[1, 0]),
        "FOOT_VEL_LEFT" => signed("FOOT_VEL_RIGHT", &polar),
        "FOOT_VEL_RIGHT" => signed("FOOT_VEL_LEFT", &polar),
        "JOINT_POS" | "JOINT_VEL" | "LAST_ACTION" | "ACTION" | "TORQUE" => {
            joints.iter().map(|&(j, s)| (key.to_string(), j, s)).collect()
        }
        _ => return Err(format!("field `{key}` has no mirror rule")),
    };
    if rule.len() != len {
        return Err(format!("field `{key}`: {len} entries, its mirror rule has {}", rule.len()));
    }
    Ok(rule)
}

/// Entry `i` of `field` as stored: `alpha · raw + beta`.
fn affine(field: &Field, i: usize, ranges: &[(f64, f64)]) -> (f64, f64) {
    let bounds = |lo: f64, hi: f64| (2.0 / (hi - lo), -2.0 * lo / (hi - lo) - 1.0);
    match &field.scale {
        Scale::Raw => (1.0, 0.0),
        Scale::Times(c) => (*c, 0.0),
        Scale::Bounds(_) => {
            let [lo, hi] = field.entry_bounds(i).expect("bounds entry");
            bounds(lo, hi)
        }
        Scale::JointRange { pad } => {
            let (lo, hi) = ranges[i];
            bounds(lo - pad, hi + pad)
        }
    }
}

/// The map of one row.
fn row_mirror(layout: &Layout, joints: &JointMirror, ranges: &[(f64, f64)]) -> Result<RowMirror, String> {
    let offsets = layout.offsets();
    let (mut src, mut gain, mut offset) = (Vec::new(), Vec::new(), Vec::new());
    for (f, &o) in layout.fields.iter().zip(&offsets) {
        let rule = raw_rule(f.key, f.len, joints).map_err(|e| format!("{}: {e}", layout.row.title()))?;
        for (i, (k, j, s)) in rule.into_iter().enumerate() {
            let (at, g) = layout.field(&k).ok_or_else(|| {
                format!("{}: field `{}` mirrors `{k}`, which it lacks", layout.row.title(), f.key)
            })?;
            let (a, b) = affine(f, i, ranges);
            let (ag, bg) = affine(g, j, ranges);
            // out = a · s · raw_src + b, raw_src = (stored_src − bg) / ag.
            let k_gain = a * s / ag;
            src.push(at + j);
            gain.push(k_gain as f32);
            offset.push((b - k_gain * bg) as f32);
        }
        debug_assert_eq!(src.len(), o + f.len);
    }
    Ok(RowMirror { src, gain, offset })
}

impl Mirror {
    /// The mirror of `task`'s rows on its own robot (loaded by name).
    pub fn for_task(task: &TaskConfig) -> Result<Self, EnvError> {
        Self::of_task(task, &RobotModel::load(&task.robot)?)
    }

    /// The mirror of `task`'s rows on `model`. Refuses a robot that is not left–right
    /// symmetric (`joint_mirror`), a default pose that is not, and a layout field without a
    /// rule; the message names the task and what is not symmetric.
    pub fn of_task(task: &TaskConfig, model: &RobotModel) -> Result<Self, EnvError> {
        let err = |e: String| EnvError::Config(format!("task `{}`: mirror augmentation: {e}", task.name));
        // The Playground tasks' reward reads per-contact forces and swing peaks whose mirror
        // images are not checked against the oracle yet; only the low-dim tasks' are.
        if task.variant.is_playground() {
            return Err(err("covers the T1 low-dim tasks only (their mirror invariance is tested)".into()));
        }
        let joints = joint_mirror(model).map_err(err)?;
        let home =
            model.keyframe(&task.keyframe).ok_or_else(|| err(format!("no keyframe `{}`", task.keyframe)))?;
        let q0: Vec<f64> = model.actuated_q_indices().iter().map(|&i| home.q[i]).collect();
        for (k, &(j, s)) in joints.iter().enumerate() {
            if (q0[k] - s * q0[j]).abs() > 1e-9 {
                let name = &model.bodies[model.actuated[k]].joint_name;
                return Err(err(format!(
                    "the default pose `{}` is not symmetric at joint `{name}`",
                    task.keyframe
                )));
            }
        }
        let ranges: Vec<(f64, f64)> =
            model.actuated.iter().map(|&b| model.bodies[b].limit.unwrap_or((-1e3, 1e3))).collect();
        let [actor, privileged, _] = layouts(task.variant, model.nu());
        let action = RowMirror {
            src: joints.iter().map(|&(j, _)| j).collect(),
            gain: joints.iter().map(|&(_, s)| s as f32).collect(),
            offset: vec![0.0; joints.len()],
        };
        Ok(Self {
            obs: row_mirror(&actor, &joints, &ranges).map_err(err)?,
            privileged: row_mirror(&privileged, &joints, &ranges).map_err(err)?,
            action,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t1() -> RobotModel {
        RobotModel::load("t1_12dof").expect("t1_12dof")
    }

    #[test]
    fn t1_joints_pair_left_and_right_with_roll_and_yaw_reversed() {
        let m = t1();
        let j = joint_mirror(&m).unwrap();
        let name = |k: usize| m.bodies[m.actuated[k]].joint_name.clone();
        for (k, &(p, s)) in j.iter().enumerate() {
            assert_eq!(name(p), partner_name(&name(k)));
            let flips = name(k).contains("Roll") || name(k).contains("Yaw");
            assert_eq!(s, if flips { -1.0 } else { 1.0 }, "{}", name(k));
        }
    }

    #[test]
    fn every_row_map_is_an_involution() {
        for task in [TaskConfig::t1_lowdim_joystick(), TaskConfig::t1_lowdim_sim_finetune()] {
            let m = Mirror::of_task(&task, &t1()).unwrap();
            for r in [&m.obs, &m.privileged, &m.action] {
                let x: Vec<f32> = (0..r.width() * 3).map(|i| ((i * 37 % 101) as f32 - 50.0) / 17.0).collect();
                let twice = r.mirrored(&r.mirrored(&x));
                for (a, b) in x.iter().zip(&twice) {
                    assert!((a - b).abs() < 1e-5, "{}: {a} against {b}", task.name);
                }
            }
        }
    }

    #[test]
    fn an_asymmetric_pose_is_refused_by_name() {
        let mut m = t1();
        let q = m.actuated_q_indices()[1];
        m.keyframes.iter_mut().find(|k| k.name == "home").unwrap().q[q] = 0.1;
        let e = Mirror::of_task(&TaskConfig::t1_lowdim_joystick(), &m).unwrap_err().to_string();
        assert!(e.contains("t1-lowdim-joystick") && e.contains("Left_Hip_Roll"), "{e}");
    }
}
