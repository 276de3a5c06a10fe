//! The world model's closed-loop drift under the current policy (docs/finetune.md, "The model's
//! closed-loop drift"). The target is deterministic and so is the policy that visits it, so the
//! rows the policy has just recorded are its own closed-loop trajectory in the target. From
//! their states, the same deterministic policy is rolled `H` steps in the world model (its mean,
//! no noise, no restart) and each step is set beside the recorded one: the forward speed of the
//! reached state, the return so far and the action. The model was fitted before these rows were
//! collected, so they are held out from it.

use burn::tensor::Tensor;

use crate::gpu::GpuContext;
use crate::rl::Learner;

use super::FtError;
use super::buffer::EnvBuffer;
use super::rollout::Imagine;

/// The steps whose comparison an epoch reports.
pub const DRIFT_HORIZONS: [usize; 5] = [1, 2, 5, 10, 20];

/// One step `h` of the closed-loop comparison, means over the start rows.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DriftAt {
    pub h: usize,
    /// Forward speed (m/s) of the state reached at step `h`: in the model, in the target, and
    /// the root mean square of their difference.
    pub model_speed: f64,
    pub target_speed: f64,
    pub speed_rmse: f64,
    /// The reward summed over steps 1..=h.
    pub model_return: f64,
    pub target_return: f64,
    /// RMS difference of the policy's action at step `h` in the model and the recorded one.
    pub action_rmse: f64,
    /// Fraction of rows the model's states had terminated by step `h` (the recorded windows
    /// never do before their last step).
    pub model_terminated: f64,
}

/// The comparison of one epoch.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drift {
    /// Start rows, and how many distinct recorded windows they are.
    pub starts: usize,
    pub windows: usize,
    pub at: Vec<DriftAt>,
}

/// Start indices of windows of `h` consecutive rows of one episode among the newest `newest`
/// rows of `buffer` (rows `i..i + h` follow each other and none before the last ends).
pub fn windows(buffer: &EnvBuffer, newest: usize, h: usize) -> Vec<usize> {
    let done = buffer.ends();
    let n = done.len();
    let first = n.saturating_sub(newest);
    (first..n.saturating_sub(h.saturating_sub(1)))
        .filter(|&i| h > 0 && !done[i..i + h - 1].iter().any(|&d| d))
        .collect()
}

/// `count` of `candidates`, evenly spaced (repeats when there are fewer): no random draw, so a
/// seeded run's trajectory does not depend on whether it measures its drift.
pub fn spread(candidates: &[usize], count: usize) -> Vec<usize> {
    if candidates.is_empty() {
        return Vec::new();
    }
    (0..count).map(|k| candidates[k * candidates.len() / count.max(1)]).collect()
}

fn host(x: Tensor<2>) -> Result<Vec<f32>, FtError> {
    Ok(x.into_data().convert::<f32>().try_to_vec::<f32>()?)
}

fn mean(x: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { s / n as f64 }
}

/// The drift of the model whose mean reached state (world-model rows on the learner's device)
/// `predict` gives for (state, action), under `learner`'s deterministic policy, from `starts`
/// windows of the newest `newest` rows of `buffer`, over `horizon` steps, reported at the
/// `DRIFT_HORIZONS` within it. None when the task reads no forward speed or no window of that
/// length is recorded.
#[allow(clippy::too_many_arguments)]
pub fn drift<I: Imagine>(
    ctx: &GpuContext,
    predict: &mut dyn FnMut(Tensor<2>, Tensor<2>) -> Result<Tensor<2>, FtError>,
    learner: &Learner,
    task: &mut I,
    buffer: &EnvBuffer,
    newest: usize,
    starts: usize,
    horizon: usize,
) -> Result<Option<Drift>, FtError> {
    let cand = windows(buffer, newest, horizon);
    let idx = spread(&cand, starts);
    let rows: Vec<_> = buffer.rows().collect();
    if idx.is_empty() || task.forward_speed(&rows[idx[0]].next_privileged).is_none() {
        return Ok(None);
    }
    let b = idx.len();
    let na = buffer.dims.action;
    let dev = learner.sac.device.clone();
    let (mut s, mut obs, _) = buffer.starts(&idx, &dev);
    let (mut model_ret, mut target_ret) = (vec![0.0f64; b], vec![0.0f64; b]);
    let mut ended = vec![false; b];
    let mut at = Vec::new();
    for h in 1..=horizon {
        let a = learner.act_tensor_scaled(obs.clone(), 0.0);
        let next = predict(s.clone(), a.clone())?;
        let j = task.judge(ctx, &s, &a, &next)?;
        let (reward, terminated) = (host(j.reward)?, host(j.terminated)?);
        let speed = task.forward_speed(&host(j.privileged.clone())?).unwrap_or_default();
        let actions = host(a)?;
        let rec = |k: usize| rows[idx[k] + h - 1];
        let recorded: Vec<f32> = (0..b).flat_map(|k| rec(k).next_privileged.iter().copied()).collect();
        let target_speed = task.forward_speed(&recorded).unwrap_or_default();
        for k in 0..b {
            model_ret[k] += reward[k] as f64;
            target_ret[k] += rec(k).reward as f64;
            ended[k] |= terminated[k] > 0.5;
        }
        if DRIFT_HORIZONS.contains(&h) {
            let act_sq = |k: usize| {
                let r = &rec(k).action;
                (0..na).map(|i| (actions[k * na + i] - r[i]) as f64).map(|d| d * d).sum::<f64>() / na as f64
            };
            at.push(DriftAt {
                h,
                model_speed: mean(speed.iter().copied()),
                target_speed: mean(target_speed.iter().copied()),
                speed_rmse: mean((0..b).map(|k| (speed[k] - target_speed[k]).powi(2))).sqrt(),
                model_return: mean(model_ret.iter().copied()),
                target_return: mean(target_ret.iter().copied()),
                action_rmse: mean((0..b).map(act_sq)).sqrt(),
                model_terminated: mean(ended.iter().map(|&e| e as u8 as f64)),
            });
        }
        s = next;
        obs = j.obs;
    }
    let mut distinct = idx.clone();
    distinct.dedup();
    Ok(Some(Drift { starts: b, windows: distinct.len(), at }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ft::buffer::{RealRow, RowDims};

    fn row(k: usize, end: bool) -> RealRow {
        let f = k as f32;
        RealRow {
            obs: vec![f],
            privileged: vec![f],
            wm: vec![f],
            action: vec![0.0],
            reward: 1.0,
            next_obs: vec![f + 1.0],
            next_privileged: vec![f + 1.0],
            next_wm: vec![f + 1.0],
            terminated: false,
            truncated: end,
        }
    }

    /// Windows never cross an episode's end, may end on one, and come from the newest rows only.
    #[test]
    fn windows_stay_inside_one_episode_of_the_newest_rows() {
        let mut b = EnvBuffer::new(RowDims { obs: 1, privileged: 1, action: 1, wm: 1 }, 100);
        // Episodes: rows 0..=4 (row 4 truncated), then 5..=11.
        for k in 0..12 {
            b.push(row(k, k == 4));
        }
        assert_eq!(windows(&b, 12, 3), vec![0, 1, 2, 5, 6, 7, 8, 9]);
        assert_eq!(windows(&b, 6, 3), vec![6, 7, 8, 9]);
        assert_eq!(windows(&b, 12, 1), (0..12).collect::<Vec<_>>());
        assert_eq!(windows(&b, 12, 8), Vec::<usize>::new());
        assert_eq!(spread(&[3, 4, 5, 6], 2), vec![3, 5]);
        assert_eq!(spread(&[3, 4], 4), vec![3, 3, 4, 4]);
        assert!(spread(&[], 4).is_empty());
    }
}
