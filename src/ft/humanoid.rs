//! Finetuning a humanoid task (docs/finetune.md, "Humanoid imagination"): imagination with the
//! target task's own kernel (`ft::judge`), the σ-noise map of the world-model row onto the actor
//! row, and the world model's known physics of the source task.

use std::sync::Arc;

use burn::tensor::{Tensor, TensorData};

use crate::envs::layout::layouts;
use crate::gpu::GpuContext;
use crate::wm::RowStep;

use super::FtError;
use super::judge::{Judge, Judged};
use super::rollout::Imagine;
use super::target::HumanoidTarget;

/// The world model's known physics of a humanoid source task: its row step under the task's
/// settings `task` and simulator `sim` (the pretraining run's), and the operation on the
/// training backend `backend` (`wm::StepSpec::for_backend`).
pub fn source_physics(
    ctx: &GpuContext,
    task: &crate::envs::TaskConfig,
    sim: &crate::sim::SimConfig,
    backend: crate::gpu::TrainBackend,
) -> Result<(crate::wm::KnownModel, Arc<RowStep>), FtError> {
    let model = crate::robot::RobotModel::load(&task.robot).map_err(crate::envs::EnvError::from)?;
    let step = Arc::new(RowStep::new(task, &model, sim)?);
    let (_, spec) = crate::wm::StepSpec::for_backend(step.clone(), ctx, backend)?;
    Ok((spec.into(), step))
}

/// The actor-row fields that get the predicted σ as noise (the gravity, ω, q and q̇ blocks, as
/// in LIFT's released code; docs/finetune.md, "Imagination rollouts"), with the keys of their
/// copies in the world-model row.
pub const NOISED_FIELDS: [(&str, &str); 4] = [
    ("GRAVITY", "ACTOR_GRAVITY"),
    ("GYRO", "ACTOR_GYRO"),
    ("JOINT_POS", "ACTOR_JOINT_POS"),
    ("JOINT_VEL", "ACTOR_JOINT_VEL"),
];

/// Imagination in a humanoid target: rewards, terminations and observation rows from the
/// target task's kernel (an imagination env per rollout size), σ from the model's world-model
/// std entries of the noised fields.
pub struct HumanoidImagine {
    target: HumanoidTarget,
    step: Arc<RowStep>,
    judge: Option<Judge>,
    /// [wm_dim][obs_dim] 0/1: world-model entry i is actor entry j's noise std.
    select: Vec<f32>,
    /// `select` as a tensor on the training device, uploaded at the first rollout step.
    select_tensor: std::cell::OnceCell<Tensor<2>>,
    wm_dim: usize,
    obs_dim: usize,
    /// Score the link terms at the start state (the released code's lag; `ft::judge`).
    lagged_link_terms: bool,
}

impl HumanoidImagine {
    /// Imagination in `target` for the world model whose row step is `step`.
    pub fn new(target: &HumanoidTarget, step: Arc<RowStep>) -> Result<Self, FtError> {
        let nu = step.codec.nu();
        let [actor, _, wm] = layouts(target.task.variant, nu);
        let (wm_dim, obs_dim) = (wm.dim(), actor.dim());
        if wm_dim != step.codec.dim() {
            return Err(FtError::Config(format!(
                "target `{}`: world-model rows of {} entries, the model's have {}",
                target.name,
                wm_dim,
                step.codec.dim()
            )));
        }
        let mut select = vec![0.0f32; wm_dim * obs_dim];
        for (key, wm_key) in NOISED_FIELDS {
            let missing =
                || FtError::Config(format!("target `{}`: no field {key} in its layouts", target.name));
            let (ao, af) = actor.field(key).ok_or_else(missing)?;
            let (wo, wf) = wm.field(wm_key).ok_or_else(missing)?;
            if af.len != wf.len {
                return Err(missing());
            }
            for i in 0..af.len {
                select[(wo + i) * obs_dim + ao + i] = 1.0;
            }
        }
        let select_tensor = std::cell::OnceCell::new();
        Ok(Self {
            target: target.clone(),
            step,
            judge: None,
            select,
            select_tensor,
            wm_dim,
            obs_dim,
            lagged_link_terms: false,
        })
    }

    /// With the released code's one-step lag of the link terms (`FinetuneConfig::lagged_link_terms`).
    pub fn with_lagged_link_terms(mut self, on: bool) -> Self {
        self.lagged_link_terms = on;
        self.judge = None;
        self
    }
}

impl Imagine for HumanoidImagine {
    fn term_names(&self) -> Vec<&'static str> {
        self.target.task.terms().to_vec()
    }

    fn forward_speed(&self, privileged: &[f32]) -> Option<Vec<f64>> {
        let reader = self.target.task.tracking_reader();
        let [_, layout, _] = layouts(self.target.task.variant, self.step.codec.nu());
        Some(privileged.chunks(layout.dim()).map(|row| reader.read(row).1[0]).collect())
    }

    fn obs_std(&self, wm_std: Tensor<2>) -> Tensor<2> {
        let s = self.select_tensor.get_or_init(|| {
            let data = TensorData::new(self.select.clone(), [self.wm_dim, self.obs_dim]);
            Tensor::<2>::from_data(data, &wm_std.device())
        });
        wm_std.matmul(s.clone())
    }

    fn judge(
        &mut self,
        ctx: &GpuContext,
        state: &Tensor<2>,
        action: &Tensor<2>,
        next: &Tensor<2>,
    ) -> Result<Judged, FtError> {
        let b = state.dims()[0];
        if self.judge.as_ref().is_none_or(|j| j.rows() != b) {
            let (task, sim) = (self.target.task.clone(), self.target.sim.clone());
            self.judge = Some(
                Judge::new(ctx, task, sim, &self.step, b)?.with_lagged_link_terms(self.lagged_link_terms)?,
            );
        }
        Ok(self.judge.as_mut().expect("made above").judge(ctx, state, action, next)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::layout::layouts;
    use crate::ft::target::{HumanoidTarget, Target};

    /// σ reaches exactly the actor's gravity, ω, q and q̇ entries, each from its own world-model
    /// twin (the wm row starts with the actor copy: entry i ↔ entry i for those blocks).
    #[test]
    fn the_noise_map_sends_each_wm_std_to_its_actor_entry() {
        let Ok(Target::Humanoid(t)) = Target::load("t1-sim-to-sim") else { panic!("humanoid target") };
        let t: HumanoidTarget = t;
        let model = crate::robot::RobotModel::load("t1_12dof").unwrap();
        let src = crate::envs::TaskConfig::preset(&t.base_task).unwrap();
        let step = RowStep::new(&src, &model, &crate::envs::VecEnv::default_sim(&src)).unwrap();
        let im = HumanoidImagine::new(&t, Arc::new(step)).unwrap();
        let [actor, _, wm] = layouts(t.task.variant, 12);
        let std: Vec<f32> = (0..wm.dim()).map(|i| 1.0 + i as f32).collect();
        let dev = burn::tensor::Device::flex();
        let x = Tensor::<2>::from_data(TensorData::new(std.clone(), [1, wm.dim()]), &dev);
        let got: Vec<f32> = im.obs_std(x).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(got.len(), actor.dim());
        let mut noised = 0;
        for (key, wm_key) in NOISED_FIELDS {
            let (ao, af) = actor.field(key).unwrap();
            let (wo, _) = wm.field(wm_key).unwrap();
            for i in 0..af.len {
                assert_eq!(got[ao + i], std[wo + i], "{key}[{i}]");
                noised += 1;
            }
        }
        // 3 + 3 + 12 + 12 noised entries; the command, clock and action entries get none.
        assert_eq!(noised, 30);
        assert_eq!(got.iter().filter(|&&x| x == 0.0).count(), actor.dim() - 30);
    }
}
