//! The env buffer: every real transition of the target env (or the robot bridge), FIFO, on the
//! host. It feeds the world model's training (consecutive rows of one env: the H-step windows),
//! the rollouts' start states and the real share of each SAC minibatch.

use std::collections::VecDeque;

use burn::tensor::{Device, Tensor, TensorData};

use crate::rl::Batch;
use crate::wm::data::Transitions;

/// One real transition.
#[derive(Clone, Debug, PartialEq)]
pub struct RealRow {
    pub obs: Vec<f32>,
    pub privileged: Vec<f32>,
    pub wm: Vec<f32>,
    pub action: Vec<f32>,
    pub reward: f32,
    pub next_obs: Vec<f32>,
    pub next_privileged: Vec<f32>,
    pub next_wm: Vec<f32>,
    pub terminated: bool,
    pub truncated: bool,
}

impl RealRow {
    /// Every value is finite (non-finite rows are never stored).
    pub fn finite(&self) -> bool {
        [
            &self.obs,
            &self.privileged,
            &self.wm,
            &self.action,
            &self.next_obs,
            &self.next_privileged,
            &self.next_wm,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
            && self.reward.is_finite()
    }
}

/// The learner's row widths (`envs::Dims`) and the world-model state's width.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RowDims {
    pub obs: usize,
    pub privileged: usize,
    pub action: usize,
    pub wm: usize,
}

impl RowDims {
    pub fn of(dims: crate::envs::Dims, wm: usize) -> Self {
        Self { obs: dims.obs, privileged: dims.privileged, action: dims.action, wm }
    }

    /// The widths the learner sees (without the world-model state).
    pub fn learner(&self) -> crate::envs::Dims {
        crate::envs::Dims::new(self.obs, self.privileged, self.action)
    }
}

pub struct EnvBuffer {
    pub dims: RowDims,
    pub capacity: usize,
    rows: VecDeque<RealRow>,
    /// Rows ever pushed (the buffer keeps the last `capacity`).
    pub pushed: usize,
    /// Rows refused for a non-finite value.
    pub rejected: usize,
}

fn tensor(v: Vec<f32>, cols: usize, dev: &Device) -> Tensor<2> {
    let n = v.len() / cols.max(1);
    Tensor::from_data(TensorData::new(v, [n, cols]), dev)
}

impl EnvBuffer {
    pub fn new(dims: RowDims, capacity: usize) -> Self {
        Self { dims, capacity, rows: VecDeque::new(), pushed: 0, rejected: 0 }
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn rows(&self) -> impl Iterator<Item = &RealRow> {
        self.rows.iter()
    }

    /// Append a transition (the oldest goes when full); a row with a non-finite value is
    /// counted and dropped, so it never reaches the model or the replay.
    pub fn push(&mut self, row: RealRow) -> bool {
        let d = self.dims;
        assert_eq!(
            (row.obs.len(), row.privileged.len(), row.action.len(), row.wm.len()),
            (d.obs, d.privileged, d.action, d.wm),
            "env buffer row sizes"
        );
        if !row.finite() {
            self.rejected += 1;
            return false;
        }
        if self.rows.len() == self.capacity {
            self.rows.pop_front();
        }
        self.rows.push_back(row);
        self.pushed += 1;
        true
    }

    /// The buffer as world-model training data: consecutive rows of one env, in order. A row
    /// whose next state is not the following row's state (an episode ended, or the buffer's
    /// oldest rows were dropped in between) is marked done, so no window crosses it.
    pub fn transitions(&self) -> Transitions {
        let d = self.dims;
        let n = self.rows.len();
        let mut t = Transitions {
            state_dim: d.wm,
            action_dim: d.action,
            envs: 1,
            state: Vec::with_capacity(n * d.wm),
            action: Vec::with_capacity(n * d.action),
            next_state: Vec::with_capacity(n * d.wm),
            done: Vec::new(),
            finite: vec![true; n],
        };
        for r in &self.rows {
            t.state.extend_from_slice(&r.wm);
            t.action.extend_from_slice(&r.action);
            t.next_state.extend_from_slice(&r.next_wm);
        }
        t.done = self.ends();
        t
    }

    /// Per row, whether its trajectory stops there: it terminated or was truncated, or its next
    /// state is not the following row's state (the newest row, or the buffer's oldest rows
    /// were dropped in between).
    pub fn ends(&self) -> Vec<bool> {
        let rows = &self.rows;
        (0..rows.len())
            .map(|i| {
                let r = &rows[i];
                r.terminated || r.truncated || !rows.get(i + 1).is_some_and(|n| n.wm == r.next_wm)
            })
            .collect()
    }

    /// Rows `idx` as a SAC batch (raw observations) on `dev`.
    pub fn batch(&self, idx: &[usize], dev: &Device) -> Batch {
        let d = self.dims;
        let get = |f: &dyn Fn(&RealRow) -> &[f32]| self.gather(idx, f);
        Batch {
            obs: tensor(get(&|r| &r.obs), d.obs, dev),
            privileged: tensor(get(&|r| &r.privileged), d.privileged, dev),
            action: tensor(get(&|r| &r.action), d.action, dev),
            reward: tensor(idx.iter().map(|&i| self.rows[i].reward).collect(), 1, dev),
            next_obs: tensor(get(&|r| &r.next_obs), d.obs, dev),
            next_privileged: tensor(get(&|r| &r.next_privileged), d.privileged, dev),
            terminated: tensor(idx.iter().map(|&i| self.rows[i].terminated as u8 as f32).collect(), 1, dev),
        }
    }

    /// Start states of rows `idx`: (world-model state, actor observation, privileged
    /// observation) on `dev`.
    pub fn starts(&self, idx: &[usize], dev: &Device) -> (Tensor<2>, Tensor<2>, Tensor<2>) {
        let d = self.dims;
        (
            tensor(self.gather(idx, |r| &r.wm), d.wm, dev),
            tensor(self.gather(idx, |r| &r.obs), d.obs, dev),
            tensor(self.gather(idx, |r| &r.privileged), d.privileged, dev),
        )
    }

    /// The recorded transitions of rows `idx` in world-model rows: (state, action, reached
    /// state) on `dev`.
    pub fn wm_transitions(&self, idx: &[usize], dev: &Device) -> (Tensor<2>, Tensor<2>, Tensor<2>) {
        let d = self.dims;
        (
            tensor(self.gather(idx, |r| &r.wm), d.wm, dev),
            tensor(self.gather(idx, |r| &r.action), d.action, dev),
            tensor(self.gather(idx, |r| &r.next_wm), d.wm, dev),
        )
    }

    /// One field of rows `idx`, concatenated.
    fn gather(&self, idx: &[usize], field: impl Fn(&RealRow) -> &[f32]) -> Vec<f32> {
        idx.iter().flat_map(|&i| field(&self.rows[i]).iter().copied()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(k: usize) -> RealRow {
        let f = k as f32;
        RealRow {
            obs: vec![f],
            privileged: vec![f],
            wm: vec![f, -f],
            action: vec![0.5],
            reward: -f,
            next_obs: vec![f + 1.0],
            next_privileged: vec![f + 1.0],
            next_wm: vec![f + 1.0, -f - 1.0],
            terminated: false,
            truncated: k % 5 == 4,
        }
    }

    #[test]
    fn fifo_keeps_the_newest_rows_and_windows_never_cross_a_gap() {
        let dims = RowDims { obs: 1, privileged: 1, action: 1, wm: 2 };
        let mut b = EnvBuffer::new(dims, 6);
        for k in 0..9 {
            assert!(b.push(row(k)));
        }
        let mut bad = row(9);
        bad.next_wm[1] = f32::NAN;
        assert!(!b.push(bad));
        assert_eq!((b.len(), b.pushed, b.rejected), (6, 9, 1));
        let t = b.transitions();
        assert_eq!(
            t.state.iter().step_by(2).copied().collect::<Vec<_>>(),
            vec![3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
        );
        // Row 4 was truncated; row 8 is the last one (no successor).
        assert_eq!(t.done, vec![false, true, false, false, false, true]);
        let mut gap = EnvBuffer::new(dims, 10);
        gap.push(row(0));
        gap.push(row(2));
        gap.push(row(3));
        assert_eq!(gap.transitions().done, vec![true, false, true]);
        let dev = Device::flex();
        let batch = b.batch(&[0, 5], &dev);
        assert_eq!(batch.reward.into_data().try_to_vec::<f32>().unwrap(), vec![-3.0, -8.0]);
    }
}
