//! The quaternion-integration smoke kernel against the CPU f64 reference.

use glam::DVec3;
use lift::qa::bench::sample_quats;
use lift::robot::spatial::quat_integrate_body;
use lift::sim::kernels::IntegrateQuat;

#[test]
fn integrate_quat_matches_cpu_f64_reference() {
    let Some(ctx) = crate::gpu!() else { return };
    let n = 10_000; // not a multiple of the workgroup size: the tail must be handled
    let (quats, omegas) = sample_quats(n, 42);
    let kernel = IntegrateQuat::new(ctx, &quats, &omegas).unwrap();
    let (steps, sim_dt) = (10u32, 0.002f32);
    kernel.set_params(ctx, steps, sim_dt);
    kernel.run(ctx, 5).unwrap();
    let got = kernel.quats.read(ctx).unwrap();
    let mut worst = 0.0f64;
    for i in 0..n {
        let mut q = quats[i].map(|x| x as f64);
        let w = DVec3::new(omegas[i][0] as f64, omegas[i][1] as f64, omegas[i][2] as f64);
        for _ in 0..steps * 5 {
            q = quat_integrate_body(q, w, sim_dt as f64);
        }
        // q and -q are the same rotation; the kernel keeps the sign, so compare directly.
        let err = (0..4).map(|k| (q[k] - got[i][k] as f64).abs()).fold(0.0, f64::max);
        worst = worst.max(err);
        let norm = got[i].iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-5, "element {i}: |q| = {norm}");
    }
    // 50 f32 steps of |ω| up to 17 rad/s: rounding stays well under 1e-4.
    assert!(worst < 1e-4, "max |q_gpu - q_ref| = {worst}");
}

#[test]
fn integrate_quat_rejects_mismatched_lengths() {
    let Some(ctx) = crate::gpu!() else { return };
    let (q, w) = sample_quats(8, 1);
    let e = IntegrateQuat::new(ctx, &q, &w[..7]).err().expect("must fail").to_string();
    assert!(e.contains("7 angular velocities for 8 quaternions"), "{e}");
}
