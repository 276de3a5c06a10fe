// Termination of the joystick tasks: a fall (trunk / torso up-vector z < 0), the simulator's
// non-finite flag, the Playground contact pairs, and with FLAG_STRICT the world-model safety
// bounds of LIFT's Brax finetune env (docs/tasks.md, "T1LowDimJoystick": strict termination).

// ZYX Euler roll and pitch of the (unnormalized) base quaternion, as the released is_done.
fn roll_pitch(q: vec4<f32>) -> vec2<f32> {
    let w = q.x; let x = q.y; let y = q.z; let z = q.w;
    let roll = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let pitch = asin(clamp(2.0 * (w * y - z * x), -1.0, 1.0));
    return vec2<f32>(roll, pitch);
}

fn terminated(s: Sensors) -> bool {
    let failed = aux[env_slot(A_STATUS)] != 0.0;
    var done = failed || s.rot[2].z < 0.0;
    if (PLAYGROUND) {
        // Playground: the torso up-vector, and the contact pairs that end an episode.
        done = failed || kin_rot[FRAME_TORSO_SLOT][2].z < 0.0 || sensor_contact_termination();
    }
    if ((TASK_FLAGS & FLAG_STRICT) != 0u) {
        let h = s.height;
        var healthy = h > tp.strict_height_lo && h < tp.strict_height_hi;
        let vw = s.rot * s.vb;
        let ww = s.rot * s.gyro;
        healthy = healthy && all(abs(vw) < vec3<f32>(tp.strict_speed_max)) && all(abs(ww) < vec3<f32>(tp.strict_speed_max));
        let rp = roll_pitch(s.quat);
        healthy = healthy && abs(rp.x) < tp.strict_tilt_max && abs(rp.y) < tp.strict_tilt_max;
        for (var k = 0u; k < NU; k++) {
            let q = joint_pos(k);
            healthy = healthy && q > 1.5 * joints[k].lower && q < 1.5 * joints[k].upper;
            healthy = healthy && abs(joint_vel(k)) < 4.0 * joints[k].velocity_limit;
        }
        done = done || !healthy;
    }
    return done;
}
