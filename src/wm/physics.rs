//! The world model's known physics, the f64 reference (TASKS_REFERENCE.md §4 item 4): given
//! `(q, v)`, an action and a predicted generalized force `f̂` per dof, the control step's
//! substeps of unconstrained rigid-body dynamics with the PD actuation:
//! `q̈_k = M⁻¹ (τ_k + f̂ − b)`, `v_{k+1} = v_k + h q̈_k`, `q_{k+1} = q_k ⊕ h v_{k+1}`, with `M`
//! the mass matrix with armature and `b = C(q, v) + G(q)` the bias forces. Everything the
//! simulator adds beyond this (contacts, joint limits, damping, friction loss) is the residual
//! `f̂` (`sim` reports it per substep; docs/wm.md).
//!
//! Two modes: LIFT's `OncePerStep` evaluates `M` and `b` once at the input state and holds them
//! and `f̂` over the substeps; `EverySubstep` recomputes them at every substep and takes one `f̂`
//! per substep, which with the simulator's reported residual reproduces the simulator's step.

use glam::DVec3;

use crate::robot::RobotModel;
use crate::robot::dynamics::{DenseMatrix, bias_forces, integrate_positions, mass_matrix_with_armature};

use super::WmError;

/// The PD actuation of the known physics: `τ = clip(kp (q* − q) − kd q̇, ±τ_max)` with
/// `q* = q0 + scale · clip(a, −1, 1)`, optionally clipped to the joint range first (the Brax
/// finetune env of §2 (B); the source simulator does not), and optionally clipped again to a
/// motor range (Brax's `to_tau`).
#[derive(Clone, Debug, PartialEq)]
pub struct PdLaw {
    pub default_q: Vec<f64>,
    pub action_scale: f64,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub torque_limit: Vec<f64>,
    pub joint_ranges: Vec<(f64, f64)>,
    /// Clip the PD target to the joint range (default: false, as the simulator).
    pub clip_target: bool,
    /// Per-joint motor torque range applied after `torque_limit` (default: none).
    pub motor_range: Option<Vec<f64>>,
}

impl PdLaw {
    /// The simulator's PD law for `model` (sidecar gains and limits) around `default_q`.
    pub fn of_model(model: &RobotModel, default_q: &[f64], action_scale: f64) -> Self {
        let a = &model.actuators;
        Self {
            default_q: default_q.to_vec(),
            action_scale,
            kp: a.iter().map(|x| x.kp).collect(),
            kd: a.iter().map(|x| x.kd).collect(),
            torque_limit: a.iter().map(|x| x.torque_limit).collect(),
            joint_ranges: model
                .actuated
                .iter()
                .map(|&b| model.bodies[b].limit.unwrap_or((-1e3, 1e3)))
                .collect(),
            clip_target: false,
            motor_range: None,
        }
    }

    /// PD targets of an action (action order).
    pub fn targets(&self, action: &[f64]) -> Vec<f64> {
        (0..self.default_q.len())
            .map(|k| {
                let t = self.default_q[k] + self.action_scale * action[k].clamp(-1.0, 1.0);
                if self.clip_target { t.clamp(self.joint_ranges[k].0, self.joint_ranges[k].1) } else { t }
            })
            .collect()
    }

    /// Torque of joint k at angle `q`, rate `qd` towards `target`.
    pub fn torque(&self, k: usize, target: f64, q: f64, qd: f64) -> f64 {
        let lim = self.torque_limit[k];
        let mut tau = (self.kp[k] * (target - q) - self.kd[k] * qd).clamp(-lim, lim);
        if let Some(m) = &self.motor_range {
            tau = tau.clamp(-m[k], m[k]);
        }
        tau
    }
}

/// When the mass matrix and the bias forces are evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recompute {
    /// Once at the input state, held with `f̂` over the substeps (LIFT, §4 item 4).
    OncePerStep,
    /// At every substep, with one `f̂` per substep (the check against the simulator).
    EverySubstep,
}

/// The known physics of one robot.
#[derive(Clone, Debug)]
pub struct KnownPhysics {
    pub model: RobotModel,
    pub pd: PdLaw,
    /// Physics step (s) and substeps per control step.
    pub sim_dt: f64,
    pub substeps: usize,
    pub gravity: [f64; 3],
}

/// The result of one control step.
#[derive(Clone, Debug, PartialEq)]
pub struct KnownStep {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    /// The last substep's PD torques (action order) and generalized accelerations.
    pub tau: Vec<f64>,
    pub qacc: Vec<f64>,
}

impl KnownPhysics {
    /// One control step from `(q, v)` under `action`. `forces` holds one `f̂` (nv) for
    /// `OncePerStep` and `substeps` of them for `EverySubstep`.
    pub fn step(
        &self,
        q: &[f64],
        v: &[f64],
        action: &[f64],
        forces: &[Vec<f64>],
        mode: Recompute,
    ) -> Result<KnownStep, WmError> {
        let m = &self.model;
        let want = match mode {
            Recompute::OncePerStep => 1,
            Recompute::EverySubstep => self.substeps,
        };
        if forces.len() != want || forces.iter().any(|f| f.len() != m.nv) {
            return Err(WmError::Config(format!(
                "known physics: {mode:?} takes {want} force vectors of {} values, got {} of {:?}",
                m.nv,
                forces.len(),
                forces.iter().map(Vec::len).collect::<Vec<_>>()
            )));
        }
        let g = DVec3::from_array(self.gravity);
        let targets = self.pd.targets(action);
        let (mut q, mut v) = (q.to_vec(), v.to_vec());
        let factor = |q: &[f64]| -> Result<DenseMatrix, WmError> {
            mass_matrix_with_armature(m, q)
                .cholesky()
                .ok_or_else(|| WmError::Numeric("mass matrix is not positive definite".into()))
        };
        let mut chol = factor(&q)?;
        let mut bias = bias_forces(m, &q, &v, g);
        let (mut tau, mut qacc) = (vec![0.0; m.nu()], vec![0.0; m.nv]);
        for k in 0..self.substeps {
            if mode == Recompute::EverySubstep && k > 0 {
                chol = factor(&q)?;
                bias = bias_forces(m, &q, &v, g);
            }
            let f = &forces[if mode == Recompute::EverySubstep { k } else { 0 }];
            let mut rhs: Vec<f64> = f.iter().zip(&bias).map(|(f, b)| f - b).collect();
            for (j, &b) in m.actuated.iter().enumerate() {
                let body = &m.bodies[b];
                tau[j] = self.pd.torque(j, targets[j], q[body.q_index], v[body.v_index]);
                rhs[body.v_index] += tau[j];
            }
            qacc = chol.cholesky_solve(&rhs);
            for (vi, a) in v.iter_mut().zip(&qacc) {
                *vi += self.sim_dt * a;
            }
            integrate_positions(m, &mut q, &v, self.sim_dt);
        }
        Ok(KnownStep { q, v, tau, qacc })
    }
}
