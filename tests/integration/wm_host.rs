//! The world model's host training step (`wm::host`, the CPU default) against burn's autodiff
//! path (`WmConfig::fused = false`): from the same networks, statistics and batches, both give
//! the same NLL at every step and the same parameters after several Adam steps, for the robot
//! physics model (gradients through the known step's VJP over an H-step window) and for the
//! ensemble; and the optimizer record one path writes continues on the other.

use std::sync::Arc;

use burn::tensor::Device;
use lift::envs::TaskConfig;
use lift::wm::model::{ModelKind, Scaling, WmConfig, WmDims, WorldModel};
use lift::wm::train::{Trainer, window_batch};
use lift::wm::{RowStep, StepSpec};

const HORIZON: usize = 3;
const BATCH: usize = 32;

fn row_step() -> Arc<RowStep> {
    Arc::new(crate::support::row_step(&TaskConfig::preset("t1-lowdim-sim-finetune").unwrap()))
}

fn config(model: ModelKind) -> WmConfig {
    WmConfig {
        model,
        hidden: vec![48, 40],
        l2: vec![2.5e-5, 5e-5, 1e-4],
        horizon: HORIZON,
        batch: BATCH,
        lr: 3e-3,
        members: 3,
        elites: 2,
        ..WmConfig::default()
    }
}

/// Every member's parameters, in visit order.
fn params(t: &mut Trainer) -> Vec<Vec<f32>> {
    t.sync();
    t.model.net.members.iter().flat_map(|m| m.to_host().tensors().cloned().collect::<Vec<_>>()).collect()
}

fn assert_close(a: &[Vec<f32>], b: &[Vec<f32>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: tensor count");
    let mut worst = 0.0f32;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.len(), y.len(), "{what}: tensor {i} size");
        for (j, (p, q)) in x.iter().zip(y).enumerate() {
            let e = (p - q).abs();
            assert!(e <= 2e-4 + 1e-3 * q.abs(), "{what}: tensor {i}[{j}]: {p} against {q}");
            worst = worst.max(e);
        }
    }
    eprintln!("{what}: largest parameter difference {worst:e}");
}

fn compare(kind: ModelKind) {
    let step = row_step();
    let (d, nu, nv) = (step.state_dim(), step.action_dim(), step.force_dim());
    let data = lift::qa::wm::synthetic(&step, 40 * BATCH, 11).unwrap();
    let out = if kind == ModelKind::Physics { nv } else { d };
    // Statistics away from 0 and 1, so that the z-score and the output scale are exercised.
    let scaling = Scaling {
        input_mean: (0..d + nu).map(|i| 0.02 * (i % 7) as f32 - 0.05).collect(),
        input_std: (0..d + nu).map(|i| 0.4 + 0.05 * (i % 5) as f32).collect(),
        output_mean: (0..out).map(|i| 0.01 * (i % 3) as f32).collect(),
        output_std: (0..out)
            .map(|i| if kind == ModelKind::Physics { 3.0 + (i % 4) as f32 } else { 0.05 })
            .collect(),
    };
    let dims = WmDims { state: d, action: nu, force: nv };
    let dev = Device::flex();
    let spec = (kind == ModelKind::Physics).then(|| StepSpec::cpu(step.clone()).into());
    let model = WorldModel::new(config(kind), dims, scaling, spec, &dev).unwrap();
    let mut burn_model = model.clone();
    burn_model.config.fused = false;
    let mut host = Trainer::new(model, &dev);
    let mut plain = Trainer::new(burn_model, &dev);
    assert!(host.is_host() && !plain.is_host(), "{kind:?}: one trainer on each path");
    let windows = data.windows(HORIZON);
    let batch = |i: usize, t: &Trainer| window_batch(&data, &windows[i * BATCH..(i + 1) * BATCH], &t.device);
    for i in 0..4 {
        let (bh, bp) = (batch(i, &host), batch(i, &plain));
        let nh = host.step(&bh).unwrap();
        let np = plain.step(&bp).unwrap();
        assert!((nh - np).abs() <= 1e-4 * (1.0 + np.abs()), "{kind:?} step {i}: NLL {nh} against {np}");
    }
    assert_close(&params(&mut host), &params(&mut plain), &format!("{kind:?} after 4 steps"));
    // The host path's optimizer record continues on burn's path (and burn's on the host's): one
    // more step from the swapped states lands where the unswapped trainers land.
    let (rec_host, rec_plain) = (host.optimizer_record(), plain.optimizer_record());
    let mut burn_from_host = {
        let mut m = host.model.clone();
        m.config.fused = false;
        Trainer::new(m, &dev)
    };
    burn_from_host.load_optimizer(rec_host).unwrap();
    let mut host_from_burn = Trainer::new(plain.model.valid_on(&dev), &dev);
    host_from_burn.load_optimizer(rec_plain).unwrap();
    for t in [&mut host, &mut plain, &mut burn_from_host, &mut host_from_burn] {
        let b = batch(5, t);
        t.step(&b).unwrap();
    }
    let reference = params(&mut plain);
    assert_close(&params(&mut host), &reference, &format!("{kind:?}: host, 5 steps"));
    assert_close(&params(&mut burn_from_host), &reference, &format!("{kind:?}: burn from the host record"));
    assert_close(&params(&mut host_from_burn), &reference, &format!("{kind:?}: host from burn's record"));
}

#[test]
fn the_physics_models_host_step_is_burns_autodiff_step() {
    compare(ModelKind::Physics);
}

#[test]
fn the_ensembles_host_step_is_burns_autodiff_step() {
    compare(ModelKind::Ensemble);
}

/// After a fit on the host path, the parameters it steps from are the members the fit restored
/// (the finetuning loop fits the same trainer every epoch), and a non-finite batch is refused
/// with the parameters unchanged.
#[test]
fn a_host_fit_continues_from_its_best_members_and_refuses_a_non_finite_batch() {
    let step = row_step();
    let (d, nu, nv) = (step.state_dim(), step.action_dim(), step.force_dim());
    let mut data = lift::qa::wm::synthetic(&step, 30 * BATCH, 5).unwrap();
    let scaling = Scaling {
        input_mean: vec![0.0; d + nu],
        input_std: vec![1.0; d + nu],
        output_mean: vec![0.0; nv],
        output_std: vec![5.0; nv],
    };
    let mut cfg = config(ModelKind::Physics);
    cfg.max_epochs = 2;
    let dev = Device::flex();
    let model = WorldModel::new(
        cfg,
        WmDims { state: d, action: nu, force: nv },
        scaling,
        Some(StepSpec::cpu(step.clone()).into()),
        &dev,
    )
    .unwrap();
    let mut t = Trainer::new(model, &dev);
    let wm_data = lift::wm::train::WmData::from_transitions(vec![data.clone()]);
    t.fit(&wm_data, |_, _| Ok(())).unwrap();
    // The networks the fit left in the model (each member's best), read without a sync, are
    // the parameters the host path steps from next: a sync changes nothing.
    let fitted: Vec<Vec<f32>> =
        t.model.net.members.iter().flat_map(|m| m.to_host().tensors().cloned().collect::<Vec<_>>()).collect();
    let before = params(&mut t);
    assert_eq!(before, fitted);
    let windows = data.windows(HORIZON);
    // A batch with a non-finite state: an error naming the loss, nothing changed.
    data.state[3] = f32::NAN;
    let bad = window_batch(&data, &windows[..BATCH], &t.device);
    let e = t.step(&bad).unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
    assert_eq!(params(&mut t), before, "a refused step leaves the parameters");
}

/// A model made for prediction on the CPU backend (`for_prediction`, the networks' forward on
/// the host) predicts what the same model predicts through burn (`valid_on`), for both kinds.
#[test]
fn host_prediction_is_burns_prediction() {
    let step = row_step();
    let (d, nu, nv) = (step.state_dim(), step.action_dim(), step.force_dim());
    let data = lift::qa::wm::synthetic(&step, 300, 3).unwrap();
    let dev = Device::flex();
    for kind in [ModelKind::Physics, ModelKind::Ensemble] {
        let out = if kind == ModelKind::Physics { nv } else { d };
        let scaling = Scaling {
            input_mean: vec![0.01; d + nu],
            input_std: vec![0.7; d + nu],
            output_mean: vec![0.0; out],
            output_std: vec![if kind == ModelKind::Physics { 4.0 } else { 0.05 }; out],
        };
        let spec = (kind == ModelKind::Physics).then(|| StepSpec::cpu(step.clone()).into());
        let model =
            WorldModel::new(config(kind), WmDims { state: d, action: nu, force: nv }, scaling, spec, &dev)
                .unwrap();
        let rows = |x: &[f32], w: usize| {
            burn::tensor::Tensor::<2>::from_data(
                burn::tensor::TensorData::new(x.to_vec(), [x.len() / w, w]),
                &dev,
            )
        };
        let (s, a) = (rows(&data.state, d), rows(&data.action, nu));
        let values = |t: burn::tensor::Tensor<2>| t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        let burn_p = model.valid_on(&dev).predict(s.clone(), a.clone(), true).unwrap();
        let host_p = model.for_prediction(&dev).predict(s, a, true).unwrap();
        for (what, x, y) in [
            ("mean", values(host_p.mean), values(burn_p.mean)),
            ("log-variance", values(host_p.logvar), values(burn_p.logvar)),
        ] {
            for (i, (p, q)) in x.iter().zip(&y).enumerate() {
                assert!((p - q).abs() <= 1e-4 + 1e-4 * q.abs(), "{kind:?} {what}[{i}]: {p} against {q}");
            }
        }
    }
}
