//! Robot descriptions: URDF + sidecar loading into a merged kinematic tree (`RobotModel`), and
//! the CPU f64 reference dynamics every kernel is tested against. Knows nothing about wgpu.

pub mod dynamics;
mod error;
mod model;
mod sidecar;
pub mod spatial;
pub mod states;
mod urdf;

pub use error::ModelError;
pub use model::{
    Actuator, Body, Collision, ContactPoint, Frame, GRAVITY, JointKind, Keyframe, RobotModel, Shape,
};
pub use sidecar::{Sidecar, apply_sidecar, builtin_robots};
pub use urdf::{WORLD_LINK, model_from_urdf_file, model_from_urdf_str};
