//! `SimConfig`: physics step, solver and contact parameters (defaults: MuJoCo Playground's).

use serde::{Deserialize, Serialize};

/// Simulator settings shared by the GPU kernels and the CPU reference stepper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Physics time step (s) (default: 0.002).
    pub sim_dt: f64,
    /// Physics steps per control step (default: 10, i.e. ctrl_dt = 0.02 s; see `ctrl_dt`).
    pub substeps: u32,
    /// World gravity (m/s²) (default: (0, 0, −9.81)).
    pub gravity: [f64; 3],
    /// Projected Gauss–Seidel sweeps per physics step (default: 10).
    pub solver_iterations: u32,
    /// Constraint time constant (s), MuJoCo `solref[0]` (default: 0.02; at least 2·sim_dt is used).
    pub timeconst: f64,
    /// Constraint damping ratio, MuJoCo `solref[1]` (default: 1.0).
    pub dampratio: f64,
    /// Constraint impedance d ∈ (0, 1), MuJoCo `solimp[1]` (default: 0.95).
    pub impedance: f64,
    /// Impedance of the friction rows (default: 0.99). Friction creeps at about
    /// `(1−d)/d · g sinθ / b` on a slope θ; 0.99 keeps that under 1 mm/s below the friction angle.
    pub friction_impedance: f64,
    /// Floor friction coefficient when an env does not randomize it (default: 0.6).
    pub friction: f64,
    /// |v| beyond which an env is flagged and frozen (default: 100 m/s or rad/s).
    pub max_speed: f64,
    /// Report every substep's residual generalized force (contacts, joint limits, damping,
    /// friction loss: what the world model's known physics leaves out), readable with
    /// `Simulator::read_residual` (default: false; it costs a write per dof and substep).
    pub report_residual: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            sim_dt: 0.002,
            substeps: 10,
            gravity: [0.0, 0.0, -9.81],
            solver_iterations: 10,
            timeconst: 0.02,
            dampratio: 1.0,
            impedance: 0.95,
            friction_impedance: 0.99,
            friction: 0.6,
            max_speed: 100.0,
            report_residual: false,
        }
    }
}

impl SimConfig {
    /// Control period (s).
    pub fn ctrl_dt(&self) -> f64 {
        self.sim_dt * self.substeps as f64
    }

    /// Reject settings the solver cannot use, naming the field.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, x: f64| {
            if x.is_finite() && x > 0.0 { Ok(()) } else { Err(format!("sim.{name} must be > 0, got {x}")) }
        };
        pos("sim_dt", self.sim_dt)?;
        pos("timeconst", self.timeconst)?;
        pos("dampratio", self.dampratio)?;
        pos("max_speed", self.max_speed)?;
        if self.substeps == 0 {
            return Err("sim.substeps must be >= 1".into());
        }
        if !(self.impedance > 0.0 && self.impedance < 1.0) {
            return Err(format!("sim.impedance must be in (0, 1), got {}", self.impedance));
        }
        if !(self.friction_impedance > 0.0 && self.friction_impedance < 1.0) {
            return Err(format!("sim.friction_impedance must be in (0, 1), got {}", self.friction_impedance));
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return Err(format!("sim.friction must be >= 0, got {}", self.friction));
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err("sim.gravity must be finite".into());
        }
        Ok(())
    }

    /// The solver's reference-acceleration gains (b, k) for the current settings.
    pub fn solref_gains(&self) -> (f64, f64) {
        let tc = self.timeconst.max(2.0 * self.sim_dt);
        let d = self.impedance;
        (2.0 / (d * tc), 1.0 / (d * tc * tc * self.dampratio * self.dampratio))
    }
}
