//! The RL stack learns: SAC solves the batched pendulum swing-up (Pendulum-v1 scale: 200-step
//! episodes, returns from about −1500 for a random policy to about −150 for a good one).

use lift::envs::pendulum::{PendulumEnv, reference_step};
use lift::rl::check::{PendulumRun, learn_pendulum, learn_pendulum_with};

#[test]
fn pendulum_kernel_matches_gymnasium_dynamics_and_truncates_at_200_steps() {
    let Some(ctx) = crate::gpu!() else { return };
    let n = 16;
    let mut env = PendulumEnv::new(ctx, n).unwrap();
    env.reset(ctx, 3).unwrap();
    let start: Vec<[f32; 2]> = (0..n).map(|e| [-3.0 + 0.4 * e as f32, -8.0 + e as f32]).collect();
    env.write_state(ctx, &start).unwrap();
    let actions: Vec<f32> = (0..n).map(|e| -1.0 + 2.0 * e as f32 / (n - 1) as f32).collect();
    env.step(ctx, &actions).unwrap();
    let s = env.read_state(ctx).unwrap();
    let rd = env.rdone.read(ctx).unwrap();
    let obs = env.cur.read(ctx).unwrap();
    for e in 0..n {
        let (th, thd, r) = reference_step(start[e][0] as f64, start[e][1] as f64, 2.0 * actions[e] as f64);
        assert!(
            (s[e][0] as f64 - th).abs() < 1e-5 && (s[e][1] as f64 - thd).abs() < 1e-5,
            "env {e}: {:?} vs {th}, {thd}",
            s[e]
        );
        assert!(
            (rd[3 * e] as f64 - r).abs() < 1e-4 * (1.0 + r.abs()),
            "env {e}: reward {} vs {r}",
            rd[3 * e]
        );
        assert!((obs[3 * e] as f64 - th.cos()).abs() < 1e-5 && (obs[3 * e + 2] as f64 - thd).abs() < 1e-5);
    }
    for t in 1..200 {
        env.step(ctx, &vec![0.0; n]).unwrap();
        let rd = env.rdone.read(ctx).unwrap();
        let truncated = (0..n).all(|e| rd[3 * e + 2] == 1.0 && rd[3 * e + 1] == 0.0);
        assert_eq!(truncated, t == 199, "step {}", t + 1);
    }
}

/// SAC on the pendulum, on the training backend `auto` picks (flex with the fused host
/// operations on a CPU adapter), or on the one `LIFT_TEST_TRAIN_BACKEND` names (`wgpu`: burn's
/// fused wgpu backend; too slow on lavapipe for CI, run by hand: docs/PERF.md).
#[test]
fn sac_solves_the_pendulum_swing_up() {
    let Some(ctx) = crate::gpu!() else { return };
    let choice = match std::env::var("LIFT_TEST_TRAIN_BACKEND") {
        Ok(v) => v.parse().expect("LIFT_TEST_TRAIN_BACKEND"),
        Err(_) => Default::default(),
    };
    let device = ctx.train_device(lift::gpu::TrainBackend::resolve(choice, ctx)).unwrap();
    let report = learn_pendulum(ctx, &device, &PendulumRun::default()).unwrap();
    println!("{}", serde_json::to_string(&report).unwrap());
    assert!(report.eval_return >= -250.0, "mean evaluation return {} < −250", report.eval_return);
    // The CPU backend learns through the fused host operations by default (rl::fused).
    assert_eq!(report.fused, device == burn::tensor::Device::flex(), "fused path on flex only");
}

/// A host learner's pendulum check: a random or untrained policy scores about −1,200 to
/// −1,500 over 200 steps, one that swings up and balances from most starts above −400. A
/// learner with a wrong sign, a broken ratio, advantage or projection does not get there.
fn host_learner_check<L: lift::rl::host_run::HostLearner>() {
    let Some(ctx) = crate::gpu!() else { return };
    let report = learn_pendulum_with::<L>(ctx, 32).unwrap();
    println!("{}", serde_json::to_string(&report).unwrap());
    assert!(
        report.eval_return >= -400.0,
        "{}: mean evaluation return {} < −400",
        L::ALGO,
        report.eval_return
    );
    assert!(
        report.eval_return > report.initial_return + 400.0,
        "{}: return {} against {} before training",
        L::ALGO,
        report.eval_return,
        report.initial_return
    );
}

#[test]
fn ppo_learns_the_pendulum_swing_up() {
    host_learner_check::<lift::rl::ppo::Ppo>();
}

#[test]
fn fasttd3_learns_the_pendulum_swing_up() {
    host_learner_check::<lift::rl::fasttd3::FastTd3>();
}

/// Mean length of every env's first episode under zero actions (the PD controller holding the
/// default pose), on `env` from `seed`: the baseline a learner has to beat.
fn zero_policy_length(
    ctx: &lift::gpu::GpuContext,
    env: &mut lift::envs::VecEnv,
    seed: u32,
    max: usize,
) -> f64 {
    use lift::envs::BatchEnv;
    let n = env.num_envs();
    let lift::envs::Dims { action: a, .. } = env.dims();
    env.reset(ctx, seed).unwrap();
    let mut len = vec![0usize; n];
    let mut open = vec![true; n];
    for _ in 0..max {
        let r = env.step_rows(ctx, &vec![0.0; n * a]).unwrap();
        for e in 0..n {
            if !open[e] {
                continue;
            }
            len[e] += 1;
            if r.terminated[e] != 0.0 || r.truncated[e] != 0.0 {
                open[e] = false;
            }
        }
        if !open.iter().any(|o| *o) {
            break;
        }
    }
    len.iter().sum::<usize>() as f64 / n as f64
}

/// A CI-sized learning check for the humanoid: `lift pretrain --preset cpu-walk` (the walking
/// recipe, on the fused CPU path) from a fixed seed for `STEPS` env steps, in its own process
/// (the initial weights come from burn's seeded generator, which tests running beside it would
/// draw from), then its final deterministic evaluation (64 envs, seed 1000) against the zero
/// policy on the same 64 episodes. A learner that does not learn stays near the zero policy (the
/// recipe starts at μ ≈ 0, the default pose). The check trains the recipe with one-step returns
/// (`n_step = 1` from a config file), whose early curve takes off sooner: measured (seed 0) 59
/// steps at 450 k env steps (the zero policy: about 55), 339 at 1.02 M on 256 envs, where the
/// recipe's 3-step returns stand 209 at 1.02 M and overtake it from 3 M on (docs/PERF.md, "A
/// walking T1 on this CPU"); so the check runs 1.02 M env steps (about 5 minutes on two cores)
/// and asks for 3× the zero policy. With the recipe's layer-normalized critics (since session
/// 17) it measured 323 steps against the zero policy's 58 on these 64 episodes (5.6×). The n-step returns themselves are checked against returns
/// worked out by hand (`rl::nstep`'s unit test).
#[test]
fn sac_humanoid_stands_clearly_longer_than_the_zero_policy_after_a_short_run() {
    const STEPS: usize = 1_024_000;
    const MARGIN: f64 = 3.0;
    let Some(ctx) = crate::gpu!() else { return };
    let dir = crate::support::scratch("rl_learning", "humanoid");
    let one_step = dir.join("one_step.toml");
    std::fs::write(&one_step, "[train]\nn_step = 1\n").unwrap();
    let out = crate::support::run_ok(
        crate::support::lift()
            .args(["pretrain", "--task", "t1-lowdim-joystick", "--preset", "cpu-walk", "--seed", "0"])
            .arg("--config")
            .arg(&one_step)
            .args(["--steps", &STEPS.to_string(), "--eval-every", "0", "--eval-envs", "64"])
            .args(["--checkpoint-every", "0", "--no-tensorboard", "--backend", "flex", "--out"])
            .arg(dir.join("run")),
    );
    let report = crate::support::last_json(&out);
    let trained = report["eval"]["mean_length"].as_f64().unwrap();
    let task = lift::envs::TaskConfig::preset("t1-lowdim-joystick").unwrap();
    let sim = lift::envs::VecEnv::default_sim(&task);
    let max = task.episode_length as usize;
    let mut env = lift::envs::VecEnv::with_sim(ctx, task, sim, 64).unwrap();
    let zero = zero_policy_length(ctx, &mut env, 1000, max);
    println!("trained {trained} (return {}), zero policy {zero}", report["eval"]["mean_return"]);
    assert!(
        trained >= MARGIN * zero,
        "mean episode length {trained} after {STEPS} env steps, zero policy {zero}: not {MARGIN}× longer"
    );
}
