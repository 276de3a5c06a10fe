// Observation rows of T1LowDimJoystick (docs/tasks.md, "T1LowDimJoystick"; OBS_* / PRIV_*
// offsets of the layout table, src/envs/layout.rs), into `next` or `cur` per obs_target. The
// actor row is noisy when `noisy`; the privileged row starts with the same row noise-free.
//!include envs/joystick/obs_joystick_common.wgsl

fn write_observation(s: Sensors, noisy: bool) {
    let c = command();
    let moving = select(0.0, 1.0, length(c) > 0.01);
    var nz = vec4<f32>(0.0);
    if (noisy) {
        nz = vec4<f32>(tp.noise_gravity, tp.noise_gyro, tp.noise_joint_pos, tp.noise_joint_vel);
    }
    let n0 = rand4() * 2.0 - 1.0;
    let n1 = rand4() * 2.0 - 1.0;
    let gb_n = s.gb + nz.x * n0.xyz;
    let gyro_n = s.gyro + nz.y * vec3<f32>(n0.w, n1.x, n1.y);
    let phase = vec2<f32>(cos(task_get(T_PHASE)), sin(task_get(T_PHASE))) * moving;
    for (var k = 0u; k < 3u; k++) {
        put(OBS_GRAVITY + k, gb_n[k]);
        put(OBS_GYRO + k, gyro_n[k]);
        put(OBS_COMMAND + k, c[k]);
        put(PRIV_ACTOR_GRAVITY + k, s.gb[k]);
        put(PRIV_ACTOR_GYRO + k, s.gyro[k]);
        put(PRIV_ACTOR_COMMAND + k, c[k]);
    }
    for (var k = 0u; k < 2u; k++) {
        put(OBS_PHASE + k, phase[k]);
        put(PRIV_ACTOR_PHASE + k, phase[k]);
    }
    // The actor row scales q̇ (the privileged copy uses the same scale).
    write_actor_joints(nz, OBS_JOINT_VEL_SCALE);
    write_privileged_tail(s);
}
