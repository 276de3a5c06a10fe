//! The replay buffer: a fixed-capacity ring of transitions held as tensors on the training
//! device ([capacity, dim] per field of `Batch`), filled with whole batches of env steps and
//! sampled uniformly on the device. Bytes per transition: 4 × Σ field dims (f32).

use burn::tensor::{Device, Distribution, Int, Tensor};

/// Transitions, one per row ([rows, dim] per field, all on one device). A minibatch handed to
/// `Sac::update` has its observations normalized already.
#[derive(Clone, Debug)]
pub struct Batch {
    pub obs: Tensor<2>,
    pub privileged: Tensor<2>,
    pub action: Tensor<2>,
    pub reward: Tensor<2>,
    pub next_obs: Tensor<2>,
    pub next_privileged: Tensor<2>,
    pub terminated: Tensor<2>,
}

impl Batch {
    /// Zero rows of (actor observation, privileged observation, action) sizes `dims`.
    pub fn zeros(rows: usize, dims: crate::envs::Dims, device: &Device) -> Self {
        let crate::envs::Dims { obs: o, privileged: p, action: a } = dims;
        let z = |d: usize| Tensor::zeros([rows, d], device);
        Self {
            obs: z(o),
            privileged: z(p),
            action: z(a),
            reward: z(1),
            next_obs: z(o),
            next_privileged: z(p),
            terminated: z(1),
        }
    }

    /// Rows (of the first field; every field has as many).
    pub fn rows(&self) -> usize {
        self.obs.dims()[0]
    }

    fn fields(&self) -> [&Tensor<2>; 7] {
        [
            &self.obs,
            &self.privileged,
            &self.action,
            &self.reward,
            &self.next_obs,
            &self.next_privileged,
            &self.terminated,
        ]
    }

    /// The rows at `idx`, in that order.
    pub fn select(&self, idx: Tensor<1, Int>) -> Self {
        self.clone().map(|_, f| f.select(0, idx.clone()))
    }

    /// The rows of `parts`, one after another.
    pub fn cat(parts: Vec<Batch>) -> Self {
        let mut it = parts.into_iter();
        let first = it.next().expect("Batch::cat of no batches");
        it.fold(first, |acc, b| {
            let mut other = b.fields().map(|t| t.clone()).into_iter();
            acc.map(|_, f| Tensor::cat(vec![f, other.next().expect("one tensor per field")], 0))
        })
    }

    /// Rows `start .. start + rows`.
    pub fn narrow(&self, start: usize, rows: usize) -> Self {
        self.clone().map(|_, f| f.narrow(0, start, rows))
    }

    /// Each field through `f` (given the field's name, for messages).
    pub fn map(self, mut f: impl FnMut(&str, Tensor<2>) -> Tensor<2>) -> Self {
        Self {
            obs: f("obs", self.obs),
            privileged: f("privileged", self.privileged),
            action: f("action", self.action),
            reward: f("reward", self.reward),
            next_obs: f("next_obs", self.next_obs),
            next_privileged: f("next_privileged", self.next_privileged),
            terminated: f("terminated", self.terminated),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Replay {
    pub capacity: usize,
    /// The stored transitions, [capacity, dim] per field.
    pub data: Batch,
    /// Valid rows (≤ capacity).
    pub len: usize,
    /// Next row to write.
    pub pos: usize,
}

impl Replay {
    /// A ring of `capacity` transitions of (actor observation, privileged observation, action)
    /// sizes `dims`.
    pub fn new(capacity: usize, dims: crate::envs::Dims, device: &Device) -> Self {
        assert!(capacity > 0, "replay capacity must be >= 1");
        Self { capacity, data: Batch::zeros(capacity, dims, device), len: 0, pos: 0 }
    }

    /// What a replay of `capacity` transitions of sizes `dims` (actor obs, privileged, action)
    /// needs: its fields (obs, privileged, action, reward, next obs, next privileged,
    /// terminated) in f32, the largest one alone (`gpu::memory::check_fits`).
    pub fn need(capacity: usize, dims: crate::envs::Dims) -> crate::gpu::memory::Need {
        let crate::envs::Dims { obs: o, privileged: p, action: a } = dims;
        let c = capacity as u64;
        let floats = (2 * o + 2 * p + a + 2) as u64;
        let (name, widest) = if p >= o { ("privileged", p) } else { ("obs", o) };
        crate::gpu::memory::Need {
            setting: "replay_capacity".into(),
            units: c,
            unit: "transitions",
            total: 4 * floats * c,
            largest: (name.into(), 4 * widest as u64 * c),
        }
    }

    /// Every field as host values (name, width, [capacity × width] row-major), for a
    /// checkpoint that keeps the replay (`rl::checkpoint::Exact`).
    pub fn to_host(&self) -> Result<Vec<(&'static str, usize, Vec<f32>)>, String> {
        const NAMES: [&str; 7] =
            ["obs", "privileged", "action", "reward", "next_obs", "next_privileged", "terminated"];
        NAMES
            .iter()
            .zip(self.data.fields())
            .map(|(n, t)| {
                let v =
                    t.clone().into_data().try_to_vec::<f32>().map_err(|e| format!("replay `{n}`: {e:?}"))?;
                Ok((*n, t.dims()[1], v))
            })
            .collect()
    }

    /// A replay from `to_host`'s fields (in its order) of sizes `dims`, `len` rows valid and
    /// the next write at `pos`, on `device`.
    pub fn from_host(
        capacity: usize,
        len: usize,
        pos: usize,
        dims: crate::envs::Dims,
        fields: Vec<Vec<f32>>,
        device: &Device,
    ) -> Result<Self, String> {
        let crate::envs::Dims { obs: o, privileged: p, action: a } = dims;
        let widths = [o, p, a, 1, o, p, 1];
        if fields.len() != 7 || len > capacity || pos >= capacity.max(1) {
            return Err(format!("replay of {capacity}: {} fields, len {len}, pos {pos}", fields.len()));
        }
        let mut it = fields.into_iter().zip(widths);
        let mut next = |name: &str| -> Result<Tensor<2>, String> {
            let (v, w) = it.next().expect("seven fields");
            if v.len() != capacity * w {
                return Err(format!("replay `{name}`: {} values for {capacity} × {w}", v.len()));
            }
            Ok(Tensor::from_data(burn::tensor::TensorData::new(v, [capacity, w]), device))
        };
        let data = Batch {
            obs: next("obs")?,
            privileged: next("privileged")?,
            action: next("action")?,
            reward: next("reward")?,
            next_obs: next("next_obs")?,
            next_privileged: next("next_privileged")?,
            terminated: next("terminated")?,
        };
        Ok(Self { capacity, data, len, pos })
    }

    /// f32 bytes one transition occupies.
    pub fn bytes_per_transition(&self) -> usize {
        4 * self.data.fields().iter().map(|f| f.dims()[1]).sum::<usize>()
    }

    /// Append one batch (same rows in every field); the oldest rows are overwritten.
    pub fn insert(&mut self, batch: Batch) {
        let n = batch.rows();
        assert!(n <= self.capacity, "a batch of {n} does not fit a replay of {}", self.capacity);
        let (pos, capacity) = (self.pos, self.capacity);
        let first = n.min(capacity - pos);
        let mut new = batch.fields().map(|t| t.clone()).into_iter();
        // Take the stored tensors out (a one-row stand-in meanwhile) so that each is uniquely
        // owned and `slice_assign` writes in place: on burn's CPU backend a shared tensor is
        // copied whole first, which cost about a second per insert at 1,000,000 transitions.
        let dims = crate::envs::Dims::new(
            self.data.obs.dims()[1],
            self.data.privileged.dims()[1],
            self.data.action.dims()[1],
        );
        let stand_in = Batch::zeros(1, dims, &self.data.obs.device());
        let data = std::mem::replace(&mut self.data, stand_in);
        self.data = data.map(|name, f| {
            let b = new.next().expect("one tensor per field");
            let d = f.dims()[1];
            assert_eq!(b.dims(), [n, d], "replay field `{name}`: shape");
            let head = b.clone().narrow(0, 0, first);
            let mut f = f.slice_assign([pos..pos + first, 0..d], head);
            if first < n {
                let tail = b.narrow(0, first, n - first);
                f = f.slice_assign([0..n - first, 0..d], tail);
            }
            f
        });
        self.pos = (self.pos + n) % self.capacity;
        self.len = (self.len + n).min(self.capacity);
    }

    /// The same transitions in a ring of `capacity`: the newest `min(len, capacity)` rows, in
    /// the order they were inserted (a growing or shrinking buffer keeps its latest data).
    pub fn resized(&self, capacity: usize) -> Self {
        assert!(capacity > 0, "replay capacity must be >= 1");
        let dev = self.data.obs.device();
        let dims = crate::envs::Dims::new(
            self.data.obs.dims()[1],
            self.data.privileged.dims()[1],
            self.data.action.dims()[1],
        );
        let mut out = Self::new(capacity, dims, &dev);
        let keep = self.len.min(capacity);
        if keep > 0 {
            // Oldest first: slot (pos − len + k) mod capacity for k = 0..len.
            let first = (self.pos + self.capacity - self.len) % self.capacity;
            let idx: Vec<i64> =
                (self.len - keep..self.len).map(|k| ((first + k) % self.capacity) as i64).collect();
            let n = idx.len();
            out.insert(self.gather(Tensor::from_data(burn::tensor::TensorData::new(idx, [n]), &dev)));
        }
        out
    }

    /// `batch` row indices uniform over the valid rows, drawn on the device.
    pub fn sample_indices(&self, batch: usize, device: &Device) -> Tensor<1, Int> {
        assert!(self.len > 0, "sampling an empty replay");
        let u = Tensor::<1>::random([batch], Distribution::Uniform(0.0, 1.0), device);
        u.mul_scalar(self.len as f64).floor().clamp(0.0, (self.len - 1) as f64).int()
    }

    /// The transitions at `idx`.
    pub fn gather(&self, idx: Tensor<1, Int>) -> Batch {
        self.data.clone().map(|_, f| f.select(0, idx.clone()))
    }

    /// The transitions at `idx` as `ns`'s returns (`rl::nstep`), formed on the device: for each
    /// later step j < n, the rows j·envs slots on are gathered, and a row takes them where its
    /// return goes on (not terminated, that step written, the observation it reached is the one
    /// the later row acts on).
    pub fn gather_n_step(&self, idx: Tensor<1, Int>, ns: &super::nstep::NStep) -> Batch {
        let mut b = self.gather(idx.clone());
        if ns.n <= 1 {
            return b;
        }
        let rows = idx.dims()[0];
        let (cap, pos) = (self.capacity as i64, self.pos as i64);
        let age = idx.clone().neg().add_scalar(pos + cap - 1).remainder_scalar(cap).reshape([rows, 1]);
        let mut alive = b.terminated.clone().equal_elem(0.0);
        let mut discount = b.reward.zeros_like().add_scalar(1.0);
        let mut last_terminated = b.terminated.clone();
        for j in 1..ns.n {
            let at = idx.clone().add_scalar(j as i64 * ns.envs as i64).remainder_scalar(cap);
            let pick = |f: &Tensor<2>| f.clone().select(0, at.clone());
            let same = pick(&self.data.obs).sub(b.next_obs.clone()).abs().sum_dim(1).equal_elem(0.0);
            let written = age.clone().greater_equal_elem(j as i64 * ns.envs as i64);
            let on = alive.bool_and(same).bool_and(written);
            let g = (ns.gamma as f64).powi(j as i32);
            b.reward = b.reward + pick(&self.data.reward).mul_scalar(g).mask_fill(on.clone().bool_not(), 0.0);
            let wide = |w: usize| on.clone().expand([rows, w]);
            b.next_obs = b.next_obs.clone().mask_where(wide(b.next_obs.dims()[1]), pick(&self.data.next_obs));
            b.next_privileged = b
                .next_privileged
                .clone()
                .mask_where(wide(b.next_privileged.dims()[1]), pick(&self.data.next_privileged));
            let term = pick(&self.data.terminated);
            last_terminated = last_terminated.mask_where(on.clone(), term.clone());
            discount = discount.mask_fill(on.clone(), g);
            alive = on.bool_and(term.equal_elem(0.0));
        }
        // 1 − γ^{k−1} (1 − d): 1 where terminated, 1 − γ^{k−1} otherwise (NStep::terminated_column).
        let continuing = last_terminated.clone().equal_elem(0.0);
        b.terminated = last_terminated.ones_like().mask_where(continuing, discount.neg().add_scalar(1.0));
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::TensorData;

    fn rows(start: usize, n: usize, d: usize, dev: &Device) -> Tensor<2> {
        let v: Vec<f32> = (start..start + n).flat_map(|r| (0..d).map(move |c| (r * 10 + c) as f32)).collect();
        Tensor::from_data(TensorData::new(v, [n, d]), dev)
    }

    /// `n` transitions numbered from `start`; each field holds `10·k + column` in row k, with
    /// the reward `-k` so that fields are told apart.
    fn batch(start: usize, n: usize, dev: &Device) -> Batch {
        let mut b = Batch::zeros(n, crate::envs::Dims::new(3, 2, 1), dev);
        b.obs = rows(start, n, 3, dev);
        b.next_obs = rows(start, n, 3, dev).add_scalar(0.5);
        b.reward = rows(start, n, 1, dev).neg();
        b
    }

    fn values(t: &Tensor<2>) -> Vec<f32> {
        t.to_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn insert_wraps_around_keeping_the_newest_rows() {
        let dev = Device::flex();
        let mut r = Replay::new(10, crate::envs::Dims::new(3, 2, 1), &dev);
        assert_eq!(r.bytes_per_transition(), 4 * (2 * 3 + 2 * 2 + 1 + 2));
        let mut next = 0;
        for n in [4, 4, 4, 5] {
            r.insert(batch(next, n, &dev));
            next += n;
        }
        assert_eq!((r.len, r.pos), (10, 7));
        // Rows 7..17 were written last; row k lives at slot k % 10.
        let (obs, next_obs, reward) = (values(&r.data.obs), values(&r.data.next_obs), values(&r.data.reward));
        for slot in 0..10 {
            let k = if slot < 7 { 10 + slot } else { slot };
            assert_eq!(obs[slot * 3], (k * 10) as f32, "slot {slot}");
            assert_eq!(obs[slot * 3 + 2], (k * 10 + 2) as f32);
            assert_eq!(next_obs[slot * 3 + 1], (k * 10 + 1) as f32 + 0.5);
            assert_eq!(reward[slot], -((k * 10) as f32));
        }
    }

    #[test]
    fn resizing_keeps_the_newest_rows_in_insertion_order() {
        let dev = Device::flex();
        let mut r = Replay::new(10, crate::envs::Dims::new(3, 2, 1), &dev);
        r.insert(batch(0, 7, &dev));
        r.insert(batch(7, 6, &dev)); // rows 3..13 live, wrapped: pos 3
        let small = r.resized(4);
        assert_eq!((small.len, small.pos), (4, 0));
        assert_eq!(values(&small.data.reward), vec![-90.0, -100.0, -110.0, -120.0]);
        let big = r.resized(25);
        assert_eq!((big.len, big.pos), (10, 10));
        let want: Vec<f32> = (3..13).map(|k| -((k * 10) as f32)).collect();
        assert_eq!(values(&big.data.reward)[..10], want[..]);
        assert_eq!(values(&big.data.obs)[..3], [30.0, 31.0, 32.0]);
        let mut grown = big;
        grown.insert(batch(13, 2, &dev));
        assert_eq!(values(&grown.data.reward)[10..12], [-130.0, -140.0]);
    }

    #[test]
    fn sampling_is_uniform_over_the_valid_rows() {
        let _rng = crate::rl::TEST_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let dev = Device::flex();
        let mut r = Replay::new(100, crate::envs::Dims::new(3, 2, 1), &dev);
        r.insert(batch(0, 20, &dev));
        let idx: Vec<i64> =
            r.sample_indices(40_000, &dev).into_data().convert::<i64>().try_to_vec::<i64>().unwrap();
        let mut hist = [0usize; 20];
        for i in &idx {
            assert!((0..20).contains(i), "index {i} outside the 20 valid rows");
            hist[*i as usize] += 1;
        }
        // Chi-square with 19 degrees of freedom: 99.9 % quantile ≈ 43.8.
        let e = 40_000.0 / 20.0;
        let chi2: f64 = hist.iter().map(|&h| (h as f64 - e).powi(2) / e).sum();
        assert!(chi2 < 43.8, "chi² {chi2}, histogram {hist:?}");
        let got = r.gather(Tensor::from_data(TensorData::new(vec![3i64, 19], [2]), &dev));
        assert_eq!(values(&got.reward), vec![-30.0, -190.0]);
        assert_eq!(values(&got.obs), vec![30.0, 31.0, 32.0, 190.0, 191.0, 192.0]);
    }
}
