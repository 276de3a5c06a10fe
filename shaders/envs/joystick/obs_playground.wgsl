// Observation rows of Playground T1Joystick / G1Joystick (docs/tasks.md, "Playground T1Joystick
// and G1Joystick"; OBS_* / PRIV_* offsets of the layout table, src/envs/layout.rs), into `next`
// or `cur` per obs_target: the actor row (noisy when `noisy`), then the privileged row (the
// actor row noise-free, then the shared sensor block).
//!include envs/joystick/obs_joystick_common.wgsl

fn write_observation(s: Sensors, noisy: bool) {
    let c = command();
    var nz = vec4<f32>(0.0);
    var nv = 0.0;
    if (noisy) {
        nz = vec4<f32>(tp.noise_gravity, tp.noise_gyro, tp.noise_joint_pos, tp.noise_joint_vel);
        nv = tp.linvel_noise;
    }
    let n0 = rand4() * 2.0 - 1.0;
    let n1 = rand4() * 2.0 - 1.0;
    let n2 = rand4() * 2.0 - 1.0;
    let vb_n = s.vb + nv * n0.xyz;
    let gyro_n = s.gyro + nz.y * vec3<f32>(n0.w, n1.x, n1.y);
    let gb_n = s.gb + nz.x * vec3<f32>(n1.z, n1.w, n2.x);
    for (var k = 0u; k < 3u; k++) {
        put(OBS_BASE_VEL + k, vb_n[k]);
        put(OBS_GYRO + k, gyro_n[k]);
        put(OBS_GRAVITY + k, gb_n[k]);
        put(OBS_COMMAND + k, c[k]);
        put(PRIV_ACTOR_BASE_VEL + k, s.vb[k]);
        put(PRIV_ACTOR_GYRO + k, s.gyro[k]);
        put(PRIV_ACTOR_GRAVITY + k, s.gb[k]);
        put(PRIV_ACTOR_COMMAND + k, c[k]);
    }
    write_actor_joints(nz, 1.0);
    let ph = vec2<f32>(task_get(T_PHASE), task_get(T_PHASE + 1u));
    let feats = vec4<f32>(cos(ph.x), cos(ph.y), sin(ph.x), sin(ph.y));
    for (var k = 0u; k < 4u; k++) {
        put(OBS_PHASE + k, feats[k]);
        put(PRIV_ACTOR_PHASE + k, feats[k]);
    }
    write_privileged_tail(s);
}
