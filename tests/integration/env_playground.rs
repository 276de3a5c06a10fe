//! The Playground T1Joystick (23-DoF) and G1Joystick (29-DoF) task kernels against the CPU
//! oracle (`envs::reference`) on crafted states, flat and rough; closed forms of the new terms
//! (first-contact air time, vertical contact force, swing-height target), the sensor pairs
//! (hand-thigh collision, crossed feet ending a G1 episode), randomization ranges and
//! determinism.

use std::f64::consts::PI;

use glam::DVec3;
use lift::envs::joystick::{T_AIR, T_CMD, T_FREQ, T_LAST_ACT, T_PHASE, T_STEP, t_last_contact, t_swing_peak};
use lift::envs::reference::{TaskInput, evaluate, foot_height_target, segment_distance};
use lift::envs::{PLAYGROUND_TERMS, TaskConfig, VecEnv};
use lift::robot::RobotModel;
use lift::robot::dynamics::forward_kinematics;
use lift::sim::Terrain;

use crate::env_tasks::{CTRL_DT, close, compare, observe, quat_rpy, quiet};
use crate::support::Rng;

fn term(name: &str) -> usize {
    PLAYGROUND_TERMS.iter().position(|t| *t == name).unwrap()
}

/// Base height that puts the lowest contact point `clearance` above the terrain under it.
fn place(model: &RobotModel, terrain: &Terrain, q: &mut [f64], clearance: f64) {
    let kin = forward_kinematics(model, q, None);
    let depth = model
        .contacts
        .iter()
        .map(|c| {
            let p = kin.point_position(c.body, DVec3::from_array(c.pos));
            let (h, n) = terrain.height_normal(p.x, p.y);
            (p.z - h) * n.z - c.radius
        })
        .fold(f64::INFINITY, f64::min);
    q[2] += clearance - depth;
}

/// A state of the kind the task sees: joints near or far from the default pose, half the envs
/// with a foot on the ground, commands zero / tiny / random, every task-state slot random.
fn random_input(
    model: &RobotModel,
    config: &TaskConfig,
    terrain: &Terrain,
    rng: &mut Rng,
    e: usize,
) -> TaskInput {
    let mut q = model.keyframe(&config.keyframe).unwrap().q.clone();
    q[0] = rng.uniform(-1.0, 1.0);
    q[1] = rng.uniform(-1.0, 1.0);
    q[3..7].copy_from_slice(&quat_rpy(
        rng.uniform(-0.2, 0.2),
        rng.uniform(-0.2, 0.2),
        rng.uniform(-3.0, 3.0),
    ));
    let spread = if e % 3 == 0 { 1.0 } else { 0.15 };
    for &b in &model.actuated {
        let body = &model.bodies[b];
        let (lo, hi) = body.limit.unwrap();
        let x = q[body.q_index] + spread * rng.uniform(lo, hi);
        q[body.q_index] = x.clamp(lo - 0.05, hi + 0.05);
    }
    place(model, terrain, &mut q, if e % 2 == 0 { -0.002 } else { 0.05 });
    let nu = model.nu();
    let mut v: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
    for x in &mut v[..6] {
        *x *= 0.3;
    }
    let r = config.command_range;
    let command = match e % 5 {
        0 => [0.0; 3],
        1 => [0.03, -0.02, 0.04],
        _ => [rng.uniform(-r[0], r[0]), rng.uniform(-r[1], r[1]), rng.uniform(-r[2], r[2])],
    };
    TaskInput {
        q,
        v,
        qacc: (0..model.nv).map(|_| rng.uniform(-5.0, 5.0)).collect(),
        tau: (0..nu).map(|_| rng.uniform(-20.0, 20.0)).collect(),
        failed: false,
        command,
        frequency: rng.uniform(1.25, 1.75),
        phase: [rng.uniform(-3.1, 3.1), rng.uniform(-3.1, 3.1)],
        air_time: if e % 4 == 0 { [0.0, 0.0] } else { [rng.uniform(0.0, 0.6), rng.uniform(0.0, 0.6)] },
        last_action: (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect(),
        action: (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect(),
        step: rng.uniform(0.0, 900.0) as u32,
        last_contact: [
            (rng.uniform(0.0, 1.0) > 0.5) as u8 as f64,
            (rng.uniform(0.0, 1.0) > 0.5) as u8 as f64,
        ],
        swing_peak: [rng.uniform(0.0, 0.3), rng.uniform(0.0, 0.3)],
        contact_force: model
            .contacts
            .iter()
            .map(|_| [rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0), rng.uniform(0.0, 300.0)])
            .collect(),
    }
}

/// Every observation component, reward term, reward, done flag and the carried task state of a
/// Playground task against the oracle; returns how often each term was non-zero.
fn check_against_reference(name: &str, seed: u64) -> Vec<usize> {
    let ctx = crate::support::ctx().expect("adapter");
    let config = quiet(name);
    let n = 30;
    let mut env = VecEnv::new(ctx, config.clone(), n).unwrap();
    let model = env.sim.model.clone();
    let lift::envs::Dims { obs: a, privileged: p, .. } = config.dims();
    assert_eq!((env.obs_dim, env.priv_dim), (a, p));
    env.reset(ctx, 3).unwrap();
    let terrain = env.sim.terrain.clone();
    let mut rng = Rng::new(seed);
    let inputs: Vec<TaskInput> =
        (0..n).map(|e| random_input(&model, &config, &terrain, &mut rng, e)).collect();
    let out = observe(ctx, &env, &inputs);
    let task = env.read_task_state(ctx).unwrap();
    let nu = model.nu();
    let pg = config.playground.as_ref().unwrap();
    let mut nonzero = vec![0usize; PLAYGROUND_TERMS.len()];
    for (e, (s, g)) in inputs.iter().zip(&out).enumerate() {
        let r = evaluate(&config, &model, &terrain, CTRL_DT, s);
        assert_eq!(r.obs.len(), a);
        assert_eq!(r.privileged.len(), p);
        compare("obs", e, &g.next_obs, &r.obs, 2e-4, None);
        compare("privileged", e, &g.next_privileged, &r.privileged, 2e-4, None);
        compare("terms", e, &g.terms, &r.terms, 2e-4, Some(&PLAYGROUND_TERMS));
        assert!(close(g.reward, r.reward, 2e-4), "env {e} reward: gpu {} vs cpu {}", g.reward, r.reward);
        assert_eq!((g.terminated, g.truncated), (r.terminated, r.truncated), "env {e} done flags");
        for (k, t) in r.terms.iter().enumerate() {
            nonzero[k] += (*t != 0.0) as usize;
        }
        if r.terminated || r.truncated {
            continue;
        }
        // The task state a continuing episode carries on.
        let t = &task[e];
        assert_eq!(t[T_STEP].to_bits(), s.step + 1, "env {e}: step counter");
        let contact = [r.privileged[p - 10], r.privileged[p - 9]];
        let moving = s.command.iter().map(|c| c * c).sum::<f64>().sqrt() > 0.01;
        let wrap = |x: f64| (x + PI) % (2.0 * PI) - PI;
        for k in 0..2 {
            let want = if pg.freeze_phase_without_command && !moving {
                PI
            } else {
                wrap(s.phase[k] + 2.0 * PI * s.frequency * CTRL_DT)
            };
            assert!(close(t[T_PHASE + k], want, 1e-5), "env {e}: phase {k} {} vs {want}", t[T_PHASE + k]);
            let air = (s.air_time[k] + CTRL_DT) * (1.0 - contact[k]);
            assert!(close(t[T_AIR + k], air, 1e-5), "env {e}: air time {k}");
            assert_eq!(t[t_last_contact(nu) + k] as f64, contact[k], "env {e}: last contact {k}");
            let peak = t[t_swing_peak(nu) + k] as f64;
            if contact[k] > 0.0 {
                assert_eq!(peak, 0.0, "env {e}: a foot on the ground clears its swing peak");
            } else {
                assert!(peak >= s.swing_peak[k] - 1e-6, "env {e}: the swing peak only grows in the air");
            }
        }
        for k in 0..nu {
            assert!(close(t[T_LAST_ACT + k], s.action[k], 1e-6), "env {e}: last action {k}");
        }
    }
    nonzero
}

#[test]
fn t1_joystick_observations_and_reward_terms_match_the_cpu_reference() {
    let nz = check_against_reference("t1-joystick", 21);
    for t in
        ["feet_air_time", "feet_slip", "feet_height", "dof_pos_limits", "joint_deviation_hip", "stand_still"]
    {
        assert!(nz[term(t)] > 0, "no crafted state exercised {t}");
    }
}

#[test]
fn t1_joystick_rough_matches_the_cpu_reference() {
    let nz = check_against_reference("t1-joystick-rough", 22);
    assert!(nz[term("feet_slip")] > 0, "no crafted state had a foot on the rough ground");
}

#[test]
fn g1_joystick_observations_and_reward_terms_match_the_cpu_reference() {
    let nz = check_against_reference("g1-joystick", 23);
    for t in ["feet_air_time", "contact_force", "stand_still", "joint_deviation_hip", "feet_phase"] {
        assert!(nz[term(t)] > 0, "no crafted state exercised {t}");
    }
}

#[test]
fn g1_joystick_rough_matches_the_cpu_reference() {
    let nz = check_against_reference("g1-joystick-rough", 24);
    assert!(nz[term("feet_slip")] > 0, "no crafted state had a foot on the rough ground");
}

/// The robot standing still on the plane in its default pose, facing +x.
fn standing(model: &RobotModel, config: &TaskConfig) -> TaskInput {
    let mut rng = Rng::new(1);
    let mut s = random_input(model, config, &Terrain::default(), &mut rng, 2);
    s.q = model.keyframe(&config.keyframe).unwrap().q.clone();
    place(model, &Terrain::default(), &mut s.q, -0.001);
    s.v = vec![0.0; model.nv];
    s.qacc = vec![0.0; model.nv];
    s.contact_force = vec![[0.0; 3]; model.contacts.len()];
    s.command = [0.5, 0.0, 0.0];
    s.step = 10;
    s
}

#[test]
fn air_time_is_rewarded_at_first_contact_above_its_threshold() {
    let ctx = crate::support::ctx().expect("adapter");
    let config = quiet("t1-joystick");
    let mut env = VecEnv::new(ctx, config.clone(), 3).unwrap();
    env.reset(ctx, 1).unwrap();
    let model = env.sim.model.clone();
    let base = standing(&model, &config);
    let mut inputs = vec![base.clone(), base.clone(), base];
    // Left foot lands after 0.4 s in the air; the right one has stood (air 0, so no first contact).
    inputs[0].air_time = [0.4, 0.0];
    inputs[0].last_contact = [0.0, 1.0];
    // Both land: 0.6 s (capped at 0.5 - 0.2) and 0.3 s.
    inputs[1].air_time = [0.6, 0.3];
    // The same landing without a command earns nothing on the T1.
    inputs[2].air_time = [0.6, 0.3];
    inputs[2].command = [0.0; 3];
    let out = observe(ctx, &env, &inputs);
    let p = env.priv_dim;
    for g in &out {
        assert_eq!((g.next_privileged[p - 10], g.next_privileged[p - 9]), (1.0, 1.0), "both feet down");
    }
    let k = term("feet_air_time");
    let want = [0.4 + CTRL_DT - 0.2, 0.3 + (0.3 + CTRL_DT - 0.2), 0.0];
    for (g, w) in out.iter().zip(want) {
        assert!((g.terms[k] as f64 - w).abs() < 1e-5, "feet_air_time {} vs {w}", g.terms[k]);
    }
    let task = env.read_task_state(ctx).unwrap();
    for t in &task {
        assert_eq!((t[T_AIR], t[T_AIR + 1]), (0.0, 0.0), "air time clears on contact");
    }
}

#[test]
fn hip_deviation_counts_as_upstream_computes_it() {
    // Hip roll/yaw errors 0.1, −0.2, 0.05, 0 (sum 0.35) under three commands. T1: the sum
    // when |c_y| > 0.1, else 0. G1 (upstream's (4, 1) index array broadcast against the
    // 4 weights): 4 × the sum, or 2 × the sum when c_y > 0.1 (roll weights 0); c_y < −0.1 is
    // not lateral there.
    let ctx = crate::support::ctx().expect("adapter");
    for (task, joints, want) in [
        (
            "t1-joystick",
            ["Left_Hip_Roll", "Left_Hip_Yaw", "Right_Hip_Roll", "Right_Hip_Yaw"],
            [0.0, 0.35, 0.35],
        ),
        (
            "g1-joystick",
            ["left_hip_roll_joint", "left_hip_yaw_joint", "right_hip_roll_joint", "right_hip_yaw_joint"],
            [1.4, 0.7, 1.4],
        ),
    ] {
        let config = quiet(task);
        let mut env = VecEnv::new(ctx, config.clone(), 3).unwrap();
        env.reset(ctx, 1).unwrap();
        let model = env.sim.model.clone();
        let base = standing(&model, &config);
        let home = model.keyframe(&config.keyframe).unwrap().q.clone();
        let at = |name: &str| home[model.bodies.iter().find(|b| b.joint_name == name).unwrap().q_index];
        let set: Vec<(&str, f64)> =
            joints.iter().zip([0.1, -0.2, 0.05, 0.0]).map(|(j, d)| (*j, at(j) + d)).collect();
        let mut inputs = vec![base.clone(), base.clone(), base];
        for (s, cy) in inputs.iter_mut().zip([0.0, 0.5, -0.5]) {
            s.q = with_joints(&model, &s.q, &set);
            s.command = [0.3, cy, 0.0];
        }
        let out = observe(ctx, &env, &inputs);
        let k = term("joint_deviation_hip");
        for ((g, s), w) in out.iter().zip(&inputs).zip(want) {
            let cpu = evaluate(&config, &model, &Terrain::default(), CTRL_DT, s).terms[k];
            assert!((cpu - w).abs() < 1e-9, "{task} c_y {}: oracle {cpu} vs {w}", s.command[1]);
            assert!(
                (g.terms[k] as f64 - w).abs() < 1e-5,
                "{task} c_y {}: kernel {} vs {w}",
                s.command[1],
                g.terms[k]
            );
        }
    }
}

#[test]
fn g1_contact_force_penalty_counts_the_vertical_force_above_500_newtons() {
    let ctx = crate::support::ctx().expect("adapter");
    let config = quiet("g1-joystick");
    let mut env = VecEnv::new(ctx, config.clone(), 1).unwrap();
    env.reset(ctx, 1).unwrap();
    let model = env.sim.model.clone();
    let mut s = standing(&model, &config);
    let lf = model.frame("left_foot").unwrap().body;
    s.contact_force = model
        .contacts
        .iter()
        .map(|c| if c.body == lf { [0.0, 0.0, 200.0] } else { [10.0, 0.0, 100.0] })
        .collect();
    let g = &observe(ctx, &env, &[s])[0];
    // 4 × 200 N under the left foot: 300 N above the limit; 4 × 100 N under the right: none.
    // (The knees_bent soles are level to 6 mrad, cos = 0.99998.)
    let k = term("contact_force");
    assert!((g.terms[k] as f64 - 300.0).abs() < 0.1, "contact_force {}", g.terms[k]);
}

#[test]
fn swing_height_target_follows_the_bezier_gait() {
    let h = 0.15;
    for (phi, want) in [(-PI, 0.0), (-PI / 2.0, 0.5 * h), (0.0, h), (PI / 2.0, 0.5 * h), (PI - 1e-12, 0.0)] {
        assert!((foot_height_target(phi, h) - want).abs() < 1e-9, "phi {phi}");
    }
    // Monotone up over the first half of the cycle, down over the second.
    let xs: Vec<f64> = (0..=100).map(|i| -PI + 2.0 * PI * i as f64 / 100.0).collect();
    for w in xs.windows(2) {
        let (a, b) = (foot_height_target(w[0], h), foot_height_target(w[1], h));
        if w[1] <= 0.0 {
            assert!(b >= a);
        } else if w[0] >= 0.0 {
            assert!(b <= a);
        }
    }
}

#[test]
fn segment_distance_matches_a_convex_search() {
    let mut rng = Rng::new(9);
    let mut v = || DVec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
    for case in 0..200 {
        let (a0, mut a1, b0, b1) = (v(), v(), v(), v());
        if case % 10 == 0 {
            a1 = a0 + (b1 - b0) * 0.7; // parallel segments
        }
        // Distance from a point moving along a to the convex segment b is convex in the
        // parameter: a ternary search finds its minimum.
        let d = b1 - b0;
        let f = |s: f64| {
            let p = a0 + (a1 - a0) * s;
            let t = ((p - b0).dot(d) / d.length_squared()).clamp(0.0, 1.0);
            (p - (b0 + d * t)).length()
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if f(m1) < f(m2) { hi = m2 } else { lo = m1 }
        }
        let best = f(0.5 * (lo + hi));
        let got = segment_distance(a0, a1, b0, b1);
        assert!((got - best).abs() < 1e-9, "case {case}: {got} vs search {best}");
    }
}

/// Joint angles of `model` with the named joints set.
fn with_joints(model: &RobotModel, q: &[f64], set: &[(&str, f64)]) -> Vec<f64> {
    let mut q = q.to_vec();
    for (name, x) in set {
        let b = model.bodies.iter().find(|b| b.joint_name == *name).unwrap_or_else(|| panic!("{name}"));
        q[b.q_index] = *x;
    }
    q
}

#[test]
fn g1_hand_on_thigh_is_a_collision_and_crossed_feet_end_the_episode() {
    let ctx = crate::support::ctx().expect("adapter");
    let config = quiet("g1-joystick");
    let mut env = VecEnv::new(ctx, config.clone(), 4).unwrap();
    env.reset(ctx, 1).unwrap();
    let model = env.sim.model.clone();
    let terrain = Terrain::default();
    let base = standing(&model, &config);
    let kin = |q: &[f64]| forward_kinematics(&model, q, None);
    let at = |q: &[f64], link: &str, p: [f64; 3]| {
        let f = model.frame(link).unwrap();
        kin(q).point_position(f.body, f.pose.transform_point(DVec3::from_array(p)))
    };
    // Distance between the left hand and left thigh capsules (negative: overlap), from the
    // link frames directly.
    let hand_thigh = |q: &[f64]| {
        let (h0, h1) =
            (at(q, "left_wrist_yaw_link", [0.05, 0.0, 0.0]), at(q, "left_wrist_yaw_link", [0.1, 0.0, 0.0]));
        let (t0, t1) =
            (at(q, "left_hip_roll_link", [0.02, 0.0, 0.0]), at(q, "left_hip_roll_link", [0.02, 0.0, -0.2]));
        segment_distance(h0, h1, t0, t1) - 0.11
    };
    // Do the sole boxes overlap?
    let soles = |q: &[f64]| {
        let k = kin(q);
        let sole = |link: &str| {
            let f = model.frame(link).unwrap();
            (at(q, link, [0.04, 0.0, -0.029]), k.world_from_body[f.body].rot)
        };
        let ((ca, ra), (cb, rb)) = (sole("left_ankle_roll_link"), sole("right_ankle_roll_link"));
        let h = DVec3::new(0.09, 0.03, 0.008);
        lift::envs::reference::boxes_overlap(ca, &ra, h, cb, &rb, h)
    };
    // The arm pose (shoulder pitch, roll, elbow on a grid) that pushes the hand deepest into the
    // thigh capsule.
    let arm = |x: [f64; 3]| {
        with_joints(
            &model,
            &base.q,
            &[
                ("left_shoulder_pitch_joint", x[0]),
                ("left_shoulder_roll_joint", x[1]),
                ("left_elbow_joint", x[2]),
            ],
        )
    };
    let mut deepest = ([0.0; 3], f64::INFINITY);
    for i in 0..=10 {
        for j in 0..=10 {
            for k in 0..=10 {
                let x = [-1.0 + 0.2 * i as f64, -0.5 + 0.1 * j as f64, -1.0 + 0.3 * k as f64];
                let d = hand_thigh(&arm(x));
                if d < deepest.1 {
                    deepest = (x, d);
                }
            }
        }
    }
    assert!(deepest.1 < -0.01, "no arm pose puts the hand on the thigh: {deepest:?}");
    // Legs rolled towards each other symmetrically: the middle of the range where the soles overlap.
    let legs =
        |t: f64| with_joints(&model, &base.q, &[("left_hip_roll_joint", -t), ("right_hip_roll_joint", t)]);
    let crossing: Vec<f64> = (0..100).map(|i| 0.005 * i as f64).filter(|t| soles(&legs(*t))).collect();
    assert!(!crossing.is_empty(), "no leg pose crosses the soles");
    let mid = crossing[crossing.len() / 2];
    let mut inputs = vec![base.clone(); 4];
    // Env 0: the default pose (elbows bent forward, feet apart): no pair touches.
    inputs[1].q = arm(deepest.0);
    inputs[2].q = legs(mid);
    inputs[3].q = legs(0.5 * crossing[0]);
    assert!(hand_thigh(&inputs[0].q) > 0.0 && !soles(&inputs[0].q) && !soles(&inputs[3].q));
    for s in &mut inputs {
        place(&model, &terrain, &mut s.q, 0.2);
    }
    let cpu: Vec<_> = inputs.iter().map(|s| evaluate(&config, &model, &terrain, CTRL_DT, s)).collect();
    let k_col = term("collision");
    let k_term = term("termination");
    let expect = [(0.0, false), (1.0, false), (0.0, true), (0.0, false)];
    let out = observe(ctx, &env, &inputs);
    for (e, ((g, r), (col, term_))) in out.iter().zip(&cpu).zip(expect).enumerate() {
        assert_eq!(r.terms[k_col], col, "env {e}: oracle collision");
        assert_eq!(r.terminated, term_, "env {e}: oracle termination");
        assert_eq!(g.terms[k_col] as f64, col, "env {e}: collision");
        assert_eq!(g.terminated, term_, "env {e}: terminated");
        assert_eq!(g.terms[k_term] as f64, term_ as u8 as f64, "env {e}: termination term");
        assert!(close(g.reward, r.reward, 2e-4), "env {e}: reward {} vs {}", g.reward, r.reward);
    }
    // G1's reward is not clipped: the termination penalty makes it negative.
    assert!(out[2].reward < -1.0, "termination costs 100 × ctrl_dt: {}", out[2].reward);
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

#[test]
fn g1_randomization_commands_and_gait_fall_in_their_ranges() {
    let ctx = crate::support::ctx().expect("adapter");
    let config = TaskConfig::preset("g1-joystick").unwrap();
    let n = 2048;
    let mut env = VecEnv::new(ctx, config.clone(), n).unwrap();
    env.reset(ctx, 12).unwrap();
    let sizes = env.sim.buffers.sizes;
    let p = env.sim.state.env_params.read(ctx).unwrap();
    let slot = |s: usize| -> Vec<f64> { (0..n).map(|e| p[s * n + e] as f64).collect() };
    let within = |what: &str, x: &[f64], lo: f64, hi: f64| {
        assert!(x.iter().all(|v| *v >= lo - 1e-6 && *v <= hi + 1e-6), "{what}: outside [{lo}, {hi}]");
        let se = (hi - lo) / 12f64.sqrt() / (x.len() as f64).sqrt();
        assert!((mean(x) - 0.5 * (lo + hi)).abs() < 5.0 * se + 1e-9, "{what}: mean {}", mean(x));
    };
    let r = &config.randomization;
    within("floor friction", &slot(0), r.floor_friction[0], r.floor_friction[1]);
    within("link mass scale", &slot(2 + 5), r.link_mass_scale[0], r.link_mass_scale[1]);
    let (nb, nu) = (sizes.nb, sizes.nu);
    within(
        "frictionloss scale",
        &slot(2 + nb + 4 * nu + 20),
        r.frictionloss_scale[0],
        r.frictionloss_scale[1],
    );
    assert!(slot(2 + nb).iter().all(|x| *x == 1.0), "G1 upstream does not randomize kp");
    let task = env.read_task_state(ctx).unwrap();
    let moving: Vec<[f64; 3]> = task
        .iter()
        .map(|t| [0, 1, 2].map(|k| t[T_CMD + k] as f64))
        .filter(|c| c.iter().any(|x| *x != 0.0))
        .collect();
    let zero = 1.0 - moving.len() as f64 / n as f64;
    assert!((zero - 0.1).abs() < 5.0 * (0.09f64 / n as f64).sqrt(), "zero-command fraction {zero}");
    within("command vy", &moving.iter().map(|c| c[1]).collect::<Vec<_>>(), -0.5, 0.5);
    within("gait frequency", &task.iter().map(|t| t[T_FREQ] as f64).collect::<Vec<_>>(), 1.25, 1.5);
    for t in &task {
        assert_eq!((t[T_PHASE], t[T_PHASE + 1]), (0.0, PI as f32), "phases start at (0, π)");
    }
}

fn rollout(ctx: &lift::gpu::GpuContext, seed: u32) -> Vec<u32> {
    let mut env = VecEnv::new(ctx, TaskConfig::preset("g1-joystick-rough").unwrap(), 32).unwrap();
    env.reset(ctx, seed).unwrap();
    let mut out = Vec::new();
    for t in 0..30 {
        let a = lift::envs::rng::uniform_actions(env.actions.len(), t, 5, 0);
        env.write_actions(ctx, &a).unwrap();
        env.step(ctx, 1);
        out.extend(env.cur.read(ctx).unwrap().iter().map(|x| x.to_bits()));
        out.extend(env.rdone.read(ctx).unwrap().iter().map(|x| x.to_bits()));
    }
    out
}

#[test]
fn g1_rollouts_are_bitwise_deterministic_per_seed() {
    let ctx = crate::support::ctx().expect("adapter");
    let (a, b, c) = (rollout(ctx, 4), rollout(ctx, 4), rollout(ctx, 5));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn velocity_tracking_error_reads_command_and_base_velocity_of_every_layout() {
    use lift::envs::BatchEnv;
    let ctx = crate::support::ctx().expect("adapter");
    for name in ["t1-lowdim-joystick", "t1-lowdim-sim-finetune", "t1-joystick"] {
        let mut config = quiet(name);
        config.command = lift::envs::CommandMode::Random;
        let mut env = VecEnv::new(ctx, config.clone(), 2).unwrap();
        env.reset(ctx, 1).unwrap();
        let model = env.sim.model.clone();
        let mut a = standing(&model, &config);
        a.q[2] += 0.3; // off the ground: nothing but the crafted velocity moves
        let mut b = a.clone();
        // Env a translates at (0.3, −0.2) m/s under the command (0.5, 0.1, 0): error √(0.2² + 0.3²).
        a.v[0] = 0.3;
        a.v[1] = -0.2;
        a.command = [0.5, 0.1, 0.0];
        // Env b spins at 0.2 rad/s about z under the command (0, 0, 0.5): yaw-rate error 0.3.
        b.v[5] = 0.2;
        b.command = [0.0, 0.0, 0.5];
        let out = observe(ctx, &env, &[a, b]);
        let rows: Vec<f32> = out.iter().flat_map(|g| g.next_privileged.iter().copied()).collect();
        let t = env.tracking_errors(&rows).unwrap();
        assert!((t[0][0] - 0.13f64.sqrt()).abs() < 2e-4, "{name}: linear error {}", t[0][0]);
        assert!(t[0][1].abs() < 2e-4, "{name}: angular error {}", t[0][1]);
        assert!((t[1][1] - 0.3).abs() < 2e-4, "{name}: yaw-rate error {}", t[1][1]);
        // The forward speed is the body-frame v_x (the base is upright and unrotated here).
        assert!((t[0][2] - 0.3).abs() < 2e-4 && t[1][2].abs() < 2e-4, "{name}: forward speed {t:?}");
    }
}

/// Upstream's `<position inheritrange="1">` actuators clamp ctrl to the joint range, so the
/// Playground presets clamp the PD target there: ±1 actions give clamp(q0 + scale · a, range),
/// and some of them leave the range (T1 scale 1.0, G1 0.5).
#[test]
fn playground_pd_targets_are_clamped_to_the_joint_range_as_upstream() {
    let ctx = crate::support::ctx().expect("adapter");
    for task in ["t1-joystick", "g1-joystick"] {
        let config = quiet(task);
        assert!(config.clip_target, "{task}");
        let model = RobotModel::load(&config.robot).unwrap();
        let home = model.keyframe(&config.keyframe).unwrap().clone();
        let q0: Vec<f64> = model.actuated_q_indices().iter().map(|&i| home.q[i]).collect();
        let ranges: Vec<(f64, f64)> =
            model.actuated.iter().map(|&b| model.bodies[b].limit.unwrap()).collect();
        let (n, nu) = (2, model.nu());
        let actions: Vec<f32> = (0..n * nu).map(|i| if i < nu { 1.0 } else { -1.0 }).collect();
        let mut env = VecEnv::new(ctx, config.clone(), n).unwrap();
        env.reset(ctx, 1).unwrap();
        env.write_actions(ctx, &actions).unwrap();
        env.apply_actions(ctx);
        let ctrl = env.sim.state.ctrl.read(ctx).unwrap();
        let mut clamped = 0;
        for e in 0..n {
            for k in 0..nu {
                let raw = q0[k] + config.action_scale * actions[e * nu + k] as f64;
                let want = raw.clamp(ranges[k].0, ranges[k].1);
                clamped += (want != raw) as usize;
                let got = ctrl[k * n + e] as f64;
                assert!((got - want).abs() < 1e-6, "{task} env {e} joint {k}: {got} vs {want}");
            }
        }
        assert!(clamped > 0, "{task}: no target left the joint range");
    }
}
