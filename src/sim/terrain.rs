//! Terrain: a horizontal plane or a bilinear heightfield.

use glam::DVec3;

/// The ground all envs stand on.
#[derive(Clone, Debug, PartialEq)]
pub enum Terrain {
    /// The plane z = `height`.
    Plane { height: f64 },
    /// Heights `base + heights[iy * nx + ix]` at `(origin_x + ix·cell, origin_y + iy·cell)`,
    /// bilinear in between, clamped to the edge samples outside.
    Heightfield { nx: usize, ny: usize, cell: f64, origin: [f64; 2], base: f64, heights: Vec<f32> },
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain::Plane { height: 0.0 }
    }
}

impl Terrain {
    /// A seeded random rough patch: `n × n` samples `cell` apart, centred on the origin, with
    /// smooth bumps of up to `amplitude` metres (sum of a few random sinusoids).
    pub fn rough(n: usize, cell: f64, amplitude: f64, seed: u64) -> Self {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let waves: Vec<(f64, f64, f64, f64)> = (0..6)
            .map(|_| (next() * 6.0 + 1.0, next() * 6.0 + 1.0, next() * std::f64::consts::TAU, next()))
            .collect();
        let total: f64 = waves.iter().map(|w| w.3).sum::<f64>().max(1e-9);
        let half = (n as f64 - 1.0) * cell / 2.0;
        let mut heights = Vec::with_capacity(n * n);
        for iy in 0..n {
            for ix in 0..n {
                let (x, y) = (ix as f64 * cell - half, iy as f64 * cell - half);
                let h: f64 = waves.iter().map(|(kx, ky, ph, a)| a * (kx * x + ky * y + ph).sin()).sum();
                heights.push((amplitude * 0.5 * (1.0 + h / total)) as f32);
            }
        }
        Terrain::Heightfield { nx: n, ny: n, cell, origin: [-half, -half], base: 0.0, heights }
    }

    /// The rough terrain of the tasks' rough variants (MuJoCo Playground's rough scene): a
    /// 10 m × 10 m patch of 201 × 201 samples 0.05 m apart with bumps of up to 0.05 m, from
    /// `seed`.
    pub fn playground_rough(seed: u64) -> Self {
        Self::rough(201, 0.05, 0.05, seed)
    }

    /// Height and unit normal at (x, y), with the kernel's formulas (f64).
    pub fn height_normal(&self, x: f64, y: f64) -> (f64, DVec3) {
        match self {
            Terrain::Plane { height } => (*height, DVec3::Z),
            Terrain::Heightfield { nx, ny, cell, origin, base, heights } => {
                let gx = ((x - origin[0]) / cell).clamp(0.0, (*nx as f64 - 1.0) - 1e-4);
                let gy = ((y - origin[1]) / cell).clamp(0.0, (*ny as f64 - 1.0) - 1e-4);
                let (ix, iy) = (gx.floor() as usize, gy.floor() as usize);
                let (fx, fy) = (gx - ix as f64, gy - iy as f64);
                let h = |i: usize, j: usize| heights[j * nx + i] as f64;
                let (h00, h10, h01, h11) = (h(ix, iy), h(ix + 1, iy), h(ix, iy + 1), h(ix + 1, iy + 1));
                let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
                let z = lerp(lerp(h00, h10, fx), lerp(h01, h11, fx), fy);
                let dhdx = (lerp(h10, h11, fy) - lerp(h00, h01, fy)) / cell;
                let dhdy = (lerp(h01, h11, fx) - lerp(h00, h10, fx)) / cell;
                (base + z, DVec3::new(-dhdx, -dhdy, 1.0).normalize())
            }
        }
    }

    /// The GPU encoding: kind, nx, ny, cell, origin (x, y, base) and the sample buffer contents.
    pub fn gpu_fields(&self) -> (u32, u32, u32, f32, [f32; 3], Vec<f32>) {
        match self {
            Terrain::Plane { height } => (0, 1, 1, 1.0, [0.0, 0.0, *height as f32], vec![0.0]),
            Terrain::Heightfield { nx, ny, cell, origin, base, heights } => (
                1,
                *nx as u32,
                *ny as u32,
                *cell as f32,
                [origin[0] as f32, origin[1] as f32, *base as f32],
                heights.clone(),
            ),
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if let Terrain::Heightfield { nx, ny, cell, heights, .. } = self {
            if *nx < 2 || *ny < 2 {
                return Err(format!("terrain: heightfield needs at least 2×2 samples, got {nx}×{ny}"));
            }
            if heights.len() != nx * ny {
                return Err(format!("terrain: {} heights for {nx}×{ny} samples", heights.len()));
            }
            if !(*cell > 0.0) || heights.iter().any(|h| !h.is_finite()) {
                return Err("terrain: cell size must be > 0 and heights finite".into());
            }
        }
        Ok(())
    }
}
