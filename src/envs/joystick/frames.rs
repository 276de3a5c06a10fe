//! The sensor frames of a joystick task (`FrameSet`): which bodies the kernel's generated
//! kinematics follow, in kernel slot order, with their roles.

use crate::envs::EnvError;
use crate::envs::task::{GeomShape, TaskConfig};
use crate::robot::RobotModel;

use super::abi::*;
use super::params::{FrameParams, v4};

/// The sensor frames of a joystick task in kernel slot order: imu, left and right foot sites,
/// every contact point (role left/right by the foot body it hangs on), then for the Playground
/// tasks the torso site and one frame per sensor geom.
pub struct FrameSet {
    pub bodies: Vec<usize>,
    pub params: Vec<FrameParams>,
    /// Slot of the torso frame (the imu slot 0 for the low-dim tasks).
    pub torso: usize,
    /// Slot of each configured sensor geom, config order.
    pub geoms: Vec<usize>,
}

impl FrameSet {
    pub fn roles(&self) -> Vec<u32> {
        self.params.iter().map(|f| f.role).collect()
    }
}

pub fn frames(model: &RobotModel, config: &TaskConfig) -> Result<FrameSet, EnvError> {
    let site = |name: &str| {
        model.frame(name).ok_or_else(|| {
            EnvError::Config(format!(
                "robot `{}`: task `{}` needs a site named `{name}` ([[site]])",
                model.name, config.name
            ))
        })
    };
    let pg = if config.variant.is_playground() { Some(config.playground()?) } else { None };
    let imu_name = pg.map_or("imu", |p| p.imu_site.as_str());
    let (imu, lf, rf) = (site(imu_name)?, site("left_foot")?, site("right_foot")?);
    if model.bodies[imu.body].parent.is_some() {
        return Err(EnvError::Config(format!(
            "robot `{}`: site `{imu_name}` must be on the floating root body (the accelerometer uses the base acceleration)",
            model.name
        )));
    }
    let mut set = FrameSet { bodies: Vec::new(), params: Vec::new(), torso: 0, geoms: Vec::new() };
    for (f, role) in [(imu, FRAME_IMU), (lf, FRAME_LEFT_FOOT), (rf, FRAME_RIGHT_FOOT)] {
        set.bodies.push(f.body);
        set.params.push(FrameParams::point(v4(f.pose.trans.to_array(), 0.0), role));
    }
    for c in &model.contacts {
        let role = if c.body == lf.body {
            FRAME_LEFT_CONTACT
        } else if c.body == rf.body {
            FRAME_RIGHT_CONTACT
        } else {
            return Err(EnvError::Config(format!(
                "robot `{}`: contact `{}` is on neither foot (the task's foot contacts)",
                model.name, c.name
            )));
        };
        set.bodies.push(c.body);
        set.params.push(FrameParams::point(v4(c.pos, c.radius), role));
    }
    let Some(pg) = pg else { return Ok(set) };
    let torso = site(&pg.torso_site)?;
    set.torso = set.bodies.len();
    set.bodies.push(torso.body);
    set.params.push(FrameParams::point(v4(torso.pose.trans.to_array(), 0.0), FRAME_TORSO));
    for (i, g) in pg.geoms.iter().enumerate() {
        let link = model.frame(&g.link).ok_or_else(|| {
            EnvError::Config(format!(
                "task `{}`: playground.geoms[{i}] (`{}`): robot `{}` has no link `{}`",
                config.name, g.name, model.name, g.link
            ))
        })?;
        let (offset, extent) = match &g.shape {
            GeomShape::Box { half, pos } => {
                if !link.pose.rot.abs_diff_eq(glam::DMat3::IDENTITY, 1e-9) {
                    return Err(EnvError::Config(format!(
                        "task `{}`: playground.geoms[{i}] (`{}`): box on link `{}`, which is merged into body `{}` with a rotation; boxes need the body's axes",
                        config.name, g.name, g.link, model.bodies[link.body].name
                    )));
                }
                let c = link.pose.transform_point(glam::DVec3::from_array(*pos));
                (v4(c.to_array(), 0.0), v4(*half, 0.0))
            }
            GeomShape::Capsule { from, to, radius } => {
                let a = link.pose.transform_point(glam::DVec3::from_array(*from));
                let b = link.pose.transform_point(glam::DVec3::from_array(*to));
                (v4(a.to_array(), 0.0), v4((b - a).to_array(), *radius))
            }
        };
        set.geoms.push(set.bodies.len());
        set.bodies.push(link.body);
        set.params.push(FrameParams { offset, extent, role: FRAME_GEOM, _pad0: 0, _pad1: 0, _pad2: 0 });
    }
    Ok(set)
}

/// Contact groups of the generated kinematics: 0 left foot, 1 right foot (by frame role).
pub fn touch_groups(roles: &[u32]) -> Vec<Option<usize>> {
    roles
        .iter()
        .map(|&r| match r {
            FRAME_LEFT_CONTACT => Some(0),
            FRAME_RIGHT_CONTACT => Some(1),
            _ => None,
        })
        .collect()
}
