//! Fused MLP operations on the host, for the CPU training path (docs/PERF.md, "SAC on the CPU"):
//! matrix products through `gemm` (the kernels burn flex itself calls, AVX-512 where the CPU has
//! it), and every elementwise step fused into one pass over its rows: bias + swish (keeping σ(z)
//! for the backward pass), swish' ⊙ upstream gradient together with the bias-gradient reduction,
//! and one AdamW step (moments, bias correction, weight decay) per parameter tensor. No autodiff
//! graph: the backward pass is written out by hand and checked against burn's autodiff in the tests
//! below.
//!
//! Layouts follow burn's `Linear` (weight `[in, out]` row-major, `y = x W + b`) so that parameters
//! move between a burn `Mlp` and a `HostMlp` as flat copies.

use gemm::{Parallelism, gemm};

/// Whether a product may use the rayon pool (the twin critics run one per thread instead).
/// `Pool` splits the product's output rows into one block per pool thread, each block a
/// single-threaded product: at the widths of the small networks (a few hundred) that runs at
/// nearly the two-product rate of this machine, where gemm's own threading of one product ran
/// at its one-thread rate or below (docs/PERF.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    One,
    Pool,
}

/// Rows of output below which a `Threads::Pool` product is not split.
const SPLIT_MIN_ROWS: usize = 64;

/// `dst[m×n] (+)= op(a) · op(b)`, all row-major: `a` is `[m, k]`, or `[k, m]` read transposed
/// when `ta`; `b` is `[k, n]`, or `[n, k]` read transposed when `tb`. `acc` adds to `dst`.
#[allow(clippy::too_many_arguments)]
pub fn matmul(
    dst: &mut [f32],
    a: &[f32],
    b: &[f32],
    (m, n, k): (usize, usize, usize),
    ta: bool,
    tb: bool,
    acc: bool,
    threads: Threads,
) {
    assert!(dst.len() >= m * n && a.len() >= m * k && b.len() >= k * n, "matmul: operands too short");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !acc {
            dst[..m * n].fill(0.0);
        }
        return;
    }
    let (a_rs, a_cs) = if ta { (1, m as isize) } else { (k as isize, 1) };
    let (b_rs, b_cs) = if tb { (1, k as isize) } else { (n as isize, 1) };
    let blocks = match threads {
        Threads::One => 1,
        Threads::Pool => rayon::current_num_threads().min(m / SPLIT_MIN_ROWS).max(1),
    };
    // Output rows [r0, r1): dst rows r0.., a's rows r0.. (its columns r0.. when transposed).
    let block = |r0: usize, r1: usize, dst: &mut [f32]| {
        let a_off = r0 * a_rs as usize;
        // SAFETY: the asserts above bound every index the strides reach: a row-major [m, n] dst
        // (row stride n) of which this block holds rows r0..r1, a as [m, k] or its transpose
        // read from row r0 on, b as [k, n] or its transpose.
        unsafe {
            gemm(
                r1 - r0,
                n,
                k,
                dst.as_mut_ptr(),
                1,
                n as isize,
                acc,
                a.as_ptr().add(a_off),
                a_cs,
                a_rs,
                b.as_ptr(),
                b_cs,
                b_rs,
                1.0,
                1.0,
                false,
                false,
                false,
                Parallelism::None,
            );
        }
    };
    if blocks == 1 {
        block(0, m, dst);
        return;
    }
    let per = m.div_ceil(blocks);
    rayon::scope(|s| {
        for (i, d) in dst[..m * n].chunks_mut(per * n).enumerate() {
            let r0 = i * per;
            let r1 = (r0 + per).min(m);
            s.spawn(move |_| block(r0, r1, d));
        }
    });
}

/// Compiles `$body` three times (AVX-512, AVX2+FMA, baseline) and picks one at run time, so that
/// the elementwise loops vectorize without building the crate for one CPU.
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn imp($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx2,fma")]
                unsafe fn v4($($arg: $ty),*) { imp($($arg),*) }
                #[target_feature(enable = "avx2,fma")]
                unsafe fn v3($($arg: $ty),*) { imp($($arg),*) }
                if std::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has the features v4 is compiled for.
                    return unsafe { v4($($arg),*) };
                }
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    // SAFETY: as above, for v3.
                    return unsafe { v3($($arg),*) };
                }
            }
            imp($($arg),*)
        }
    };
}

/// e^x in f32 without branches (so that it vectorizes): x = n ln 2 + r with |r| ≤ ln2/2, a
/// degree-6 polynomial for e^r (Cephes' expf coefficients), 2^n from the exponent bits. Relative
/// error about 2 ulp; inputs are clamped to [−87, 88] (the normal range of f32), NaN stays NaN.
#[inline(always)]
pub fn exp_f32(x: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5 · 2^23: adding it rounds to an integer
    let xc = x.clamp(-87.0, 88.0);
    let t = xc * std::f32::consts::LOG2_E + SHIFT;
    let n = t - SHIFT;
    let r = xc - n * 0.693_359_4;
    let r = r - n * -2.121_944_4e-4;
    let mut p = 1.987_569_1e-4f32;
    p = p * r + 1.398_2e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_5e-1;
    p = p * r + 5.000_000_1e-1;
    let e = p * r * r + r + 1.0;
    let bits = ((t.to_bits() as i32 - 0x4B40_0000 + 127) as u32) << 23;
    let y = e * f32::from_bits(bits);
    if x.is_nan() { x } else { y }
}

#[inline(always)]
fn sigmoid(z: f32) -> f32 {
    1.0 / (1.0 + exp_f32(-z))
}

multiversion! {
    /// Hidden layer epilogue over `[rows, n]`: z += b; s = σ(z); h = z·s.
    pub fn bias_swish(z: &mut [f32], s: &mut [f32], h: &mut [f32], bias: &[f32]) {
        let n = bias.len();
        for ((zr, sr), hr) in z.chunks_exact_mut(n).zip(s.chunks_exact_mut(n)).zip(h.chunks_exact_mut(n)) {
            for j in 0..n {
                let zz = zr[j] + bias[j];
                let ss = sigmoid(zz);
                zr[j] = zz;
                sr[j] = ss;
                hr[j] = zz * ss;
            }
        }
    }
}

multiversion! {
    /// Output layer epilogue: z += b.
    pub fn bias_add(z: &mut [f32], bias: &[f32]) {
        let n = bias.len();
        for zr in z.chunks_exact_mut(n) {
            for j in 0..n {
                zr[j] += bias[j];
            }
        }
    }
}

multiversion! {
    /// Swish backward over `[rows, n]`, in place: d ← d · s (1 + z (1 − s)) (d: gradient of h,
    /// then of z), and the bias gradient db = Σ_rows d (overwritten).
    pub fn swish_backward(d: &mut [f32], z: &[f32], s: &[f32], db: &mut [f32]) {
        let n = db.len();
        db.fill(0.0);
        for ((dr, zr), sr) in d.chunks_exact_mut(n).zip(z.chunks_exact(n)).zip(s.chunks_exact(n)) {
            for j in 0..n {
                let g = dr[j] * sr[j] * (1.0 + zr[j] * (1.0 - sr[j]));
                dr[j] = g;
                db[j] += g;
            }
        }
    }
}

multiversion! {
    /// db = Σ_rows d over `[rows, n]` (overwritten).
    pub fn column_sums(d: &[f32], db: &mut [f32]) {
        let n = db.len();
        db.fill(0.0);
        for dr in d.chunks_exact(n) {
            for j in 0..n {
                db[j] += dr[j];
            }
        }
    }
}

/// ε of the hidden layers' layer normalization (burn's `LayerNormConfig` default).
pub const LAYER_NORM_EPS: f32 = 1e-5;

multiversion! {
    /// Hidden layer epilogue with layer normalization (no affine parameters) over `[rows, n]`:
    /// z += b, then each row normalized, u = (z − mean) / √(var + ε) (var the rows' mean square
    /// deviation), kept in `z`, with 1/√(var + ε) in `rstd` `[rows]`; s = σ(u); h = u·s.
    pub fn bias_norm_swish(z: &mut [f32], s: &mut [f32], h: &mut [f32], rstd: &mut [f32], bias: &[f32]) {
        let n = bias.len();
        let rows = z.chunks_exact_mut(n).zip(s.chunks_exact_mut(n)).zip(h.chunks_exact_mut(n));
        for (((zr, sr), hr), r) in rows.zip(rstd.iter_mut()) {
            let mut sum = 0.0f32;
            for j in 0..n {
                zr[j] += bias[j];
                sum += zr[j];
            }
            let mean = sum / n as f32;
            let mut sq = 0.0f32;
            for j in 0..n {
                let c = zr[j] - mean;
                sq += c * c;
            }
            let inv = 1.0 / (sq / n as f32 + LAYER_NORM_EPS).sqrt();
            *r = inv;
            for j in 0..n {
                let u = (zr[j] - mean) * inv;
                let ss = sigmoid(u);
                zr[j] = u;
                sr[j] = ss;
                hr[j] = u * ss;
            }
        }
    }
}

multiversion! {
    /// Backward of `bias_norm_swish` over `[rows, n]`, in place: d (the gradient of h) becomes
    /// the gradient of the pre-normalization z, through swish (at u, with s = σ(u)) and then the
    /// normalization: dz = rstd (du − mean(du) − u · mean(du ⊙ u)) per row; the bias gradient
    /// db = Σ_rows dz (overwritten).
    pub fn norm_swish_backward(d: &mut [f32], u: &[f32], s: &[f32], rstd: &[f32], db: &mut [f32]) {
        let n = db.len();
        db.fill(0.0);
        let rows = d.chunks_exact_mut(n).zip(u.chunks_exact(n)).zip(s.chunks_exact(n));
        for (((dr, ur), sr), &r) in rows.zip(rstd.iter()) {
            let (mut m1, mut m2) = (0.0f32, 0.0f32);
            for j in 0..n {
                let g = dr[j] * sr[j] * (1.0 + ur[j] * (1.0 - sr[j]));
                dr[j] = g;
                m1 += g;
                m2 += g * ur[j];
            }
            let (m1, m2) = (m1 / n as f32, m2 / n as f32);
            for j in 0..n {
                let g = r * (dr[j] - m1 - ur[j] * m2);
                dr[j] = g;
                db[j] += g;
            }
        }
    }
}

/// AdamW's settings, as burn's `AdamWConfig` defaults them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamW {
    pub beta_1: f32,
    pub beta_2: f32,
    pub epsilon: f32,
    pub weight_decay: f32,
}

impl Default for AdamW {
    fn default() -> Self {
        Self { beta_1: 0.9, beta_2: 0.999, epsilon: 1e-5, weight_decay: 1e-4 }
    }
}

multiversion! {
    /// One AdamW step of one parameter tensor, as burn's `AdamW` computes it: m ← β₁m + (1−β₁)g,
    /// v ← β₂v + (1−β₂)g², p ← p(1 − lr·wd) − lr · (m/c₁) / (√(v/c₂) + ε) with cᵢ = 1 − βᵢᵗ.
    /// `coef` = [β₁, β₂, ε, 1 − lr·wd, lr, 1/c₁, 1/c₂].
    fn adamw_kernel(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], coef: &[f32; 7]) {
        let [b1, b2, eps, decay, lr, ic1, ic2] = *coef;
        for i in 0..p.len() {
            let gi = g[i];
            let mi = b1 * m[i] + (1.0 - b1) * gi;
            let vi = b2 * v[i] + (1.0 - b2) * gi * gi;
            m[i] = mi;
            v[i] = vi;
            p[i] = p[i] * decay - lr * (mi * ic1) / ((vi * ic2).sqrt() + eps);
        }
    }
}

impl AdamW {
    /// Step `p` by gradient `g` with moments `m`, `v` at step `t` (1 for the first).
    pub fn step(&self, lr: f64, t: u64, p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        assert!(g.len() == p.len() && m.len() == p.len() && v.len() == p.len(), "AdamW: lengths differ");
        let time = t.min(i32::MAX as u64) as i32;
        let c1 = 1.0 - self.beta_1.powi(time);
        let c2 = 1.0 - self.beta_2.powi(time);
        let decay = 1.0 - (lr * self.weight_decay as f64) as f32;
        let coef = [self.beta_1, self.beta_2, self.epsilon, decay, lr as f32, 1.0 / c1, 1.0 / c2];
        adamw_kernel(p, g, m, v, &coef);
    }
}

multiversion! {
    /// Polyak averaging: target ← (1 − τ) target + τ online.
    pub fn polyak(target: &mut [f32], online: &[f32], tau: f32) {
        for (t, o) in target.iter_mut().zip(online) {
            *t = *t * (1.0 - tau) + *o * tau;
        }
    }
}

/// An MLP's parameters on the host: layer `l` maps `sizes[l]` → `sizes[l + 1]`, swish after every
/// layer but the last.
#[derive(Clone, Debug, PartialEq)]
pub struct HostMlp {
    pub sizes: Vec<usize>,
    /// Weights `[sizes[l], sizes[l + 1]]`, row-major.
    pub w: Vec<Vec<f32>>,
    pub b: Vec<Vec<f32>>,
    /// Normalize every hidden layer's pre-activation per row before its swish (layer
    /// normalization without affine parameters, `bias_norm_swish`); no parameters of its own.
    pub layer_norm: bool,
}

/// Gradients of a `HostMlp`'s parameters, same shapes.
#[derive(Clone, Debug)]
pub struct MlpGrads {
    pub w: Vec<Vec<f32>>,
    pub b: Vec<Vec<f32>>,
}

/// What a forward pass keeps for its backward pass, reused across calls of the same row count.
#[derive(Default, Debug)]
pub struct MlpCache {
    rows: usize,
    /// Pre-activations of every layer (the last one is the output).
    z: Vec<Vec<f32>>,
    /// σ(z) and swish(z) of the hidden layers (of the normalized z with layer normalization,
    /// which `z` then holds).
    s: Vec<Vec<f32>>,
    h: Vec<Vec<f32>>,
    /// 1/√(var + ε) of each row of each hidden layer (layer normalization only).
    rstd: Vec<Vec<f32>>,
    /// Backward scratch: gradient rows of the widest hidden layer, twice.
    d: [Vec<f32>; 2],
}

/// Adam moments and step count of one MLP.
#[derive(Clone, Debug, PartialEq)]
pub struct AdamState {
    pub t: u64,
    pub m: MlpParamsF32,
    pub v: MlpParamsF32,
}

/// Flat per-tensor storage in the order weight₀, bias₀, weight₁, … (burn's visit order).
pub type MlpParamsF32 = Vec<Vec<f32>>;

impl HostMlp {
    pub fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    pub fn outputs(&self) -> usize {
        *self.sizes.last().unwrap()
    }

    /// Parameter tensors in burn's visit order (weight, bias per layer).
    pub fn tensors(&self) -> impl Iterator<Item = &Vec<f32>> {
        self.w.iter().zip(&self.b).flat_map(|(w, b)| [w, b])
    }

    pub fn tensors_mut(&mut self) -> impl Iterator<Item = &mut Vec<f32>> {
        self.w.iter_mut().zip(self.b.iter_mut()).flat_map(|(w, b)| [w, b])
    }

    /// From tensors in visit order with the layer widths they imply.
    pub fn from_tensors(sizes: Vec<usize>, tensors: Vec<Vec<f32>>) -> Self {
        let layers = sizes.len() - 1;
        assert_eq!(tensors.len(), 2 * layers, "HostMlp: one weight and one bias per layer");
        let mut w = Vec::with_capacity(layers);
        let mut b = Vec::with_capacity(layers);
        for (l, pair) in tensors.chunks_exact(2).enumerate() {
            assert_eq!(pair[0].len(), sizes[l] * sizes[l + 1], "HostMlp: weight {l} shape");
            assert_eq!(pair[1].len(), sizes[l + 1], "HostMlp: bias {l} shape");
            w.push(pair[0].clone());
            b.push(pair[1].clone());
        }
        Self { sizes, w, b, layer_norm: false }
    }

    /// This network with (or without) layer normalization of its hidden layers.
    pub fn with_layer_norm(mut self, on: bool) -> Self {
        self.layer_norm = on;
        self
    }

    pub fn zero_grads(&self) -> MlpGrads {
        MlpGrads {
            w: self.w.iter().map(|w| vec![0.0; w.len()]).collect(),
            b: self.b.iter().map(|b| vec![0.0; b.len()]).collect(),
        }
    }

    pub fn adam_state(&self) -> AdamState {
        let zeros: MlpParamsF32 = self.tensors().map(|t| vec![0.0; t.len()]).collect();
        AdamState { t: 0, m: zeros.clone(), v: zeros }
    }

    fn prepare(&self, cache: &mut MlpCache, rows: usize) {
        if cache.rows == rows && cache.z.len() == self.layers() {
            return;
        }
        let l = self.layers();
        cache.rows = rows;
        cache.z = (0..l).map(|i| vec![0.0; rows * self.sizes[i + 1]]).collect();
        cache.s = (0..l - 1).map(|i| vec![0.0; rows * self.sizes[i + 1]]).collect();
        cache.h = (0..l - 1).map(|i| vec![0.0; rows * self.sizes[i + 1]]).collect();
        cache.rstd = (0..l - 1).map(|_| vec![0.0; rows]).collect();
        let widest = self.sizes[1..].iter().copied().max().unwrap_or(0);
        cache.d = [vec![0.0; rows * widest], vec![0.0; rows * widest]];
    }

    /// Forward pass over `x` `[rows, sizes[0]]`; the output `[rows, outputs]` is `cache`'s.
    pub fn forward<'c>(
        &self,
        x: &[f32],
        rows: usize,
        cache: &'c mut MlpCache,
        threads: Threads,
    ) -> &'c [f32] {
        assert_eq!(x.len(), rows * self.sizes[0], "HostMlp::forward: input shape");
        self.prepare(cache, rows);
        let l = self.layers();
        for i in 0..l {
            let (k, n) = (self.sizes[i], self.sizes[i + 1]);
            let input: &[f32] = if i == 0 { x } else { &cache.h[i - 1] };
            matmul(&mut cache.z[i], input, &self.w[i], (rows, n, k), false, false, false, threads);
            if i + 1 < l && self.layer_norm {
                let c = &mut *cache;
                bias_norm_swish(&mut c.z[i], &mut c.s[i], &mut c.h[i], &mut c.rstd[i], &self.b[i]);
            } else if i + 1 < l {
                bias_swish(&mut cache.z[i], &mut cache.s[i], &mut cache.h[i], &self.b[i]);
            } else {
                bias_add(&mut cache.z[i], &self.b[i]);
            }
        }
        &cache.z[l - 1]
    }

    /// Backward pass of the last `forward` (same `x`), given the output gradient `d_out`
    /// `[rows, outputs]`: parameter gradients into `grads` when given, and the input gradient of
    /// columns `cols` (a range of `sizes[0]`) into `dx` `[rows, cols.len()]` when given.
    pub fn backward(
        &self,
        x: &[f32],
        cache: &mut MlpCache,
        d_out: &[f32],
        mut grads: Option<&mut MlpGrads>,
        mut dx: Option<(&mut [f32], std::ops::Range<usize>)>,
        threads: Threads,
    ) {
        let rows = cache.rows;
        let l = self.layers();
        assert_eq!(d_out.len(), rows * self.outputs(), "HostMlp::backward: output gradient shape");
        let [d_a, d_b] = &mut cache.d;
        let (mut cur, mut next) = (d_a, d_b);
        cur[..d_out.len()].copy_from_slice(d_out);
        for i in (0..l).rev() {
            let (k, n) = (self.sizes[i], self.sizes[i + 1]);
            let dz = &mut cur[..rows * n];
            let hidden_backward = |dz: &mut [f32], db: &mut [f32]| {
                if self.layer_norm {
                    norm_swish_backward(dz, &cache.z[i], &cache.s[i], &cache.rstd[i], db);
                } else {
                    swish_backward(dz, &cache.z[i], &cache.s[i], db);
                }
            };
            if let Some(g) = grads.as_deref_mut() {
                if i + 1 < l {
                    hidden_backward(dz, &mut g.b[i]);
                } else {
                    column_sums(dz, &mut g.b[i]);
                }
                let input: &[f32] = if i == 0 { x } else { &cache.h[i - 1] };
                matmul(&mut g.w[i], input, dz, (k, n, rows), true, false, false, threads);
            } else if i + 1 < l {
                // Only the input gradient is wanted: the bias sums go to a scratch row.
                let mut db = vec![0.0; n];
                hidden_backward(dz, &mut db);
            }
            if i > 0 {
                matmul(&mut next[..rows * k], dz, &self.w[i], (rows, k, n), false, true, false, threads);
                std::mem::swap(&mut cur, &mut next);
            } else if let Some((dx, cols)) = dx.take() {
                let c = cols.len();
                assert!(cols.end <= k && dx.len() == rows * c, "HostMlp::backward: input-gradient columns");
                matmul(
                    dx,
                    dz,
                    &self.w[0][cols.start * n..cols.end * n],
                    (rows, c, n),
                    false,
                    true,
                    false,
                    threads,
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::Mlp;
    use burn::tensor::{Device, Distribution, Tensor};

    fn data(t: Tensor<2>) -> Vec<f32> {
        t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn exp_is_within_a_few_ulp_of_libm_over_the_normal_range() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let (a, b) = (exp_f32(x) as f64, (x as f64).exp());
            worst = worst.max(((a - b) / b).abs());
            x += 0.0137;
        }
        assert!(worst < 4.0 * f32::EPSILON as f64, "relative error {worst}");
        assert_eq!(exp_f32(-1000.0), exp_f32(-87.0));
        assert!(exp_f32(f32::NAN).is_nan());
    }

    #[test]
    fn matmul_transposes_and_accumulates_as_written() {
        // a [2,3], b [3,2].
        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let b = [1.0, -1.0, 0.5, 2.0, -2.0, 1.0];
        let mut c = [0.0f32; 4];
        matmul(&mut c, &a, &b, (2, 2, 3), false, false, false, Threads::One);
        assert_eq!(c, [-4.0, 6.0, -5.5, 12.0]);
        // aᵀ stored as [3,2]: aᵀ = [[1,4],[2,5],[3,6]]; (aᵀ)ᵀ·b = a·b, accumulated.
        let at = [1.0, 4.0, 2.0, 5.0, 3.0, 6.0];
        matmul(&mut c, &at, &b, (2, 2, 3), true, false, true, Threads::Pool);
        assert_eq!(c, [-8.0, 12.0, -11.0, 24.0]);
        // b stored transposed as [2,3].
        let bt = [1.0, 0.5, -2.0, -1.0, 2.0, 1.0];
        matmul(&mut c, &a, &bt, (2, 2, 3), false, true, false, Threads::One);
        assert_eq!(c, [-4.0, 6.0, -5.5, 12.0]);
    }

    /// The host forward pass, input gradient and parameter gradients against burn's autodiff
    /// of the same `Mlp`, without and with layer normalization of the hidden layers.
    #[test]
    fn forward_and_backward_match_burn_autodiff() {
        forward_and_backward_match(false);
        forward_and_backward_match(true);
    }

    fn forward_and_backward_match(layer_norm: bool) {
        let dev = Device::flex().autodiff();
        let sizes = [7usize, 33, 18, 5];
        let net = Mlp::new(&sizes, &dev);
        let rows = 13;
        let x = Tensor::<2>::random([rows, 7], Distribution::Normal(0.0, 2.0), &dev).require_grad();
        let w_out = Tensor::<2>::random([rows, 5], Distribution::Normal(0.0, 1.0), &dev);
        let y = net.forward_normed(x.clone(), layer_norm);
        let loss = (y.clone() * w_out.clone()).sum();
        let grads = loss.backward();
        let host = HostMlp::from_tensors(
            sizes.to_vec(),
            net.layers()
                .iter()
                .flat_map(|l| {
                    [
                        data(l.weight.val()),
                        l.bias.as_ref().unwrap().val().into_data().try_to_vec::<f32>().unwrap(),
                    ]
                })
                .collect(),
        )
        .with_layer_norm(layer_norm);
        let xv = data(x.clone());
        let mut cache = MlpCache::default();
        let out = host.forward(&xv, rows, &mut cache, Threads::Pool).to_vec();
        let close = |a: &[f32], b: &[f32], what: &str| {
            assert_eq!(a.len(), b.len(), "{what}");
            for (i, (p, q)) in a.iter().zip(b).enumerate() {
                assert!((p - q).abs() <= 1e-5 + 1e-4 * q.abs(), "{what}[{i}]: {p} vs {q}");
            }
        };
        close(&out, &data(y), "output");
        let mut g = host.zero_grads();
        let mut dx = vec![0.0; rows * 3];
        host.backward(&xv, &mut cache, &data(w_out), Some(&mut g), Some((&mut dx, 2..5)), Threads::One);
        let gx = data(x.grad(&grads).unwrap());
        let gx_cols: Vec<f32> = gx.chunks(7).flat_map(|r| r[2..5].to_vec()).collect();
        close(&dx, &gx_cols, "input gradient");
        for (l, layer) in net.layers().iter().enumerate() {
            close(&g.w[l], &data(layer.weight.val().grad(&grads).unwrap()), &format!("weight {l}"));
            let gb = layer.bias.as_ref().unwrap().val().grad(&grads).unwrap();
            close(&g.b[l], &gb.into_data().try_to_vec::<f32>().unwrap(), &format!("bias {l}"));
        }
    }

    #[test]
    fn adamw_step_matches_burns_formula_by_hand() {
        let a = AdamW::default();
        let (mut p, g) = (vec![1.0f32, -2.0], vec![0.5f32, -0.25]);
        let (mut m, mut v) = (vec![0.0; 2], vec![0.0; 2]);
        a.step(0.1, 1, &mut p, &g, &mut m, &mut v);
        // Step 1: m/c1 = g, v/c2 = g², so the delta is g/(|g| + ε).
        for (i, (&p0, &gi)) in [1.0f32, -2.0].iter().zip(&g).enumerate() {
            let want = p0 * (1.0 - 0.1 * 1e-4) - 0.1 * gi / (gi.abs() + 1e-5);
            assert!((p[i] - want).abs() < 1e-6, "{} vs {want}", p[i]);
        }
    }
}
