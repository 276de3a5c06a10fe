//! The fused host SAC update (`rl::fused`, the CPU default) against the plain burn path
//! (autodiff and burn's AdamW): from the same networks, batches and noise draws, both give the
//! same losses, parameters, temperature and optimizer state after several updates, within f32
//! tolerance; and a checkpoint's optimizer record moves between the paths.

use burn::tensor::{Device, Distribution, Tensor};
use lift::nn::host::HostMlp;
use lift::rl::{Batch, Sac, SacConfig};

const DIMS: (usize, usize, usize) = (7, 9, 3);

fn config(fused: bool) -> SacConfig {
    SacConfig {
        actor_hidden: vec![32, 24],
        critic_hidden: vec![40, 16],
        gamma: 0.97,
        tau: 0.05,
        lr_actor: 2e-3,
        lr_critic: 3e-3,
        lr_alpha: 1e-2,
        target_entropy_coef: 0.5,
        init_log_alpha: -1.0,
        reward_scale: 2.0,
        batch: 64,
        fused,
        actor_output_scale: 1.0,
        actor_init_log_std: None,
        policy_delay: 1,
        log_std_max: lift::rl::dist::LOG_STD_MAX,
        critic_layer_norm: false,
    }
}

fn batch(rows: usize, dev: &Device) -> Batch {
    let (o, p, a) = DIMS;
    let u = |c: usize, lo: f64, hi: f64| Tensor::<2>::random([rows, c], Distribution::Uniform(lo, hi), dev);
    Batch {
        obs: u(o, -2.0, 2.0),
        privileged: u(p, -2.0, 2.0),
        action: u(a, -1.0, 1.0),
        reward: u(1, -1.0, 1.0),
        next_obs: u(o, -2.0, 2.0),
        next_privileged: u(p, -2.0, 2.0),
        // About a fifth of the rows terminated.
        terminated: u(1, 0.0, 1.0).greater_elem(0.8).float(),
    }
}

/// The same values on `dev` (the plain path trains on burn's autodiff device, the fused one on
/// the plain CPU device).
fn on(b: &Batch, dev: &Device) -> Batch {
    b.clone().map(|_, t| Tensor::from_data(t.into_data(), dev))
}

/// Standard-normal noise `[rows, A]` from its own generator (xorshift and Box–Muller), not
/// burn's process-wide one that other tests draw from concurrently.
fn noise(rows: usize, seed: u64, dev: &Device) -> Tensor<2> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let a = DIMS.2;
    let v: Vec<f32> = (0..rows * a)
        .map(|_| ((-2.0 * u().ln()).sqrt() * (std::f64::consts::TAU * u()).cos()) as f32)
        .collect();
    Tensor::from_data(burn::tensor::TensorData::new(v, [rows, a]), dev)
}

fn host_of(sac: &Sac) -> (HostMlp, [HostMlp; 2], [HostMlp; 2]) {
    let c = |x: lift::rl::sac::Critic| x.nets().map(|m| m.to_host());
    (sac.actor().net().to_host(), c(sac.critic()), c(sac.target()))
}

/// Largest |a − b| / (1e-3 + |b|) over two networks' parameters.
fn gap(a: &HostMlp, b: &HostMlp) -> f32 {
    a.tensors()
        .zip(b.tensors())
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs() / (1e-3 + q.abs())))
        .fold(0.0, f32::max)
}

fn assert_same(a: &Sac, b: &Sac, tol: f32, when: &str) {
    let (aa, ac, at) = host_of(a);
    let (ba, bc, bt) = host_of(b);
    let g =
        [gap(&aa, &ba), gap(&ac[0], &bc[0]), gap(&ac[1], &bc[1]), gap(&at[0], &bt[0]), gap(&at[1], &bt[1])];
    assert!(g.iter().all(|&x| x <= tol), "{when}: parameter gaps (actor, q1, q2, target q1, q2) {g:?}");
    let (x, y) = (a.alpha(), b.alpha());
    assert!((x - y).abs() <= tol * y, "{when}: α {x} vs {y}");
}

#[test]
fn fused_and_plain_updates_agree_and_share_checkpoints() {
    let dev = Device::flex();
    let mut fused = Sac::new(config(true), DIMS.0, DIMS.1, DIMS.2, &dev);
    let mut plain = Sac::new(config(false), DIMS.0, DIMS.1, DIMS.2, &dev);
    assert!(fused.is_fused() && !plain.is_fused(), "flex trains fused unless told not to");
    plain.set_networks(fused.actor(), fused.critic(), fused.target(), fused.temperature());
    assert_same(&fused, &plain, 0.0, "start");
    let ad = fused.device.clone();
    let mut moved = 0.0f32;
    let (start, _, _) = host_of(&fused);
    for step in 0..6u64 {
        let b = batch(256, &ad);
        let (n1, n2) = (2 * step, 2 * step + 1);
        let lf = fused.update_with_noise(b.clone(), noise(256, n1, &ad), noise(256, n2, &ad));
        let pd = plain.device.clone();
        let lp = plain.update_with_noise(on(&b, &pd), noise(256, n1, &pd), noise(256, n2, &pd));
        for (name, x, y) in [
            ("critic", lf.critic, lp.critic),
            ("actor", lf.actor, lp.actor),
            ("alpha", lf.alpha, lp.alpha),
            ("alpha value", lf.alpha_value, lp.alpha_value),
            ("entropy", lf.entropy, lp.entropy),
        ] {
            assert!(
                x.is_finite() && (x - y).abs() <= 1e-4 * (1.0 + y.abs()),
                "update {step}: {name} loss {x} vs {y}"
            );
        }
        assert_same(&fused, &plain, 2e-3, &format!("after update {}", step + 1));
        moved = gap(&host_of(&fused).0, &start);
    }
    // The comparison can fail: six updates moved the actor far beyond the tolerance.
    assert!(moved > 0.05, "the actor barely moved ({moved}): the test cannot tell");
    // The fused path's optimizer state, written as burn's records, continues the plain path
    // exactly as its own state does (and the other way round).
    let mut plain2 = Sac::new(config(false), DIMS.0, DIMS.1, DIMS.2, &dev);
    plain2.set_networks(fused.actor(), fused.critic(), fused.target(), fused.temperature());
    let (r0, r1, r2) = fused.optimizer_records();
    plain2.load_optimizer_records(r0, r1, r2).unwrap();
    let mut fused2 = Sac::new(config(true), DIMS.0, DIMS.1, DIMS.2, &dev);
    fused2.set_networks(plain.actor(), plain.critic(), plain.target(), plain.temperature());
    let (r0, r1, r2) = plain.optimizer_records();
    fused2.load_optimizer_records(r0, r1, r2).unwrap();
    let b = batch(256, &ad);
    let mut control = Sac::new(config(false), DIMS.0, DIMS.1, DIMS.2, &dev);
    control.set_networks(fused.actor(), fused.critic(), fused.target(), fused.temperature());
    for s in [&mut fused, &mut plain2, &mut fused2, &mut plain, &mut control] {
        let d = s.device.clone();
        s.update_with_noise(on(&b, &d), noise(256, 100, &d), noise(256, 101, &d));
    }
    assert_same(&fused, &plain2, 2e-3, "fused state continued by the plain path");
    assert_same(&plain, &fused2, 2e-3, "plain state continued by the fused path");
    // Control: fresh optimizer moments end up elsewhere, so the record did carry the state.
    let (fa, _, _) = host_of(&fused);
    let (ca, _, _) = host_of(&control);
    assert!(gap(&ca, &fa) > 0.05, "fresh moments gave the same step: the test cannot tell");
}

#[test]
fn fused_deterministic_actions_are_the_plain_actors_actions() {
    let dev = Device::flex();
    let fused = Sac::new(config(true), DIMS.0, DIMS.1, DIMS.2, &dev);
    let mut plain = Sac::new(config(false), DIMS.0, DIMS.1, DIMS.2, &dev);
    plain.set_networks(fused.actor(), fused.critic(), fused.target(), fused.temperature());
    let ad = fused.device.clone();
    let obs = Tensor::<2>::random([33, DIMS.0], Distribution::Uniform(-3.0, 3.0), &ad);
    let obs_plain = Tensor::<2>::from_data(obs.clone().into_data(), &plain.device);
    let v = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().unwrap();
    // Deterministic actions (the sampled ones share `rl::fused`'s sampler with the update,
    // compared draw for draw above).
    let a = v(fused.act(obs, false));
    let b = v(plain.act(obs_plain, false));
    assert_eq!(a.len(), 33 * DIMS.2);
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-5 && x.abs() <= 1.0, "{x} vs {y}");
    }
}

/// With layer-normalized critics (`SacConfig::critic_layer_norm`) the two paths still compute
/// one update, and the normalization changes it (the same start without it ends elsewhere).
#[test]
fn layer_normalized_critics_agree_on_both_paths() {
    let dev = Device::flex();
    let ln = |fused: bool| SacConfig { critic_layer_norm: true, ..config(fused) };
    let mut fused = Sac::new(ln(true), DIMS.0, DIMS.1, DIMS.2, &dev);
    let mut plain = Sac::new(ln(false), DIMS.0, DIMS.1, DIMS.2, &dev);
    let mut without = Sac::new(config(true), DIMS.0, DIMS.1, DIMS.2, &dev);
    plain.set_networks(fused.actor(), fused.critic(), fused.target(), fused.temperature());
    without.set_networks(fused.actor(), fused.critic(), fused.target(), fused.temperature());
    let ad = fused.device.clone();
    for step in 0..4u64 {
        let b = batch(256, &ad);
        let (n1, n2) = (2 * step, 2 * step + 1);
        let lf = fused.update_with_noise(b.clone(), noise(256, n1, &ad), noise(256, n2, &ad));
        let pd = plain.device.clone();
        let lp = plain.update_with_noise(on(&b, &pd), noise(256, n1, &pd), noise(256, n2, &pd));
        without.update_with_noise(b, noise(256, n1, &ad), noise(256, n2, &ad));
        assert!(
            lf.critic.is_finite() && (lf.critic - lp.critic).abs() <= 1e-4 * (1.0 + lp.critic.abs()),
            "update {step}: critic loss {} vs {}",
            lf.critic,
            lp.critic
        );
        assert_same(&fused, &plain, 2e-3, &format!("after update {}", step + 1));
    }
    let (_, fc, _) = host_of(&fused);
    let (_, wc, _) = host_of(&without);
    assert!(gap(&fc[0], &wc[0]) > 0.01, "the normalization changed nothing: the test cannot tell");
}
