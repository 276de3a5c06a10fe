//! Loading: the built-in robots have the published masses and sizes, and each kind of bad input
//! is a clear error naming the file and the element.

use lift::robot::{JointKind, ModelError, RobotModel, model_from_urdf_file};

use crate::support::fixture;

#[test]
fn t1_12dof_matches_booster_numbers() {
    let m = RobotModel::load("t1_12dof").unwrap();
    assert!((m.total_mass() - 31.614).abs() < 1e-3, "total mass {}", m.total_mass());
    assert_eq!((m.nq, m.nv, m.nu()), (19, 18, 12));
    assert_eq!(m.contacts.len(), 8);
    assert!(m.floating());
    // Head, arms and waist are merged into the trunk: 13 bodies (trunk + 12 leg links).
    assert_eq!(m.bodies.len(), 13);
    let trunk = &m.bodies[0];
    assert_eq!(trunk.name, "Trunk");
    for merged in ["H1", "H2", "AL1", "left_hand_link", "AR3", "Waist"] {
        assert!(trunk.links.iter().any(|l| l == merged), "{merged} not merged into the trunk");
    }
    // Per-actuator data from the sidecar (LIFT gains and limits).
    let knee = m.actuated.iter().position(|&b| m.bodies[b].joint_name == "Left_Knee_Pitch").unwrap();
    assert_eq!(
        (m.actuators[knee].kp, m.actuators[knee].damping, m.actuators[knee].torque_limit),
        (50.0, 3.0, 65.0)
    );
    let ankle = m.actuated.iter().position(|&b| m.bodies[b].joint_name == "Right_Ankle_Roll").unwrap();
    assert_eq!(
        (m.actuators[ankle].kp, m.actuators[ankle].damping, m.actuators[ankle].torque_limit),
        (30.0, 1.0, 15.0)
    );
    let home = m.keyframe("home").unwrap();
    assert_eq!(home.q[2], 0.665);
    assert_eq!(home.q[7 + 4], -0.25);
}

#[test]
fn t1_23dof_and_g1_29dof_load_with_their_published_sizes() {
    let t1 = RobotModel::load("t1-23dof").unwrap();
    assert_eq!((t1.nq, t1.nv, t1.nu()), (30, 29, 23));
    assert!((t1.total_mass() - 31.614).abs() < 1e-3);
    assert_eq!(t1.bodies[t1.actuated[0]].joint_name, "AAHead_yaw");
    let g1 = RobotModel::load("g1_29dof").unwrap();
    assert_eq!((g1.nq, g1.nv, g1.nu()), (36, 35, 29));
    assert!((g1.total_mass() - 33.341).abs() < 1e-3, "G1 mass {}", g1.total_mass());
    assert_eq!(g1.contacts.len(), 8);
    // The imu / camera links have no <inertial>: kept as massless frames of the torso.
    let torso = g1.body_index("torso_link").unwrap();
    for l in ["imu_in_torso", "d435_link", "mid360_link"] {
        assert!(g1.bodies[torso].massless_links.iter().any(|x| x == l), "{l}");
    }
    assert!(g1.frame("imu").is_some() && g1.keyframe("knees_bent").unwrap().q[2] == 0.755);
}

#[test]
fn fixed_merge_combines_inertia_exactly() {
    // double_pendulum.urdf welds a 0.1 kg tip at 0.6 m below the elbow onto link 2.
    let m = model_from_urdf_file(&fixture("double_pendulum.urdf")).unwrap();
    assert!(!m.floating());
    assert_eq!((m.nq, m.nv), (2, 2));
    let link2 = &m.bodies[1];
    assert_eq!(link2.joint, JointKind::Continuous);
    assert!((link2.inertia.mass - 0.8).abs() < 1e-15);
    let com_z: f64 = (0.7 * -0.3 + 0.1 * -0.6) / 0.8;
    assert!((link2.inertia.com.z - com_z).abs() < 1e-15);
    // Iyy about the combined COM: parts' own Iyy plus m d² terms.
    let iyy = 0.02 + 0.001 + 0.7 * (-0.3 - com_z).powi(2) + 0.1 * (-0.6 - com_z).powi(2);
    assert!((link2.inertia.inertia_com.y_axis.y - iyy).abs() < 1e-14);
}

fn load_err(name: &str) -> String {
    let p = fixture(name);
    let r =
        if name.ends_with(".toml") { RobotModel::load_sidecar_file(&p) } else { model_from_urdf_file(&p) };
    match r {
        Ok(_) => panic!("{name} loaded but must fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_inputs_name_the_file_and_element() {
    let e = load_err("no_such_robot.urdf");
    assert!(e.contains("no_such_robot.urdf") && e.contains("cannot read"), "{e}");
    let e = load_err("unknown_parent.urdf");
    assert!(e.contains("unknown_parent.urdf") && e.contains("`hip`") && e.contains("`pelvis`"), "{e}");
    let e = load_err("cycle.urdf");
    assert!(e.contains("cycle.urdf") && e.contains("cycle"), "{e}");
    let e = load_err("zero_axis.urdf");
    assert!(e.contains("zero_axis.urdf") && e.contains("`knee`") && e.contains("zero axis"), "{e}");
    let e = load_err("bad_inertia.urdf");
    assert!(
        e.contains("bad_inertia.urdf") && e.contains("`shin`") && e.contains("not positive definite"),
        "{e}"
    );
    let e = load_err("unknown_joint.toml");
    assert!(
        e.contains("unknown_joint.toml") && e.contains("`elbow`") && e.contains("actuated_joints"),
        "{e}"
    );
    let e = load_err("missing_urdf.toml");
    assert!(e.contains("does_not_exist.urdf") && e.contains("cannot read"), "{e}");
    match RobotModel::load("t1_99dof") {
        Err(ModelError::UnknownRobot(name, list)) => assert!(name == "t1_99dof" && list.contains("t1_12dof")),
        other => panic!("{other:?}"),
    }
}
