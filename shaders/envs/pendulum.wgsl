// Batched pendulum swing-up with Gymnasium Pendulum-v1's dynamics and reward (defaults g = 10,
// m = 1, l = 1, ctrl_dt = 0.05, |θ̇| ≤ 8, |u| ≤ 2, 200-step episodes, truncation only), plus a
// viscous joint friction (0 by default) and a reward-only mode for imagined transitions. A learning check
// for the RL stack, laid out like the humanoid tasks. One invocation per env.
// Bindings (group 0):
//   0 pp      uniform PendulumParams
//   1 state   storage rw   [4][N]: θ, θ̇, step (u32 bits), counter (u32 bits)
//   2 actions storage read [N][1] in [−1, 1] (scaled by max_torque)
//   3 cur     storage rw   [N][3]: (cos θ, sin θ, θ̇) to act on
//   4 next    storage rw   [N][3]: a finished episode's final observation
//   5 rdone   storage rw   [N][3]: reward, terminated (always 0), truncated
//!include common/rng.wgsl

struct PendulumParams {
    num_envs: u32,
    seed: u32,
    episode_length: u32,
    force_reset: u32,
    ctrl_dt: f32,
    gravity: f32,
    mass: f32,
    length: f32,
    max_speed: f32,
    max_torque: f32,
    mode: u32,
    damping: f32,
}

@group(0) @binding(0) var<uniform> pp: PendulumParams;
@group(0) @binding(1) var<storage, read_write> state: array<f32>;
@group(0) @binding(2) var<storage, read> actions: array<f32>;
@group(0) @binding(3) var<storage, read_write> cur: array<f32>;
@group(0) @binding(4) var<storage, read_write> next: array<f32>;
@group(0) @binding(5) var<storage, read_write> rdone: array<f32>;

const WORKGROUP_SIZE: u32 = 64u;
const PI: f32 = 3.14159265358979;

fn slot(s: u32, e: u32) -> u32 {
    return s * pp.num_envs + e;
}

fn angle_normalize(x: f32) -> f32 {
    let y = (x + PI) - 2.0 * PI * floor((x + PI) / (2.0 * PI));
    return y - PI;
}

fn write_obs(e: u32, to_cur: bool, th: f32, thd: f32) {
    let o = vec3<f32>(cos(th), sin(th), thd);
    for (var k = 0u; k < 3u; k++) {
        if (to_cur) {
            cur[e * 3u + k] = o[k];
        } else {
            next[e * 3u + k] = o[k];
        }
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step(@builtin(global_invocation_id) gid: vec3<u32>) {
    let e = gid.x;
    if (e >= pp.num_envs) {
        return;
    }
    let counter = bitcast<u32>(state[slot(3u, e)]);
    var th = state[slot(0u, e)];
    var thd = state[slot(1u, e)];
    var done = pp.force_reset != 0u;
    if (!done) {
        let a = actions[e];
        let u = clamp(select(0.0, a, a == a), -1.0, 1.0) * pp.max_torque;
        let cost = angle_normalize(th) * angle_normalize(th) + 0.1 * thd * thd + 0.001 * u * u;
        if (pp.mode == 1u) {
            // Reward only: the cost of this state and action, nothing stepped.
            rdone[e * 3u] = -cost;
            rdone[e * 3u + 1u] = 0.0;
            rdone[e * 3u + 2u] = 0.0;
            return;
        }
        let g = pp.gravity;
        let l = pp.length;
        let acc = 3.0 * g / (2.0 * l) * sin(th) + 3.0 / (pp.mass * l * l) * (u - pp.damping * thd);
        thd = clamp(thd + acc * pp.ctrl_dt, -pp.max_speed, pp.max_speed);
        th = th + thd * pp.ctrl_dt;
        let step = bitcast<u32>(state[slot(2u, e)]) + 1u;
        done = step >= pp.episode_length;
        rdone[e * 3u] = -cost;
        rdone[e * 3u + 1u] = 0.0;
        rdone[e * 3u + 2u] = select(0.0, 1.0, done);
        write_obs(e, !done, th, thd);
        state[slot(2u, e)] = bitcast<f32>(step);
    } else {
        for (var k = 0u; k < 3u; k++) {
            rdone[e * 3u + k] = 0.0;
        }
    }
    if (done) {
        let r = rng_uniform4(vec4<u32>(e, counter, pp.seed, 7u));
        th = PI * (2.0 * r.x - 1.0);
        thd = 2.0 * r.y - 1.0;
        state[slot(2u, e)] = bitcast<f32>(0u);
        write_obs(e, true, th, thd);
    }
    state[slot(0u, e)] = th;
    state[slot(1u, e)] = thd;
    state[slot(3u, e)] = bitcast<f32>(counter + 1u);
}
