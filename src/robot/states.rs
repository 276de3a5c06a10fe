//! `lift model dynamics --states FILE`: a JSON array of robot states `{q, v, tau?}` checked
//! against a model and evaluated with the CPU f64 reference (mass matrix, bias forces, forward
//! dynamics, body poses, contact points). Errors are one line naming the file and the state.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::dynamics::{
    bias_forces, forward_dynamics, forward_kinematics, mass_matrix_with_armature, normalize_q,
};
use super::spatial::quat_to_wxyz;
use super::{GRAVITY, RobotModel};

/// One input state.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    tau: Option<Vec<f64>>,
}

#[derive(Serialize)]
pub struct BodyPose {
    pub name: String,
    pub pos: [f64; 3],
    pub quat: [f64; 4],
}

/// What the reference dynamics give at one state.
#[derive(Serialize)]
pub struct Evaluated {
    pub mass_matrix: Vec<Vec<f64>>,
    pub bias: Vec<f64>,
    pub qacc: Vec<f64>,
    pub bodies: Vec<BodyPose>,
    pub contacts: Vec<(String, [f64; 3])>,
}

/// Read the file `path` and evaluate its states (`evaluate`).
pub fn evaluate_file(model: &RobotModel, path: &std::path::Path) -> Result<Vec<Evaluated>, String> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read ({e})"))?;
    evaluate(model, &file, &text)
}

/// Parse `text` (the file `file`) as states of `model` and evaluate each.
pub fn evaluate(model: &RobotModel, file: &str, text: &str) -> Result<Vec<Evaluated>, String> {
    let states: Vec<State> = serde_json::from_str(text).map_err(|e| {
        format!("{file}: not a JSON array of {{q, v, tau?}} ({})", crate::io::one_line(&e.to_string()))
    })?;
    let mut out = Vec::with_capacity(states.len());
    for (i, s) in states.iter().enumerate() {
        if s.q.len() != model.nq {
            return Err(format!(
                "{file}: state {i}: q has {} values, {} needs nq = {}",
                s.q.len(),
                model.name,
                model.nq
            ));
        }
        if s.v.len() != model.nv {
            return Err(format!(
                "{file}: state {i}: v has {} values, {} needs nv = {}",
                s.v.len(),
                model.name,
                model.nv
            ));
        }
        let tau = s.tau.clone().unwrap_or_else(|| vec![0.0; model.nv]);
        if tau.len() != model.nv {
            return Err(format!(
                "{file}: state {i}: tau has {} values, {} needs nv = {}",
                tau.len(),
                model.name,
                model.nv
            ));
        }
        if s.q.iter().chain(&s.v).chain(&tau).any(|x| !x.is_finite()) {
            return Err(format!("{file}: state {i}: non-finite value in q, v or tau"));
        }
        let mut q = s.q.clone();
        normalize_q(model, &mut q);
        let qacc = forward_dynamics(model, &q, &s.v, &tau, GRAVITY)
            .ok_or_else(|| format!("{file}: state {i}: mass matrix is not positive definite"))?;
        let kin = forward_kinematics(model, &q, Some(&s.v));
        out.push(Evaluated {
            mass_matrix: mass_matrix_with_armature(model, &q).rows(),
            bias: bias_forces(model, &q, &s.v, GRAVITY),
            qacc,
            bodies: model
                .bodies
                .iter()
                .zip(&kin.world_from_body)
                .map(|(b, p)| BodyPose {
                    name: b.name.clone(),
                    pos: p.trans.to_array(),
                    quat: quat_to_wxyz(DQuat::from_mat3(&p.rot)),
                })
                .collect(),
            contacts: model
                .contacts
                .iter()
                .map(|c| (c.name.clone(), kin.point_position(c.body, DVec3::from_array(c.pos)).to_array()))
                .collect(),
        });
    }
    Ok(out)
}
