//! The counter-based generator of `shaders/common/rng.wgsl`, bit for bit: tests use it to
//! predict what a kernel drew, and host code to draw the same numbers.

/// The 4x32-bit hash (Jarzynski & Olano 2020, "pcg4d").
pub fn hash4(key: [u32; 4]) -> [u32; 4] {
    let mut v = key.map(|k| k.wrapping_mul(1_664_525).wrapping_add(1_013_904_223));
    mix(&mut v);
    for x in &mut v {
        *x ^= *x >> 16;
    }
    mix(&mut v);
    v
}

fn mix(v: &mut [u32; 4]) {
    v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
    v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
    v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
    v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
}

/// Four uniforms in [0, 1), as `rng_uniform4`.
pub fn uniform4(key: [u32; 4]) -> [f32; 4] {
    hash4(key).map(|x| (x >> 8) as f32 * (1.0 / 16_777_216.0))
}

/// `n` uniform values in [−1, 1) keyed by (index, step, seed, stream): the random actions of
/// benches, rollouts and the replay warm-up.
pub fn uniform_actions(n: usize, step: u32, seed: u32, stream: u32) -> Vec<f32> {
    (0..n as u32).map(|i| 2.0 * uniform4([i, step, seed, stream])[0] - 1.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniforms_are_in_range_and_roughly_uniform() {
        let mut sum = 0.0f64;
        let mut sq = 0.0f64;
        let n = 40_000u32;
        for i in 0..n {
            for u in uniform4([i, 7, 3, 1]) {
                assert!((0.0..1.0).contains(&u));
                sum += u as f64;
                sq += (u as f64) * (u as f64);
            }
        }
        let m = sum / (4 * n) as f64;
        let var = sq / (4 * n) as f64 - m * m;
        // Mean 1/2 (std of the mean 0.0014), variance 1/12.
        assert!((m - 0.5).abs() < 0.006, "{m}");
        assert!((var - 1.0 / 12.0).abs() < 0.003, "{var}");
    }

    #[test]
    fn neighbouring_keys_give_unrelated_numbers() {
        let a = hash4([1, 2, 3, 4]);
        let b = hash4([1, 2, 3, 5]);
        let same = a.iter().zip(&b).filter(|(x, y)| x == y).count();
        assert_eq!(same, 0);
        assert_eq!(hash4([1, 2, 3, 4]), a);
    }
}
