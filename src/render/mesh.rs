//! Unit primitives as indexed triangle lists with normals: a cube of side 1, a sphere of radius
//! 1, a cylinder of radius 1 and length 1 along z (all centred at the origin), and a terrain grid.

use glam::DVec3;

use crate::sim::Terrain;

/// Interleaved (position, normal) vertices and triangle indices.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub vertices: Vec<[f32; 6]>,
    pub indices: Vec<u32>,
}

impl MeshData {
    fn vertex(&mut self, p: DVec3, n: DVec3) -> u32 {
        self.vertices.push([p.x as f32, p.y as f32, p.z as f32, n.x as f32, n.y as f32, n.z as f32]);
        self.vertices.len() as u32 - 1
    }

    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.indices.extend([a, b, c, a, c, d]);
    }
}

/// Side 1, centred: four vertices per face so each face has its own normal.
pub fn cube() -> MeshData {
    let mut m = MeshData::default();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut n = DVec3::ZERO;
            n[axis] = sign;
            let (u, v) = (
                DVec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 })),
                DVec3::from_array(std::array::from_fn(|i| if i == (axis + 2) % 3 { 1.0 } else { 0.0 })),
            );
            let c = 0.5 * n;
            let corner = |a: f64, b: f64| c + 0.5 * a * u + 0.5 * b * v;
            let i = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)]
                .map(|p| m.vertex(p, n));
            // Counter-clockwise seen from outside: u × v is +axis, so the −axis face turns back.
            if sign > 0.0 { m.quad(i[0], i[1], i[2], i[3]) } else { m.quad(i[0], i[3], i[2], i[1]) }
        }
    }
    m
}

/// Radius 1: `seg` around, `rings` from pole to pole.
pub fn sphere(seg: u32, rings: u32) -> MeshData {
    let mut m = MeshData::default();
    for r in 0..=rings {
        let th = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..=seg {
            let ph = std::f64::consts::TAU * s as f64 / seg as f64;
            let p = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
            m.vertex(p, p);
        }
    }
    let w = seg + 1;
    for r in 0..rings {
        for s in 0..seg {
            m.quad(r * w + s, (r + 1) * w + s, (r + 1) * w + s + 1, r * w + s + 1);
        }
    }
    m
}

/// Radius 1, length 1 along z, with caps.
pub fn cylinder(seg: u32) -> MeshData {
    let mut m = MeshData::default();
    let ring = |s: u32| {
        let ph = std::f64::consts::TAU * s as f64 / seg as f64;
        DVec3::new(ph.cos(), ph.sin(), 0.0)
    };
    for s in 0..seg {
        let (a, b) = (ring(s), ring(s + 1));
        let h = DVec3::new(0.0, 0.0, 0.5);
        let i = [m.vertex(a - h, a), m.vertex(b - h, b), m.vertex(b + h, b), m.vertex(a + h, a)];
        m.quad(i[0], i[1], i[2], i[3]);
        for z in [-0.5, 0.5] {
            let n = DVec3::new(0.0, 0.0, z * 2.0);
            let c = m.vertex(DVec3::new(0.0, 0.0, z), n);
            let (p, q) = (m.vertex(a + DVec3::new(0.0, 0.0, z), n), m.vertex(b + DVec3::new(0.0, 0.0, z), n));
            m.indices.extend([c, p, q]);
        }
    }
    m
}

/// The terrain's surface over the square of half-side `half` around `centre` (xy), in squares
/// of side `cell`, with the terrain's normals.
pub fn ground(terrain: &Terrain, centre: DVec3, half: f64, cell: f64) -> MeshData {
    let mut m = MeshData::default();
    let n = ((2.0 * half / cell).ceil() as u32).clamp(1, 1024);
    let step = 2.0 * half / n as f64;
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (centre.x - half + i as f64 * step, centre.y - half + j as f64 * step);
            let (h, normal) = terrain.height_normal(x, y);
            m.vertex(DVec3::new(x, y, h), normal);
        }
    }
    let w = n + 1;
    for j in 0..n {
        for i in 0..n {
            m.quad(j * w + i, j * w + i + 1, (j + 1) * w + i + 1, (j + 1) * w + i);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_are_closed_and_their_normals_point_outward() {
        for (name, m) in [("cube", cube()), ("sphere", sphere(12, 8)), ("cylinder", cylinder(16))] {
            assert_eq!(m.indices.len() % 3, 0, "{name}");
            assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()), "{name}");
            // Outward: every vertex's normal has a non-negative component along its position
            // (all three are star-shaped around the origin), and every vertex lies on the unit
            // bounding surface.
            for v in &m.vertices {
                let (p, n) = (
                    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64),
                    DVec3::new(v[3] as f64, v[4] as f64, v[5] as f64),
                );
                assert!(p.dot(n) > -1e-6, "{name}: {p} {n}");
                assert!(p.abs().max_element() <= 1.0 + 1e-6, "{name}");
            }
        }
        // A cube's faces enclose volume 1 (divergence theorem over its triangles).
        let m = cube();
        let vol: f64 = m
            .indices
            .chunks(3)
            .map(|t| {
                let p = |i: u32| {
                    let v = m.vertices[i as usize];
                    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
                };
                p(t[0]).dot(p(t[1]).cross(p(t[2]))) / 6.0
            })
            .sum();
        assert!((vol.abs() - 1.0).abs() < 1e-9, "{vol}");
    }

    #[test]
    fn the_ground_grid_follows_the_terrain_heights() {
        let t = Terrain::rough(64, 0.1, 0.05, 3);
        let m = ground(&t, DVec3::new(0.3, -0.2, 0.0), 1.0, 0.25);
        assert_eq!(m.vertices.len(), 81);
        for v in &m.vertices {
            let (h, _) = t.height_normal(v[0] as f64, v[1] as f64);
            assert!((v[2] as f64 - h).abs() < 1e-6);
        }
    }
}
