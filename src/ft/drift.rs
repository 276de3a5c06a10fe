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
use super::collect::{Outcome, Probe};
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

/// The model's answer to the stochastic actor's sampled actions against the simulated target's,
/// one step from states the deterministic policy visited (`collect::Probe`): the error of the
/// reached state's forward speed and of the reward under the deterministic and under the
/// sampled action, and how well the model follows the target's response to the sampling (the
/// change from the deterministic action's outcome to the sampled one's).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActionResponse {
    pub probes: usize,
    /// RMS error of the model's forward speed (m/s) and reward, deterministic / sampled action.
    pub speed_rmse: f64,
    pub sampled_speed_rmse: f64,
    pub reward_rmse: f64,
    pub sampled_reward_rmse: f64,
    /// Mean reward of the sampled action in the target and in the model, and the same of the
    /// deterministic action.
    pub sampled_reward: f64,
    pub model_sampled_reward: f64,
    pub reward: f64,
    pub model_reward: f64,
    /// The target's response to the sampling: RMS of (sampled − deterministic) outcome; the RMS
    /// of the model's error in it; the least-squares slope of the model's response on the
    /// target's (1: it answers as the target does; 0: it does not see the difference).
    pub speed_response_rms: f64,
    pub speed_response_error_rms: f64,
    pub speed_response_slope: f64,
    pub reward_response_rms: f64,
    pub reward_response_error_rms: f64,
    pub reward_response_slope: f64,
    /// The same three of each unscaled reward term (`Imagine::term_names`), the target's terms
    /// judged from its reached world-model rows by the same code as the model's.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub term_response: std::collections::BTreeMap<String, [f64; 3]>,
}

/// RMS of `x`.
fn rms(x: &[f64]) -> f64 {
    mean(x.iter().map(|v| v * v)).sqrt()
}

/// (RMS of `want`, RMS of `got − want`, the slope of `got` on `want` through the origin).
fn response(got: &[f64], want: &[f64]) -> (f64, f64, f64) {
    let err: Vec<f64> = got.iter().zip(want).map(|(g, w)| g - w).collect();
    let ww: f64 = want.iter().map(|w| w * w).sum();
    let gw: f64 = got.iter().zip(want).map(|(g, w)| g * w).sum();
    (rms(want), rms(&err), if ww > 0.0 { gw / ww } else { 0.0 })
}

/// Compare the model (`predict`, as for `drift`) with the target on `probes`, judging the
/// model's reached states by `task` in batches of `rows` (the rollouts' size, so the task's
/// judge is not rebuilt). None without probes or a speed to read.
pub fn action_response<I: Imagine>(
    ctx: &GpuContext,
    predict: &mut dyn FnMut(Tensor<2>, Tensor<2>) -> Result<Tensor<2>, FtError>,
    task: &mut I,
    probes: &[Probe],
    rows: usize,
    dev: &burn::tensor::Device,
) -> Result<Option<ActionResponse>, FtError> {
    let Some(first) = probes.first() else { return Ok(None) };
    if task.forward_speed(&first.deterministic.next_privileged).is_none() || rows == 0 {
        return Ok(None);
    }
    let (wd, na) = (first.wm.len(), first.deterministic.action.len());
    // Rows 2k and 2k + 1: probe k with its deterministic and its sampled outcome.
    let cases: Vec<(&[f32], &Outcome)> =
        probes.iter().flat_map(|p| [(&p.wm[..], &p.deterministic), (&p.wm[..], &p.sampled)]).collect();
    let names = task.term_names();
    let (mut speed, mut reward) = (Vec::new(), Vec::new());
    let (mut model_terms, mut target_terms) = (Vec::new(), Vec::new());
    for chunk in cases.chunks(rows) {
        // `rows` rows of one field of the chunk's cases, the last repeated to fill the batch.
        let batch = |field: &dyn Fn(&(&[f32], &Outcome)) -> Vec<f32>, width: usize| {
            let v: Vec<f32> = (0..rows).flat_map(|k| field(&chunk[k.min(chunk.len() - 1)])).collect();
            Tensor::<2>::from_data(burn::tensor::TensorData::new(v, [rows, width]), dev)
        };
        let s = batch(&|c| c.0.to_vec(), wd);
        let a = batch(&|c| c.1.action.clone(), na);
        let reached = batch(&|c| c.1.next_wm.clone(), wd);
        let next = predict(s.clone(), a.clone())?;
        let j = task.judge(ctx, &s, &a, &next)?;
        let v = task.forward_speed(&host(j.privileged)?).unwrap_or_default();
        let r = host(j.reward)?;
        speed.extend(v.into_iter().take(chunk.len()));
        reward.extend(r.into_iter().take(chunk.len()).map(f64::from));
        let jt = task.judge(ctx, &s, &a, &reached)?;
        if let (Some(mt), Some(tt)) = (j.terms, jt.terms) {
            let nt = names.len();
            model_terms.extend(host(mt)?.into_iter().take(chunk.len() * nt).map(f64::from));
            target_terms.extend(host(tt)?.into_iter().take(chunk.len() * nt).map(f64::from));
        }
    }
    let target = |o: &Outcome| task.forward_speed(&o.next_privileged).unwrap_or_default()[0];
    let n = probes.len();
    let col = |x: &[f64], k: usize| (0..n).map(|i| x[2 * i + k]).collect::<Vec<f64>>();
    let (ms, mss) = (col(&speed, 0), col(&speed, 1));
    let (mr, msr) = (col(&reward, 0), col(&reward, 1));
    let ts: Vec<f64> = probes.iter().map(|p| target(&p.deterministic)).collect();
    let tss: Vec<f64> = probes.iter().map(|p| target(&p.sampled)).collect();
    let tr: Vec<f64> = probes.iter().map(|p| p.deterministic.reward as f64).collect();
    let tsr: Vec<f64> = probes.iter().map(|p| p.sampled.reward as f64).collect();
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<f64>>();
    let (srms, serr, sslope) = response(&diff(&mss, &ms), &diff(&tss, &ts));
    let (rrms, rerr, rslope) = response(&diff(&msr, &mr), &diff(&tsr, &tr));
    let nt = names.len();
    let mut term_response = std::collections::BTreeMap::new();
    if nt > 0 && model_terms.len() == 2 * n * nt {
        for (t, name) in names.iter().enumerate() {
            // Sampled minus deterministic, per probe.
            let delta =
                |x: &[f64]| (0..n).map(|i| x[(2 * i + 1) * nt + t] - x[2 * i * nt + t]).collect::<Vec<f64>>();
            let (r, e, k) = response(&delta(&model_terms), &delta(&target_terms));
            term_response.insert(name.to_string(), [r, e, k]);
        }
    }
    Ok(Some(ActionResponse {
        probes: n,
        speed_rmse: rms(&diff(&ms, &ts)),
        sampled_speed_rmse: rms(&diff(&mss, &tss)),
        reward_rmse: rms(&diff(&mr, &tr)),
        sampled_reward_rmse: rms(&diff(&msr, &tsr)),
        sampled_reward: mean(tsr.iter().copied()),
        model_sampled_reward: mean(msr.iter().copied()),
        reward: mean(tr.iter().copied()),
        model_reward: mean(mr.iter().copied()),
        speed_response_rms: srms,
        speed_response_error_rms: serr,
        speed_response_slope: sslope,
        reward_response_rms: rrms,
        reward_response_error_rms: rerr,
        reward_response_slope: rslope,
        term_response,
    }))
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
