//! n-step returns from the replay ring (`TrainConfig::n_step`).
//!
//! A sampled transition at time t of env e becomes the k-step transition
//! (s_t, a_t, Σ_{j<k} γ^j r_{t+j}, s_{t+k}, bootstrap weight γ^k (1 − terminated_{t+k−1})),
//! with k = n unless the episode ended first (a termination or a truncation at step t+j gives
//! k = j + 1) or the ring holds fewer than n − 1 later steps of that env (then k is what it
//! holds). The update's target is r·scale + γ (1 − terminated) · soft (`sac::target`); the
//! k-step weight enters through the batch's `terminated` column as 1 − γ^{k−1} (1 − d), which
//! is 0 or 1 for one-step rows as before, so that neither update path changes.
//!
//! Where the later steps are: both loops insert one row per env per batched step, `envs` rows at
//! a time from slot 0, so with a capacity that is a multiple of `envs` the step t+j of the row in
//! slot i lives in slot (i + j·envs) mod capacity, and it was written after slot i exactly when
//! j·envs ≤ the number of rows written since (`age`). An episode went on from step t+j−1 to t+j
//! exactly when the later row's observation is the earlier row's next observation bit for bit
//! (the env hands out the observation it reached as the next one to act on unless the episode
//! ended, when it acts on a reset state instead), so truncations need no column of their own.

/// How the replay forms n-step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NStep {
    /// Steps per return (1: one-step transitions, unchanged).
    pub n: usize,
    /// Rows per batched step (the env count): the stride between one env's consecutive steps.
    pub envs: usize,
    pub gamma: f32,
}

impl NStep {
    /// The replay's capacity for `requested` rows: a multiple of `envs` (rounded down, at least
    /// `envs`) when n > 1, so that each env keeps its column of the ring; `requested` (at least
    /// `envs`) otherwise.
    pub fn capacity(&self, requested: usize) -> usize {
        let c = requested.max(self.envs);
        if self.n > 1 { c / self.envs * self.envs } else { c }
    }

    /// Can a ring of `capacity` rows written `envs` at a time from slot 0 form these returns?
    pub fn check_capacity(&self, capacity: usize, pos: usize) -> Result<(), String> {
        if self.n > 1 && (capacity % self.envs != 0 || pos % self.envs != 0) {
            return Err(format!(
                "n_step {}: the replay of {capacity} rows (next row {pos}) is not made of whole batched steps \
                 of {} envs; resume without the saved replay",
                self.n, self.envs
            ));
        }
        Ok(())
    }

    /// Rows written after slot `i` of a ring of `capacity` whose next write is at `pos`.
    pub fn age(i: usize, pos: usize, capacity: usize) -> usize {
        (pos + capacity - 1 - i) % capacity
    }

    /// The `terminated` column of a k-step row: 1 − γ^{k−1} (1 − d), given `discount` = γ^{k−1}.
    pub fn terminated_column(discount: f32, terminated: f32) -> f32 {
        if terminated != 0.0 { 1.0 } else { 1.0 - discount }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::host_loop::{HostReplay, HostRng};
    use burn::tensor::{Device, Int, Tensor, TensorData};

    /// Two envs, 5 batched steps in a ring of 8 rows (the first step overwritten). Env 0: steps
    /// 0–4 of one episode, terminated at step 3, a new one from step 4. Env 1: truncated at step 1
    /// (its step 2 acts on a reset state), then going on. Row (t, e): obs = 100 t + e (one
    /// column; next obs = obs of (t+1, e) unless the episode ended), reward = t + 10 e.
    fn ring() -> HostReplay {
        let mut r = HostReplay::new(8, crate::envs::Dims::new(1, 1, 1));
        let end = |t: usize, e: usize| (e == 0 && t == 3) || (e == 1 && t == 1);
        for t in 0..5 {
            let obs: Vec<f32> = (0..2).map(|e| (100 * t + e) as f32).collect();
            let next: Vec<f32> = (0..2)
                .map(|e| if end(t, e) { -1.0 - t as f32 } else { (100 * (t + 1) + e) as f32 })
                .collect();
            let reward: Vec<f32> = (0..2).map(|e| (t + 10 * e) as f32).collect();
            let term: Vec<f32> = (0..2).map(|e| f32::from(e == 0 && t == 3)).collect();
            let act = [0.0f32; 2];
            r.insert(2, [&obs, &obs, &act, &reward, &next, &next, &term]);
        }
        r
    }

    /// (reward, next obs, terminated column) by hand for slot `i` of `ring()` with n = 3.
    fn expected(i: usize, g: f32) -> (f32, f32, f32) {
        // Slot i holds step t = 1 + ((i + 8 − 2) % 8) / 2 of env i % 2 (slots 0,1: step 4).
        match i {
            // Env 0, step 1: steps 1, 2, 3 (terminated at 3): k = 3, weight 0.
            2 => (1.0 + 2.0 * g + 3.0 * g * g, -4.0, 1.0),
            // Env 0, step 2: steps 2, 3, terminated: k = 2.
            4 => (2.0 + 3.0 * g, -4.0, 1.0),
            // Env 0, step 3: terminated itself.
            6 => (3.0, -4.0, 1.0),
            // Env 0, step 4: the newest step, nothing later.
            0 => (4.0, 500.0, 0.0),
            // Env 1, step 1: truncated there: k = 1, bootstraps from its final state.
            3 => (11.0, -2.0, 0.0),
            // Env 1, step 2: steps 2, 3, 4: k = 3.
            5 => (12.0 + 13.0 * g + 14.0 * g * g, 501.0, 1.0 - g * g),
            // Env 1, step 3: steps 3, 4 (the newest): k = 2.
            7 => (13.0 + 14.0 * g, 501.0, 1.0 - g),
            1 => (14.0, 501.0, 0.0),
            _ => unreachable!(),
        }
    }

    #[test]
    fn host_and_tensor_replays_form_the_k_step_returns_by_hand() {
        let g = 0.9f32;
        let ns = NStep { n: 3, envs: 2, gamma: g };
        let r = ring();
        assert_eq!((r.len, r.pos), (8, 2));
        let idx: Vec<usize> = (0..8).collect();
        let host = r.gather(&idx, &ns);
        let dev = Device::flex();
        let t = r.to_replay(&dev).unwrap();
        let ids =
            Tensor::<1, Int>::from_data(TensorData::new(idx.iter().map(|&i| i as i64).collect(), [8]), &dev);
        let dev_b = t.gather_n_step(ids, &ns);
        let vals = |x: Tensor<2>| x.into_data().try_to_vec::<f32>().unwrap();
        let (rw, no, te) = (vals(dev_b.reward), vals(dev_b.next_obs), vals(dev_b.terminated));
        let npr = vals(dev_b.next_privileged);
        for i in 0..8 {
            let (er, en, et) = expected(i, g);
            let close = |a: f32, b: f32| (a - b).abs() <= 1e-5 * b.abs().max(1.0);
            assert!(
                close(host.reward[i], er) && close(rw[i], er),
                "slot {i} reward {} {} vs {er}",
                host.reward[i],
                rw[i]
            );
            assert_eq!(
                (host.next_obs[i], no[i], host.next_privileged[i], npr[i]),
                (en, en, en, en),
                "slot {i}"
            );
            assert!(
                close(host.terminated[i], et) && close(te[i], et),
                "slot {i} column {} {} vs {et}",
                host.terminated[i],
                te[i]
            );
            assert_eq!(host.obs[i], r.gather(&[i], &NStep { n: 1, ..ns }).obs[0]);
        }
        // n = 1 is the plain one-step row.
        let one = r.gather(&idx, &NStep { n: 1, ..ns });
        assert_eq!(one.reward, vec![4.0, 14.0, 1.0, 11.0, 2.0, 12.0, 3.0, 13.0]);
        assert_eq!(one.terminated, vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        // Sampling draws valid rows through the same gather.
        let s = r.sample(16, &mut HostRng::new(5), &ns);
        for k in 0..16 {
            let i = (0..8).find(|&i| r.gather(&[i], &NStep { n: 1, ..ns }).obs[0] == s.obs[k]).unwrap();
            assert_eq!(s.reward[k], host.reward[i]);
        }
    }

    #[test]
    fn capacity_is_whole_batched_steps_and_a_ring_that_is_not_is_refused() {
        let ns = NStep { n: 3, envs: 256, gamma: 0.97 };
        assert_eq!(ns.capacity(1_000_000), 999_936);
        assert_eq!(ns.capacity(10), 256);
        assert_eq!(NStep { n: 1, ..ns }.capacity(1_000_000), 1_000_000);
        assert!(ns.check_capacity(999_936, 512).is_ok());
        let e = ns.check_capacity(1_000_000, 0).unwrap_err();
        assert!(e.contains("n_step 3") && e.contains("1000000"), "{e}");
        assert!(NStep { n: 1, ..ns }.check_capacity(1_000_000, 17).is_ok());
        assert_eq!(NStep::age(1, 2, 8), 0);
        assert_eq!(NStep::age(2, 2, 8), 7);
    }
}
