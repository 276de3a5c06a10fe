// Resets of the joystick tasks: command sampling and a fresh episode (domain randomization,
// base pose and velocity, joints, simulator outputs, task state), all drawn from the
// counter-based RNG.

fn sample_command() {
    var c = tp.fixed_command.xyz;
    if ((TASK_FLAGS & FLAG_FIXED_COMMAND) == 0u) {
        let u = rand4();
        c = vec3<f32>(uniform_in(u.x, -1.0, 1.0), uniform_in(u.y, -1.0, 1.0), uniform_in(u.z, -1.0, 1.0)) * tp.command_range.xyz;
        if (u.w < tp.zero_command_probability) {
            c = vec3<f32>(0.0);
        }
    }
    task_set(T_CMD, c.x);
    task_set(T_CMD + 1u, c.y);
    task_set(T_CMD + 2u, c.z);
}

// A fresh episode for env_id: randomized parameters, command, gait, state.
fn reset_env() {
    let n = tp.num_envs;
    let dr = (TASK_FLAGS & FLAG_DR) != 0u;
    // Domain randomization (sim parameter slots), nominal without DR.
    var friction = tp.nominal_friction;
    var added = 0.0;
    if (dr) {
        let u = rand4();
        friction = uniform_in(u.x, tp.floor_friction_lo, tp.floor_friction_hi);
        added = uniform_in(u.y, tp.trunk_added_mass_lo, tp.trunk_added_mass_hi);
    }
    env_params[P_FRICTION * n + env_id] = friction;
    env_params[P_ADDED_MASS * n + env_id] = added;
    for (var b = 0u; b < NB; b++) {
        var s = 1.0;
        if (dr) {
            s = uniform_in(rand4().x, tp.link_mass_scale_lo, tp.link_mass_scale_hi);
        }
        env_params[(P_MASS_SCALE + b) * n + env_id] = s;
    }
    for (var k = 0u; k < NU; k++) {
        var u = vec4<f32>(0.5);
        if (dr) {
            u = rand4();
        }
        var kp = 1.0;
        var damp = 1.0;
        var arm = 1.0;
        var fl = 1.0;
        if (dr) {
            kp = uniform_in(u.x, tp.kp_scale_lo, tp.kp_scale_hi);
            damp = uniform_in(u.y, tp.damping_scale_lo, tp.damping_scale_hi);
            if (joints[k].ankle != 0u) {
                damp = uniform_in(u.y, tp.ankle_damping_scale_lo, tp.ankle_damping_scale_hi);
            }
            arm = uniform_in(u.z, tp.armature_scale_lo, tp.armature_scale_hi);
            fl = uniform_in(u.w, tp.frictionloss_scale_lo, tp.frictionloss_scale_hi);
        }
        env_params[(P_KP + k) * n + env_id] = kp;
        env_params[(P_KD + k) * n + env_id] = 1.0;
        env_params[(P_DAMPING + k) * n + env_id] = damp;
        env_params[(P_ARMATURE + k) * n + env_id] = arm;
        env_params[(P_FRICTIONLOSS + k) * n + env_id] = fl;
    }
    // Base pose and velocity.
    let u0 = rand4();
    let x = tp.home_pos.x + uniform_in(u0.x, -tp.reset_xy, tp.reset_xy);
    let y = tp.home_pos.y + uniform_in(u0.y, -tp.reset_xy, tp.reset_xy);
    let yaw = uniform_in(u0.z, -tp.reset_yaw, tp.reset_yaw);
    let ground = terrain_at(tp.terrain_kind, tp.hf_nx, tp.hf_ny, tp.hf_cell, tp.hf_origin, x, y).w;
    let qyaw = vec4<f32>(cos(0.5 * yaw), 0.0, 0.0, sin(0.5 * yaw));
    let quat = quat_mul(qyaw, tp.home_quat);
    state[env_slot(0u)] = x;
    state[env_slot(1u)] = y;
    state[env_slot(2u)] = tp.home_pos.z + ground;
    state[env_slot(3u)] = quat.x;
    state[env_slot(4u)] = quat.y;
    state[env_slot(5u)] = quat.z;
    state[env_slot(6u)] = quat.w;
    let u1 = rand4();
    let u2 = rand4();
    let bv = tp.reset_base_velocity;
    state[env_slot(NQ)] = uniform_in(u1.x, -bv, bv);
    state[env_slot(NQ + 1u)] = uniform_in(u1.y, -bv, bv);
    state[env_slot(NQ + 2u)] = uniform_in(u1.z, -bv, bv);
    state[env_slot(NQ + 3u)] = uniform_in(u1.w, -bv, bv);
    state[env_slot(NQ + 4u)] = uniform_in(u2.x, -bv, bv);
    state[env_slot(NQ + 5u)] = uniform_in(u2.y, -bv, bv);
    for (var i = 6u; i < NV; i++) {
        state[env_slot(NQ + i)] = 0.0;
    }
    for (var k = 0u; k < NU; k++) {
        let u = rand4();
        var q = joints[k].default_q * uniform_in(u.x, tp.reset_joint_scale_lo, tp.reset_joint_scale_hi);
        if (dr) {
            q += uniform_in(u.y, -tp.initial_joint_offset, tp.initial_joint_offset);
        }
        state[env_slot(joints[k].q_index)] = q;
        ctrl[k * n + env_id] = q;
    }
    // Simulator outputs and warm start.
    for (var i = 0u; i < NAUX; i++) {
        aux[env_slot(i)] = 0.0;
    }
    // Task state.
    task_set_u32(T_STEP, 0u);
    task_set_u32(T_CMD_STEP, 0u);
    sample_command();
    let ug = rand4();
    var f = uniform_in(ug.x, tp.gait_frequency_lo, tp.gait_frequency_hi);
    if (VARIANT != VARIANT_SIM_FINETUNE) {
        task_set(T_PHASE, 0.0);
        task_set(T_PHASE + 1u, PI);
    } else {
        if (length(command()) < 0.01) {
            f = 0.0;
        }
        task_set(T_PHASE, 0.0);
        task_set(T_PHASE + 1u, 0.0);
    }
    task_set(T_FREQ, f);
    task_set_u32(T_PUSH_INTERVAL, max(1u, u32(round(uniform_in(ug.y, tp.push_interval_lo, tp.push_interval_hi) / tp.ctrl_dt))));
    task_set(T_AIR, 0.0);
    task_set(T_AIR + 1u, 0.0);
    for (var k = 0u; k < NU; k++) {
        task_set(T_LAST_ACT + k, 0.0);
    }
    for (var k = 0u; k < 4u; k++) {
        task_set(T_LAST_CONTACT + k, 0.0);
    }
}
