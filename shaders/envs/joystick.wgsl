// Task kernels of the joystick tasks (docs/tasks.md), one invocation per env. This file holds
// the bindings and the two entry points; the parts are under
// envs/joystick/ (types, state access, sensors, geometry, termination, reset) and the variant's
// observation writer and reward, which the generated include pulls in (docs/kernels.md):
//   T1LowDimJoystick     obs_lowdim.wgsl      + reward_lowdim.wgsl
//   T1LowDimSimFinetune  obs_normalized.wgsl  + reward_lowdim.wgsl
//   T1Joystick, G1Joystick obs_playground.wgsl + reward_playground.wgsl
//   pre_step:  actions -> PD targets (default pose + scale * clamp(a, -1, 1), clipped to the
//              joint range with FLAG_CLIP_TARGET), pushes.
//   post_step: sensors from the generated forward kinematics, the reward terms, termination
//              and truncation, the observation of the reached state, then auto-reset of
//              finished envs (domain randomization, command, gait, state). Row `cur` is the
//              observation to act on (the reached state's, or the reset one for a finished
//              episode); row `final` holds a finished episode's last observation (written only
//              for finished envs). With FLAG_FORCE_RESET every env is reset. With FLAG_JUDGE
//              (imagination, src/envs/judge.rs) post_step scores the state the buffers hold
//              as reached from the task state, writes its observation to `cur` and never
//              truncates or resets.
// Bindings (group 0):
//   0 tp        uniform TaskParams
//   1 bodies    storage read  array<BodyParams>   the sim model
//   2 frames    storage read  array<FrameParams>  sensor points (imu, foot sites, contacts)
//   3 joints    storage read  array<JointParams>  actuated joints (action order)
//   4 terrain   storage read  array<f32>          heightfield samples
//   5 state     storage rw    array<f32>          sim state [NQ + NV][N]
//   6 ctrl      storage rw    array<f32>          PD targets [NU][N]
//   7 env_params storage rw   array<f32>          sim randomized parameters [NPARAM][N]
//   8 aux       storage rw    array<f32>          sim outputs [NAUX][N]
//   9 task      storage rw    array<f32>          task state [NTASK][N] (counters as u32 bits)
//  10 actions   storage read  array<f32>          [N][NU], row-major (a burn tensor's layout)
//  11 cur       storage rw    array<f32>          [N][ROW]: obs | privileged | wm state to act on
//  12 next      storage rw    array<f32>          [N][ROW]: the same of a finished episode's last state
//  13 rdone     storage rw    array<f32>          [N][3]: reward, terminated, truncated
//  14 terms     storage rw    array<f32>          [N][NTERM] unscaled reward terms
//  15 scales    storage read  array<f32>          [NTERM] reward scales
//!include sim/model_sizes.wgsl
//!include common/quat.wgsl
//!include common/model_types.wgsl
//!include common/spatial.wgsl
//!include common/terrain.wgsl
//!include common/rng.wgsl
//!include common/sim_slots.wgsl
//!include envs/joystick/types.wgsl
//!include envs/joystick/state.wgsl
//!include envs/joystick/sensors.wgsl
//!include envs/joystick/termination.wgsl
//!include envs/joystick/reset.wgsl
// Generated per task at pipeline creation (src/envs/joystick_include.rs): the variant (VARIANT,
// VARIANT_* values, PLAYGROUND), TASK_FLAGS (FLAG_* bits), the frame roles, joint groups and
// task-state slots (FRAME_*, JOINT_*, T_*), the layout tables' offsets and bounds (OBS_*,
// PRIV_*, WM_*), the reward-term indices (NTERM, TERM_*), the model's forward kinematics
// `env_kinematics()` (src/sim/codegen), `foot_force_left/right()`, the sensor-pair tests
// `sensor_collision()`, `sensor_contact_termination()`, and the includes of the variant's
// observation writer and reward. Constants rather than uniforms: the compiler drops the code of
// other variants and disabled features.
//!include envs/task_generated.wgsl

@group(0) @binding(0) var<uniform> tp: TaskParams;
@group(0) @binding(1) var<storage, read> bodies: array<BodyParams>;
@group(0) @binding(2) var<storage, read> frames: array<FrameParams>;
@group(0) @binding(3) var<storage, read> joints: array<JointParams>;
@group(0) @binding(4) var<storage, read> terrain: array<f32>;
@group(0) @binding(5) var<storage, read_write> state: array<f32>;
@group(0) @binding(6) var<storage, read_write> ctrl: array<f32>;
@group(0) @binding(7) var<storage, read_write> env_params: array<f32>;
@group(0) @binding(8) var<storage, read_write> aux: array<f32>;
@group(0) @binding(9) var<storage, read_write> task: array<f32>;
@group(0) @binding(10) var<storage, read> actions: array<f32>;
@group(0) @binding(11) var<storage, read_write> cur: array<f32>;
@group(0) @binding(12) var<storage, read_write> next: array<f32>;
@group(0) @binding(13) var<storage, read_write> rdone: array<f32>;
@group(0) @binding(14) var<storage, read_write> terms: array<f32>;
@group(0) @binding(15) var<storage, read> scales: array<f32>;

const WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn pre_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    env_id = gid.x;
    if (env_id >= tp.num_envs) {
        return;
    }
    let n = tp.num_envs;
    for (var k = 0u; k < NU; k++) {
        var goal = joints[k].default_q + joints[k].action_scale * action(k);
        if ((TASK_FLAGS & FLAG_CLIP_TARGET) != 0u) {
            goal = clamp(goal, joints[k].lower, joints[k].upper);
        }
        ctrl[k * n + env_id] = goal;
    }
    if ((TASK_FLAGS & FLAG_PUSH) != 0u) {
        let ps = task_get_u32(T_PUSH_STEP);
        if ((ps + 1u) % task_get_u32(T_PUSH_INTERVAL) == 0u) {
            stream = 100u;
            let u = rand4();
            let theta = 2.0 * PI * u.x;
            let m = uniform_in(u.y, tp.push_magnitude_lo, tp.push_magnitude_hi);
            state[env_slot(NQ)] += m * cos(theta);
            state[env_slot(NQ + 1u)] += m * sin(theta);
        }
        task_set_u32(T_PUSH_STEP, ps + 1u);
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn post_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    env_id = gid.x;
    if (env_id >= tp.num_envs) {
        return;
    }
    stream = 0u;
    let noisy = (TASK_FLAGS & FLAG_NOISE) != 0u;
    let judging = (tp.flags & FLAG_JUDGE) != 0u;
    // One loop with a single call site of each large routine keeps the compiled kernel small:
    // phase 0 scores the reached state; phase 2 resets, phase 1 observes the reset state.
    var phase = 0u;
    if ((tp.flags & FLAG_FORCE_RESET) != 0u) {
        task_set_u32(T_PUSH_STEP, 0u);
        for (var i = 0u; i < 3u; i++) {
            rdone[env_id * 3u + i] = 0.0;
        }
        for (var i = 0u; i < NTERM; i++) {
            terms[env_id * NTERM + i] = 0.0;
        }
        phase = 2u;
    }
    loop {
        if (phase == 2u) {
            reset_env();
            phase = 1u;
        }
        env_kinematics();
        let s = sensors();
        var done = false;
        var air = vec2<f32>(0.0);
        var step = 0u;
        if (phase == 0u) {
            // Air time accumulates before the observation, then clears on contact.
            let air0 = vec2<f32>(task_get(T_AIR), task_get(T_AIR + 1u));
            air = air0 + vec2<f32>(tp.ctrl_dt);
            task_set(T_AIR, air.x);
            task_set(T_AIR + 1u, air.y);
            if (VARIANT == VARIANT_SIM_FINETUNE) {
                // Booster-Gym clock, advanced before the observation and reward.
                task_set(T_PHASE, (task_get(T_PHASE) + task_get(T_FREQ) * tp.ctrl_dt) % 1.0);
            }
            let term = terminated(s);
            let reward = score(s, term, air0, air);
            step = task_get_u32(T_STEP) + 1u;
            let trunc = !term && step >= tp.episode_length && !judging;
            done = term || trunc;
            rdone[env_id * 3u] = finite_or_zero(reward);
            rdone[env_id * 3u + 1u] = select(0.0, 1.0, term);
            rdone[env_id * 3u + 2u] = select(0.0, 1.0, trunc);
            // The pretraining layout shows a_{t-1} in its action slot (the released code builds
            // the observation before updating last_act); the finetune layout shows a_t.
            if (VARIANT == VARIANT_SIM_FINETUNE) {
                for (var k = 0u; k < NU; k++) {
                    task_set(T_LAST_ACT + k, action(k));
                }
            }
            obs_target = select(1u, 0u, done && !judging);
        } else {
            obs_target = 1u;
        }
        write_observation(s, noisy);
        if (phase == 0u) {
            // Task-state updates after the observation (a finished env is reset below).
            task_set_u32(T_STEP, step);
            task_set(T_AIR, air.x * (1.0 - s.contact.x));
            task_set(T_AIR + 1u, air.y * (1.0 - s.contact.y));
            if (VARIANT != VARIANT_SIM_FINETUNE) {
                for (var k = 0u; k < NU; k++) {
                    task_set(T_LAST_ACT + k, action(k));
                }
                let f = task_get(T_FREQ);
                var ph = vec2<f32>(wrap(task_get(T_PHASE) + 2.0 * PI * f * tp.ctrl_dt), wrap(task_get(T_PHASE + 1u) + 2.0 * PI * f * tp.ctrl_dt));
                let freeze = VARIANT == VARIANT_LOWDIM_JOYSTICK || tp.freeze_phase_without_command != 0u;
                if (freeze && length(command()) <= 0.01) {
                    ph = vec2<f32>(PI, PI);
                }
                task_set(T_PHASE, ph.x);
                task_set(T_PHASE + 1u, ph.y);
            }
            if (tp.resample_steps > 0u) {
                let cs = task_get_u32(T_CMD_STEP) + 1u;
                if (cs > tp.resample_steps) {
                    sample_command();
                    task_set_u32(T_CMD_STEP, 0u);
                } else {
                    task_set_u32(T_CMD_STEP, cs);
                }
            }
        }
        if (done && !judging) {
            phase = 2u;
            continue;
        }
        break;
    }
    task_set_u32(T_COUNTER, task_get_u32(T_COUNTER) + 1u);
}
