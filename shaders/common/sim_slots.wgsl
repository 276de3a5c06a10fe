// Slots of the simulator's per-env buffers (component-major, `x[slot * num_envs + env]`),
// shared by the step kernel and the task kernels. Host side: src/sim/state.rs (EnvParams::slots,
// EnvOutputs). Needs the model sizes (sim/model_sizes.wgsl).

// env_params: friction, added trunk mass, mass scale per body, then per actuated joint the
// scales of kp, kd, damping, armature and friction loss.
const P_FRICTION: u32 = 0u;
const P_ADDED_MASS: u32 = 1u;
const P_MASS_SCALE: u32 = 2u;
const P_KP: u32 = 2u + NB;
const P_KD: u32 = 2u + NB + NU;
const P_DAMPING: u32 = 2u + NB + 2u * NU;
const P_ARMATURE: u32 = 2u + NB + 3u * NU;
const P_FRICTIONLOSS: u32 = 2u + NB + 4u * NU;
// aux: status, qacc (nv), actuator force (nu), contact force (3 per contact, world), contact
// warm-start impulses (3 per contact).
const A_STATUS: u32 = 0u;
const A_QACC: u32 = 1u;
const A_ACT: u32 = 1u + NV;
const A_CFORCE: u32 = 1u + NV + NU;
const A_LAMBDA: u32 = 1u + NV + NU + 3u * NC;
