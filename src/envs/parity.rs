//! States recorded in MuJoCo (by `scripts/playground_parity.py`, from upstream Playground) mapped
//! into the CPU oracle's input (`reference::TaskInput`), so that lift's reward terms can be
//! evaluated on exactly the states upstream scored. MuJoCo's generalized coordinates follow the
//! same conventions as lift's (docs/conventions.md: free joint `[p, n wxyz, q_j]`,
//! `[v_world, ω_body, q̇_j]`); only the joint and actuator order may differ, so everything is
//! mapped by joint name.

use serde::Deserialize;

use crate::robot::{JointKind, RobotModel};

use super::reference::TaskInput;

/// The first line of a states file: the names behind MuJoCo's array orders.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatesHeader {
    /// Joint names in MuJoCo's joint order, the free joint first (its name is not used).
    pub joints: Vec<String>,
    /// The joint each actuator drives, in MuJoCo's actuator order.
    pub actuator_joints: Vec<String>,
    /// Free-form provenance (upstream version, task), carried through.
    #[serde(default)]
    pub source: serde_json::Value,
}

/// One recorded step: the state reached by the step (`q`, `v`, `qacc`, `actuator_force`, MuJoCo
/// orders) and the task state the step started from (upstream's `info` before the step).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateRecord {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub qacc: Vec<f64>,
    pub actuator_force: Vec<f64>,
    pub command: [f64; 3],
    pub phase: [f64; 2],
    /// Air times before this step's increment.
    pub air_time: [f64; 2],
    pub last_contact: [f64; 2],
    pub swing_peak: [f64; 2],
    /// Actuator order, as `actuator_force`.
    pub last_action: Vec<f64>,
    pub action: Vec<f64>,
    #[serde(default)]
    pub step: u32,
    /// Anything else (upstream's own term values, ids): ignored here.
    #[serde(default)]
    pub upstream: serde_json::Value,
}

/// Index maps from MuJoCo's orders to lift's, built once per file.
pub struct OrderMap {
    /// For each MuJoCo joint after the free joint: (lift q index, lift v index).
    joints: Vec<(usize, usize)>,
    /// For each MuJoCo actuator: lift's actuator index.
    actuators: Vec<usize>,
    nq: usize,
    nv: usize,
}

impl OrderMap {
    /// Errors name the joint that does not match.
    pub fn new(model: &RobotModel, header: &StatesHeader) -> Result<Self, String> {
        if !model.floating() {
            return Err(format!("robot `{}` has no floating base", model.name));
        }
        let hinges = model.bodies.iter().filter(|b| b.joint != JointKind::Free).count();
        if header.joints.len() != hinges + 1 {
            return Err(format!(
                "joints: {} names (the free joint first), robot `{}` has {} joints besides its free joint",
                header.joints.len(),
                model.name,
                hinges
            ));
        }
        let mut joints = Vec::new();
        for name in &header.joints[1..] {
            let b = model
                .joint_index(name)
                .ok_or_else(|| format!("joints: `{name}` is not a joint of `{}`", model.name))?;
            joints.push((model.bodies[b].q_index, model.bodies[b].v_index));
        }
        if header.actuator_joints.len() != model.nu() {
            return Err(format!(
                "actuator_joints: {} names, robot `{}` has {} actuators",
                header.actuator_joints.len(),
                model.name,
                model.nu()
            ));
        }
        let mut actuators = Vec::new();
        for name in &header.actuator_joints {
            let k = model.actuated.iter().position(|&b| model.bodies[b].joint_name == *name).ok_or_else(
                || format!("actuator_joints: `{name}` is not an actuated joint of `{}`", model.name),
            )?;
            actuators.push(k);
        }
        Ok(Self { joints, actuators, nq: model.nq, nv: model.nv })
    }

    /// The oracle's input for one record; contact forces are left empty (zero): the oracle's
    /// contact_force term needs lift's own contact solver and is not comparable this way.
    pub fn input(&self, r: &StateRecord) -> Result<TaskInput, String> {
        let (nq, nv, nu) = (self.nq, self.nv, self.actuators.len());
        for (field, len, want) in [
            ("q", r.q.len(), nq),
            ("v", r.v.len(), nv),
            ("qacc", r.qacc.len(), nv),
            ("actuator_force", r.actuator_force.len(), nu),
            ("last_action", r.last_action.len(), nu),
            ("action", r.action.len(), nu),
        ] {
            if len != want {
                return Err(format!("{field}: {len} values, expected {want}"));
            }
        }
        let mut q = vec![0.0; nq];
        let mut v = vec![0.0; nv];
        let mut qacc = vec![0.0; nv];
        q[..7].copy_from_slice(&r.q[..7]);
        v[..6].copy_from_slice(&r.v[..6]);
        qacc[..6].copy_from_slice(&r.qacc[..6]);
        for (j, &(qi, vi)) in self.joints.iter().enumerate() {
            q[qi] = r.q[7 + j];
            v[vi] = r.v[6 + j];
            qacc[vi] = r.qacc[6 + j];
        }
        let by_actuator = |x: &[f64]| {
            let mut out = vec![0.0; nu];
            for (m, &k) in self.actuators.iter().enumerate() {
                out[k] = x[m];
            }
            out
        };
        Ok(TaskInput {
            q,
            v,
            qacc,
            tau: by_actuator(&r.actuator_force),
            failed: false,
            command: r.command,
            frequency: 0.0,
            phase: r.phase,
            air_time: r.air_time,
            last_action: by_actuator(&r.last_action),
            action: by_actuator(&r.action),
            step: r.step,
            last_contact: r.last_contact,
            swing_peak: r.swing_peak,
            contact_force: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_permuted_mujoco_order_lands_on_lift_indices() {
        let model = RobotModel::load("t1_23dof").unwrap();
        let mut joints: Vec<String> = vec!["root".into()];
        let hinge: Vec<usize> =
            (0..model.bodies.len()).filter(|&b| model.bodies[b].joint != JointKind::Free).collect();
        // MuJoCo order = lift's reversed, actuators rotated by one.
        joints.extend(hinge.iter().rev().map(|&b| model.bodies[b].joint_name.clone()));
        let nu = model.nu();
        let actuator_joints: Vec<String> =
            (0..nu).map(|m| model.bodies[model.actuated[(m + 1) % nu]].joint_name.clone()).collect();
        let header = StatesHeader { joints, actuator_joints, source: serde_json::Value::Null };
        let map = OrderMap::new(&model, &header).unwrap();
        let n = hinge.len();
        let mut q: Vec<f64> = vec![0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0];
        q.extend((0..n).map(|j| 100.0 + j as f64));
        let mut v: Vec<f64> = (0..6).map(|i| i as f64).collect();
        v.extend((0..n).map(|j| 200.0 + j as f64));
        let tau: Vec<f64> = (0..nu).map(|m| 300.0 + m as f64).collect();
        let rec = StateRecord {
            q,
            v: v.clone(),
            qacc: v,
            actuator_force: tau.clone(),
            command: [0.0; 3],
            phase: [0.0, 1.0],
            air_time: [0.0; 2],
            last_contact: [0.0; 2],
            swing_peak: [0.0; 2],
            last_action: tau.clone(),
            action: tau,
            step: 3,
            upstream: serde_json::Value::Null,
        };
        let s = map.input(&rec).unwrap();
        for (j, &b) in hinge.iter().rev().enumerate() {
            assert_eq!(s.q[model.bodies[b].q_index], 100.0 + j as f64);
            assert_eq!(s.v[model.bodies[b].v_index], 200.0 + j as f64);
        }
        for m in 0..nu {
            assert_eq!(s.tau[(m + 1) % nu], 300.0 + m as f64);
        }
        assert_eq!(&s.q[..7], &[0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0]);
        let mut bad = header_of(&model);
        bad.joints[3] = "No_Such_Joint".into();
        let e = OrderMap::new(&model, &bad).err().unwrap();
        assert!(e.contains("No_Such_Joint"), "{e}");
    }

    fn header_of(model: &RobotModel) -> StatesHeader {
        let mut joints = vec!["root".to_string()];
        joints
            .extend(model.bodies.iter().filter(|b| b.joint != JointKind::Free).map(|b| b.joint_name.clone()));
        let actuator_joints = model.actuated.iter().map(|&b| model.bodies[b].joint_name.clone()).collect();
        StatesHeader { joints, actuator_joints, source: serde_json::Value::Null }
    }
}
