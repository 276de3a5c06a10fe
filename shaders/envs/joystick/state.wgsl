// Per-env access of the joystick task kernel: the invocation's env, task-state slots (T_*,
// generated from src/envs/joystick/abi.rs), simulator state, actions, the counter-based RNG, the
// record writer `put` and the reward-term recorder `term`.

const PI: f32 = 3.14159265358979;

var<private> env_id: u32;
// 0: observations go to `next` (a finished episode's final row), 1: to `cur`.
var<private> obs_target: u32;
// RNG stream counter within one invocation.
var<private> stream: u32;

// Env count (the generated kinematics reads the state buffer through it).
fn num_envs() -> u32 {
    return tp.num_envs;
}

// Index of slot `slot` of this env in a slot-major buffer ([slot][env]: the task state and the
// simulator state).
fn env_slot(slot: u32) -> u32 {
    return slot * tp.num_envs + env_id;
}

fn task_get(slot: u32) -> f32 {
    return task[env_slot(slot)];
}

fn task_set(slot: u32, x: f32) {
    task[env_slot(slot)] = x;
}

fn task_get_u32(slot: u32) -> u32 {
    return bitcast<u32>(task[env_slot(slot)]);
}

fn task_set_u32(slot: u32, x: u32) {
    task[env_slot(slot)] = bitcast<f32>(x);
}

// Joint angle and velocity of actuated joint k. (Read from the state buffer: private arrays
// indexed by a loop counter would be per-invocation scratch memory, which lavapipe makes
// expensive to even set up.)
fn joint_pos(k: u32) -> f32 {
    return state[env_slot(joints[k].q_index)];
}

fn joint_vel(k: u32) -> f32 {
    return state[env_slot(NQ + joints[k].v_index)];
}

fn finite_or_zero(x: f32) -> f32 {
    return select(0.0, x, x == x && abs(x) < 3.0e38);
}

fn action(k: u32) -> f32 {
    return clamp(finite_or_zero(actions[env_id * NU + k]), -1.0, 1.0);
}

// Four fresh uniforms in [0, 1) for this env and control step.
fn rand4() -> vec4<f32> {
    let u = rng_uniform4(vec4<u32>(env_id, task_get_u32(T_COUNTER), tp.seed, stream));
    stream += 1u;
    return u;
}

// A uniform draw u in [0, 1) mapped to [lo, hi).
fn uniform_in(u: f32, lo: f32, hi: f32) -> f32 {
    return lo + (hi - lo) * u;
}

// Truncating-fmod angle wrap of the released code: correct for x >= -pi.
fn wrap(x: f32) -> f32 {
    return (x + PI) % (2.0 * PI) - PI;
}

// Store entry i of this env's record (actor | privileged | world-model rows, the OBS_* / PRIV_*
// / WM_* offsets of the generated include) in `next` or `cur`, non-finite values as 0.
fn put(i: u32, x: f32) {
    let idx = env_id * tp.row + i;
    if (obs_target == 0u) {
        next[idx] = finite_or_zero(x);
    } else {
        cur[idx] = finite_or_zero(x);
    }
}

// The same value at actor index i and in the actor copies that start the privileged and
// world-model rows (the normalized layouts; the layout table guarantees the copies' offsets).
fn put_copies(i: u32, x: f32) {
    put(i, x);
    put(OBS_DIM + i, x);
    put(OBS_DIM + PRIV_DIM + i, x);
}

// Normalization of the finetune layouts: 2 (x - lo) / (hi - lo) - 1.
fn to_unit_range(x: f32, lo: f32, hi: f32) -> f32 {
    return 2.0 * (x - lo) / (hi - lo) - 1.0;
}

// Weighted sum of the reward terms of the current scoring call.
var<private> reward_total: f32;

// Record unscaled term i (for logging) and add its weighted value to the total. Called with
// constant indices only: a private array indexed by a loop counter would be scratch memory.
fn term(i: u32, x: f32) {
    let v = finite_or_zero(x);
    terms[env_id * NTERM + i] = v;
    reward_total += scales[i] * v;
}
