//! The categorical projection of a distributional critic's Bellman target (Bellemare et al.
//! 2017, "C51"; the critic FastTD3 trains): the value distribution lives on `atoms` fixed
//! values z_j from `v_min` to `v_max`, and a target r + γ' Z (γ' the row's discount, 0 where the
//! episode terminated) is put back on that support by moving each atom's probability to its
//! two neighbours in proportion to their closeness, after clipping into [v_min, v_max].

/// The fixed support of a categorical value distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    pub v_min: f32,
    pub v_max: f32,
    pub atoms: usize,
}

impl Support {
    /// Spacing of the atoms.
    pub fn delta(&self) -> f32 {
        (self.v_max - self.v_min) / (self.atoms - 1) as f32
    }

    /// Atom `j`'s value.
    pub fn atom(&self, j: usize) -> f32 {
        self.v_min + j as f32 * self.delta()
    }

    /// The projected target distributions, [rows][atoms]: `probs` the target critic's
    /// distributions at the next state ([rows][atoms]), `reward` and `discount` one per row.
    ///
    /// # Panics
    /// With fewer than 2 atoms, `v_max ≤ v_min`, or rows of other lengths.
    pub fn project(&self, probs: &[f32], reward: &[f32], discount: &[f32]) -> Vec<f32> {
        let k = self.atoms;
        assert!(k >= 2 && self.v_max > self.v_min, "c51: support {self:?}");
        assert_eq!(probs.len(), reward.len() * k, "c51: probabilities are not [rows][{k}]");
        assert_eq!(discount.len(), reward.len(), "c51: one discount per row");
        let dz = self.delta();
        let mut out = vec![0.0f32; probs.len()];
        for (row, (p, m)) in probs.chunks(k).zip(out.chunks_mut(k)).enumerate() {
            for (j, &pj) in p.iter().enumerate() {
                let tz = (reward[row] + discount[row] * self.atom(j)).clamp(self.v_min, self.v_max);
                let b = ((tz - self.v_min) / dz).clamp(0.0, (k - 1) as f32);
                let (l, u) = (b.floor() as usize, b.ceil() as usize);
                if l == u {
                    m[l] += pj;
                } else {
                    m[l] += pj * (u as f32 - b);
                    m[u] += pj * (b - l as f32);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Support = Support { v_min: -2.0, v_max: 2.0, atoms: 5 };

    fn close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6), "{a:?} against {b:?}");
    }

    /// By hand on the support −2, −1, 0, 1, 2: r = 0.5, γ' = 0.5 sends the atoms to −0.5, 0, 0.5,
    /// 1, 1.5, split half and half where they fall between two atoms; a terminated row (γ' = 0)
    /// with r = 3 puts everything on the clipped top atom.
    #[test]
    fn projection_matches_a_hand_computed_target() {
        let probs = [0.1, 0.2, 0.3, 0.2, 0.2, 0.1, 0.2, 0.3, 0.2, 0.2];
        let got = S.project(&probs, &[0.5, 3.0], &[0.5, 0.0]);
        close(&got[..5], &[0.0, 0.05, 0.4, 0.45, 0.1]);
        close(&got[5..], &[0.0, 0.0, 0.0, 0.0, 1.0]);
    }

    /// Inside the support the projection keeps each row's probability mass and its mean
    /// (r + γ' E[Z]), whatever the distribution.
    #[test]
    fn projection_keeps_mass_and_mean_inside_the_support() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut u = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f32 / (1u64 << 53) as f32
        };
        let s = Support { v_min: -10.0, v_max: 10.0, atoms: 51 };
        for _ in 0..50 {
            let raw: Vec<f32> = (0..s.atoms).map(|_| u()).collect();
            let total: f32 = raw.iter().sum();
            let p: Vec<f32> = raw.iter().map(|v| v / total).collect();
            // |r| ≤ 2 and γ' ≤ 0.8 keep r + γ' z inside [−10, 10].
            let (r, g) = (4.0 * u() - 2.0, 0.8 * u());
            let m = s.project(&p, &[r], &[g]);
            let mean = |q: &[f32]| q.iter().enumerate().map(|(j, v)| v * s.atom(j)).sum::<f32>();
            assert!((m.iter().sum::<f32>() - 1.0).abs() < 1e-5);
            assert!(
                (mean(&m) - (r + g * mean(&p))).abs() < 1e-4,
                "{} against {}",
                mean(&m),
                r + g * mean(&p)
            );
        }
    }
}
