//! A training-step probe for choosing the burn backend: SAC's MLP at the paper's critic size
//! trained with AdamW on random regression data, timed per update. Written once against
//! `burn::tensor::Device`; the device decides the backend (wgpu, flex, ndarray).

use burn::optim::{AdamWConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};

use super::sac::Mlp;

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
    config: &super::sac::SacConfig,
    dims: (usize, usize, usize),
    warmup: usize,
    updates: usize,
) -> f64 {
    use super::replay::Batch;
    use super::sac::Sac;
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
