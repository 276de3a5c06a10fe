//! Running mean/variance observation normalization (one per observation key), updated on the
//! device from whole batches with Chan et al.'s parallel combination, so that the statistics
//! equal those of all data seen so far in one pass. Saved with checkpoints.

use burn::tensor::{Device, Tensor, TensorData};

#[derive(Clone, Debug)]
pub struct RunningNorm {
    /// Number of rows seen (a host scalar: batch sizes are known without a readback).
    pub count: f64,
    pub mean: Tensor<1>,
    /// Sum of squared deviations from the mean.
    pub m2: Tensor<1>,
    pub eps: f64,
    /// Normalized values are clipped to ±clip.
    pub clip: f64,
}

impl RunningNorm {
    pub fn new(dim: usize, device: &Device) -> Self {
        Self {
            count: 0.0,
            mean: Tensor::zeros([dim], device),
            m2: Tensor::zeros([dim], device),
            eps: 1e-8,
            clip: 10.0,
        }
    }

    pub fn dim(&self) -> usize {
        self.mean.dims()[0]
    }

    /// Fold a batch [B, D] into the statistics.
    pub fn update(&mut self, batch: Tensor<2>) {
        let b = batch.dims()[0] as f64;
        if b == 0.0 {
            return;
        }
        let bmean = batch.clone().mean_dim(0);
        let dev = batch.clone() - bmean.clone();
        let bm2 = (dev.clone() * dev).sum_dim(0).squeeze_dim::<1>(0);
        let bmean = bmean.squeeze_dim::<1>(0);
        let n = self.count + b;
        let delta = bmean - self.mean.clone();
        self.mean = self.mean.clone() + delta.clone().mul_scalar(b / n);
        self.m2 = self.m2.clone() + bm2 + (delta.clone() * delta).mul_scalar(self.count * b / n);
        self.count = n;
    }

    /// Population variance of everything seen (ones before any data).
    pub fn variance(&self) -> Tensor<1> {
        if self.count == 0.0 { self.m2.clone().ones_like() } else { self.m2.clone().div_scalar(self.count) }
    }

    /// (x − mean) / sqrt(var + eps), clipped; x is [B, D].
    pub fn normalize(&self, x: Tensor<2>) -> Tensor<2> {
        let std = (self.variance() + self.eps).sqrt().unsqueeze_dim::<2>(0);
        ((x - self.mean.clone().unsqueeze_dim::<2>(0)) / std).clamp(-self.clip, self.clip)
    }

    /// Host copy of (count, mean, m2) for checkpoints.
    pub fn to_host(&self) -> (f64, Vec<f32>, Vec<f32>) {
        (
            self.count,
            self.mean.to_data().try_to_vec::<f32>().unwrap(),
            self.m2.to_data().try_to_vec::<f32>().unwrap(),
        )
    }

    pub fn from_host(count: f64, mean: Vec<f32>, m2: Vec<f32>, device: &Device) -> Self {
        let d = mean.len();
        Self {
            count,
            mean: Tensor::from_data(TensorData::new(mean, [d]), device),
            m2: Tensor::from_data(TensorData::new(m2, [d]), device),
            eps: 1e-8,
            clip: 10.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_equal_two_pass_mean_and_variance() {
        let dev = Device::flex();
        let (d, rows) = (5, 1000);
        let mut s = 7u64;
        let data: Vec<f32> = (0..rows * d)
            .map(|i| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (s >> 40) as f32 / (1u64 << 24) as f32;
                // Columns with different offsets and scales.
                (i % d) as f32 * 3.0 - 5.0 + (1.0 + (i % d) as f32) * (u - 0.5)
            })
            .collect();
        let mut norm = RunningNorm::new(d, &dev);
        let mut start = 0;
        for chunk in [1usize, 7, 100, 392, 500] {
            let part = data[start * d..(start + chunk) * d].to_vec();
            norm.update(Tensor::from_data(TensorData::new(part, [chunk, d]), &dev));
            start += chunk;
        }
        assert_eq!(start, rows);
        let mean: Vec<f32> = norm.mean.to_data().try_to_vec::<f32>().unwrap();
        let var: Vec<f32> = norm.variance().into_data().try_to_vec::<f32>().unwrap();
        for j in 0..d {
            let col: Vec<f64> = (0..rows).map(|r| data[r * d + j] as f64).collect();
            let m = col.iter().sum::<f64>() / rows as f64;
            let v = col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / rows as f64;
            assert!((mean[j] as f64 - m).abs() < 1e-4 * (1.0 + m.abs()), "mean {j}: {} vs {m}", mean[j]);
            assert!((var[j] as f64 - v).abs() < 1e-4 * (1.0 + v), "var {j}: {} vs {v}", var[j]);
        }
        // Normalizing the data gives zero mean and unit variance per column.
        let z = norm.normalize(Tensor::from_data(TensorData::new(data, [rows, d]), &dev));
        let zm: Vec<f32> = z.clone().mean_dim(0).into_data().try_to_vec::<f32>().unwrap();
        assert!(zm.iter().all(|x| x.abs() < 1e-3), "{zm:?}");
    }
}
