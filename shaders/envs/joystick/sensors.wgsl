// Sensors of the joystick task kernel: the IMU readings, contacts and frame angles of the
// current state, read from the generated forward kinematics (`env_kinematics()`: kin_pos,
// kin_rot, kin_vel, kin_avel, kin_touch) and the simulator's outputs (aux).

struct Sensors {
    rot: mat3x3<f32>,
    gb: vec3<f32>,
    gyro: vec3<f32>,
    vb: vec3<f32>,
    acc: vec3<f32>,
    wworld: vec3<f32>,
    height: f32,
    quat: vec4<f32>,
    contact: vec2<f32>,
}

fn sensors() -> Sensors {
    var s: Sensors;
    let r = kin_rot[FRAME_IMU];
    let rt = transpose(r);
    s.rot = r;
    s.gb = rt * vec3<f32>(0.0, 0.0, -1.0);
    s.gyro = rt * kin_avel[FRAME_IMU];
    s.vb = rt * kin_vel[FRAME_IMU];
    s.wworld = kin_avel[FRAME_IMU];
    // Accelerometer at the IMU point of the root body: base-origin acceleration (world),
    // plus the angular terms of the offset, minus gravity, in the IMU frame.
    let off = frames[FRAME_IMU].offset.xyz;
    let a0 = vec3<f32>(aux[env_slot(A_QACC)], aux[env_slot(A_QACC + 1u)], aux[env_slot(A_QACC + 2u)]);
    let alpha = vec3<f32>(aux[env_slot(A_QACC + 3u)], aux[env_slot(A_QACC + 4u)], aux[env_slot(A_QACC + 5u)]);
    let w = rt * kin_avel[FRAME_IMU];
    let a_imu = a0 + r * (cross(alpha, off) + cross(w, cross(w, off)));
    s.acc = rt * (a_imu - tp.gravity.xyz);
    s.height = state[env_slot(2u)];
    s.quat = vec4<f32>(state[env_slot(3u)], state[env_slot(4u)], state[env_slot(5u)], state[env_slot(6u)]);
    let c = vec2<f32>(kin_touch[0], kin_touch[1]);
    s.contact = c;
    return s;
}

// Signed distance of a contact sphere to the terrain (negative: touching), as the simulator's.
fn ground_distance(p: vec3<f32>, radius: f32) -> f32 {
    let th = terrain_at(tp.terrain_kind, tp.hf_nx, tp.hf_ny, tp.hf_cell, tp.hf_origin, p.x, p.y);
    return (p.z - th.w) * th.z - radius;
}

fn yaw_of(r: mat3x3<f32>) -> f32 {
    return atan2(r[0][1], r[0][0]);
}

fn roll_of(r: mat3x3<f32>) -> f32 {
    return atan2(r[1][2], r[2][2]);
}

// Contact force (world, N) of contact point c, from the simulator's last substep.
fn contact_force(c: u32) -> vec3<f32> {
    return vec3<f32>(aux[env_slot(A_CFORCE + 3u * c)], aux[env_slot(A_CFORCE + 3u * c + 1u)], aux[env_slot(A_CFORCE + 3u * c + 2u)]);
}

fn command() -> vec3<f32> {
    return vec3<f32>(task_get(T_CMD), task_get(T_CMD + 1u), task_get(T_CMD + 2u));
}
