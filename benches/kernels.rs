//! Criterion benches of the kernels on the chosen adapter (`LIFT_ADAPTER`, default auto):
//! the quaternion-integration smoke kernel (`lift bench quat` prints the same as JSON) and the
//! simulator's control step (`lift bench sim`), in env-steps (10 physics steps each).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lift::gpu::GpuContext;
use lift::qa::bench::sample_quats;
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

fn bench_sim(c: &mut Criterion) {
    use lift::robot::RobotModel;
    use lift::sim::{SimConfig, Simulator, Terrain};
    let ctx = GpuContext::from_env().expect("an adapter (install mesa-vulkan-drivers for the CPU one)");
    let mut group = c.benchmark_group(format!("sim_control_step/{}", ctx.summary.name));
    group.sample_size(10);
    for robot in ["t1_12dof", "g1_29dof"] {
        let model = RobotModel::load(robot).unwrap();
        let q = model.keyframes.first().map_or_else(|| model.zero_q(), |k| k.q.clone());
        for n in [1024usize, 4096] {
            let sim =
                Simulator::new(&ctx, model.clone(), SimConfig::default(), Terrain::default(), n).unwrap();
            sim.reset_all_to(&ctx, &q).unwrap();
            group.throughput(Throughput::Elements(n as u64));
            group.bench_function(format!("{robot}/envs={n}"), |b| {
                b.iter(|| {
                    sim.step(&ctx, 1);
                    ctx.wait_idle().unwrap();
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench, bench_sim);
criterion_main!(benches);
