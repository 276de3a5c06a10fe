//! The world-model state codec: a task's normalized world-model row (`envs::layout`, the
//! `WorldModel` layout) to the simulator's generalized state `(q, v)` (docs/conventions.md free
//! joint) and back, with the gait clock advanced analytically and the command, frequency and last
//! action carried (docs/wm.md, "State codec"). Data-driven: the offsets and bounds come from the
//! layout table, the joint indices and the IMU offset from the robot, so a G1 or T1-23 world-model
//! layout is a table, not new code.

use glam::DVec3;

use crate::envs::TaskConfig;
use crate::envs::layout::{Field, Layout, Scale, denormalize, layouts, normalize};
use crate::robot::RobotModel;
use crate::robot::spatial::quat_from_wxyz;

use super::WmError;

/// What a world-model row carries besides the physical state.
#[derive(Clone, Debug, PartialEq)]
pub struct Carried {
    /// Command (v_x, v_y, ω_z).
    pub command: [f64; 3],
    /// Gait process p ∈ [0, 1) and frequency f (Hz).
    pub phase: f64,
    pub frequency: f64,
    /// The action executed to reach this state (action order, in [−1, 1]).
    pub action: Vec<f64>,
}

/// A decoded world-model state.
#[derive(Clone, Debug, PartialEq)]
pub struct WmState {
    /// Generalized coordinates (nq) and velocities (nv), free-joint convention.
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub carried: Carried,
}

/// The codec of one task on one robot.
#[derive(Clone, Debug)]
pub struct WmCodec {
    pub layout: Layout,
    pub nq: usize,
    pub nv: usize,
    /// q and v index of each actuated joint (action order), and its range.
    pub(super) joint_q: Vec<usize>,
    pub(super) joint_v: Vec<usize>,
    joint_ranges: Vec<(f64, f64)>,
    /// The IMU point in the root body's frame (the velocimeter measures its velocity).
    pub(super) imu_offset: DVec3,
    /// Base x, y of decoded states (absolute position is not in the row).
    pub base_xy: [f64; 2],
    /// Control period (s) the clock advances by.
    pub ctrl_dt: f64,
    pub(super) at: Offsets,
    /// The affine scale map of every row entry: `stored = slope · raw + zero`.
    pub(super) slope: Vec<f64>,
    pub(super) zero: Vec<f64>,
}

/// Offsets of the fields the codec reads and writes.
#[derive(Clone, Debug)]
pub(super) struct Offsets {
    pub(super) gravity: usize,
    pub(super) gyro: usize,
    pub(super) joint_pos: usize,
    pub(super) joint_vel: usize,
    pub(super) command: usize,
    pub(super) clock: usize,
    pub(super) action: usize,
    pub(super) quat: usize,
    pub(super) base_vel: usize,
    pub(super) height: usize,
    pub(super) gait_process: usize,
    pub(super) gait_frequency: usize,
}

impl WmCodec {
    /// The codec of `config`'s world-model layout on `model`. Errors if the task has no
    /// world-model layout or the robot lacks what it needs (a floating base, the `imu` site).
    pub fn new(config: &TaskConfig, model: &RobotModel, ctrl_dt: f64) -> Result<Self, WmError> {
        let [_, _, layout] = layouts(config.variant, model.nu());
        if layout.fields.is_empty() {
            return Err(WmError::Config(format!(
                "task `{}` ({:?}) defines no world-model state layout",
                config.name, config.variant
            )));
        }
        if !model.floating() {
            return Err(WmError::Config(format!(
                "robot `{}`: the world model needs a floating base",
                model.name
            )));
        }
        let imu = model.frame("imu").ok_or_else(|| {
            WmError::Config(format!("robot `{}`: the world-model codec needs the `imu` site", model.name))
        })?;
        if model.bodies[imu.body].parent.is_some() {
            return Err(WmError::Config(format!(
                "robot `{}`: site `imu` must be on the floating root body",
                model.name
            )));
        }
        let find = |key: &str| {
            layout.field(key).map(|(o, _)| o).ok_or_else(|| {
                WmError::Config(format!("task `{}`: world-model layout has no field {key}", config.name))
            })
        };
        let at = Offsets {
            gravity: find("ACTOR_GRAVITY")?,
            gyro: find("ACTOR_GYRO")?,
            joint_pos: find("ACTOR_JOINT_POS")?,
            joint_vel: find("ACTOR_JOINT_VEL")?,
            command: find("ACTOR_COMMAND")?,
            clock: find("ACTOR_CLOCK")?,
            action: find("ACTOR_ACTION")?,
            quat: find("QUAT")?,
            base_vel: find("BASE_VEL")?,
            height: find("HEIGHT")?,
            gait_process: find("GAIT_PROCESS")?,
            gait_frequency: find("GAIT_FREQUENCY")?,
        };
        let bodies: Vec<_> = model.actuated.iter().map(|&b| &model.bodies[b]).collect();
        let base_xy = model.keyframe(&config.keyframe).map_or([0.0, 0.0], |k| [k.q[0], k.q[1]]);
        let mut codec = Self {
            nq: model.nq,
            nv: model.nv,
            joint_q: bodies.iter().map(|b| b.q_index).collect(),
            joint_v: bodies.iter().map(|b| b.v_index).collect(),
            joint_ranges: bodies.iter().map(|b| b.limit.unwrap_or((-1e3, 1e3))).collect(),
            imu_offset: imu.pose.trans,
            base_xy,
            ctrl_dt,
            layout,
            at,
            slope: Vec::new(),
            zero: Vec::new(),
        };
        let (mut slope, mut zero) = (Vec::with_capacity(codec.dim()), Vec::with_capacity(codec.dim()));
        let mut row = vec![0.0; codec.dim()];
        let mut at = 0;
        for f in &codec.layout.fields {
            for i in 0..f.len {
                codec.store(&mut row, at, i, 0.0);
                let z = row[at + i];
                codec.store(&mut row, at, i, 1.0);
                slope.push(row[at + i] - z);
                zero.push(z);
            }
            at += f.len;
        }
        codec.slope = slope;
        codec.zero = zero;
        Ok(codec)
    }

    pub fn dim(&self) -> usize {
        self.layout.dim()
    }

    pub fn nu(&self) -> usize {
        self.joint_q.len()
    }

    fn field(&self, at: usize) -> &Field {
        let mut o = 0;
        for f in &self.layout.fields {
            if o == at {
                return f;
            }
            o += f.len;
        }
        unreachable!("offsets come from the layout")
    }

    /// Raw value of entry `i` of the field at offset `at`.
    pub(super) fn raw(&self, row: &[f64], at: usize, i: usize) -> f64 {
        let y = row[at + i];
        match &self.field(at).scale {
            Scale::Raw => y,
            Scale::Times(s) => y / s,
            Scale::Bounds(_) => {
                let [lo, hi] = self.field(at).entry_bounds(i).expect("bounds");
                denormalize(y, lo, hi)
            }
            Scale::JointRange { pad } => {
                let (lo, hi) = self.joint_ranges[i];
                denormalize(y, lo - pad, hi + pad)
            }
        }
    }

    /// Store raw `x` as entry `i` of the field at offset `at`.
    pub(super) fn store(&self, row: &mut [f64], at: usize, i: usize, x: f64) {
        row[at + i] = match &self.field(at).scale {
            Scale::Raw => x,
            Scale::Times(s) => s * x,
            Scale::Bounds(_) => {
                let [lo, hi] = self.field(at).entry_bounds(i).expect("bounds");
                normalize(x, lo, hi)
            }
            Scale::JointRange { pad } => {
                let (lo, hi) = self.joint_ranges[i];
                normalize(x, lo - pad, hi + pad)
            }
        };
    }

    /// `(q, v)` and the carried values of a normalized world-model row (docs/wm.md, "State codec"):
    /// base x, y from `base_xy`, height, the normalized quaternion, joints; the base's world linear
    /// velocity from the IMU velocimeter (`v_base = R (v_imu − ω × r_imu)`, exact for an IMU off
    /// the base origin), ω_body from the gyro, joint velocities.
    pub fn decode(&self, row: &[f64]) -> WmState {
        assert_eq!(row.len(), self.dim(), "world-model row length");
        let a = &self.at;
        let raw = |at: usize, i: usize| self.raw(row, at, i);
        let mut quat = [0, 1, 2, 3].map(|i| raw(a.quat, i));
        let norm = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-12 {
            quat = quat.map(|x| x / norm);
        } else {
            quat = [1.0, 0.0, 0.0, 0.0];
        }
        let r = glam::DMat3::from_quat(quat_from_wxyz(quat));
        let omega = DVec3::new(raw(a.gyro, 0), raw(a.gyro, 1), raw(a.gyro, 2));
        let v_imu = DVec3::new(raw(a.base_vel, 0), raw(a.base_vel, 1), raw(a.base_vel, 2));
        let v_base = r * (v_imu - omega.cross(self.imu_offset));
        let mut q = vec![0.0; self.nq];
        let mut v = vec![0.0; self.nv];
        q[0] = self.base_xy[0];
        q[1] = self.base_xy[1];
        q[2] = raw(a.height, 0);
        q[3..7].copy_from_slice(&quat);
        v[0..3].copy_from_slice(&v_base.to_array());
        v[3..6].copy_from_slice(&omega.to_array());
        for k in 0..self.nu() {
            q[self.joint_q[k]] = raw(a.joint_pos, k);
            v[self.joint_v[k]] = raw(a.joint_vel, k);
        }
        let carried = Carried {
            command: [0, 1, 2].map(|i| raw(a.command, i)),
            phase: raw(a.gait_process, 0),
            frequency: raw(a.gait_frequency, 0),
            action: (0..self.nu()).map(|k| raw(a.action, k)).collect(),
        };
        WmState { q, v, carried }
    }

    /// The normalized row of `(q, v)` with `carried` (docs/wm.md, "State codec"): gravity and
    /// sensors from the state, the clock features from `carried.phase`, command, frequency and
    /// action copied.
    pub fn encode(&self, s: &WmState) -> Vec<f64> {
        let a = &self.at;
        let mut row = vec![0.0; self.dim()];
        let quat = [s.q[3], s.q[4], s.q[5], s.q[6]];
        let r = glam::DMat3::from_quat(quat_from_wxyz(quat));
        let rt = r.transpose();
        let omega = DVec3::new(s.v[3], s.v[4], s.v[5]);
        let v_imu = rt * DVec3::new(s.v[0], s.v[1], s.v[2]) + omega.cross(self.imu_offset);
        let gb = rt * DVec3::new(0.0, 0.0, -1.0);
        let c = &s.carried;
        let moving = (c.command.iter().map(|x| x * x).sum::<f64>()).sqrt() > 0.01;
        let gate = if c.frequency > 1e-8 && moving { 1.0 } else { 0.0 };
        let two_pi_p = 2.0 * std::f64::consts::PI * c.phase;
        for i in 0..3 {
            self.store(&mut row, a.gravity, i, gb[i]);
            self.store(&mut row, a.gyro, i, omega[i]);
            self.store(&mut row, a.base_vel, i, v_imu[i]);
            self.store(&mut row, a.command, i, c.command[i]);
        }
        for (i, x) in quat.iter().enumerate() {
            self.store(&mut row, a.quat, i, *x);
        }
        for k in 0..self.nu() {
            self.store(&mut row, a.joint_pos, k, s.q[self.joint_q[k]]);
            self.store(&mut row, a.joint_vel, k, s.v[self.joint_v[k]]);
            self.store(&mut row, a.action, k, c.action[k]);
        }
        self.store(&mut row, a.clock, 0, two_pi_p.cos() * gate);
        self.store(&mut row, a.clock, 1, two_pi_p.sin() * gate);
        self.store(&mut row, a.height, 0, s.q[2]);
        self.store(&mut row, a.gait_process, 0, c.phase);
        self.store(&mut row, a.gait_frequency, 0, c.frequency);
        row
    }

    /// The carried values one control step later: the clock advanced analytically,
    /// `p' = fmod(p + f·ctrl_dt, 1)` (docs/wm.md, "State codec"), the command and frequency kept,
    /// `action` the action executed in the step.
    pub fn advance(&self, c: &Carried, action: &[f64]) -> Carried {
        Carried {
            command: c.command,
            phase: (c.phase + c.frequency * self.ctrl_dt) % 1.0,
            frequency: c.frequency,
            action: action.to_vec(),
        }
    }
}
