//! The world model's physics step as a burn operation (docs/wm.md, "Shown"; CPU backend): the row
//! step's VJP (codec, PD law with its clipping masks, integration; M and b held) against central
//! differences of the f64 reference, and the flex operation's forward and backward against the f64
//! reference, with gradients through burn's autodiff.

use burn::tensor::{Device, Tensor, TensorData};
use lift::envs::TaskConfig;
use lift::robot::RobotModel;
use lift::wm::{Carried, RowStep, StepSpec, WmState, physics_step};

use crate::support::Rng;

fn step() -> RowStep {
    let config = TaskConfig::preset("t1-lowdim-sim-finetune").unwrap();
    let model = RobotModel::load(&config.robot).unwrap();
    let sim = lift::envs::VecEnv::default_sim(&config);
    RowStep::new(&config, &model, &sim).unwrap()
}

/// A random world-model row (a tilted, moving robot near the home pose, gait phase away from
/// the wrap), an action and a residual force.
fn sample(step: &RowStep, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let m = &step.physics.model;
    let mut q = m.zero_q();
    q[2] = rng.uniform(0.6, 0.7);
    let quat = glam::DQuat::from_euler(
        glam::EulerRot::ZYX,
        rng.uniform(-3.0, 3.0),
        rng.uniform(-0.3, 0.3),
        rng.uniform(-0.3, 0.3),
    );
    q[3..7].copy_from_slice(&[quat.w, quat.x, quat.y, quat.z]);
    for &b in &m.actuated {
        let body = &m.bodies[b];
        let (lo, hi) = body.limit.unwrap();
        q[body.q_index] = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo));
    }
    let v: Vec<f64> = (0..m.nv).map(|i| rng.uniform(-1.0, 1.0) * if i < 6 { 0.5 } else { 2.0 }).collect();
    let nu = step.action_dim();
    let carried = Carried {
        command: [rng.uniform(0.3, 1.0), rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3)],
        phase: rng.uniform(0.05, 0.8),
        frequency: 1.5,
        action: (0..nu).map(|_| rng.uniform(-0.9, 0.9)).collect(),
    };
    let row = step.codec.encode(&WmState { q, v, carried });
    let action = (0..nu).map(|_| rng.uniform(-0.9, 0.9)).collect();
    let force = (0..m.nv).map(|_| rng.uniform(-20.0, 20.0)).collect();
    (row, action, force)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Central differences of `w · forward_held(...)` with respect to every input entry.
fn differences(s: &RowStep, row: &[f64], action: &[f64], force: &[f64], w: &[f64]) -> [Vec<f64>; 3] {
    let held = s.hold_row(row).unwrap();
    let f = |r: &[f64], a: &[f64], fo: &[f64]| dot(w, &s.forward_held(&held, r, a, fo));
    let e = 1e-6;
    let fd = |x: &[f64], which: usize| -> Vec<f64> {
        (0..x.len())
            .map(|i| {
                let (mut p, mut m) = (x.to_vec(), x.to_vec());
                p[i] += e;
                m[i] -= e;
                let (hi, lo) = match which {
                    0 => (f(&p, action, force), f(&m, action, force)),
                    1 => (f(row, &p, force), f(row, &m, force)),
                    _ => (f(row, action, &p), f(row, action, &m)),
                };
                (hi - lo) / (2.0 * e)
            })
            .collect()
    };
    [fd(row, 0), fd(action, 1), fd(force, 2)]
}

fn check(name: &str, got: &[f64], want: &[f64], rel: f64) {
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= rel * scale, "{name}[{i}]: {g} vs {w} (scale {scale})");
    }
}

#[test]
fn row_step_vjp_matches_central_differences_with_m_and_b_held() {
    let s = step();
    let mut rng = Rng::new(5);
    for _ in 0..4 {
        let (row, action, force) = sample(&s, &mut rng);
        let w: Vec<f64> = (0..row.len()).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let g = s.vjp(&row, &action, &force, &w).unwrap();
        let [fr, fa, ff] = differences(&s, &row, &action, &force, &w);
        check("row", &g.row, &fr, 1e-6);
        check("action", &g.action, &fa, 1e-6);
        check("force", &g.force, &ff, 1e-6);
        // The forward pass is the same function with M and b evaluated at the row.
        let held = s.hold_row(&row).unwrap();
        check(
            "forward",
            &s.forward(&row, &action, &force).unwrap(),
            &s.forward_held(&held, &row, &action, &force),
            1e-14,
        );
    }
}

fn rows_tensor(x: &[Vec<f64>], device: &Device) -> Tensor<2> {
    let w = x[0].len();
    let flat: Vec<f32> = x.iter().flatten().map(|&v| v as f32).collect();
    Tensor::from_data(TensorData::new(flat, [x.len(), w]), device)
}

fn host(t: Tensor<2>) -> Vec<f64> {
    t.into_data().try_to_vec::<f32>().unwrap().into_iter().map(|x| x as f64).collect()
}

/// f32-rounded copy (the operation's inputs are f32).
fn f32_round(x: &[f64]) -> Vec<f64> {
    x.iter().map(|&v| v as f32 as f64).collect()
}

/// The operation's outputs on `device`: next rows and the gradients of `Σ w ⊙ next` with respect
/// to state, action and force (flattened, f64).
fn run_op(
    spec: &StepSpec,
    device: &Device,
    rows: &[Vec<f64>],
    actions: &[Vec<f64>],
    forces: &[Vec<f64>],
    weights: &[Vec<f64>],
) -> [Vec<f64>; 4] {
    let device = device.clone().autodiff();
    let state = rows_tensor(rows, &device).require_grad();
    let action = rows_tensor(actions, &device).require_grad();
    let force = rows_tensor(forces, &device).require_grad();
    let next = physics_step(state.clone(), action.clone(), force.clone(), spec).unwrap();
    let w = rows_tensor(weights, &device);
    let grads = (next.clone() * w).sum().backward();
    [
        host(next.detach()),
        host(state.grad(&grads).unwrap()),
        host(action.grad(&grads).unwrap()),
        host(force.grad(&grads).unwrap()),
    ]
}

struct Inputs {
    rows: Vec<Vec<f64>>,
    actions: Vec<Vec<f64>>,
    forces: Vec<Vec<f64>>,
    weights: Vec<Vec<f64>>,
}

/// `n` samples, f32-rounded (the operation's inputs are f32).
fn inputs(s: &RowStep, n: usize, seed: u64) -> Inputs {
    let mut rng = Rng::new(seed);
    let samples: Vec<_> = (0..n).map(|_| sample(s, &mut rng)).collect();
    let weights = (0..n)
        .map(|_| f32_round(&(0..s.state_dim()).map(|_| rng.uniform(-1.0, 1.0)).collect::<Vec<_>>()))
        .collect();
    Inputs {
        rows: samples.iter().map(|x| f32_round(&x.0)).collect(),
        actions: samples.iter().map(|x| f32_round(&x.1)).collect(),
        forces: samples.iter().map(|x| f32_round(&x.2)).collect(),
        weights,
    }
}

/// Compare an operation's outputs with the f64 reference (forward, VJP) and, for the first
/// `fd` samples, with central differences of the f64 reference; `forward_rel` and `grad_rel`
/// are bounds relative to each vector's largest entry (at least 1).
fn check_against_reference(
    s: &RowStep,
    x: &Inputs,
    got: &[Vec<f64>; 4],
    forward_rel: f64,
    grad_rel: f64,
    fd: usize,
) {
    let (d, a, nv) = (s.state_dim(), s.action_dim(), s.force_dim());
    let [next, gs, ga, gf] = got;
    for i in 0..x.rows.len() {
        let want = s.forward(&x.rows[i], &x.actions[i], &x.forces[i]).unwrap();
        check("next", &next[i * d..(i + 1) * d], &want, forward_rel);
        let g = s.vjp(&x.rows[i], &x.actions[i], &x.forces[i], &x.weights[i]).unwrap();
        check("d state", &gs[i * d..(i + 1) * d], &g.row, grad_rel);
        check("d action", &ga[i * a..(i + 1) * a], &g.action, grad_rel);
        check("d force", &gf[i * nv..(i + 1) * nv], &g.force, grad_rel);
        if i < fd {
            let [fr, fa, ff] = differences(s, &x.rows[i], &x.actions[i], &x.forces[i], &x.weights[i]);
            let rel = grad_rel.max(1e-5);
            check("d state (differences)", &gs[i * d..(i + 1) * d], &fr, rel);
            check("d action (differences)", &ga[i * a..(i + 1) * a], &fa, rel);
            check("d force (differences)", &gf[i * nv..(i + 1) * nv], &ff, rel);
        }
    }
}

#[test]
fn flex_operation_forward_and_gradients_match_the_f64_reference() {
    let s = step();
    let spec = StepSpec::cpu(std::sync::Arc::new(s.clone()));
    let x = inputs(&s, 12, 9);
    let got = run_op(&spec, &Device::flex(), &x.rows, &x.actions, &x.forces, &x.weights);
    // f64 inside, f32 at the boundary: output rounding only.
    check_against_reference(&s, &x, &got, 2e-7, 1e-6, 2);
}

/// The wgpu kernels (f32 throughout: CRBA, RNEA, factorization, substeps) against the f64
/// reference and the flex operation. Bounds: relative 1e-5 of each vector's largest entry (at
/// least 1), ten times the measured worst case on lavapipe (about 1e-6: f32 rounding
/// accumulated over the factorization and 10 substeps; printed).
#[test]
fn wgpu_operation_forward_and_gradients_match_the_f64_reference_and_flex() {
    let Some(ctx) = crate::gpu!() else { return };
    let s = step();
    let arc = std::sync::Arc::new(s.clone());
    let gpu_spec = StepSpec::with_gpu(arc.clone(), ctx).unwrap();
    let x = inputs(&s, 40, 21);
    let device = ctx.burn_device().unwrap();
    let got = run_op(&gpu_spec, &device, &x.rows, &x.actions, &x.forces, &x.weights);
    let flex = run_op(&StepSpec::cpu(arc), &Device::flex(), &x.rows, &x.actions, &x.forces, &x.weights);
    let worst = |a: &[f64], b: &[f64]| {
        let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).map(|(x, y)| (x - y).abs() / scale).fold(0.0, f64::max)
    };
    eprintln!(
        "wgpu vs flex, worst relative difference: next {:.2e}, d state {:.2e}, d action {:.2e}, d force {:.2e}",
        worst(&got[0], &flex[0]),
        worst(&got[1], &flex[1]),
        worst(&got[2], &flex[2]),
        worst(&got[3], &flex[3])
    );
    check_against_reference(&s, &x, &got, 1e-5, 1e-5, 2);
    for k in 0..4 {
        check("wgpu vs flex", &got[k], &flex[k], 1e-5);
    }
}

#[test]
fn the_operation_on_wgpu_needs_its_compiled_kernels() {
    let s = step();
    let spec = StepSpec::cpu(std::sync::Arc::new(s.clone()));
    let Some(ctx) = crate::gpu!() else { return };
    let device = ctx.burn_device().unwrap();
    let z = |w: usize| Tensor::<2>::zeros([2, w], &device);
    let e =
        physics_step(z(s.state_dim()), z(s.action_dim()), z(s.force_dim()), &spec).unwrap_err().to_string();
    assert!(e.contains("compiled kernels"), "{e}");
}
