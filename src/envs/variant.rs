//! `Variant`: which observation layout, gait clock and reward formulas a joystick task uses. Its
//! own module, below both the task settings (`task`) and the layouts (`layout`), which both
//! name it.

use serde::{Deserialize, Serialize};

/// Which observation layout, gait clock and reward formulas the kernel uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// T1LowDimJoystick: Playground layout (actor 47, privileged 109), phase clock.
    Joystick,
    /// T1LowDimSimFinetune: normalized layouts (actor 47, privileged 55, world-model 57),
    /// Booster-Gym clock, simplified reward.
    SimFinetune,
    /// Playground T1Joystick (23-DoF): actor 85, privileged 180, T1 reward formulas.
    T1Joystick,
    /// Playground G1Joystick (29-DoF): actor 103, privileged 216, G1 reward formulas (pelvis
    /// IMU, torso orientation, contact-force and hand-thigh collision terms, foot-foot
    /// termination).
    G1Joystick,
}

impl Variant {
    pub const ALL: [Variant; 4] =
        [Variant::Joystick, Variant::SimFinetune, Variant::T1Joystick, Variant::G1Joystick];

    /// The name of the variant's constant in the task kernel (`VARIANT == VARIANT_SIM_FINETUNE`).
    pub fn wgsl_name(self) -> &'static str {
        match self {
            Variant::Joystick => "VARIANT_LOWDIM_JOYSTICK",
            Variant::SimFinetune => "VARIANT_SIM_FINETUNE",
            Variant::T1Joystick => "VARIANT_T1_JOYSTICK",
            Variant::G1Joystick => "VARIANT_G1_JOYSTICK",
        }
    }

    /// The Playground layouts (T1Joystick, G1Joystick).
    pub fn is_playground(self) -> bool {
        matches!(self, Variant::T1Joystick | Variant::G1Joystick)
    }

    /// The kernel's VARIANT constant.
    pub fn code(self) -> u32 {
        match self {
            Variant::Joystick => 0,
            Variant::SimFinetune => 1,
            Variant::T1Joystick => 2,
            Variant::G1Joystick => 3,
        }
    }
}
