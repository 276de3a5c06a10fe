//! The replay buffer: a fixed-capacity ring of transitions held as tensors on the training
//! device ([capacity, dim] per field), filled with whole batches of env steps and sampled
//! uniformly on the device. Bytes per transition: 4 × Σ field dims (f32).

use burn::tensor::{Device, Distribution, Int, Tensor};

#[derive(Clone, Debug)]
pub struct Replay {
    pub capacity: usize,
    pub names: Vec<String>,
    pub fields: Vec<Tensor<2>>,
    /// Valid rows (≤ capacity).
    pub len: usize,
    /// Next row to write.
    pub pos: usize,
}

impl Replay {
    /// A ring of `capacity` transitions with named fields of the given widths.
    pub fn new(capacity: usize, fields: &[(&str, usize)], device: &Device) -> Self {
        assert!(capacity > 0, "replay capacity must be >= 1");
        Self {
            capacity,
            names: fields.iter().map(|(n, _)| n.to_string()).collect(),
            fields: fields.iter().map(|(_, d)| Tensor::zeros([capacity, *d], device)).collect(),
            len: 0,
            pos: 0,
        }
    }

    /// f32 bytes one transition occupies.
    pub fn bytes_per_transition(&self) -> usize {
        4 * self.fields.iter().map(|f| f.dims()[1]).sum::<usize>()
    }

    /// Append one batch ([N, dim] per field, same N); the oldest rows are overwritten.
    pub fn insert(&mut self, batch: Vec<Tensor<2>>) {
        assert_eq!(batch.len(), self.fields.len(), "one tensor per replay field");
        let n = batch[0].dims()[0];
        assert!(n <= self.capacity, "a batch of {n} does not fit a replay of {}", self.capacity);
        let first = n.min(self.capacity - self.pos);
        for (f, b) in self.fields.iter_mut().zip(batch) {
            let d = f.dims()[1];
            assert_eq!(b.dims(), [n, d], "replay field shape");
            let head = b.clone().narrow(0, 0, first);
            *f = f.clone().slice_assign([self.pos..self.pos + first, 0..d], head);
            if first < n {
                let tail = b.narrow(0, first, n - first);
                *f = f.clone().slice_assign([0..n - first, 0..d], tail);
            }
        }
        self.pos = (self.pos + n) % self.capacity;
        self.len = (self.len + n).min(self.capacity);
    }

    /// `batch` row indices uniform over the valid rows, drawn on the device.
    pub fn sample_indices(&self, batch: usize, device: &Device) -> Tensor<1, Int> {
        assert!(self.len > 0, "sampling an empty replay");
        let u = Tensor::<1>::random([batch], Distribution::Uniform(0.0, 1.0), device);
        u.mul_scalar(self.len as f64).floor().clamp(0.0, (self.len - 1) as f64).int()
    }

    /// The fields at `idx`.
    pub fn gather(&self, idx: Tensor<1, Int>) -> Vec<Tensor<2>> {
        self.fields.iter().map(|f| f.clone().select(0, idx.clone())).collect()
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

    #[test]
    fn insert_wraps_around_keeping_the_newest_rows() {
        let dev = Device::flex();
        let mut r = Replay::new(10, &[("obs", 3), ("reward", 1)], &dev);
        assert_eq!(r.bytes_per_transition(), 16);
        let mut next = 0;
        for n in [4, 4, 4, 5] {
            r.insert(vec![rows(next, n, 3, &dev), rows(next, n, 1, &dev)]);
            next += n;
        }
        assert_eq!((r.len, r.pos), (10, 7));
        // Rows 7..17 were written last; row k lives at slot k % 10.
        let obs: Vec<f32> = r.fields[0].to_data().try_to_vec::<f32>().unwrap();
        for slot in 0..10 {
            let k = if slot < 7 { 10 + slot } else { slot };
            assert_eq!(obs[slot * 3], (k * 10) as f32, "slot {slot}");
            assert_eq!(obs[slot * 3 + 2], (k * 10 + 2) as f32);
        }
    }

    #[test]
    fn sampling_is_uniform_over_the_valid_rows() {
        let dev = Device::flex();
        let mut r = Replay::new(100, &[("x", 1)], &dev);
        r.insert(vec![rows(0, 20, 1, &dev)]);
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
        assert_eq!(got[0].to_data().try_to_vec::<f32>().unwrap(), vec![30.0, 190.0]);
    }
}
