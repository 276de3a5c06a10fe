// Model sizes for the simulator kernels. This file holds the sizes of t1_12dof so that the
// shaders validate on their own (tests/integration/layout.rs); at pipeline creation the host
// replaces it with the loaded model's sizes (src/sim/kernels/step_physics.rs, `sizes_wgsl`).
const NB: u32 = 13u;
const NQ: u32 = 19u;
const NV: u32 = 18u;
const NU: u32 = 12u;
const NC: u32 = 8u;
const NVNV: u32 = 324u;
// Private-array sizes (at least 1: WGSL has no empty arrays).
const NU_A: u32 = 12u;
const NC_A: u32 = 8u;
// Solver rows: 3 per contact point, then one limit row per actuated joint.
const ROWS: u32 = 36u;
// Per-env randomized parameters and outputs, counted in f32 slots (see step_physics.wgsl).
const NPARAM: u32 = 75u;
const NAUX: u32 = 79u;
