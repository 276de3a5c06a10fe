// Terrain under a point: a plane at height origin.z (kind 0), or a bilinear heightfield (kind 1)
// of nx × ny samples `terrain[iy * nx + ix]` spaced `cell` apart from (origin.x, origin.y),
// added to origin.z. Needs the includer's `terrain: array<f32>` binding. Returns the unit
// normal (xyz) and the height (w). Host side: src/sim/terrain.rs (same formulas).

const TERRAIN_PLANE: u32 = 0u;

fn terrain_at(kind: u32, nx: u32, ny: u32, cell: f32, origin: vec4<f32>, x: f32, y: f32) -> vec4<f32> {
    if (kind == TERRAIN_PLANE) {
        return vec4<f32>(0.0, 0.0, 1.0, origin.z);
    }
    let gx = clamp((x - origin.x) / cell, 0.0, f32(nx - 1u) - 1e-4);
    let gy = clamp((y - origin.y) / cell, 0.0, f32(ny - 1u) - 1e-4);
    let ix = u32(floor(gx));
    let iy = u32(floor(gy));
    let fx = gx - f32(ix);
    let fy = gy - f32(iy);
    let h00 = terrain[iy * nx + ix];
    let h10 = terrain[iy * nx + ix + 1u];
    let h01 = terrain[(iy + 1u) * nx + ix];
    let h11 = terrain[(iy + 1u) * nx + ix + 1u];
    let h = mix(mix(h00, h10, fx), mix(h01, h11, fx), fy);
    let dhdx = (mix(h10, h11, fy) - mix(h00, h01, fy)) / cell;
    let dhdy = (mix(h01, h11, fx) - mix(h00, h10, fx)) / cell;
    return vec4<f32>(normalize(vec3<f32>(-dhdx, -dhdy, 1.0)), origin.z + h);
}
