// What the T1LowDimJoystick and Playground layouts write alike (OBS_* / PRIV_* offsets of the
// layout tables, src/envs/layout.rs).

// The joint blocks of the actor row (q − q0, `vel_scale` · q̇, previous action; noise from `nz`:
// joint angle z, joint velocity w, added before the scale) and their noise-free copies.
fn write_actor_joints(nz: vec4<f32>, vel_scale: f32) {
    for (var k = 0u; k < NU; k++) {
        let u = rand4() * 2.0 - 1.0;
        let dq = joint_pos(k) - joints[k].default_q;
        let qd = joint_vel(k);
        let la = task_get(T_LAST_ACT + k);
        put(OBS_JOINT_POS + k, dq + nz.z * u.x);
        put(OBS_JOINT_VEL + k, vel_scale * (qd + nz.w * u.y));
        put(OBS_LAST_ACTION + k, la);
        put(PRIV_ACTOR_JOINT_POS + k, dq);
        put(PRIV_ACTOR_JOINT_VEL + k, vel_scale * qd);
        put(PRIV_ACTOR_LAST_ACTION + k, la);
    }
}

// The privileged row's sensor and state block after the noise-free actor copy: gyro,
// accelerometer, gravity, velocimeter, world ω, q − q0, q̇, height, actuator forces, contacts,
// foot-site velocities, air times.
fn write_privileged_tail(s: Sensors) {
    let vl = kin_vel[FRAME_LEFT_FOOT];
    let vr = kin_vel[FRAME_RIGHT_FOOT];
    for (var k = 0u; k < 3u; k++) {
        put(PRIV_GYRO + k, s.gyro[k]);
        put(PRIV_ACCEL + k, s.acc[k]);
        put(PRIV_GRAVITY + k, s.gb[k]);
        put(PRIV_BASE_VEL + k, s.vb[k]);
        put(PRIV_WORLD_ANG_VEL + k, s.wworld[k]);
        put(PRIV_FOOT_VEL_LEFT + k, vl[k]);
        put(PRIV_FOOT_VEL_RIGHT + k, vr[k]);
    }
    for (var k = 0u; k < NU; k++) {
        put(PRIV_JOINT_POS + k, joint_pos(k) - joints[k].default_q);
        put(PRIV_JOINT_VEL + k, joint_vel(k));
        put(PRIV_TORQUE + k, aux[env_slot(A_ACT + k)]);
    }
    put(PRIV_HEIGHT, s.height);
    put(PRIV_CONTACT, s.contact.x);
    put(PRIV_CONTACT + 1u, s.contact.y);
    put(PRIV_AIR_TIME, task_get(T_AIR));
    put(PRIV_AIR_TIME + 1u, task_get(T_AIR + 1u));
}
