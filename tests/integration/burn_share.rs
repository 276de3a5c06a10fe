//! burn and our WGSL kernels share one wgpu device: a burn tensor's buffer is read by our
//! kernel and our kernel writes into a burn tensor's buffer, both without a host round trip.

use burn::tensor::{Tensor, TensorData};
use glam::DVec3;
use lift::gpu::with_tensor_buffer;
use lift::qa::bench::sample_quats;
use lift::robot::spatial::quat_integrate_body;
use lift::sim::kernels::IntegrateQuat;

fn reference(quats: &[[f32; 4]], omegas: &[[f32; 4]], steps: u32, sim_dt: f32) -> Vec<[f64; 4]> {
    quats
        .iter()
        .zip(omegas)
        .map(|(q, w)| {
            let mut q = q.map(|x| x as f64);
            let w = DVec3::new(w[0] as f64, w[1] as f64, w[2] as f64);
            for _ in 0..steps {
                q = quat_integrate_body(q, w, sim_dt as f64);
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
    let (steps, sim_dt) = (20u32, 0.002f32);
    let expect = reference(&quats, &omegas, steps, sim_dt);
    let kernel = IntegrateQuat::new(ctx, &quats, &omegas).unwrap();
    kernel.set_params(ctx, steps, sim_dt);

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

/// The device data path (`VecEnv::step_tensors` on burn's wgpu backend: buffer-to-buffer
/// copies on the shared device) gives bitwise the rows of the host path (read back, uploaded to
/// a CPU backend), auto-resets included.
#[test]
fn the_device_data_path_gives_the_host_paths_rows() {
    use lift::envs::{BatchEnv, TaskConfig, VecEnv};
    let ctx = crate::support::ctx().expect("adapter");
    let gpu = ctx.burn_device().expect("burn shares the device");
    let cpu = burn::tensor::Device::flex();
    let config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let n = 48;
    let mut a = VecEnv::new(ctx, config.clone(), n).unwrap();
    let mut b = VecEnv::new(ctx, config, n).unwrap();
    a.reset(ctx, 5).unwrap();
    b.reset(ctx, 5).unwrap();
    let v = |t: &Tensor<2>| t.clone().into_data().try_to_vec::<f32>().unwrap();
    let bits = |x: Vec<f32>| x.into_iter().map(f32::to_bits).collect::<Vec<_>>();
    let (oa, pa, wa) = a.current_tensors(ctx, &gpu).unwrap();
    let (ob, pb, wb) = b.current_tensors(ctx, &cpu).unwrap();
    assert_eq!(bits(v(&oa)), bits(v(&ob)));
    assert_eq!(bits(v(&pa)), bits(v(&pb)));
    assert_eq!(bits(v(&wa.unwrap())), bits(v(&wb.unwrap())));
    let mut ended = 0;
    for t in 0..60 {
        let act = lift::envs::rng::uniform_actions(n * 12, t, 9, 0);
        let ta = Tensor::<2>::from_data(TensorData::new(act.clone(), [n, 12]), &gpu);
        let tb = Tensor::<2>::from_data(TensorData::new(act, [n, 12]), &cpu);
        let ra = a.step_tensors(ctx, ta, &gpu).unwrap();
        let rb = b.step_tensors(ctx, tb, &cpu).unwrap();
        for (what, x, y) in [
            ("obs", &ra.obs, &rb.obs),
            ("privileged", &ra.privileged, &rb.privileged),
            ("next_obs", &ra.next_obs, &rb.next_obs),
            ("next_privileged", &ra.next_privileged, &rb.next_privileged),
            ("wm_state", ra.wm_state.as_ref().unwrap(), rb.wm_state.as_ref().unwrap()),
            ("next_wm_state", ra.next_wm_state.as_ref().unwrap(), rb.next_wm_state.as_ref().unwrap()),
            ("rdone", &ra.rdone, &rb.rdone),
        ] {
            assert_eq!(bits(v(x)), bits(v(y)), "step {t}: {what}");
        }
        let rd = v(&ra.rdone);
        ended += (0..n).filter(|e| rd[3 * e + 1] != 0.0 || rd[3 * e + 2] != 0.0).count();
    }
    assert!(ended > 0, "no episode ended: the final rows went untested");
}

/// `gpu::dispatches` counts burn's kernel launches and lift's own dispatches exactly: three
/// elementwise operations on burn's wgpu tensors are three launches (no fusion in this build), five
/// dispatches of the quaternion kernel are five. The count is process-wide, so the check runs
/// alone in a child process of this test binary.
#[test]
fn dispatches_are_counted_exactly() {
    use lift::gpu::dispatches::{Dispatches, counted};
    const ALONE: &str = "LIFT_TEST_COUNTING_ALONE";
    if std::env::var_os(ALONE).is_none() {
        let name = "burn_share::dispatches_are_counted_exactly";
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([name, "--exact", "--test-threads=1"])
            .env(ALONE, "1")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains("1 passed"),
            "{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        return;
    }
    let Some(ctx) = crate::gpu!() else { return };
    let dev = ctx.burn_device().unwrap();
    let t = |k: f32| Tensor::<2>::from_data(TensorData::new(vec![k; 64], [8, 8]), &dev);
    let (a, b, c) = (t(0.5), t(0.25), t(2.0));
    let _ = dev.sync();
    let (y, d) = counted(|| ((a + b) * c).exp().into_data().try_to_vec::<f32>().unwrap());
    assert!(y.iter().all(|v| (v - 1.5f32.exp()).abs() < 1e-5), "{y:?}");
    assert_eq!(d, Dispatches { burn: 3, lift: 0 });
    let (quats, omegas) = sample_quats(100, 3);
    let kernel = IntegrateQuat::new(ctx, &quats, &omegas).unwrap();
    kernel.set_params(ctx, 1, 0.002);
    let ((), d) = counted(|| kernel.run(ctx, 5).unwrap());
    assert_eq!(d, Dispatches { burn: 0, lift: 5 });
}
