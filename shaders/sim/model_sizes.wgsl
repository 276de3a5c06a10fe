// Model sizes for the simulator kernels. This file holds the sizes of t1_12dof so that the
// shaders validate on their own (tests/integration/layout.rs); at pipeline creation the host
// replaces it with the loaded model's sizes (src/sim/kernels/step_physics.rs, `sizes_wgsl`).
const NB: u32 = 13u;
const NQ: u32 = 19u;
const NV: u32 = 18u;
const NU: u32 = 12u;
const NC: u32 = 8u;
// Per-env randomized parameters and outputs, counted in f32 slots (see step_physics.wgsl).
const NPARAM: u32 = 75u;
const NAUX: u32 = 79u;
