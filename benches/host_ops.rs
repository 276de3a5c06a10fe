//! Criterion bench of the CPU training path's fused host operations (`nn::host`): the matrix
//! products at the paper critic's shapes on one thread and on the rayon pool, the fused epilogues,
//! one AdamW pass, and a whole critic forward / backward at batch 1,024. Reports elements (or
//! multiply-adds) per second; docs/PERF.md reads GFLOP/s as 2 × MAC/s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lift::nn::host::{AdamW, HostMlp, MlpCache, Threads, bias_swish, matmul, swish_backward};

const ROWS: usize = 1024;

fn critic() -> HostMlp {
    let sizes = vec![121usize, 1024, 512, 256, 1];
    let tensors = sizes
        .windows(2)
        .flat_map(|w| {
            let k = 1.0 / (w[0] as f32).sqrt();
            let weight = (0..w[0] * w[1]).map(|i| k * ((i as f32 * 0.618).fract() - 0.5)).collect();
            [weight, vec![0.01; w[1]]]
        })
        .collect();
    HostMlp::from_tensors(sizes, tensors)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("host/matmul");
    for (m, n, k) in [(ROWS, 1024, 121), (ROWS, 512, 1024), (ROWS, 256, 512), (121, 1024, ROWS)] {
        let a = vec![0.1f32; m * k];
        let b = vec![0.1f32; k * n];
        let mut out = vec![0.0f32; m * n];
        g.throughput(Throughput::Elements((m * n * k) as u64));
        for (name, t) in [("one", Threads::One), ("pool", Threads::Pool)] {
            g.bench_function(format!("{m}x{n}x{k}/{name}"), |bch| {
                bch.iter(|| matmul(&mut out, &a, &b, (m, n, k), false, false, false, t))
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("host/elementwise");
    let n = ROWS * 1024;
    g.throughput(Throughput::Elements(n as u64));
    let (mut z, mut s, mut h) = (vec![0.3f32; n], vec![0.0f32; n], vec![0.0f32; n]);
    let bias = vec![0.1f32; 1024];
    g.bench_function("bias_swish", |b| b.iter(|| bias_swish(&mut z, &mut s, &mut h, &bias)));
    let mut d = vec![0.01f32; n];
    let mut db = vec![0.0f32; 1024];
    g.bench_function("swish_backward", |b| b.iter(|| swish_backward(&mut d, &z, &s, &mut db)));
    let (mut p, grad, mut m1, mut m2) = (vec![0.5f32; n], vec![0.01f32; n], vec![0.0f32; n], vec![0.0f32; n]);
    let mut t = 0;
    g.bench_function("adamw", |b| {
        b.iter(|| {
            t += 1;
            AdamW::default().step(1e-4, t, &mut p, &grad, &mut m1, &mut m2)
        })
    });
    g.finish();
    let net = critic();
    let macs: usize = net.sizes.windows(2).map(|w| w[0] * w[1]).sum::<usize>() * ROWS;
    let x = vec![0.5f32; ROWS * 121];
    let d_out = vec![1e-3f32; ROWS];
    let mut grads = net.zero_grads();
    let mut g = c.benchmark_group("host/critic_1024");
    for (name, t) in [("one", Threads::One), ("pool", Threads::Pool)] {
        let mut cache = MlpCache::default();
        net.forward(&x, ROWS, &mut cache, t);
        g.throughput(Throughput::Elements(macs as u64));
        g.bench_function(format!("forward/{name}"), |b| {
            b.iter(|| net.forward(&x, ROWS, &mut cache, t).len())
        });
        g.throughput(Throughput::Elements(2 * macs as u64));
        g.bench_function(format!("backward/{name}"), |b| {
            b.iter(|| net.backward(&x, &mut cache, &d_out, Some(&mut grads), None, t))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
