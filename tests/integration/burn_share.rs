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

/// Two t1-lowdim-sim-finetune envs of `n`, reset with the same `seed`: one for the device data
/// path, one for the host path.
fn twin_envs(ctx: &lift::gpu::GpuContext, n: usize, seed: u32) -> (lift::envs::VecEnv, lift::envs::VecEnv) {
    use lift::envs::{TaskConfig, VecEnv};
    let config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let mut a = VecEnv::new(ctx, config.clone(), n).unwrap();
    let mut b = VecEnv::new(ctx, config, n).unwrap();
    a.reset(ctx, seed).unwrap();
    b.reset(ctx, seed).unwrap();
    (a, b)
}

/// The device data path (`VecEnv::step_tensors` on burn's wgpu backend: buffer-to-buffer
/// copies on the shared device) gives bitwise the rows of the host path (read back, uploaded to
/// a CPU backend), auto-resets included.
#[test]
fn the_device_data_path_gives_the_host_paths_rows() {
    use lift::envs::BatchEnv;
    let ctx = crate::support::ctx().expect("adapter");
    let gpu = ctx.burn_device().expect("burn shares the device");
    let cpu = burn::tensor::Device::flex();
    let n = 48;
    let (mut a, mut b) = twin_envs(ctx, n, 5);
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

/// Set in a child process of this test binary that runs one counting test alone.
const ALONE: &str = "LIFT_TEST_COUNTING_ALONE";
/// Set (with `ALONE`) where the child turns burn's fusers off first.
const FUSION_OFF: &str = "LIFT_TEST_FUSION_OFF";

/// Run the test `name` alone in a child process of this test binary (the counters are
/// process-wide), with `vars` set, and check that it passed.
fn run_alone(name: &str, vars: &[(&str, &str)]) {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([name, "--exact", "--test-threads=1"])
        .env(ALONE, "1")
        .envs(vars.iter().copied())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "{name} {vars:?}: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// In the parent, run the test `name` alone in a child process twice, with burn's fusers on and
/// off, and return `None`; in the child, apply the setting it was started with (before any tensor
/// operation) and return whether fusion is off.
fn alone_with_each_fusion_setting(name: &str) -> Option<bool> {
    use lift::gpu::tuning::{Fusion, TuneSettings, configure};
    if std::env::var_os(ALONE).is_none() {
        run_alone(name, &[]);
        run_alone(name, &[(FUSION_OFF, "1")]);
        return None;
    }
    let off = std::env::var_os(FUSION_OFF).is_some();
    let fusion = if off { Fusion::Off } else { Fusion::On };
    configure(&TuneSettings { fusion, ..Default::default() }).unwrap();
    assert_eq!(lift::gpu::tuning::fusion(), fusion);
    Some(off)
}

/// `gpu::dispatches` counts burn's kernel launches and lift's own dispatches exactly: three
/// elementwise operations on burn's wgpu tensors are one fused launch, or three with the fusers
/// turned off (`gpu::tuning::Fusion::Off`); five dispatches of the quaternion kernel are five.
/// The count is process-wide, so the check runs alone in a child process of this test binary,
/// once with each fusion setting.
#[test]
fn dispatches_are_counted_exactly() {
    use lift::gpu::dispatches::{Dispatches, counted};
    let Some(off) = alone_with_each_fusion_setting("burn_share::dispatches_are_counted_exactly") else {
        return;
    };
    let Some(ctx) = crate::gpu!() else { return };
    let dev = ctx.burn_device().unwrap();
    let t = |k: f32| Tensor::<2>::from_data(TensorData::new(vec![k; 64], [8, 8]), &dev);
    let (a, b, c) = (t(0.5), t(0.25), t(2.0));
    let _ = dev.sync();
    let (y, d) = counted(|| ((a + b) * c).exp().into_data().try_to_vec::<f32>().unwrap());
    assert!(y.iter().all(|v| (v - 1.5f32.exp()).abs() < 1e-5), "{y:?}");
    assert_eq!(d, Dispatches { burn: if off { 3 } else { 1 }, lift: 0 });
    let (quats, omegas) = sample_quats(100, 3);
    let kernel = IntegrateQuat::new(ctx, &quats, &omegas).unwrap();
    kernel.set_params(ctx, 1, 0.002);
    let ((), d) = counted(|| kernel.run(ctx, 5).unwrap());
    assert_eq!(d, Dispatches { burn: 0, lift: 5 });
}

/// Under burn's fusion (and with its fusers off), the shared paths copy nothing through the
/// host: five env steps on the device data path (`VecEnv::step_tensors`: actions from a burn
/// tensor into the simulator, rows out into burn tensors) and the world model's physics
/// operation forward and backward on wgpu count no upload and no read-back
/// (`gpu::transfers`), while the counter does see the copies the host path makes: a host
/// tensor put on the wgpu device is one upload, a step on the CPU backend one read-back of the
/// rows. The rows equal the host path's bitwise (checked step by step in
/// `the_device_data_path_gives_the_host_paths_rows`); here their sums agree.
#[test]
fn the_shared_paths_make_no_host_copy() {
    use lift::envs::{BatchEnv, TaskConfig};
    use lift::gpu::transfers::{Transfers, counted};
    if alone_with_each_fusion_setting("burn_share::the_shared_paths_make_no_host_copy").is_none() {
        return;
    }
    let ctx = crate::support::ctx().expect("adapter");
    let gpu = ctx.burn_device().unwrap();
    let cpu = burn::tensor::Device::flex();
    let n = 32;
    let (mut a, mut b) = twin_envs(ctx, n, 3);
    let act: Vec<f32> = lift::envs::rng::uniform_actions(n * 12, 0, 9, 0);
    let ta = Tensor::<2>::from_data(TensorData::new(act.clone(), [n, 12]), &gpu);
    let tb = Tensor::<2>::from_data(TensorData::new(act, [n, 12]), &cpu);
    let _ = gpu.sync();
    // Five steps with the same actions, the rows summed on `device`.
    let five_steps = |env: &mut lift::envs::VecEnv, actions: &Tensor<2>, device: &burn::tensor::Device| {
        let mut total = Tensor::<1>::zeros([1], device);
        for _ in 0..5 {
            let r = env.step_tensors(ctx, actions.clone(), device).unwrap();
            total = total + r.next_obs.sum() + r.rdone.sum();
        }
        total
    };
    let (sum_a, t) = counted(&gpu, || five_steps(&mut a, &ta, &gpu));
    assert_eq!(t, Transfers::default(), "the device data path");
    let (sum_b, t) = counted(&gpu, || five_steps(&mut b, &tb, &cpu));
    assert!(t.lift_readbacks >= 5 && t.burn_uploads == 0, "the host path: {t:?}");
    let v = |x: Tensor<1>| x.into_data().try_to_vec::<f32>().unwrap()[0];
    let (sa, sb) = (v(sum_a), v(sum_b));
    assert!((sa - sb).abs() <= 1e-4 * sb.abs().max(1.0), "{sa} against {sb}");

    // The world model's physics operation on burn's tensors, forward and backward.
    let step =
        std::sync::Arc::new(crate::support::row_step(&TaskConfig::preset("t1-lowdim-sim-finetune").unwrap()));
    let spec = lift::wm::StepSpec::with_gpu(step.clone(), ctx).unwrap();
    let ad = gpu.clone().autodiff();
    let rows = 16;
    let data = lift::qa::wm::synthetic(&step, rows, 4).unwrap();
    let take = |f: lift::wm::data::Field, w: usize| {
        Tensor::<2>::from_data(TensorData::new(data.gather(f, 0..rows), [rows, w]), &ad)
    };
    let state = take(lift::wm::data::Field::State, step.state_dim()).require_grad();
    let action = take(lift::wm::data::Field::Action, step.action_dim());
    let force = Tensor::<2>::zeros([rows, step.force_dim()], &ad).require_grad();
    let (grad, t) = counted(&gpu, || {
        let next = lift::wm::physics_step(state.clone(), action.clone(), force.clone(), &spec).unwrap();
        let g = next.powi_scalar(2).sum().backward();
        state.grad(&g).unwrap()
    });
    assert_eq!(t, Transfers::default(), "the world model's operation");
    let g = grad.into_data().try_to_vec::<f32>().unwrap();
    assert!(g.iter().all(|x| x.is_finite()) && g.iter().any(|x| *x != 0.0));

    // The counter sees copies: one host tensor in, one buffer read back.
    let ((), t) = counted(&gpu, || {
        let _ = Tensor::<2>::from_data(TensorData::new(vec![1.0f32; 8], [2, 4]), &gpu);
    });
    assert_eq!(t, Transfers { burn_uploads: 1, lift_uploads: 0, lift_readbacks: 0 });
    let buf = lift::gpu::GpuBuffer::from_slice(ctx, "probe", &[1.0f32, 2.0]).unwrap();
    let (x, t) = counted(&gpu, || buf.read(ctx).unwrap());
    assert_eq!((x, t), (vec![1.0, 2.0], Transfers { burn_uploads: 0, lift_uploads: 0, lift_readbacks: 1 }));
}
