//! `lift model inspect` and `lift model dynamics`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Subcommand;
use serde::Serialize;

use lift::robot::dynamics::forward_kinematics;
use lift::robot::{RobotModel, Shape};

#[derive(Subcommand, Debug)]
pub enum ModelCommand {
    /// Bodies, joints, masses, contact points and keyframe heights of a robot.
    Inspect {
        /// Built-in robot name (t1_12dof, t1_23dof, g1_29dof) or a sidecar .toml path.
        robot: String,
        #[arg(long)]
        json: bool,
    },
    /// Evaluate M, C+G, forward dynamics and kinematics at the states in a JSON file.
    Dynamics {
        robot: String,
        /// JSON array of {"q": [...nq], "v": [...nv], "tau": [...nv] (optional)}.
        #[arg(long)]
        states: PathBuf,
    },
}

pub fn run(cmd: ModelCommand) -> Result<()> {
    match cmd {
        ModelCommand::Inspect { robot, json } => inspect(&robot, json),
        ModelCommand::Dynamics { robot, states } => dynamics(&robot, &states),
    }
}

#[derive(Serialize)]
struct BodyInfo {
    index: usize,
    name: String,
    parent: Option<String>,
    joint: String,
    joint_type: lift::robot::JointKind,
    limit: Option<(f64, f64)>,
    axis: [f64; 3],
    mass: f64,
    com: [f64; 3],
    merged_links: Vec<String>,
    massless_links: Vec<String>,
    collisions: Vec<Shape>,
}

#[derive(Serialize)]
struct KeyframeInfo {
    name: String,
    base_height: Option<f64>,
    /// Base height above the lowest contact surface point (contact z minus radius).
    base_height_over_lowest_contact: Option<f64>,
}

#[derive(Serialize)]
struct Inspect {
    name: String,
    source: String,
    total_mass: f64,
    nq: usize,
    nv: usize,
    nu: usize,
    floating_base: bool,
    bodies: Vec<BodyInfo>,
    actuators: Vec<(String, lift::robot::Actuator)>,
    contacts: Vec<lift::robot::ContactPoint>,
    keyframes: Vec<KeyframeInfo>,
}

fn inspect(robot: &str, json: bool) -> Result<()> {
    let model = RobotModel::load(robot)?;
    let bodies = model
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| BodyInfo {
            index: i,
            name: b.name.clone(),
            parent: b.parent.map(|p| model.bodies[p].name.clone()),
            joint: b.joint_name.clone(),
            joint_type: b.joint,
            limit: b.limit,
            axis: b.axis.to_array(),
            mass: b.inertia.mass,
            com: b.inertia.com.to_array(),
            merged_links: b.links.iter().skip(1).cloned().collect(),
            massless_links: b.massless_links.clone(),
            collisions: b.collisions.iter().map(|c| c.shape.clone()).collect(),
        })
        .collect();
    let keyframes = model
        .keyframes
        .iter()
        .map(|k| {
            let kin = forward_kinematics(&model, &k.q, None);
            let lowest = model
                .contacts
                .iter()
                .zip(kin.contact_positions(&model))
                .map(|(c, p)| p.z - c.radius)
                .fold(f64::INFINITY, f64::min);
            let base = model.floating().then(|| k.q[2]);
            KeyframeInfo {
                name: k.name.clone(),
                base_height: base,
                base_height_over_lowest_contact: (lowest.is_finite())
                    .then(|| kin.world_from_body[0].trans.z - lowest),
            }
        })
        .collect();
    let out = Inspect {
        name: model.name.clone(),
        source: model.source.clone(),
        total_mass: model.total_mass(),
        nq: model.nq,
        nv: model.nv,
        nu: model.nu(),
        floating_base: model.floating(),
        bodies,
        actuators: model
            .actuated
            .iter()
            .zip(&model.actuators)
            .map(|(&b, a)| (model.bodies[b].joint_name.clone(), a.clone()))
            .collect(),
        contacts: model.contacts.clone(),
        keyframes,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("{} ({})", out.name, out.source);
    println!(
        "total mass {:.4} kg, nq {}, nv {}, actuated {}, {} base",
        out.total_mass,
        out.nq,
        out.nv,
        out.nu,
        if out.floating_base { "floating" } else { "fixed" }
    );
    println!("bodies:");
    for b in &out.bodies {
        let lim = b.limit.map(|(l, h)| format!(" [{l:.3}, {h:.3}]")).unwrap_or_default();
        println!(
            "  {:2} {:<22} parent {:<18} joint {:<22} {:?}{} mass {:.4}",
            b.index,
            b.name,
            b.parent.as_deref().unwrap_or("world"),
            b.joint,
            b.joint_type,
            lim,
            b.mass
        );
        if !b.merged_links.is_empty() {
            println!("       merged: {}", b.merged_links.join(", "));
        }
        if !b.massless_links.is_empty() {
            println!("       no <inertial> (massless): {}", b.massless_links.join(", "));
        }
    }
    println!("actuators (action order):");
    for (name, a) in &out.actuators {
        println!(
            "  {:<26} kp {:>6.1} kd {:>4.1} damping {:>4.1} armature {:.4} frictionloss {:.2} torque ±{:.1} vel {:.1}",
            name, a.kp, a.kd, a.damping, a.armature, a.frictionloss, a.torque_limit, a.velocity_limit
        );
    }
    println!("contact points: {}", out.contacts.len());
    for c in &out.contacts {
        println!(
            "  {:<14} body {:<22} pos ({:+.4}, {:+.4}, {:+.4}) r {:.3}",
            c.name, model.bodies[c.body].name, c.pos[0], c.pos[1], c.pos[2], c.radius
        );
    }
    println!("keyframes:");
    for k in &out.keyframes {
        println!(
            "  {:<12} base z {} ; over lowest contact {}",
            k.name,
            k.base_height.map(|z| format!("{z:.4}")).unwrap_or("-".into()),
            k.base_height_over_lowest_contact.map(|z| format!("{z:.4} m")).unwrap_or("-".into())
        );
    }
    Ok(())
}

fn dynamics(robot: &str, states: &PathBuf) -> Result<()> {
    let model = RobotModel::load(robot)?;
    let out = lift::robot::states::evaluate_file(&model, states).map_err(anyhow::Error::msg)?;
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
