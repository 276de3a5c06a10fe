//! WGSL generated from a robot's kinematic tree: the physics step, one module per stage, with
//! every loop over bodies, dofs and solver rows unrolled and every index a constant, and the task
//! kernels' forward kinematics. docs/codegen.md: why, what is baked in, the emitted names.

mod dynamics;
mod emitter;
mod factorization;
mod integrate;
mod kinematics;
mod rows;
mod solver;
mod step;
mod topology;
mod wm;

pub use kinematics::kinematics_wgsl;
pub use step::{StepOptions, step_env_wgsl, step_env_wgsl_with};
pub use topology::{Kind, Topology};
pub use wm::{LoadSlots, WmKernelSpec, WmPass, wm_load_wgsl, wm_step_wgsl};
