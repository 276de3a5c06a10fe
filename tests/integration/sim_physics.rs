//! Physical behaviour of the GPU simulator against closed forms and invariants.

use glam::DVec3;
use lift::robot::RobotModel;
use lift::robot::dynamics::{centroidal_momentum, forward_kinematics};
use lift::sim::{SimConfig, Simulator, Terrain};

use crate::sim_reference::t1_stand_model;
use crate::support::{Rng, fixture};

fn f64s(x: &[f32]) -> Vec<f64> {
    x.iter().map(|v| *v as f64).collect()
}

fn box_model() -> RobotModel {
    RobotModel::load_sidecar_file(&fixture("box.toml")).unwrap()
}

/// x-velocity of a box sliding on the plane after `t` seconds, starting at `v0` (m/s).
fn slide(ctx: &lift::gpu::GpuContext, mu: f64, gravity: [f64; 3], v0: f64, t: f64) -> Vec<(f64, f64, f64)> {
    let model = box_model();
    let config = SimConfig { friction: mu, gravity, ..SimConfig::default() };
    let sim = Simulator::new(ctx, model.clone(), config.clone(), Terrain::default(), 1).unwrap();
    let mut q = model.keyframe("rest").unwrap().q.clone();
    q[2] = 0.0998; // resting on its corners (the soft contact sinks ~0.2 mm)
    let mut v = vec![0.0; 6];
    v[0] = v0;
    sim.state.write_all(ctx, &[q], &[v]).unwrap();
    let mut out = Vec::new();
    let steps = (t / config.ctrl_dt()).round() as usize;
    for s in 1..=steps {
        sim.step(ctx, 1);
        let (q, v) = sim.state.read_all(ctx).unwrap();
        out.push((s as f64 * config.ctrl_dt(), v[0][0] as f64, q[0][0] as f64));
    }
    out
}

#[test]
fn sliding_box_decelerates_at_mu_g() {
    let Some(ctx) = crate::gpu!() else { return };
    let (mu, g) = (0.5, 9.81);
    let trace = slide(ctx, mu, [0.0, 0.0, -g], 2.0, 0.3);
    // Fit the deceleration between 0.1 s and 0.3 s (after the contact has settled).
    let (t1, v1, _) = trace[4];
    let (t2, v2, _) = trace[14];
    let decel = (v1 - v2) / (t2 - t1);
    println!("box: v({t1:.2}) = {v1:.4}, v({t2:.2}) = {v2:.4}, deceleration {decel:.4} vs μg {:.4}", mu * g);
    assert!((decel - mu * g).abs() < 0.05 * mu * g, "deceleration {decel} vs {}", mu * g);
}

#[test]
fn box_on_a_slope_sticks_below_the_friction_angle_and_slides_above() {
    let Some(ctx) = crate::gpu!() else { return };
    let (mu, g) = (0.5f64, 9.81);
    // A slope is modelled by tilting gravity about y by the slope angle: the plane's frame.
    for (deg, should_slide) in [(20.0f64, false), (35.0, true)] {
        let th = deg.to_radians();
        let gravity = [g * th.sin(), 0.0, -g * th.cos()];
        let trace = slide(ctx, mu, gravity, 0.0, 1.0);
        let (_, v_end, x_end) = *trace.last().unwrap();
        let (_, _, x_half) = trace[24];
        let creep = (x_end - x_half) / 0.5;
        println!("slope {deg}°: v_end {v_end:.5} m/s, creep over the last 0.5 s {creep:.5} m/s");
        if should_slide {
            let expect = g * (th.sin() - mu * th.cos());
            let (t1, v1, _) = trace[9];
            let (t2, v2, _) = trace[49];
            let acc = (v2 - v1) / (t2 - t1);
            assert!((acc - expect).abs() < 0.05 * expect, "slides at {acc} m/s², expected {expect}");
        } else {
            assert!(creep.abs() < 1e-3, "creeps at {creep} m/s below the friction angle");
        }
    }
}

#[test]
fn zero_gravity_floating_robot_conserves_momentum() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = RobotModel::load("t1_12dof").unwrap();
    let config = SimConfig { gravity: [0.0; 3], ..SimConfig::default() };
    let sim = Simulator::new(ctx, model.clone(), config, Terrain::default(), 1).unwrap();
    let mut rng = Rng::new(31);
    let mut q = model.keyframe("home").unwrap().q.clone();
    q[2] = 5.0;
    let v: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-1.0, 1.0)).collect();
    sim.state.write_all(ctx, &[q.clone()], &[v.clone()]).unwrap();
    let targets: Vec<Vec<f64>> =
        vec![model.actuated_q_indices().iter().map(|&i| q[i] + rng.uniform(-0.3, 0.3)).collect()];
    sim.state.write_ctrl(ctx, &targets).unwrap();
    let m0 = centroidal_momentum(&model, &q, &v);
    sim.step(ctx, 50); // 1 s of internal PD, damping, friction-loss and limit forces
    let (gq, gv) = sim.state.read_all(ctx).unwrap();
    let m1 = centroidal_momentum(&model, &f64s(&gq[0]), &f64s(&gv[0]));
    // The same rollout in f64: what is left is the time discretisation, not f32 rounding.
    let mut r = lift::sim::ReferenceSim::new(&model, &sim.config, &Terrain::default(), &sim.nominal_params());
    r.q = q.clone();
    r.v = v.clone();
    r.ctrl = targets[0].clone();
    for _ in 0..50 {
        r.step();
    }
    let mr = centroidal_momentum(&model, &r.q, &r.v);
    let dp = (m1.linear - m0.linear).length();
    let dl = (m1.angular - m0.angular).length();
    println!(
        "momentum drift over 1 s: linear {dp:.2e} of {:.3} kg·m/s (f64 reference {:.2e}), angular {dl:.2e} of {:.3} kg·m²/s (reference {:.2e})",
        m0.linear.length(),
        (mr.linear - m0.linear).length(),
        m0.angular.length(),
        (mr.angular - m0.angular).length()
    );
    // Stated bounds: semi-implicit Euler at sim_dt = 2 ms over 1 s of flailing drifts by less than
    // 0.2 % (linear) and 0.5 % (angular); the f32 kernel agrees with the f64 run to 1e-3.
    assert!(dp < 2e-3 * m0.linear.length(), "linear momentum drift {dp}");
    assert!(dl < 5e-3 * m0.angular.length(), "angular momentum drift {dl}");
    assert!((m1.linear - mr.linear).length() < 1e-3 && (m1.angular - mr.angular).length() < 1e-3);
}

#[test]
fn t1_stands_for_ten_seconds_after_a_drop() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = t1_stand_model();
    let sim = Simulator::new(ctx, model.clone(), SimConfig::default(), Terrain::default(), 1).unwrap();
    let mut q = model.keyframe("feet_flat").unwrap().q.clone();
    q[2] = 0.72;
    sim.reset_all_to(ctx, &q).unwrap();
    let mut heights = Vec::new();
    let mut last = (vec![], vec![]);
    for s in 0..500 {
        sim.step(ctx, 1);
        let (gq, gv) = sim.state.read_all(ctx).unwrap();
        if s >= 100 {
            heights.push(gq[0][2] as f64);
        }
        last = (gq[0].clone(), gv[0].clone());
    }
    let status = sim.state.read_outputs(ctx).unwrap()[0].status;
    assert_eq!(status, 0.0, "env flagged");
    let (hmin, hmax) = heights.iter().fold((f64::MAX, f64::MIN), |(a, b), h| (a.min(*h), b.max(*h)));
    let qf = f64s(&last.0);
    let kin = forward_kinematics(&model, &qf, None);
    let pen = model
        .contacts
        .iter()
        .zip(kin.contact_positions(&model))
        .map(|(c, p)| -(p.z - c.radius))
        .fold(f64::MIN, f64::max);
    let drift = (qf[0].powi(2) + qf[1].powi(2)).sqrt();
    println!(
        "stand: base height in [{hmin:.4}, {hmax:.4}] after landing, penetration {:.2} mm, drift {:.2} mm",
        pen * 1e3,
        drift * 1e3
    );
    assert!(hmin > 0.6, "fell: min height {hmin}");
    assert!(hmax - hmin < 0.01, "base height varies by {} m", hmax - hmin);
    assert!(pen < 2e-3, "steady-state penetration {pen} m");
    assert!(drift < 0.01, "horizontal drift {drift} m");
}

#[test]
fn robot_dropped_on_rough_terrain_rests_on_the_surface() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = t1_stand_model();
    let terrain = Terrain::rough(61, 0.05, 0.08, 7);
    let sim = Simulator::new(ctx, model.clone(), SimConfig::default(), terrain.clone(), 4).unwrap();
    let mut rng = Rng::new(41);
    let mut qs = Vec::new();
    for _ in 0..4 {
        let mut q = model.keyframe("feet_flat").unwrap().q.clone();
        q[0] = rng.uniform(-0.5, 0.5);
        q[1] = rng.uniform(-0.5, 0.5);
        q[2] = 0.95;
        qs.push(q);
    }
    sim.state.write_all(ctx, &qs, &vec![vec![0.0; model.nv]; 4]).unwrap();
    let targets: Vec<f64> = model.actuated_q_indices().iter().map(|&i| qs[0][i]).collect();
    sim.state.write_ctrl(ctx, &vec![targets; 4]).unwrap();
    sim.step(ctx, 100);
    let (gq, gv) = sim.state.read_all(ctx).unwrap();
    for e in 0..4 {
        let q = f64s(&gq[e]);
        let kin = forward_kinematics(&model, &q, None);
        let mut deepest = f64::MIN;
        for (c, p) in model.contacts.iter().zip(kin.contact_positions(&model)) {
            let (h, n) = terrain.height_normal(p.x, p.y);
            deepest = deepest.max(-((p.z - h) * n.z - c.radius));
        }
        let speed = gv[e].iter().fold(0.0f32, |a, x| a.max(x.abs()));
        let (h, _) = terrain.height_normal(q[0], q[1]);
        println!(
            "rough env {e}: deepest contact {:.2} mm, base {:.3} m over the ground, max |v| {speed:.3}",
            deepest * 1e3,
            q[2] - h
        );
        assert!(deepest < 5e-3, "env {e}: a contact point is {deepest} m under the surface");
        assert!(q[2] - h > 0.2, "env {e}: base at {} m over the ground", q[2] - h);
    }
}

#[test]
fn same_inputs_give_bitwise_identical_results() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = RobotModel::load("t1_12dof").unwrap();
    let run = || {
        let sim = Simulator::new(ctx, model.clone(), SimConfig::default(), Terrain::default(), 8).unwrap();
        let q = model.keyframe("home").unwrap().q.clone();
        sim.reset_all_to(ctx, &q).unwrap();
        let mut rng = Rng::new(5);
        for _ in 0..20 {
            let t: Vec<Vec<f64>> = (0..8)
                .map(|_| model.actuated_q_indices().iter().map(|&i| q[i] + rng.uniform(-0.5, 0.5)).collect())
                .collect();
            sim.state.write_ctrl(ctx, &t).unwrap();
            sim.step(ctx, 1);
        }
        sim.state.state.read(ctx).unwrap()
    };
    let (a, b) = (run(), run());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "runs differ");
    let _ = DVec3::ZERO;
}

#[test]
fn a_million_random_action_steps_keep_every_value_finite() {
    let Some(ctx) = crate::gpu!() else { return };
    let model = RobotModel::load("t1_12dof").unwrap();
    let n = 1024;
    let steps = 1_000_000usize.div_ceil(n); // 977 control steps of 1024 envs
    let sim = Simulator::new(ctx, model.clone(), SimConfig::default(), Terrain::default(), n).unwrap();
    let home = model.keyframe("home").unwrap().q.clone();
    sim.reset_all_to(ctx, &home).unwrap();
    let qi = model.actuated_q_indices();
    let mut rng = Rng::new(77);
    let t = std::time::Instant::now();
    for _ in 0..steps {
        let targets: Vec<Vec<f64>> =
            (0..n).map(|_| qi.iter().map(|&i| home[i] + rng.uniform(-1.0, 1.0)).collect()).collect();
        sim.state.write_ctrl(ctx, &targets).unwrap();
        sim.step(ctx, 1);
    }
    let (q, v) = sim.state.read_all(ctx).unwrap();
    let outs = sim.state.read_outputs(ctx).unwrap();
    let flagged = outs.iter().filter(|o| o.status != 0.0).count();
    let finite = q.iter().chain(&v).flatten().all(|x| x.is_finite())
        && outs.iter().all(|o| {
            o.qacc.iter().chain(&o.actuator_force).all(|x| x.is_finite())
                && o.contact_force.iter().flatten().all(|x| x.is_finite())
        });
    println!(
        "{} env-steps with random actions in {:.1} s: {flagged} of {n} envs flagged (frozen at their last finite state)",
        steps * n,
        t.elapsed().as_secs_f64()
    );
    assert!(finite, "a non-finite value escaped into the state or outputs");
}
