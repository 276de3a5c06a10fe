// Observation rows of T1LowDimSimFinetune (docs/tasks.md, "T1LowDimSimFinetune"): the actor
// (47), privileged (55) and world-model (57) rows, every entry mapped 2 (x − lo)/(hi − lo) − 1
// with the bounds of the layout table (src/envs/layout.rs; OBS_* / PRIV_* / WM_* offsets and
// *_LO, *_HI, *_PAD bounds in the generated include). The privileged and world-model rows start
// with the actor row.

fn write_observation(s: Sensors, noisy: bool) {
    let c = command();
    let moving = select(0.0, 1.0, length(c) > 0.01);
    let f = task_get(T_FREQ);
    let p = task_get(T_PHASE);
    let gate = select(0.0, 1.0, f > 1e-8) * moving;
    for (var i = 0u; i < 3u; i++) {
        put_copies(OBS_GRAVITY + i, s.gb[i]);
        put_copies(OBS_GYRO + i, to_unit_range(s.gyro[i], OBS_GYRO_LO, OBS_GYRO_HI));
        put_copies(OBS_COMMAND + i, c[i]);
    }
    for (var k = 0u; k < NU; k++) {
        let lo = joints[k].lower - OBS_JOINT_POS_PAD;
        let hi = joints[k].upper + OBS_JOINT_POS_PAD;
        put_copies(OBS_JOINT_POS + k, to_unit_range(joint_pos(k), lo, hi));
        put_copies(OBS_JOINT_VEL + k, to_unit_range(joint_vel(k), OBS_JOINT_VEL_LO, OBS_JOINT_VEL_HI));
        put_copies(OBS_ACTION + k, task_get(T_LAST_ACT + k));
    }
    put_copies(OBS_CLOCK, cos(2.0 * PI * p) * gate);
    put_copies(OBS_CLOCK + 1u, sin(2.0 * PI * p) * gate);
    for (var k = 0u; k < 4u; k++) {
        put(PRIV_QUAT + k, s.quat[k]);
        put(WM_QUAT + k, s.quat[k]);
    }
    for (var k = 0u; k < 3u; k++) {
        put(PRIV_BASE_VEL + k, to_unit_range(s.vb[k], PRIV_BASE_VEL_LO[k], PRIV_BASE_VEL_HI[k]));
        put(WM_BASE_VEL + k, to_unit_range(s.vb[k], WM_BASE_VEL_LO[k], WM_BASE_VEL_HI[k]));
    }
    put(PRIV_HEIGHT, to_unit_range(s.height, PRIV_HEIGHT_LO, PRIV_HEIGHT_HI));
    put(WM_HEIGHT, to_unit_range(s.height, WM_HEIGHT_LO, WM_HEIGHT_HI));
    put(WM_GAIT_PROCESS, to_unit_range(p, WM_GAIT_PROCESS_LO, WM_GAIT_PROCESS_HI));
    put(WM_GAIT_FREQUENCY, to_unit_range(f, WM_GAIT_FREQUENCY_LO, WM_GAIT_FREQUENCY_HI));
}
