//! CPU f64 oracle of the joystick task kernel (`shaders/envs/joystick.wgsl`): the observation rows,
//! reward terms, reward and termination of one env in a given state, written from the task
//! definitions (docs/tasks.md) on `robot::dynamics`. Noise-free: tests run the kernel with
//! observation noise off and check the noise bounds separately.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use crate::robot::Frame;
use crate::robot::RobotModel;
use crate::robot::dynamics::{Kinematics, forward_kinematics};
use crate::sim::Terrain;

use super::layout::{Layout, RowWriter, layouts};
use super::task::{GeomShape, TaskConfig, Termination, Variant};

/// One env as the task kernel sees it before `post_step`.
#[derive(Clone, Debug)]
pub struct TaskInput {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    /// The last substep's generalized accelerations and actuator forces (sim outputs).
    pub qacc: Vec<f64>,
    pub tau: Vec<f64>,
    /// The simulator flagged this env (non-finite state).
    pub failed: bool,
    pub command: [f64; 3],
    pub frequency: f64,
    /// Variant 0: (φL, φR); variant 1: (p, unused).
    pub phase: [f64; 2],
    pub air_time: [f64; 2],
    pub last_action: Vec<f64>,
    pub action: Vec<f64>,
    /// Episode steps done before this one.
    pub step: u32,
    /// Playground tasks: the feet's contact flags of the previous step and their swing peaks.
    pub last_contact: [f64; 2],
    pub swing_peak: [f64; 2],
    /// Playground tasks: each contact point's force (world, N), model contact order (the
    /// simulator's output of the last substep); empty: zero.
    pub contact_force: Vec<[f64; 3]>,
}

#[derive(Clone, Debug)]
pub struct TaskOutput {
    pub obs: Vec<f64>,
    pub privileged: Vec<f64>,
    pub wm_state: Vec<f64>,
    pub terms: Vec<f64>,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

fn wrap(x: f64) -> f64 {
    (x + PI) % (2.0 * PI) - PI
}

/// Element (row, col) of a rotation matrix.
fn at(m: &DMat3, row: usize, col: usize) -> f64 {
    m.col(col)[row]
}

fn yaw(m: &DMat3) -> f64 {
    at(m, 1, 0).atan2(at(m, 0, 0))
}

fn roll(m: &DMat3) -> f64 {
    at(m, 2, 1).atan2(at(m, 2, 2))
}

/// Do two oriented boxes (centre, world_from_box, half sizes) overlap? Separating axes.
pub fn boxes_overlap(ca: DVec3, ra: &DMat3, ha: DVec3, cb: DVec3, rb: &DMat3, hb: DVec3) -> bool {
    let t = cb - ca;
    let mut axes = Vec::with_capacity(15);
    for i in 0..3 {
        axes.push(ra.col(i));
        axes.push(rb.col(i));
        for j in 0..3 {
            axes.push(ra.col(i).cross(rb.col(j)));
        }
    }
    let proj = |r: &DMat3, h: DVec3, a: DVec3| {
        h.x * r.col(0).dot(a).abs() + h.y * r.col(1).dot(a).abs() + h.z * r.col(2).dot(a).abs()
    };
    axes.iter()
        .filter(|a| a.length_squared() >= 1e-10)
        .all(|&a| t.dot(a).abs() <= proj(ra, ha, a) + proj(rb, hb, a))
}

/// The kernel's outputs for one env, noise-free.
pub fn evaluate(
    config: &TaskConfig,
    model: &RobotModel,
    terrain: &Terrain,
    ctrl_dt: f64,
    s: &TaskInput,
) -> TaskOutput {
    if config.variant.is_playground() {
        return evaluate_playground(config, model, terrain, ctrl_dt, s);
    }
    let default_q = default_pose(config, model);
    let kin = forward_kinematics(model, &s.q, Some(&s.v));
    let site = |name: &str| model.frame(name).expect("site");
    let (imu, lf, rf) = (site("imu"), site("left_foot"), site("right_foot"));
    let Imu { r, gb, gyro, vb, w_world, acc, .. } = imu_readings(&kin, imu, &s.qacc);
    let h = s.q[2];
    let quat = [s.q[3], s.q[4], s.q[5], s.q[6]];
    let mut contact = [0.0f64; 2];
    for c in &model.contacts {
        let p = kin.point_position(c.body, DVec3::from_array(c.pos));
        let (th, n) = terrain.height_normal(p.x, p.y);
        if (p.z - th) * n.z - c.radius < 0.0 {
            contact[if c.body == lf.body { 0 } else { 1 }] = 1.0;
        }
    }
    let (pl, rl, vl) = site_state(&kin, lf);
    let (pr, rr, vr) = site_state(&kin, rf);
    let nu = model.nu();
    let joint = |k: usize| {
        let b = &model.bodies[model.actuated[k]];
        (s.q[b.q_index], s.v[b.v_index], s.qacc[b.v_index], b.limit.unwrap_or((-1e3, 1e3)))
    };
    let c = s.command;
    let moving = if (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() > 0.01 { 1.0 } else { 0.0 };
    let air = [s.air_time[0] + ctrl_dt, s.air_time[1] + ctrl_dt];
    let p_gait =
        if config.variant == Variant::SimFinetune { (s.phase[0] + s.frequency * ctrl_dt) % 1.0 } else { 0.0 };

    // Reward terms.
    let sigma = config.tracking_sigma;
    let mut t = vec![0.0; 23];
    t[0] = 1.0;
    t[1] = (-(c[0] - vb.x).powi(2) / sigma).exp();
    t[2] = (-(c[1] - vb.y).powi(2) / sigma).exp();
    t[3] = (-(c[2] - gyro.z).powi(2) / sigma).exp();
    let half = 0.5 * config.swing_period;
    let window = |x: f64, centre: f64, free: f64| if (x - centre).abs() < half { free } else { 0.0 };
    let (free_l, free_r) = (1.0 - contact[0], 1.0 - contact[1]);
    match config.variant {
        Variant::Joystick => {
            let g = (s.phase[0] + PI) % (2.0 * PI) / (2.0 * PI);
            t[4] = (window(g, 0.25, free_l) + window(g, 0.75, free_r)) * moving;
            t[5] = (h - config.base_height_target).powi(2);
        }
        _ => {
            let gate = if s.frequency > 1e-8 { 1.0 } else { 0.0 };
            t[4] = (window(p_gait, 0.25, free_l) + window(p_gait, 0.75, free_r)) * gate;
            t[5] = (-0.1 * (h - config.base_height_target).abs()).exp();
        }
    }
    let up = r.col(2);
    t[6] = up.x * up.x + up.y * up.y;
    for k in 0..nu {
        let (qk, qd, qdd, (lo, hi)) = joint(k);
        let tau = s.tau[k];
        t[7] += tau * tau;
        t[8] += (tau.abs() / model.actuators[k].torque_limit).clamp(0.0, 1.0).powi(2);
        t[9] += (qd * tau).max(0.0);
        t[12] += qd * qd;
        t[13] += qdd * qdd;
        t[15] += (s.action[k] - s.last_action[k]).powi(2);
        let (mid, range) = (0.5 * (lo + hi), hi - lo);
        if qk < mid - 0.475 * range || qk > mid + 0.475 * range {
            t[16] += 1.0;
        }
    }
    t[10] = vb.z * vb.z;
    t[11] = gyro.x * gyro.x + gyro.y * gyro.y;
    t[14] = s.qacc[..6].iter().map(|a| a * a).sum();
    let bo = DVec3::from_array(config.foot_box_offset);
    let hb = DVec3::from_array(config.foot_box_half);
    t[17] = if boxes_overlap(pl + rl * bo, &rl, hb, pr + rr * bo, &rr, hb) { 1.0 } else { 0.0 };
    t[18] = contact[0] * vl.length_squared() + contact[1] * vr.length_squared();
    t[19] = roll(&rl).powi(2) + roll(&rr).powi(2);
    let (yl, yr, yb) = (yaw(&rl), yaw(&rr), yaw(&r));
    t[20] = wrap(yr - yl).powi(2);
    t[21] = wrap(yb - 0.5 * (yl + yr)).powi(2);
    let d = (yb.cos() * (pl.y - pr.y) - yb.sin() * (pl.x - pr.x)).abs();
    t[22] = (config.foot_distance_min - d).clamp(0.0, 0.1);
    let scales = config.scale_vector().expect("valid scales");
    let total: f64 = t.iter().zip(&scales).map(|(x, w)| x * *w as f64).sum();
    let reward = (total * ctrl_dt).clamp(0.0, 1e4);

    // Termination.
    let terminated = s.failed || up.z < 0.0 || !strict_healthy(config, model, s, &r, vb, gyro);
    let truncated = !terminated && s.step + 1 >= config.episode_length;

    // Observations, written through the layout tables.
    let dq: Vec<f64> = (0..nu).map(|k| joint(k).0 - default_q[k]).collect();
    let qd: Vec<f64> = (0..nu).map(|k| joint(k).1).collect();
    let ranges: Vec<(f64, f64)> = (0..nu).map(|k| joint(k).3).collect();
    let tables = layouts(config.variant, nu);
    let (obs, privileged, wm_state) = match config.variant {
        Variant::Joystick => {
            let actor = [
                ("GRAVITY", gb.to_array().to_vec()),
                ("GYRO", gyro.to_array().to_vec()),
                ("COMMAND", c.to_vec()),
                ("PHASE", vec![s.phase[0].cos() * moving, s.phase[0].sin() * moving]),
                ("JOINT_POS", dq.clone()),
                ("JOINT_VEL", qd.clone()),
                ("LAST_ACTION", s.last_action.clone()),
            ];
            let [o, mut p, _] = actor_rows(&tables, &ranges, &actor);
            let r = Readings { gyro, acc, gb, vb, w_world, h, contact, vl, vr, air };
            r.put_privileged(&mut p, &dq, &qd, &s.tau);
            (o.finish(), p.finish(), Vec::new())
        }
        _ => {
            let gate = if s.frequency > 1e-8 { moving } else { 0.0 };
            let q: Vec<f64> = (0..nu).map(|k| joint(k).0).collect();
            let clock = vec![(2.0 * PI * p_gait).cos() * gate, (2.0 * PI * p_gait).sin() * gate];
            let actor = [
                ("GRAVITY", gb.to_array().to_vec()),
                ("GYRO", gyro.to_array().to_vec()),
                ("JOINT_POS", q),
                ("JOINT_VEL", qd.clone()),
                ("COMMAND", c.to_vec()),
                ("CLOCK", clock),
                ("ACTION", s.action.clone()),
            ];
            let [o, mut p, mut w] = actor_rows(&tables, &ranges, &actor);
            for row in [&mut p, &mut w] {
                row.put("QUAT", &quat).put("BASE_VEL", &vb.to_array()).put("HEIGHT", &[h]);
            }
            w.put("GAIT_PROCESS", &[p_gait]).put("GAIT_FREQUENCY", &[s.frequency]);
            (o.finish(), p.finish(), w.finish())
        }
    };
    TaskOutput { obs, privileged, wm_state, terms: t, reward, terminated, truncated }
}

/// The IMU site's sensors: rotation (world ← IMU body), gravity in the IMU frame, gyro, world
/// and IMU-frame velocity of the site, world angular velocity, accelerometer (includes −g).
struct Imu {
    r: DMat3,
    gb: DVec3,
    gyro: DVec3,
    v_world: DVec3,
    vb: DVec3,
    w_world: DVec3,
    acc: DVec3,
}

/// The IMU on the floating root: the accelerometer uses the base accelerations `qacc[0..6]`.
fn imu_readings(kin: &Kinematics, imu: &Frame, qacc: &[f64]) -> Imu {
    let r = kin.world_from_body[imu.body].rot;
    let rt = r.transpose();
    let off = imu.pose.trans;
    let w_body = kin.body_velocity[imu.body].ang;
    let v_world = kin.point_velocity(imu.body, off);
    let a0 = DVec3::new(qacc[0], qacc[1], qacc[2]);
    let alpha = DVec3::new(qacc[3], qacc[4], qacc[5]);
    let a_imu = a0 + r * (alpha.cross(off) + w_body.cross(w_body.cross(off)));
    Imu {
        r,
        gb: rt * DVec3::new(0.0, 0.0, -1.0),
        gyro: w_body,
        v_world,
        vb: rt * v_world,
        w_world: r * w_body,
        acc: rt * (a_imu - DVec3::new(0.0, 0.0, -9.81)),
    }
}

/// World position, body rotation and world velocity of a site.
fn site_state(kin: &Kinematics, f: &Frame) -> (DVec3, DMat3, DVec3) {
    (
        kin.point_position(f.body, f.pose.trans),
        kin.world_from_body[f.body].rot,
        kin.point_velocity(f.body, f.pose.trans),
    )
}

/// The sensor readings of the privileged rows' common tail.
struct Readings {
    gyro: DVec3,
    acc: DVec3,
    gb: DVec3,
    vb: DVec3,
    w_world: DVec3,
    h: f64,
    contact: [f64; 2],
    vl: DVec3,
    vr: DVec3,
    air: [f64; 2],
}

impl Readings {
    /// The privileged rows' block after the actor copy in the joystick layouts (gyro,
    /// accelerometer, gravity, velocimeter, world ω, q − q0, q̇, height, τ, contacts, foot
    /// velocities, air times), by key.
    fn put_privileged(&self, p: &mut RowWriter<'_>, dq: &[f64], qd: &[f64], tau: &[f64]) {
        p.put("GYRO", &self.gyro.to_array())
            .put("ACCEL", &self.acc.to_array())
            .put("GRAVITY", &self.gb.to_array());
        p.put("BASE_VEL", &self.vb.to_array()).put("WORLD_ANG_VEL", &self.w_world.to_array());
        p.put("JOINT_POS", dq).put("JOINT_VEL", qd).put("HEIGHT", &[self.h]).put("TORQUE", tau);
        p.put("CONTACT", &self.contact).put("FOOT_VEL_LEFT", &self.vl.to_array());
        p.put("FOOT_VEL_RIGHT", &self.vr.to_array()).put("AIR_TIME", &self.air);
    }
}

/// Writers of the three rows with the actor fields written: into the actor row by key and into
/// every row that starts with the actor copy as `ACTOR_<key>`.
fn actor_rows<'a>(
    tables: &'a [Layout; 3],
    ranges: &'a [(f64, f64)],
    actor: &[(&str, Vec<f64>)],
) -> [RowWriter<'a>; 3] {
    let mut rows = tables.each_ref().map(|t| RowWriter::new(t, ranges));
    for (key, values) in actor {
        rows[0].put(key, values);
        for row in rows[1..].iter_mut().filter(|r| !r.is_empty()) {
            row.put(&format!("ACTOR_{key}"), values);
        }
    }
    rows
}

fn default_pose(config: &TaskConfig, model: &RobotModel) -> Vec<f64> {
    let key = model.keyframe(&config.keyframe).expect("the task's keyframe");
    model.actuated_q_indices().iter().map(|&i| key.q[i]).collect()
}

/// The strict termination bounds (true when they are off or all hold).
fn strict_healthy(
    config: &TaskConfig,
    model: &RobotModel,
    s: &TaskInput,
    r: &DMat3,
    vb: DVec3,
    gyro: DVec3,
) -> bool {
    if config.termination != Termination::Strict {
        return true;
    }
    let b = config.strict_bounds;
    let h = s.q[2];
    let vw = *r * vb;
    let ww = *r * gyro;
    let mut healthy = h > b[0] && h < b[1];
    healthy &= (0..3).all(|i| vw[i].abs() < b[2] && ww[i].abs() < b[2]);
    let (w, x, y, z) = (s.q[3], s.q[4], s.q[5], s.q[6]);
    let roll_b = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch_b = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    healthy &= roll_b.abs() < b[3] && pitch_b.abs() < b[3];
    for k in 0..model.nu() {
        let body = &model.bodies[model.actuated[k]];
        let (lo, hi) = body.limit.unwrap_or((-1e3, 1e3));
        let (qk, qd) = (s.q[body.q_index], s.v[body.v_index]);
        healthy &= qk > 1.5 * lo && qk < 1.5 * hi && qd.abs() < 4.0 * model.actuators[k].velocity_limit;
    }
    healthy
}

/// Shortest distance between the segments a0-a1 and b0-b1.
pub fn segment_distance(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3) -> f64 {
    // Minimise |a0 + s da - b0 - t db| over the unit square: the minimum is interior (the
    // unconstrained solution) or on an edge, where the other parameter has a clamped closed form.
    let (da, db) = (a1 - a0, b1 - b0);
    let dist = |s: f64, t: f64| (a0 + da * s - b0 - db * t).length();
    let on_a = |p: DVec3| {
        let l = da.length_squared();
        if l < 1e-24 { 0.0 } else { ((p - a0).dot(da) / l).clamp(0.0, 1.0) }
    };
    let on_b = |p: DVec3| {
        let l = db.length_squared();
        if l < 1e-24 { 0.0 } else { ((p - b0).dot(db) / l).clamp(0.0, 1.0) }
    };
    let mut best = f64::INFINITY;
    let (aa, bb, ab) = (da.dot(da), db.dot(db), da.dot(db));
    let den = aa * bb - ab * ab;
    if den > 1e-18 * (aa * bb).max(1e-30) {
        let r = a0 - b0;
        let s = (ab * db.dot(r) - bb * da.dot(r)) / den;
        let t = (aa * db.dot(r) - ab * da.dot(r)) / den;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            best = dist(s, t);
        }
    }
    for t in [0.0, 1.0] {
        let s = on_a(b0 + db * t);
        best = best.min(dist(s, t));
    }
    for s in [0.0, 1.0] {
        let t = on_b(a0 + da * s);
        best = best.min(dist(s, t));
    }
    best
}

/// Swing-foot height target of Playground's gait at phase φ (cubic Bezier, peak `h`).
pub fn foot_height_target(phi: f64, h: f64) -> f64 {
    let bezier = |t: f64| t.powi(3) + 3.0 * t * t * (1.0 - t);
    let x = (phi + PI) / (2.0 * PI);
    if x <= 0.5 { h * bezier(2.0 * x) } else { h * (1.0 - bezier(2.0 * x - 1.0)) }
}

/// Playground T1Joystick / G1Joystick (docs/tasks.md, "Playground T1Joystick and G1Joystick"),
/// `PLAYGROUND_TERMS` order.
fn evaluate_playground(
    config: &TaskConfig,
    model: &RobotModel,
    terrain: &Terrain,
    ctrl_dt: f64,
    s: &TaskInput,
) -> TaskOutput {
    let pg = config.playground().expect("playground settings");
    let g1 = config.variant == Variant::G1Joystick;
    let default_q = default_pose(config, model);
    let kin = forward_kinematics(model, &s.q, Some(&s.v));
    let site = |name: &str| model.frame(name).expect("site");
    let (imu, torso, lf, rf) =
        (site(&pg.imu_site), site(&pg.torso_site), site("left_foot"), site("right_foot"));
    let Imu { r, gb, gyro, v_world, vb, w_world, acc } = imu_readings(&kin, imu, &s.qacc);
    let rot_t = kin.world_from_body[torso.body].rot;
    let torso_v = kin.point_velocity(torso.body, torso.pose.trans);
    let torso_w = rot_t * kin.body_velocity[torso.body].ang;
    let h = s.q[2];
    let mut contact = [0.0f64; 2];
    let mut force = [DVec3::ZERO; 2];
    for (i, c) in model.contacts.iter().enumerate() {
        let side = if c.body == lf.body { 0 } else { 1 };
        let p = kin.point_position(c.body, DVec3::from_array(c.pos));
        let (th, n) = terrain.height_normal(p.x, p.y);
        if (p.z - th) * n.z - c.radius < 0.0 {
            contact[side] = 1.0;
        }
        if let Some(f) = s.contact_force.get(i) {
            force[side] += DVec3::from_array(*f);
        }
    }
    let (pl, rl, vl) = site_state(&kin, lf);
    let (pr, rr, vr) = site_state(&kin, rf);
    // Sensor geoms in world coordinates.
    let overlap = |a: &str, b: &str| {
        let world = |name: &str| {
            let g = pg.geoms.iter().find(|g| g.name == name).expect("geom");
            let link = model.frame(&g.link).expect("geom link");
            let at =
                |p: [f64; 3]| kin.point_position(link.body, link.pose.transform_point(DVec3::from_array(p)));
            (g.shape.clone(), at, kin.world_from_body[link.body].rot * link.pose.rot)
        };
        let (sa, at_a, ra) = world(a);
        let (sb, at_b, rb) = world(b);
        match (sa, sb) {
            (GeomShape::Box { half: ha, pos: pa }, GeomShape::Box { half: hb, pos: pb }) => {
                boxes_overlap(at_a(pa), &ra, DVec3::from_array(ha), at_b(pb), &rb, DVec3::from_array(hb))
            }
            (
                GeomShape::Capsule { from: fa, to: ta, radius: ra },
                GeomShape::Capsule { from: fb, to: tb, radius: rb },
            ) => segment_distance(at_a(fa), at_a(ta), at_b(fb), at_b(tb)) < ra + rb,
            _ => panic!("unsupported sensor pair"),
        }
    };
    let nu = model.nu();
    let joint = |k: usize| {
        let b = &model.bodies[model.actuated[k]];
        (s.q[b.q_index], s.v[b.v_index], s.qacc[b.v_index], b.limit.unwrap_or((-1e3, 1e3)))
    };
    let c = s.command;
    let cn = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let air0 = s.air_time;
    let air = [air0[0] + ctrl_dt, air0[1] + ctrl_dt];
    let first: Vec<f64> = (0..2)
        .map(|i| if air0[i] > 0.0 && (contact[i] > 0.0 || s.last_contact[i] > 0.0) { 1.0 } else { 0.0 })
        .collect();
    let peak = [s.swing_peak[0].max(pl.z), s.swing_peak[1].max(pr.z)];
    let up = rot_t.col(2);
    let terminated = s.failed
        || up.z < 0.0
        || pg.termination_pairs.iter().any(|[a, b]| overlap(a, b))
        || !strict_healthy(config, model, s, &r, vb, gyro);
    let truncated = !terminated && s.step + 1 >= config.episode_length;

    let sigma = config.tracking_sigma;
    let mut t = vec![0.0; 26];
    t[0] = (-((c[0] - vb.x).powi(2) + (c[1] - vb.y).powi(2)) / sigma).exp();
    t[1] = (-(c[2] - gyro.z).powi(2) / sigma).exp();
    if g1 {
        t[2] = v_world.z.powi(2) + torso_v.z.powi(2);
        t[3] = torso_w.x.powi(2) + torso_w.y.powi(2);
    } else {
        t[2] = vb.z.powi(2);
        t[3] = gyro.x.powi(2) + gyro.y.powi(2);
    }
    t[4] = match pg.orientation_target {
        Some(target) => (up - DVec3::from_array(target)).length_squared(),
        None => up.x * up.x + up.y * up.y,
    };
    t[5] = (h - config.base_height_target).powi(2);
    let weights = if pg.pose_weights.is_empty() { vec![1.0; nu] } else { pg.pose_weights.clone() };
    let named =
        |names: &[String], k: usize| names.iter().any(|n| *n == model.bodies[model.actuated[k]].joint_name);
    for k in 0..nu {
        let (qk, qd, qdd, (lo, hi)) = joint(k);
        let tau = s.tau[k];
        let dq = qk - default_q[k];
        t[6] += tau.abs();
        t[7] += (s.action[k] - s.last_action[k]).powi(2);
        t[8] += (qd * tau).abs();
        t[9] += qdd * qdd;
        t[10] += qd * qd;
        t[18] += dq.abs();
        let (roll, yaw) = (named(&pg.hip_roll_joints, k), named(&pg.hip_yaw_joints, k));
        if roll || yaw {
            t[21] += dq.abs();
        }
        if named(&pg.knee_joints, k) {
            t[22] += dq.abs();
        }
        let (mid, half) = (0.5 * (lo + hi), 0.5 * pg.soft_limit_factor * (hi - lo));
        t[23] += (mid - half - qk).max(0.0) + (qk - mid - half).max(0.0);
        t[24] += weights[k] * dq * dq;
    }
    if cn >= pg.stand_still_threshold {
        t[18] = 0.0;
    }
    // joint_deviation_hip. T1: the sum, gated by a lateral command. G1, as upstream computes
    // it: its (hips, 1) index array broadcasts the per-joint weights (roll 0 under a lateral
    // command, else 1) against the errors, so every joint's error counts Σ weights times.
    let (n_roll, n_yaw) = (pg.hip_roll_joints.len() as f64, pg.hip_yaw_joints.len() as f64);
    t[21] *= if g1 {
        if c[1] > pg.hip_deviation_threshold { n_yaw } else { n_roll + n_yaw }
    } else if c[1].abs() > pg.hip_deviation_threshold {
        1.0
    } else {
        0.0
    };
    t[11] = v_world.truncate().length() * (contact[0] + contact[1]);
    let hmax = pg.max_foot_height;
    t[12] = (pl.z - hmax).abs() * vl.truncate().length().sqrt()
        + (pr.z - hmax).abs() * vr.truncate().length().sqrt();
    t[13] = (0..2).map(|i| (peak[i] / hmax - 1.0).powi(2) * first[i]).sum();
    let [lo_air, hi_air] = pg.air_time_range;
    t[14] = (0..2).map(|i| ((air[i] - lo_air) * first[i]).min(hi_air - lo_air)).sum();
    if !g1 && cn <= 0.1 {
        t[14] = 0.0;
    }
    let ez = (pl.z - foot_height_target(s.phase[0], hmax)).powi(2)
        + (pr.z - foot_height_target(s.phase[1], hmax)).powi(2);
    t[15] = (-ez / 0.01).exp();
    if g1 && !(v_world.truncate().length() > 0.1 || w_world.z.abs() > 0.1 || cn > 0.01) {
        t[15] = 0.0;
    }
    t[16] = 1.0;
    t[17] = if terminated { 1.0 } else { 0.0 };
    t[19] = if pg.collision_pairs.iter().any(|[a, b]| overlap(a, b)) { 1.0 } else { 0.0 };
    t[20] = (force[0].dot(rl.col(2)).abs() - pg.max_contact_force).max(0.0)
        + (force[1].dot(rr.col(2)).abs() - pg.max_contact_force).max(0.0);
    let yb = yaw(&r);
    let d = (yb.cos() * (pl.y - pr.y) - yb.sin() * (pl.x - pr.x)).abs();
    t[25] = (config.foot_distance_min - d).clamp(0.0, 0.1);
    let scales = config.scale_vector().expect("valid scales");
    let total: f64 = t.iter().zip(&scales).map(|(x, w)| x * *w as f64).sum::<f64>() * ctrl_dt;
    let reward = match pg.reward_clip {
        Some(hi) => total.clamp(0.0, hi),
        None => total,
    };

    let dq: Vec<f64> = (0..nu).map(|k| joint(k).0 - default_q[k]).collect();
    let qd: Vec<f64> = (0..nu).map(|k| joint(k).1).collect();
    let ranges: Vec<(f64, f64)> = (0..nu).map(|k| joint(k).3).collect();
    let tables = layouts(config.variant, nu);
    let actor = [
        ("BASE_VEL", vb.to_array().to_vec()),
        ("GYRO", gyro.to_array().to_vec()),
        ("GRAVITY", gb.to_array().to_vec()),
        ("COMMAND", c.to_vec()),
        ("JOINT_POS", dq.clone()),
        ("JOINT_VEL", qd.clone()),
        ("LAST_ACTION", s.last_action.clone()),
        ("PHASE", vec![s.phase[0].cos(), s.phase[1].cos(), s.phase[0].sin(), s.phase[1].sin()]),
    ];
    let [o, mut p, _] = actor_rows(&tables, &ranges, &actor);
    let r = Readings { gyro, acc, gb, vb, w_world, h, contact, vl, vr, air };
    r.put_privileged(&mut p, &dq, &qd, &s.tau);
    let (o, p) = (o.finish(), p.finish());
    TaskOutput { obs: o, privileged: p, wm_state: Vec::new(), terms: t, reward, terminated, truncated }
}
