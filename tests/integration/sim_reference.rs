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

#[test]
fn free_motion_matches_reference_over_100_substeps() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = RobotModel::load("t1_12dof").unwrap();
    let config = SimConfig::default();
    let n = 4;
    let sim = Simulator::new(ctx, model.clone(), config.clone(), Terrain::default(), n).unwrap();
    let mut rng = Rng::new(21);
    let mut refs = Vec::new();
    let (mut qs, mut vs, mut targets) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        let mut q = model.keyframe("home").unwrap().q.clone();
        q[2] = 5.0; // far above the ground: no contacts
        let v: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let t: Vec<f64> = model.actuated_q_indices().iter().map(|&i| q[i] + rng.uniform(-0.3, 0.3)).collect();
        let mut r = ReferenceSim::new(&model, &config, &Terrain::default(), &sim.nominal_params());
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
    sim.step(ctx, 10);
    for r in &mut refs {
        for _ in 0..10 {
            r.step();
        }
    }
    let (gq, gv) = sim.state.read_all(ctx).unwrap();
    for e in 0..n {
        let eq = rel_err(&gq[e], &refs[e].q);
        let ev = rel_err(&gv[e], &refs[e].v);
        println!("env {e}: max rel err q {eq:.2e} v {ev:.2e}");
        assert!(eq < 1e-4 && ev < 1e-4, "env {e}: q err {eq:.2e}, v err {ev:.2e}");
    }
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
