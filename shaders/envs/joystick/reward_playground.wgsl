// Reward of the Playground T1Joystick / G1Joystick tasks: the 26 terms of PLAYGROUND_TERMS
// (TERM_* indices generated from src/envs/task.rs), the first-contact and swing-peak bookkeeping,
// and the total (clipped on the T1 only).
//!include envs/joystick/geometry.wgsl

fn foot_height_target(phi: f32, h: f32) -> f32 {
    let x = (phi + PI) / (2.0 * PI);
    if (x <= 0.5) {
        let t = 2.0 * x;
        return h * (t * t * t + 3.0 * t * t * (1.0 - t));
    }
    let t = 2.0 * x - 1.0;
    return h * (1.0 - (t * t * t + 3.0 * t * t * (1.0 - t)));
}

// Playground T1/G1 reward terms (unscaled, PLAYGROUND_TERMS order) of the reached state; `first`
// marks a foot's first contact, `air` the air times after this step's increment, `peak` the
// swing peaks (docs/tasks.md, "Playground T1Joystick and G1Joystick").
fn reward_terms_pg(s: Sensors, done: bool, first: vec2<f32>, air: vec2<f32>, peak: vec2<f32>) -> f32 {
    reward_total = 0.0;
    let c = command();
    let cn = length(c);
    let sigma = tp.tracking_sigma;
    let g1 = VARIANT == VARIANT_G1_JOYSTICK;
    // World velocity of the IMU point; the torso frame (G1's torso, T1's trunk).
    let vworld = kin_vel[FRAME_IMU];
    let torso_v = kin_vel[FRAME_TORSO_SLOT];
    let torso_w = kin_avel[FRAME_TORSO_SLOT];
    let dv = c.xy - s.vb.xy;
    term(TERM_TRACKING_LIN_VEL, exp(-dot(dv, dv) / sigma));
    term(TERM_TRACKING_ANG_VEL, exp(-(c.z - s.gyro.z) * (c.z - s.gyro.z) / sigma));
    if (g1) {
        term(TERM_LIN_VEL_Z, vworld.z * vworld.z + torso_v.z * torso_v.z);
        term(TERM_ANG_VEL_XY, torso_w.x * torso_w.x + torso_w.y * torso_w.y);
    } else {
        term(TERM_LIN_VEL_Z, s.vb.z * s.vb.z);
        term(TERM_ANG_VEL_XY, s.gyro.x * s.gyro.x + s.gyro.y * s.gyro.y);
    }
    let up = kin_rot[FRAME_TORSO_SLOT][2];
    if (tp.orientation_target.w > 0.5) {
        let d = up - tp.orientation_target.xyz;
        term(TERM_ORIENTATION, dot(d, d));
    } else {
        term(TERM_ORIENTATION, up.x * up.x + up.y * up.y);
    }
    term(TERM_BASE_HEIGHT, (s.height - tp.base_height_target) * (s.height - tp.base_height_target));
    var torques = 0.0;
    var action_rate = 0.0;
    var energy = 0.0;
    var dof_acc = 0.0;
    var dof_vel = 0.0;
    var dev_all = 0.0;
    var hip = 0.0;
    var knee = 0.0;
    var limits = 0.0;
    var pose = 0.0;
    let soft = tp.soft_limit_factor;
    for (var k = 0u; k < NU; k++) {
        let tau = aux[env_slot(A_ACT + k)];
        let qd = joint_vel(k);
        let qdd = aux[env_slot(A_QACC + joints[k].v_index)];
        let q = joint_pos(k);
        let dq = q - joints[k].default_q;
        torques += abs(tau);
        let da = action(k) - task_get(T_LAST_ACT + k);
        action_rate += da * da;
        energy += abs(qd * tau);
        dof_acc += qdd * qdd;
        dof_vel += qd * qd;
        dev_all += abs(dq);
        let grp = joints[k].group;
        if ((grp & (JOINT_HIP_ROLL | JOINT_HIP_YAW)) != 0u) {
            hip += abs(dq);
        }
        if ((grp & JOINT_KNEE) != 0u) {
            knee += abs(dq);
        }
        let mid = 0.5 * (joints[k].lower + joints[k].upper);
        let half = 0.5 * soft * (joints[k].upper - joints[k].lower);
        limits += max(mid - half - q, 0.0) + max(q - mid - half, 0.0);
        pose += joints[k].pose_weight * dq * dq;
    }
    term(TERM_TORQUES, torques);
    term(TERM_ACTION_RATE, action_rate);
    term(TERM_ENERGY, energy);
    term(TERM_DOF_ACC, dof_acc);
    term(TERM_DOF_VEL, dof_vel);
    term(TERM_FEET_SLIP, length(vworld.xy) * (s.contact.x + s.contact.y));
    let pl = kin_pos[FRAME_LEFT_FOOT];
    let pr = kin_pos[FRAME_RIGHT_FOOT];
    let vl = kin_vel[FRAME_LEFT_FOOT];
    let vr = kin_vel[FRAME_RIGHT_FOOT];
    let hmax = tp.max_foot_height;
    term(TERM_FEET_CLEARANCE, abs(pl.z - hmax) * sqrt(length(vl.xy)) + abs(pr.z - hmax) * sqrt(length(vr.xy)));
    let el = peak.x / hmax - 1.0;
    let er = peak.y / hmax - 1.0;
    term(TERM_FEET_HEIGHT, el * el * first.x + er * er * first.y);
    let cap = tp.air_time_max - tp.air_time_min;
    var air_r = min((air.x - tp.air_time_min) * first.x, cap) + min((air.y - tp.air_time_min) * first.y, cap);
    if (!g1) {
        air_r *= select(0.0, 1.0, cn > 0.1);
    }
    term(TERM_FEET_AIR_TIME, air_r);
    let zl = pl.z - foot_height_target(task_get(T_PHASE), hmax);
    let zr = pr.z - foot_height_target(task_get(T_PHASE + 1u), hmax);
    var fp = exp(-(zl * zl + zr * zr) / 0.01);
    if (g1) {
        let moving = length(vworld.xy) > 0.1 || abs(s.wworld.z) > 0.1 || cn > 0.01;
        fp *= select(0.0, 1.0, moving);
    }
    term(TERM_FEET_PHASE, fp);
    term(TERM_ALIVE, 1.0);
    term(TERM_TERMINATION, select(0.0, 1.0, done));
    term(TERM_STAND_STILL, dev_all * select(0.0, 1.0, cn < tp.stand_still_threshold));
    term(TERM_COLLISION, select(0.0, 1.0, sensor_collision()));
    let fl = abs(dot(foot_force_left(), kin_rot[FRAME_LEFT_FOOT][2]));
    let fr = abs(dot(foot_force_right(), kin_rot[FRAME_RIGHT_FOOT][2]));
    term(TERM_CONTACT_FORCE, max(fl - tp.max_contact_force, 0.0) + max(fr - tp.max_contact_force, 0.0));
    // T1: gated by a lateral command. G1, as upstream computes it: its (hips, 1) index array
    // broadcasts the weights (roll 0 under a lateral command, else 1) against the errors, so
    // each error counts Σ weights times (docs/tasks.md, "Parity").
    if (g1) {
        let n_roll = f32(HIP_ROLL_JOINTS);
        let n_yaw = f32(HIP_YAW_JOINTS);
        hip *= select(n_roll + n_yaw, n_yaw, c.y > tp.hip_deviation_threshold);
    } else {
        hip *= select(0.0, 1.0, abs(c.y) > tp.hip_deviation_threshold);
    }
    term(TERM_JOINT_DEVIATION_HIP, hip);
    term(TERM_JOINT_DEVIATION_KNEE, knee);
    term(TERM_DOF_POS_LIMITS, limits);
    term(TERM_POSE, pose);
    let yaw_b = yaw_of(s.rot);
    let d = abs(cos(yaw_b) * (pl.y - pr.y) - sin(yaw_b) * (pl.x - pr.x));
    term(TERM_FEET_DISTANCE, clamp(tp.foot_distance_min - d, 0.0, 0.1));
    return reward_total;
}

// ZYX Euler roll and pitch of the (unnormalized) base quaternion, as the released is_done.

// The reward of the reached state, after updating the feet's first-contact bookkeeping (last
// contacts, swing peaks) in the task state. `air0` / `air` are the air times before and after
// this step's increment.
fn score(s: Sensors, done: bool, air0: vec2<f32>, air: vec2<f32>) -> f32 {
    // First contact: touching now or last step, after time in the air.
    let filt = max(s.contact, vec2<f32>(task_get(T_LAST_CONTACT), task_get(T_LAST_CONTACT + 1u)));
    let first = select(vec2<f32>(0.0), filt, air0 > vec2<f32>(0.0));
    let peak = max(vec2<f32>(task_get(T_SWING_PEAK), task_get(T_SWING_PEAK + 1u)),
        vec2<f32>(kin_pos[FRAME_LEFT_FOOT].z, kin_pos[FRAME_RIGHT_FOOT].z));
    task_set(T_SWING_PEAK, peak.x * (1.0 - s.contact.x));
    task_set(T_SWING_PEAK + 1u, peak.y * (1.0 - s.contact.y));
    task_set(T_LAST_CONTACT, s.contact.x);
    task_set(T_LAST_CONTACT + 1u, s.contact.y);
    var reward = reward_terms_pg(s, done, first, air, peak) * tp.ctrl_dt;
    if (tp.reward_clip >= 0.0) {
        reward = clamp(reward, 0.0, tp.reward_clip);
    }
    return reward;
}
