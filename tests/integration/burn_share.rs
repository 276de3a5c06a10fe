//! burn and our WGSL kernels share one wgpu device: a burn tensor's buffer is read by our
//! kernel and our kernel writes into a burn tensor's buffer, both without a host round trip.

use burn::tensor::{Tensor, TensorData};
use glam::DVec3;
use lift::bench::sample_quats;
use lift::gpu::with_tensor_buffer;
use lift::robot::spatial::quat_integrate_body;
use lift::sim::kernels::IntegrateQuat;

fn reference(quats: &[[f32; 4]], omegas: &[[f32; 4]], steps: u32, dt: f32) -> Vec<[f64; 4]> {
    quats
        .iter()
        .zip(omegas)
        .map(|(q, w)| {
            let mut q = q.map(|x| x as f64);
            let w = DVec3::new(w[0] as f64, w[1] as f64, w[2] as f64);
            for _ in 0..steps {
                q = quat_integrate_body(q, w, dt as f64);
            }
            q
        })
        .collect()
}

fn max_err(a: &[[f64; 4]], b: &[f32]) -> f64 {
    a.iter().flatten().zip(b).map(|(x, y)| (x - *y as f64).abs()).fold(0.0, f64::max)
}

#[test]
fn burn_tensor_and_wgsl_kernel_exchange_buffers_on_device() {
    let Some(ctx) = crate::gpu!() else { return };
    let device = ctx.burn_device().expect("burn shares the device");
    let n = 1000;
    let (quats, omegas) = sample_quats(n, 3);
    let (steps, dt) = (20u32, 0.002f32);
    let expect = reference(&quats, &omegas, steps, dt);
    let kernel = IntegrateQuat::new(ctx, &quats, &omegas).unwrap();
    kernel.set_params(ctx, steps, dt);

    // burn -> kernel: burn computes ω = 2 · (ω/2) on the device; our kernel reads that buffer.
    let half: Vec<f32> = omegas.iter().flatten().map(|x| x * 0.5).collect();
    let omega_t = Tensor::<2>::from_data(TensorData::new(half, [n, 4]), &device).mul_scalar(2.0);
    with_tensor_buffer(&omega_t, |omega_binding| {
        let group =
            kernel.bind_external(ctx, omega_binding, kernel.quats.raw().as_entire_buffer_binding()).unwrap();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            kernel.encode_with(&mut pass, &group);
        }
        ctx.queue.submit([enc.finish()]);
    })
    .unwrap();
    let got = kernel.quats.read(ctx).unwrap();
    let flat: Vec<f32> = got.iter().flatten().copied().collect();
    let e = max_err(&expect, &flat);
    assert!(e < 1e-5, "kernel reading burn's ω: max error {e}");

    // kernel -> burn: our kernel integrates in a burn tensor's buffer (filled by a device-side
    // copy), and burn then computes with what our kernel wrote.
    let out_t = Tensor::<2>::empty([n, 4], &device);
    with_tensor_buffer(&out_t, |out_binding| {
        let staging = lift::gpu::GpuBuffer::from_slice(ctx, "start quats", &quats).unwrap();
        let group = kernel
            .bind_external(ctx, kernel.omegas.raw().as_entire_buffer_binding(), out_binding.clone())
            .unwrap();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(
            staging.raw(),
            0,
            out_binding.buffer,
            out_binding.offset,
            staging.byte_size(),
        );
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            kernel.encode_with(&mut pass, &group);
        }
        ctx.queue.submit([enc.finish()]);
    })
    .unwrap();
    // burn op on our kernel's output: |q|² per row must be 1, and the values match the reference.
    let norms = out_t.clone().powi_scalar(2).sum_dim(1).into_data().try_into_vec::<f32>().unwrap();
    assert_eq!(norms.len(), n);
    assert!(norms.iter().all(|x| (x - 1.0).abs() < 1e-5), "norms {:?}", &norms[..4]);
    let vals = out_t.into_data().try_into_vec::<f32>().unwrap();
    let e = max_err(&expect, &vals);
    assert!(e < 1e-5, "burn reading our kernel's output: max error {e}");
}
