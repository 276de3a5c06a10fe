//! Criterion bench of the quaternion-integration smoke kernel: elements/s on the chosen adapter
//! (`LIFT_ADAPTER`, default auto). `lift bench quat` runs the same code and prints JSON.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lift::bench::sample_quats;
use lift::gpu::GpuContext;
use lift::sim::kernels::IntegrateQuat;

fn bench(c: &mut Criterion) {
    let ctx = GpuContext::from_env().expect("an adapter (install mesa-vulkan-drivers for the CPU one)");
    let mut group = c.benchmark_group(format!("integrate_quat/{}", ctx.summary.name));
    group.sample_size(10);
    for n in [1usize << 14, 1 << 18, 1 << 20] {
        let (q, w) = sample_quats(n, 7);
        let kernel = IntegrateQuat::new(&ctx, &q, &w).unwrap();
        let steps = 10;
        kernel.set_params(&ctx, steps, 0.002);
        group.throughput(Throughput::Elements(n as u64 * steps as u64));
        group.bench_function(format!("n={n}"), |b| b.iter(|| kernel.run(&ctx, 1).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
