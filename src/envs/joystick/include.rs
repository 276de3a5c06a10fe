//! The generated include of the joystick task kernel (`envs/task_generated.wgsl`): every
//! constant the shader shares with the host (variant values, feature bits, frame roles, joint
//! groups, task-state slots, reward-term indices, the observation layouts' offsets and bounds),
//! the forward kinematics of the task's sensor frames, the per-foot contact forces, the sensor-pair
//! tests, and the includes of the variant's observation writer and reward. One source for each
//! fact: the shader declares none of these itself.

use crate::sim::codegen::{Topology, kinematics_wgsl};

use crate::envs::EnvError;
use crate::envs::layout::layouts;
use crate::envs::task::{GeomShape, TaskConfig, Variant};

use super::abi::{
    FLAG_CLIP_TARGET, FLAG_DR, FLAG_FIXED_COMMAND, FLAG_FORCE_RESET, FLAG_JUDGE, FLAG_NOISE, FLAG_PUSH,
    FLAG_STRICT, FRAME_GEOM, FRAME_IMU, FRAME_LEFT_CONTACT, FRAME_LEFT_FOOT, FRAME_RIGHT_CONTACT,
    FRAME_RIGHT_FOOT, FRAME_TORSO, JOINT_HIP_ROLL, JOINT_HIP_YAW, JOINT_KNEE, task_flags, task_slot_table,
    task_slots,
};
use super::frames::{FrameSet, touch_groups};

/// The observation writer and reward files of a variant (under `shaders/`).
pub fn variant_files(variant: Variant) -> [&'static str; 2] {
    match variant {
        Variant::Joystick => ["envs/joystick/obs_lowdim.wgsl", "envs/joystick/reward_lowdim.wgsl"],
        Variant::SimFinetune => ["envs/joystick/obs_normalized.wgsl", "envs/joystick/reward_lowdim.wgsl"],
        Variant::T1Joystick | Variant::G1Joystick => {
            ["envs/joystick/obs_playground.wgsl", "envs/joystick/reward_playground.wgsl"]
        }
    }
}

fn consts(out: &mut String, ty: &str, items: &[(&str, u32)]) {
    for (name, v) in items {
        *out += &format!("const {name}: {ty} = {v}u;\n");
    }
}

/// The shared constants: everything but the kinematics and the sensor pairs.
pub fn constants(config: &TaskConfig, set: &FrameSet, nu: usize) -> String {
    let mut out = String::from("// ---- task constants (src/envs/joystick/include.rs) ----\n");
    let variants: Vec<(&str, u32)> = Variant::ALL.iter().map(|v| (v.wgsl_name(), v.code())).collect();
    consts(&mut out, "u32", &variants);
    out += &format!("const VARIANT: u32 = {};\n", config.variant.wgsl_name());
    out += &format!("const PLAYGROUND: bool = {};\n", config.variant.is_playground());
    consts(
        &mut out,
        "u32",
        &[
            ("FLAG_NOISE", FLAG_NOISE),
            ("FLAG_PUSH", FLAG_PUSH),
            ("FLAG_DR", FLAG_DR),
            ("FLAG_STRICT", FLAG_STRICT),
            ("FLAG_FIXED_COMMAND", FLAG_FIXED_COMMAND),
            ("FLAG_FORCE_RESET", FLAG_FORCE_RESET),
            ("FLAG_JUDGE", FLAG_JUDGE),
            ("FLAG_CLIP_TARGET", FLAG_CLIP_TARGET),
            ("TASK_FLAGS", task_flags(config)),
            ("FRAME_IMU", FRAME_IMU),
            ("FRAME_LEFT_FOOT", FRAME_LEFT_FOOT),
            ("FRAME_RIGHT_FOOT", FRAME_RIGHT_FOOT),
            ("FRAME_LEFT_CONTACT", FRAME_LEFT_CONTACT),
            ("FRAME_RIGHT_CONTACT", FRAME_RIGHT_CONTACT),
            ("FRAME_TORSO", FRAME_TORSO),
            ("FRAME_GEOM", FRAME_GEOM),
            ("FRAME_TORSO_SLOT", set.torso as u32),
            ("JOINT_HIP_ROLL", JOINT_HIP_ROLL),
            ("JOINT_HIP_YAW", JOINT_HIP_YAW),
            ("JOINT_KNEE", JOINT_KNEE),
        ],
    );
    // How many hip roll and hip yaw joints the Playground task names (their group bits are
    // set from the same lists, `joystick::joint_params`): the G1's joint-deviation weights
    // broadcast over them (reward_playground.wgsl). Names resolve to distinct joints.
    let count = |names: Option<&Vec<String>>| {
        names.map_or(0, |v| v.iter().collect::<std::collections::BTreeSet<_>>().len())
    };
    let pg = config.playground.as_ref();
    consts(
        &mut out,
        "u32",
        &[
            ("HIP_ROLL_JOINTS", count(pg.map(|p| &p.hip_roll_joints)) as u32),
            ("HIP_YAW_JOINTS", count(pg.map(|p| &p.hip_yaw_joints)) as u32),
        ],
    );
    let slots: Vec<(&str, u32)> = task_slot_table(nu).iter().map(|(n, at, _)| (*n, *at as u32)).collect();
    consts(&mut out, "u32", &slots);
    out += &format!("const NTASK: u32 = {}u;\n", task_slots(nu));
    let terms = config.terms();
    out += &format!("const NTERM: u32 = {}u;\n", terms.len());
    for (i, t) in terms.iter().enumerate() {
        out += &format!("const TERM_{}: u32 = {i}u;\n", t.to_ascii_uppercase());
    }
    let [actor, privileged, wm] = layouts(config.variant, nu);
    consts(
        &mut out,
        "u32",
        &[
            ("OBS_DIM", actor.dim() as u32),
            ("PRIV_DIM", privileged.dim() as u32),
            ("WM_DIM", wm.dim() as u32),
        ],
    );
    out += &actor.wgsl_constants(0);
    out += &privileged.wgsl_constants(actor.dim());
    if !wm.fields.is_empty() {
        out += &wm.wgsl_constants(actor.dim() + privileged.dim());
    }
    out
}

/// The generated include of a task: the constants, `env_kinematics()` of the task's frames, the
/// per-foot contact forces, the sensor-pair overlap tests (every frame index a constant) and the
/// includes of the variant's observation writer and reward.
pub fn task_include(
    topology: &Topology,
    config: &TaskConfig,
    set: &FrameSet,
    nu: usize,
) -> Result<String, EnvError> {
    let roles = set.roles();
    let mut out = constants(config, set, nu);
    out += "// ---- sensor-frame kinematics (src/sim/codegen) ----\n";
    out += &kinematics_wgsl(topology, &set.bodies, &touch_groups(&roles));
    out += "// ---- per-foot contact forces and sensor pairs ----\n";
    // Contact c is frame 3 + c (model order, as the simulator's contact-force slots).
    for (side, role) in [("left", FRAME_LEFT_CONTACT), ("right", FRAME_RIGHT_CONTACT)] {
        let mut e = String::from("vec3<f32>(0.0)");
        for (c, _) in roles.iter().skip(3).enumerate().filter(|(_, r)| **r == role) {
            e += &format!(" + contact_force({c}u)");
        }
        out += &format!("fn foot_force_{side}() -> vec3<f32> {{\n    return {e};\n}}\n");
    }
    let (pairs_c, pairs_t) = match &config.playground {
        Some(pg) if config.variant.is_playground() => {
            let index = |n: &str| pg.geoms.iter().position(|g| g.name == n).expect("validated");
            let test = |pair: &[String; 2]| -> Result<String, EnvError> {
                let (a, b) = (index(&pair[0]), index(&pair[1]));
                let (fa, fb) = (set.geoms[a], set.geoms[b]);
                let boxed = |f: usize| format!("kin_pos[{f}], kin_rot[{f}], frames[{f}].extent.xyz");
                let capsule = |f: usize| {
                    format!(
                        "kin_pos[{f}], kin_pos[{f}] + kin_rot[{f}] * frames[{f}].extent.xyz, frames[{f}].extent.w"
                    )
                };
                match (&pg.geoms[a].shape, &pg.geoms[b].shape) {
                    (GeomShape::Box { .. }, GeomShape::Box { .. }) => {
                        Ok(format!("boxes_overlap({}, {})", boxed(fa), boxed(fb)))
                    }
                    (GeomShape::Capsule { .. }, GeomShape::Capsule { .. }) => {
                        Ok(format!("capsules_overlap({}, {})", capsule(fa), capsule(fb)))
                    }
                    _ => Err(EnvError::Config(format!(
                        "task `{}`: sensor pair {pair:?}: only box-box and capsule-capsule pairs are supported",
                        config.name
                    ))),
                }
            };
            let join = |pairs: &[[String; 2]]| -> Result<String, EnvError> {
                let tests = pairs.iter().map(test).collect::<Result<Vec<_>, _>>()?;
                Ok(if tests.is_empty() { "false".into() } else { tests.join(" || ") })
            };
            (join(&pg.collision_pairs)?, join(&pg.termination_pairs)?)
        }
        _ => ("false".into(), "false".into()),
    };
    out += &format!("fn sensor_collision() -> bool {{\n    return {pairs_c};\n}}\n");
    out += &format!("fn sensor_contact_termination() -> bool {{\n    return {pairs_t};\n}}\n");
    out += "// ---- the variant's observation writer and reward ----\n";
    for f in variant_files(config.variant) {
        out += &format!("//!include {f}\n");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_slots_are_contiguous() {
        let table = task_slot_table(12);
        let mut at = 0;
        for (name, slot, len) in &table {
            assert_eq!(*slot, at, "{name}");
            at += len;
        }
        assert_eq!(at, task_slots(12));
    }
}
