//! The sidecar TOML beside each URDF: what URDF cannot say (actuator order and gains, passive
//! joint parameters, contact points, sites, keyframes). Format: `docs/robot-format.md`.

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use glam::DVec3;
use serde::Deserialize;

use super::ModelError;
use super::model::{Actuator, ContactPoint, Frame, JointKind, Keyframe, RobotModel};
use super::spatial::Pose;
use super::urdf::model_from_urdf_str;

/// The sidecar file, as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// Model name (`t1_12dof`).
    pub name: String,
    /// URDF path, relative to the sidecar file.
    pub urdf: String,
    /// Free text: where the numbers come from.
    #[serde(default)]
    pub description: String,
    /// Actuated joints in action order. Every movable joint must be listed.
    pub actuated_joints: Vec<String>,
    /// Gains and passive parameters, by joint group; every actuated joint in exactly one group.
    #[serde(rename = "actuator_group")]
    pub actuator_groups: Vec<ActuatorGroup>,
    /// Contact spheres for terrain contact.
    #[serde(default, rename = "contact")]
    pub contacts: Vec<ContactSpec>,
    /// Named frames (IMU, foot sites).
    #[serde(default, rename = "site")]
    pub sites: Vec<SiteSpec>,
    /// Named configurations.
    #[serde(default)]
    pub keyframes: BTreeMap<String, KeyframeSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorGroup {
    pub joints: Vec<String>,
    /// Position gain (N·m/rad).
    pub kp: f64,
    /// PD derivative gain inside the torque clamp (N·m·s/rad) (default: 0).
    #[serde(default)]
    pub kd: f64,
    /// Passive joint damping (N·m·s/rad) (default: 0).
    #[serde(default)]
    pub damping: f64,
    /// Rotor armature (kg·m²) (default: 0).
    #[serde(default)]
    pub armature: f64,
    /// Coulomb friction loss (N·m) (default: 0).
    #[serde(default)]
    pub frictionloss: f64,
    /// Torque limit (N·m) (default: the URDF `effort`).
    pub torque_limit: Option<f64>,
    /// Velocity limit (rad/s) (default: the URDF `velocity`).
    pub velocity_limit: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    pub name: String,
    /// URDF link the point is given in (it may have been merged into another body).
    pub link: String,
    /// Centre in the link frame (m).
    pub pos: [f64; 3],
    /// Sphere radius (m) (default: 0).
    #[serde(default)]
    pub radius: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteSpec {
    pub name: String,
    pub link: String,
    /// Position in the link frame (m) (default: origin).
    #[serde(default)]
    pub pos: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyframeSpec {
    /// Base position (m); required for floating-base models.
    pub base_pos: Option<[f64; 3]>,
    /// Base orientation (w, x, y, z) (default: upright).
    pub base_quat: Option<[f64; 4]>,
    /// Joint positions in `actuated_joints` order.
    pub joints: Vec<f64>,
}

/// Built-in robots shipped in `assets/robots/` (embedded: the binary needs no asset folder).
const BUILTIN: &[(&str, &str, &str)] = &[
    (
        "t1_12dof",
        include_str!("../../assets/robots/t1_12dof.toml"),
        include_str!("../../assets/robots/t1_12dof.urdf"),
    ),
    (
        "t1_12dof_box",
        include_str!("../../assets/robots/t1_12dof_box.toml"),
        include_str!("../../assets/robots/t1_12dof.urdf"),
    ),
    (
        "t1_23dof",
        include_str!("../../assets/robots/t1_23dof.toml"),
        include_str!("../../assets/robots/t1_23dof.urdf"),
    ),
    (
        "g1_29dof",
        include_str!("../../assets/robots/g1_29dof.toml"),
        include_str!("../../assets/robots/g1_29dof.urdf"),
    ),
    (
        "pendulum",
        include_str!("../../assets/robots/pendulum.toml"),
        include_str!("../../assets/robots/pendulum.urdf"),
    ),
];

/// Names of the built-in robots.
pub fn builtin_robots() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _, _)| *n).collect()
}

impl RobotModel {
    /// A built-in robot by name (`t1_12dof`, `t1_23dof`, `g1_29dof`; `-` and `_` are the same),
    /// or a path to a sidecar `.toml` on disk.
    pub fn load(name_or_path: &str) -> Result<RobotModel, ModelError> {
        let key = name_or_path.replace('-', "_");
        if let Some((name, toml, urdf)) = BUILTIN.iter().find(|(n, _, _)| *n == key) {
            let toml_file = format!("assets/robots/{name}.toml");
            let sidecar = parse_sidecar(&toml_file, toml)?;
            let urdf_file = format!("assets/robots/{}", sidecar.urdf);
            return apply_sidecar(&toml_file, &sidecar, &urdf_file, urdf);
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            return Self::load_sidecar_file(path);
        }
        Err(ModelError::UnknownRobot(name_or_path.into(), builtin_robots().join(", ")))
    }

    /// Load a sidecar `.toml` and the URDF it names, from disk.
    pub fn load_sidecar_file(path: &Path) -> Result<RobotModel, ModelError> {
        let file = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|source| ModelError::Io { file: file.clone(), source })?;
        let sidecar = parse_sidecar(&file, &text)?;
        let urdf_path = path.parent().unwrap_or(Path::new(".")).join(&sidecar.urdf);
        let urdf_file = urdf_path.display().to_string();
        let urdf = std::fs::read_to_string(&urdf_path).map_err(|e| ModelError::Sidecar {
            file: file.clone(),
            field: "urdf".into(),
            what: format!("{urdf_file}: cannot read ({e})"),
        })?;
        apply_sidecar(&file, &sidecar, &urdf_file, &urdf)
    }
}

fn parse_sidecar(file: &str, text: &str) -> Result<Sidecar, ModelError> {
    let bad = |what: String| ModelError::Toml { file: file.into(), what };
    let table: toml::Table = text.parse().map_err(|e| bad(crate::io::toml_error(text, &e)))?;
    // Names end up in messages and lookups: no line breaks or other control characters.
    fn strings<'a>(v: &'a toml::Value, key: String, out: &mut Vec<(String, &'a str)>) {
        match v {
            toml::Value::String(s) => out.push((key, s)),
            toml::Value::Array(a) => {
                a.iter().enumerate().for_each(|(i, x)| strings(x, format!("{key}[{i}]"), out))
            }
            toml::Value::Table(t) => t.iter().for_each(|(k, x)| strings(x, format!("{key}.{k}"), out)),
            _ => {}
        }
    }
    let mut all = Vec::new();
    for (k, v) in &table {
        strings(v, k.clone(), &mut all);
        if k.chars().any(char::is_control) {
            return Err(bad(format!(
                "key {} contains a control character",
                crate::io::one_line(&format!("{k:?}"))
            )));
        }
    }
    // The free-text `description` may span lines; everything else names something.
    if let Some((key, _)) = all.iter().find(|(k, s)| k != "description" && s.chars().any(char::is_control)) {
        return Err(bad(format!("`{}` contains a control character", crate::io::one_line(key))));
    }
    Sidecar::deserialize(table).map_err(|e| bad(crate::io::one_line(&e.to_string())))
}

/// Combine a parsed sidecar with its URDF text into a complete model.
pub fn apply_sidecar(
    file: &str,
    sidecar: &Sidecar,
    urdf_file: &str,
    urdf_text: &str,
) -> Result<RobotModel, ModelError> {
    let mut model = model_from_urdf_str(urdf_file, urdf_text)?;
    model.name = sidecar.name.clone();
    model.source = file.into();
    let err = |field: String, what: String| ModelError::Sidecar { file: file.into(), field, what };
    let unknown_joint = |field: &str, joint: &str| ModelError::UnknownJoint {
        file: file.into(),
        field: field.into(),
        joint: joint.into(),
        urdf: urdf_file.into(),
    };
    // Actuated joints: exist, movable, unique, and all movable joints covered.
    let mut seen = HashSet::new();
    for name in &sidecar.actuated_joints {
        let b = model.joint_index(name).ok_or_else(|| unknown_joint("actuated_joints", name))?;
        if model.bodies[b].joint == JointKind::Free {
            return Err(err("actuated_joints".into(), format!("`{name}` is the floating base")));
        }
        if !seen.insert(name.as_str()) {
            return Err(err("actuated_joints".into(), format!("`{name}` is listed twice")));
        }
        model.actuated.push(b);
    }
    for b in &model.bodies {
        if b.joint != JointKind::Free && !seen.contains(b.joint_name.as_str()) {
            return Err(err(
                "actuated_joints".into(),
                format!("movable joint `{}` is not listed (passive joints are not supported)", b.joint_name),
            ));
        }
    }
    // Actuator groups: each actuated joint exactly once.
    let mut actuators: Vec<Option<Actuator>> = vec![None; model.actuated.len()];
    for (gi, g) in sidecar.actuator_groups.iter().enumerate() {
        let field = format!("actuator_group[{gi}]");
        for (name, value) in [
            ("kp", g.kp),
            ("kd", g.kd),
            ("damping", g.damping),
            ("armature", g.armature),
            ("frictionloss", g.frictionloss),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(err(format!("{field}.{name}"), format!("must be finite and >= 0, got {value}")));
            }
        }
        for name in &g.joints {
            let k = sidecar.actuated_joints.iter().position(|j| j == name).ok_or_else(|| {
                match model.joint_index(name) {
                    Some(_) => err(format!("{field}.joints"), format!("`{name}` is not in actuated_joints")),
                    None => unknown_joint(&format!("{field}.joints"), name),
                }
            })?;
            if actuators[k].is_some() {
                return Err(err(format!("{field}.joints"), format!("`{name}` is in two groups")));
            }
            let body = &model.bodies[model.actuated[k]];
            let torque_limit = g.torque_limit.unwrap_or(body.effort);
            let velocity_limit = g.velocity_limit.unwrap_or(body.velocity);
            if !(torque_limit > 0.0 && torque_limit.is_finite()) {
                return Err(err(
                    format!("{field}.torque_limit"),
                    format!("`{name}` needs a positive torque limit (URDF effort is {})", body.effort),
                ));
            }
            actuators[k] = Some(Actuator {
                kp: g.kp,
                kd: g.kd,
                torque_limit,
                velocity_limit,
                damping: g.damping,
                armature: g.armature,
                frictionloss: g.frictionloss,
            });
        }
    }
    model.actuators = actuators
        .into_iter()
        .enumerate()
        .map(|(k, a)| {
            a.ok_or_else(|| {
                err("actuator_group".into(), format!("joint `{}` is in no group", sidecar.actuated_joints[k]))
            })
        })
        .collect::<Result<_, _>>()?;
    // Link lookups through the frames left by merging.
    let frames = model.frames.clone();
    let link_frame = |field: String, link: &str| -> Result<Frame, ModelError> {
        frames.iter().find(|f| f.name == link).cloned().ok_or_else(|| ModelError::UnknownSidecarLink {
            file: file.into(),
            field,
            link: link.into(),
            urdf: urdf_file.into(),
        })
    };
    let mut contacts = Vec::new();
    for (i, c) in sidecar.contacts.iter().enumerate() {
        let f = link_frame(format!("contact[{i}].link"), &c.link)?;
        if !(c.radius >= 0.0 && c.radius.is_finite()) || c.pos.iter().any(|x| !x.is_finite()) {
            return Err(err(
                format!("contact[{i}]"),
                "position and radius must be finite, radius >= 0".into(),
            ));
        }
        let p = f.pose.transform_point(DVec3::from_array(c.pos));
        contacts.push(ContactPoint {
            name: c.name.clone(),
            body: f.body,
            pos: p.to_array(),
            radius: c.radius,
        });
    }
    model.contacts = contacts;
    for (i, s) in sidecar.sites.iter().enumerate() {
        let f = link_frame(format!("site[{i}].link"), &s.link)?;
        let pose = f.pose.compose(&Pose::new(glam::DMat3::IDENTITY, DVec3::from_array(s.pos)));
        model.frames.push(Frame { name: s.name.clone(), body: f.body, pose });
    }
    // Keyframes: full q in tree order from base pose + actuated-order joints.
    for (name, k) in &sidecar.keyframes {
        let field = format!("keyframes.{name}");
        if k.joints.len() != model.actuated.len() {
            return Err(err(
                format!("{field}.joints"),
                format!("{} values for {} actuated joints", k.joints.len(), model.actuated.len()),
            ));
        }
        let mut q = model.zero_q();
        if model.floating() {
            let p = k
                .base_pos
                .ok_or_else(|| err(format!("{field}.base_pos"), "required for a floating base".into()))?;
            let quat = k.base_quat.unwrap_or([1.0, 0.0, 0.0, 0.0]);
            let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(n > 1e-9) {
                return Err(err(format!("{field}.base_quat"), "zero quaternion".into()));
            }
            q[..3].copy_from_slice(&p);
            for (d, s) in q[3..7].iter_mut().zip(quat) {
                *d = s / n;
            }
        }
        for (kk, &b) in model.actuated.iter().enumerate() {
            q[model.bodies[b].q_index] = k.joints[kk];
        }
        model.keyframes.push(Keyframe { name: name.clone(), q });
    }
    Ok(model)
}
