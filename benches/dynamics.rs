//! Criterion bench of the CPU f64 reference dynamics per state: CRBA (M), RNEA (C+G) and the
//! Cholesky solve (forward dynamics), for each built-in robot.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use lift::robot::RobotModel;
use lift::robot::dynamics::{bias_forces, forward_dynamics, mass_matrix};

fn bench(c: &mut Criterion) {
    for name in ["t1_12dof", "t1_23dof", "g1_29dof"] {
        let model = RobotModel::load(name).unwrap();
        let q = model.keyframes[0].q.clone();
        let v: Vec<f64> = (0..model.nv).map(|i| 0.1 * (i as f64).sin()).collect();
        let tau = vec![1.0; model.nv];
        let g = DVec3::new(0.0, 0.0, -9.81);
        let mut group = c.benchmark_group(format!("dynamics/{name}"));
        group.bench_function("crba", |b| b.iter(|| mass_matrix(&model, &q)));
        group.bench_function("rnea_bias", |b| b.iter(|| bias_forces(&model, &q, &v, g)));
        group.bench_function("forward_dynamics", |b| b.iter(|| forward_dynamics(&model, &q, &v, &tau, g)));
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
