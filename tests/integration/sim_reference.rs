//! The GPU simulator (f32) against the CPU f64 reference stepper, same algorithm.

use lift::robot::RobotModel;
use lift::sim::{ReferenceSim, SimConfig, Simulator, Terrain};

use crate::support::Rng;

/// T1-12 with the stand gains of the simulator's acceptance test: kp 200 on every leg joint,
/// kd 5 (hips, knees) / 1 (ankles) inside the torque clamp, no extra passive damping.
pub fn t1_stand_model() -> RobotModel {
    let mut m = RobotModel::load("t1_12dof").unwrap();
    for (k, a) in m.actuators.iter_mut().enumerate() {
        a.kp = 200.0;
        a.kd = if k % 6 >= 4 { 1.0 } else { 5.0 };
        a.damping = 0.0;
    }
    m
}

fn rel_err(a: &[f32], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (*x as f64 - y).abs() / (1.0 + y.abs())).fold(0.0, f64::max)
}

/// Free motion (no contacts) of `model` on the GPU against the reference over 100 substeps:
/// random joint angles and velocities; envs 0 and 1 track targets near their joint angles, envs
/// 2 and 3 are driven 0.5 past a joint limit so that limit rows are active. Returns the largest
/// limit violation the reference saw (> 0 shows the limit rows were exercised).
fn free_motion_vs_reference(model: &RobotModel, seed: u64) -> f64 {
    let ctx = crate::support::ctx().expect("adapter");
    let config = SimConfig::default();
    let n = 4;
    let sim = Simulator::new(ctx, model.clone(), config.clone(), Terrain::default(), n).unwrap();
    let mut rng = Rng::new(seed);
    let mut refs = Vec::new();
    let (mut qs, mut vs, mut targets) = (Vec::new(), Vec::new(), Vec::new());
    let q0 = model.keyframes.first().map_or_else(|| model.zero_q(), |k| k.q.clone());
    for e in 0..n {
        let mut q = q0.clone();
        if model.floating() {
            q[2] = 5.0; // far above the ground: no contacts
        }
        let mut t = Vec::new();
        for &b in &model.actuated {
            let body = &model.bodies[b];
            let (lo, hi) = body.limit.unwrap_or((-1.0, 1.0));
            let qi = body.q_index;
            q[qi] = rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo));
            t.push(if e < 2 {
                q[qi] + rng.uniform(-0.3, 0.3)
            } else if rng.uniform(0.0, 1.0) < 0.5 {
                lo - 0.5
            } else {
                hi + 0.5
            });
        }
        let v: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut r = ReferenceSim::new(model, &config, &Terrain::default(), &sim.nominal_params());
        r.q = q.clone();
        r.v = v.clone();
        r.ctrl = t.clone();
        refs.push(r);
        qs.push(q);
        vs.push(v);
        targets.push(t);
    }
    sim.state.write_all(ctx, &qs, &vs).unwrap();
    sim.state.write_ctrl(ctx, &targets).unwrap();
    let mut violation = 0.0f64;
    for _ in 0..10 {
        sim.step(ctx, 1);
        for r in &mut refs {
            r.step();
            for &b in &model.actuated {
                let body = &model.bodies[b];
                if let Some((lo, hi)) = body.limit {
                    let x = r.q[body.q_index];
                    violation = violation.max(lo - x).max(x - hi);
                }
            }
        }
    }
    let (gq, gv) = sim.state.read_all(ctx).unwrap();
    for e in 0..n {
        assert!(!refs[e].failed, "{}: reference env {e} failed", model.name);
        let eq = rel_err(&gq[e], &refs[e].q);
        let ev = rel_err(&gv[e], &refs[e].v);
        println!("{} env {e}: max rel err q {eq:.2e} v {ev:.2e}", model.name);
        assert!(eq < 1e-4 && ev < 1e-4, "{} env {e}: q err {eq:.2e}, v err {ev:.2e}", model.name);
    }
    violation
}

#[test]
fn free_motion_matches_reference_over_100_substeps() {
    if crate::gpu!().is_none() {
        return;
    }
    for (name, seed) in [("t1_12dof", 21), ("t1_23dof", 22), ("g1_29dof", 23)] {
        let model = RobotModel::load(name).unwrap();
        let violation = free_motion_vs_reference(&model, seed);
        println!("{name}: largest joint-limit violation {violation:.3e} rad");
        assert!(violation > 0.0, "{name}: no joint limit was reached, the limit rows went untested");
    }
}

#[test]
fn fixed_base_prismatic_and_revolute_limits_match_reference() {
    if crate::gpu!().is_none() {
        return;
    }
    let model = RobotModel::load_sidecar_file(&crate::support::fixture("cartpole.toml")).unwrap();
    let violation = free_motion_vs_reference(&model, 24);
    println!("cartpole: largest joint-limit violation {violation:.3e}");
    assert!(violation > 0.0, "no joint limit was reached");
}

#[test]
fn standing_and_drop_match_reference_within_a_millimetre() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = t1_stand_model();
    let config = SimConfig::default();
    let mut q_stand = model.keyframe("feet_flat").unwrap().q.clone();
    q_stand[2] = 0.6659 + 0.001; // feet just above the ground (lift model inspect: 0.6659 m)
    let mut q_drop = q_stand.clone();
    q_drop[2] += 0.1;
    let sim = Simulator::new(ctx, model.clone(), config.clone(), Terrain::default(), 2).unwrap();
    let qs = vec![q_stand.clone(), q_drop.clone()];
    sim.state.write_all(ctx, &qs, &vec![vec![0.0; model.nv]; 2]).unwrap();
    let targets: Vec<f64> = model.actuated_q_indices().iter().map(|&i| q_stand[i]).collect();
    sim.state.write_ctrl(ctx, &vec![targets.clone(); 2]).unwrap();
    let mut refs: Vec<ReferenceSim> = qs
        .iter()
        .map(|q| {
            let mut r = ReferenceSim::new(&model, &config, &Terrain::default(), &sim.nominal_params());
            r.q = q.clone();
            r.ctrl = targets.clone();
            r
        })
        .collect();
    let mut worst = [0.0f64; 2];
    for _ in 0..50 {
        sim.step(ctx, 1);
        let (gq, _) = sim.state.read_all(ctx).unwrap();
        for (e, r) in refs.iter_mut().enumerate() {
            r.step();
            let d = (0..3).map(|k| (gq[e][k] as f64 - r.q[k]).abs()).fold(0.0, f64::max);
            worst[e] = worst[e].max(d);
        }
    }
    println!("max base-position difference over 1 s: stand {:.2e} m, drop {:.2e} m", worst[0], worst[1]);
    assert!(worst[0] < 1e-3 && worst[1] < 1e-3, "{worst:?}");
    assert!(refs.iter().all(|r| !r.failed));
}

#[test]
fn larger_robots_dropped_on_the_ground_match_reference() {
    let Some(ctx) = crate::gpu!() else { return };
    for (name, key) in [("t1_23dof", "home"), ("g1_29dof", "knees_bent")] {
        let model = RobotModel::load(name).unwrap();
        let config = SimConfig::default();
        let mut q = model.keyframe(key).unwrap().q.clone();
        // Lowest contact point 0.1 m above the plane.
        let kin = lift::robot::dynamics::forward_kinematics(&model, &q, None);
        let low = model
            .contacts
            .iter()
            .map(|c| kin.point_position(c.body, glam::DVec3::from_array(c.pos)).z - c.radius)
            .fold(f64::INFINITY, f64::min);
        q[2] += 0.1 - low;
        let sim = Simulator::new(ctx, model.clone(), config.clone(), Terrain::default(), 1).unwrap();
        sim.state.write_all(ctx, &[q.clone()], &[vec![0.0; model.nv]]).unwrap();
        let targets: Vec<f64> = model.actuated_q_indices().iter().map(|&i| q[i]).collect();
        sim.state.write_ctrl(ctx, &[targets.clone()]).unwrap();
        let mut r = ReferenceSim::new(&model, &config, &Terrain::default(), &sim.nominal_params());
        r.q = q.clone();
        r.ctrl = targets;
        let mut worst = 0.0f64;
        let mut landed = false;
        for _ in 0..50 {
            sim.step(ctx, 1);
            r.step();
            let (gq, _) = sim.state.read_all(ctx).unwrap();
            worst = (0..3).map(|k| (gq[0][k] as f64 - r.q[k]).abs()).fold(worst, f64::max);
            landed |= r.contact_force.iter().any(|f| f.z > 0.0);
        }
        println!("{name}: max base-position difference over 1 s {worst:.2e} m");
        assert!(landed, "{name}: never touched the ground");
        assert!(!r.failed);
        assert!(worst < 1e-3, "{name}: {worst:.2e} m");
    }
}
