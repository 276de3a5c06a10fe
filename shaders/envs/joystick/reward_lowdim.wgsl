// Reward of the T1 low-dim tasks (T1LowDimJoystick, T1LowDimSimFinetune): the 23 terms of
// REWARD_TERMS (TERM_* indices generated from src/envs/task.rs) and the clipped total.
//!include envs/joystick/geometry.wgsl

// Reward terms (unscaled) of the reached state: the reward table of docs/tasks.md,
// "T1LowDimJoystick", with the T1LowDimSimFinetune variants it lists.
fn reward_terms(s: Sensors) -> f32 {
    reward_total = 0.0;
    let c = command();
    let sigma = tp.tracking_sigma;
    let moving = select(0.0, 1.0, length(c) > 0.01);
    term(TERM_SURVIVAL, 1.0);
    term(TERM_TRACKING_LIN_VEL_X, exp(-(c.x - s.vb.x) * (c.x - s.vb.x) / sigma));
    term(TERM_TRACKING_LIN_VEL_Y, exp(-(c.y - s.vb.y) * (c.y - s.vb.y) / sigma));
    term(TERM_TRACKING_ANG_VEL, exp(-(c.z - s.gyro.z) * (c.z - s.gyro.z) / sigma));
    let half = 0.5 * tp.swing_period;
    let no_contact = vec2<f32>(1.0) - s.contact;
    if (VARIANT == VARIANT_LOWDIM_JOYSTICK) {
        let g = (task_get(T_PHASE) + PI) % (2.0 * PI) / (2.0 * PI);
        term(TERM_FEET_SWING, (select(0.0, no_contact.x, abs(g - 0.25) < half) + select(0.0, no_contact.y, abs(g - 0.75) < half)) * moving);
        term(TERM_BASE_HEIGHT, (s.height - tp.base_height_target) * (s.height - tp.base_height_target));
    } else {
        let p = task_get(T_PHASE);
        let gate = select(0.0, 1.0, task_get(T_FREQ) > 1e-8);
        term(TERM_FEET_SWING, (select(0.0, no_contact.x, abs(p - 0.25) < half) + select(0.0, no_contact.y, abs(p - 0.75) < half)) * gate);
        term(TERM_BASE_HEIGHT, exp(-0.1 * abs(s.height - tp.base_height_target)));
    }
    let up = s.rot[2];
    term(TERM_ORIENTATION, up.x * up.x + up.y * up.y);
    var torques = 0.0;
    var tired = 0.0;
    var power = 0.0;
    var dof_vel = 0.0;
    var dof_acc = 0.0;
    var action_rate = 0.0;
    var limits = 0.0;
    for (var k = 0u; k < NU; k++) {
        let tau = aux[env_slot(A_ACT + k)];
        let qd = joint_vel(k);
        let qdd = aux[env_slot(A_QACC + joints[k].v_index)];
        torques += tau * tau;
        let x = clamp(abs(tau) / joints[k].torque_limit, 0.0, 1.0);
        tired += x * x;
        power += max(qd * tau, 0.0);
        dof_vel += qd * qd;
        dof_acc += qdd * qdd;
        let da = action(k) - task_get(T_LAST_ACT + k);
        action_rate += da * da;
        let mid = 0.5 * (joints[k].lower + joints[k].upper);
        let rng = joints[k].upper - joints[k].lower;
        let q = joint_pos(k);
        limits += select(0.0, 1.0, q < mid - 0.475 * rng || q > mid + 0.475 * rng);
    }
    var root_acc = 0.0;
    for (var i = 0u; i < 6u; i++) {
        let a = aux[env_slot(A_QACC + i)];
        root_acc += a * a;
    }
    term(TERM_TORQUES, torques);
    term(TERM_TORQUE_TIREDNESS, tired);
    term(TERM_POWER, power);
    term(TERM_LIN_VEL_Z, s.vb.z * s.vb.z);
    term(TERM_ANG_VEL_XY, s.gyro.x * s.gyro.x + s.gyro.y * s.gyro.y);
    term(TERM_DOF_VEL, dof_vel);
    term(TERM_DOF_ACC, dof_acc);
    term(TERM_ROOT_ACC, root_acc);
    term(TERM_ACTION_RATE, action_rate);
    term(TERM_DOF_POS_LIMITS, limits);
    let rl = kin_rot[FRAME_LEFT_FOOT];
    let rr = kin_rot[FRAME_RIGHT_FOOT];
    let pl = kin_pos[FRAME_LEFT_FOOT];
    let pr = kin_pos[FRAME_RIGHT_FOOT];
    let bo = tp.foot_box_offset.xyz;
    let hb = tp.foot_box.xyz;
    term(TERM_COLLISION, select(0.0, 1.0, boxes_overlap(pl + rl * bo, rl, hb, pr + rr * bo, rr, hb)));
    let vl = kin_vel[FRAME_LEFT_FOOT];
    let vr = kin_vel[FRAME_RIGHT_FOOT];
    term(TERM_FEET_SLIP, s.contact.x * dot(vl, vl) + s.contact.y * dot(vr, vr));
    let roll_l = roll_of(rl);
    let roll_r = roll_of(rr);
    term(TERM_FEET_ROLL, roll_l * roll_l + roll_r * roll_r);
    let yaw_l = yaw_of(rl);
    let yaw_r = yaw_of(rr);
    let yaw_b = yaw_of(s.rot);
    let yd = wrap(yaw_r - yaw_l);
    term(TERM_FEET_YAW_DIFF, yd * yd);
    let ym = wrap(yaw_b - 0.5 * (yaw_l + yaw_r));
    term(TERM_FEET_YAW_MEAN, ym * ym);
    let d = abs(cos(yaw_b) * (pl.y - pr.y) - sin(yaw_b) * (pl.x - pr.x));
    term(TERM_FEET_DISTANCE, clamp(tp.foot_distance_min - d, 0.0, 0.1));
    return reward_total;
}

// Swing-foot height target of Playground's gait (cubic Bezier up over the first half of the
// cycle x = (φ + π) / 2π, down over the second).

// The reward of the reached state: clip(ctrl_dt Σ_k w_k r_k, 0, 1e4). `air0` / `air` are the
// feet's air times before and after this step's increment (used by the Playground reward only).
fn score(s: Sensors, done: bool, air0: vec2<f32>, air: vec2<f32>) -> f32 {
    return clamp(reward_terms(s) * tp.ctrl_dt, 0.0, 1e4);
}
