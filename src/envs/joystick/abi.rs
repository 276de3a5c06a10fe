//! The numbers the joystick task kernel and the host share (its ABI): joint-group and feature
//! bits, frame roles, the task-state slots, and the feature bits of a task. The generated
//! include (`include`) writes each as a WGSL constant; nothing else declares them.

use crate::envs::task::{CommandMode, TaskConfig, Termination};

pub const JOINT_HIP_ROLL: u32 = 1;
pub const JOINT_HIP_YAW: u32 = 2;
pub const JOINT_KNEE: u32 = 4;

pub const FLAG_NOISE: u32 = 1;
pub const FLAG_PUSH: u32 = 2;
pub const FLAG_DR: u32 = 4;
pub const FLAG_STRICT: u32 = 8;
pub const FLAG_FIXED_COMMAND: u32 = 16;
pub const FLAG_FORCE_RESET: u32 = 32;
/// Compile-time: PD targets clipped to the joint range (`TaskConfig::clip_target`).
pub const FLAG_CLIP_TARGET: u32 = 128;
/// Runtime flag of an imagination env (`envs::judge`): score what the buffers hold, no reset.
pub const FLAG_JUDGE: u32 = 64;

pub const FRAME_IMU: u32 = 0;
pub const FRAME_LEFT_FOOT: u32 = 1;
pub const FRAME_RIGHT_FOOT: u32 = 2;
pub const FRAME_LEFT_CONTACT: u32 = 3;
pub const FRAME_RIGHT_CONTACT: u32 = 4;
pub const FRAME_TORSO: u32 = 5;
pub const FRAME_GEOM: u32 = 6;

/// Task-state slots per env, [slot][N] in the `task` buffer (counters are u32 bit patterns).
/// The kernel's `T_*` constants are generated from `task_slot_table`.
pub const T_STEP: usize = 0;
pub const T_CMD_STEP: usize = 1;
pub const T_CMD: usize = 2;
pub const T_FREQ: usize = 5;
pub const T_PHASE: usize = 6;
pub const T_PUSH_INTERVAL: usize = 8;
pub const T_PUSH_STEP: usize = 9;
pub const T_AIR: usize = 10;
pub const T_COUNTER: usize = 12;
pub const T_LAST_ACT: usize = 13;
/// After the last actions: the Playground tasks' last foot contacts (2) and swing peaks (2).
pub fn t_last_contact(nu: usize) -> usize {
    T_LAST_ACT + nu
}
pub fn t_swing_peak(nu: usize) -> usize {
    T_LAST_ACT + nu + 2
}

pub fn task_slots(nu: usize) -> usize {
    T_LAST_ACT + nu + 4
}

/// Every task-state slot with its kernel name, in order (the generated `T_*` constants and
/// `NTASK`); a unit test checks the slots are contiguous.
pub fn task_slot_table(nu: usize) -> Vec<(&'static str, usize, usize)> {
    vec![
        ("T_STEP", T_STEP, 1),
        ("T_CMD_STEP", T_CMD_STEP, 1),
        ("T_CMD", T_CMD, 3),
        ("T_FREQ", T_FREQ, 1),
        ("T_PHASE", T_PHASE, 2),
        ("T_PUSH_INTERVAL", T_PUSH_INTERVAL, 1),
        ("T_PUSH_STEP", T_PUSH_STEP, 1),
        ("T_AIR", T_AIR, 2),
        ("T_COUNTER", T_COUNTER, 1),
        ("T_LAST_ACT", T_LAST_ACT, nu),
        ("T_LAST_CONTACT", t_last_contact(nu), 2),
        ("T_SWING_PEAK", t_swing_peak(nu), 2),
    ]
}

/// The compile-time feature bits of a task (`TASK_FLAGS` of the generated include).
pub fn task_flags(config: &TaskConfig) -> u32 {
    [
        (config.noise, FLAG_NOISE),
        (config.push, FLAG_PUSH),
        (config.domain_randomization, FLAG_DR),
        (config.termination == Termination::Strict, FLAG_STRICT),
        (config.command == CommandMode::Fixed, FLAG_FIXED_COMMAND),
        (config.clip_target, FLAG_CLIP_TARGET),
    ]
    .into_iter()
    .filter(|(on, _)| *on)
    .fold(0, |acc, (_, f)| acc | f)
}
