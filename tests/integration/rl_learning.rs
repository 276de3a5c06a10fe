//! The RL stack learns: SAC solves the batched pendulum swing-up (Pendulum-v1 scale: 200-step
//! episodes, returns from about −1500 for a random policy to about −150 for a good one).

use lift::envs::pendulum::{PendulumEnv, reference_step};
use lift::rl::check::{PendulumRun, learn_pendulum};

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

#[test]
fn sac_solves_the_pendulum_swing_up() {
    let Some(ctx) = crate::gpu!() else { return };
    let device = ctx.train_device(lift::gpu::TrainBackend::resolve(Default::default(), ctx)).unwrap();
    let report = learn_pendulum(ctx, &device, &PendulumRun::default()).unwrap();
    println!("{}", serde_json::to_string(&report).unwrap());
    assert!(report.eval_return >= -250.0, "mean evaluation return {} < −250", report.eval_return);
    // The CPU backend learns through the fused host operations by default (rl::fused).
    assert_eq!(report.fused, device == burn::tensor::Device::flex(), "fused path on flex only");
}
