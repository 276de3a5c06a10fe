//! A training-step probe for choosing the burn backend: SAC's MLP at the paper's critic size
//! trained with AdamW on random regression data, timed per update. Written once against
//! `burn::tensor::Device`; the device decides the backend (wgpu, flex, ndarray).

use burn::optim::{AdamWConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};

use crate::rl::sac::Mlp;

/// Seconds per AdamW update of an MLP `sizes` on a batch of `batch` rows (after `warmup`
/// updates), and the final loss (to show the updates learn).
pub fn time_updates(
    device: &Device,
    sizes: &[usize],
    batch: usize,
    warmup: usize,
    updates: usize,
) -> (f64, f32) {
    let dev = device.clone().autodiff();
    let (d_in, d_out) = (sizes[0], *sizes.last().unwrap());
    let mut model = Mlp::new(sizes, &dev);
    let mut optim = AdamWConfig::new().init();
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut rand = |n: usize| -> Vec<f32> {
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            })
            .collect()
    };
    let x = Tensor::<2>::from_data(TensorData::new(rand(batch * d_in), [batch, d_in]), &dev);
    let y = Tensor::<2>::from_data(TensorData::new(rand(batch * d_out), [batch, d_out]), &dev);
    let mut loss_value = 0.0;
    let mut t0 = std::time::Instant::now();
    for i in 0..warmup + updates {
        if i == warmup {
            let _ = device.sync();
            t0 = std::time::Instant::now();
        }
        let err = model.forward(x.clone()) - y.clone();
        let loss = (err.clone() * err).mean();
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-3, model, grads);
        if i + 1 == warmup + updates {
            loss_value = loss.into_scalar::<f32>();
        }
    }
    let _ = device.sync();
    (t0.elapsed().as_secs_f64() / updates as f64, loss_value)
}

/// Seconds per full SAC update (`Sac::update`: critics, actor, α, Polyak targets) with the
/// networks and batch of `config`, for observation/privileged/action sizes `dims`, on a fixed
/// random batch (after `warmup` updates). The losses are read back every update, as training
/// does.
pub fn time_sac_updates(
    device: &Device,
    config: &crate::rl::SacConfig,
    dims: (usize, usize, usize),
    warmup: usize,
    updates: usize,
) -> f64 {
    use crate::rl::replay::Batch;
    use crate::rl::sac::Sac;
    let (o, p, a) = dims;
    let mut sac = Sac::new(config.clone(), o, p, a, device);
    let dev = sac.device.clone();
    let b = config.batch;
    let uniform = |cols: usize, lo: f64, hi: f64| {
        Tensor::<2>::random([b, cols], burn::tensor::Distribution::Uniform(lo, hi), &dev)
    };
    let batch = || Batch {
        obs: uniform(o, -1.0, 1.0),
        privileged: uniform(p, -1.0, 1.0),
        action: uniform(a, -1.0, 1.0),
        reward: uniform(1, 0.0, 0.1),
        next_obs: uniform(o, -1.0, 1.0),
        next_privileged: uniform(p, -1.0, 1.0),
        terminated: uniform(1, 0.0, 1.0).greater_elem(0.98).float(),
    };
    let fixed = batch();
    let mut t0 = std::time::Instant::now();
    for i in 0..warmup + updates {
        if i == warmup {
            let _ = device.sync();
            t0 = std::time::Instant::now();
        }
        sac.update(fixed.clone());
    }
    let _ = device.sync();
    t0.elapsed().as_secs_f64() / updates as f64
}

/// Seconds of the matrix products alone of one fused SAC update (`rl::fused::update_flops`
/// counts them), run on scratch buffers in the update's own pattern: the actor's products on
/// the rayon pool, each critic's on its own thread beside its twin. The update's time over this
/// is what everything that is not a product costs (after `warmup` rounds, mean of `reps`). With
/// a `policy_delay` of d the actor's step (its forward at the observations, the critics at its
/// actions, its backward) runs in every d-th round only, as in the update.
pub fn time_update_products(
    dims: (usize, usize, usize),
    actor_hidden: &[usize],
    critic_hidden: &[usize],
    rows: usize,
    policy_delay: usize,
    warmup: usize,
    reps: usize,
) -> f64 {
    use crate::nn::host::{Threads, matmul};
    let (o, p, a) = dims;
    let chain = |input: usize, hidden: &[usize], out: usize| -> Vec<usize> {
        std::iter::once(input).chain(hidden.iter().copied()).chain(std::iter::once(out)).collect()
    };
    let (sa, sc) = (chain(o, actor_hidden, 2 * a), chain(p + a, critic_hidden, 1));
    let widest = sa.iter().chain(&sc).copied().max().unwrap_or(1);
    let buf = || vec![0.5f32; rows.max(widest) * widest];
    // Forward, backward with weight gradients (and input gradients below the first layer), and
    // backward with input gradients only (the first layer's `first_cols` columns of them).
    let fwd = |s: &[usize], x: &mut [f32], y: &mut [f32], w: &[f32], t: Threads| {
        for win in s.windows(2) {
            matmul(y, x, w, (rows, win[1], win[0]), false, false, false, t);
        }
    };
    let bwd = |s: &[usize],
               x: &mut [f32],
               y: &mut [f32],
               w: &[f32],
               weights: bool,
               first_cols: usize,
               t: Threads| {
        for (i, win) in s.windows(2).enumerate().rev() {
            let (k, n) = (win[0], win[1]);
            if weights {
                matmul(y, x, w, (k, n, rows), true, false, false, t);
            }
            if i > 0 {
                matmul(y, x, w, (rows, k, n), false, true, false, t);
            } else if first_cols > 0 {
                matmul(y, x, w, (rows, first_cols, n), false, true, false, t);
            }
        }
    };
    let (mut ax, mut ay, aw) = (buf(), buf(), buf());
    let mut c: [(Vec<f32>, Vec<f32>, Vec<f32>); 2] = [(buf(), buf(), buf()), (buf(), buf(), buf())];
    let mut once = |actor_step: bool| {
        fwd(&sa, &mut ax, &mut ay, &aw, Threads::Pool);
        let [c0, c1] = &mut c;
        let critic = |(x, y, w): &mut (Vec<f32>, Vec<f32>, Vec<f32>)| {
            fwd(&sc, x, y, w, Threads::One); // target
            fwd(&sc, x, y, w, Threads::One); // critic step
            bwd(&sc, x, y, w, true, 0, Threads::One);
        };
        rayon::join(|| critic(c0), || critic(c1));
        if !actor_step {
            return;
        }
        fwd(&sa, &mut ax, &mut ay, &aw, Threads::Pool);
        let through = |(x, y, w): &mut (Vec<f32>, Vec<f32>, Vec<f32>)| {
            fwd(&sc, x, y, w, Threads::One);
            bwd(&sc, x, y, w, false, a, Threads::One);
        };
        rayon::join(|| through(c0), || through(c1));
        bwd(&sa, &mut ax, &mut ay, &aw, true, 0, Threads::Pool);
    };
    let d = policy_delay.max(1);
    for i in 0..warmup {
        once(i % d == 0);
    }
    let t0 = std::time::Instant::now();
    for i in 0..reps {
        once(i % d == 0);
    }
    t0.elapsed().as_secs_f64() / reps.max(1) as f64
}
