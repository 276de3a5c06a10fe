//! Reinforcement-learning building blocks on burn, written once against `burn::tensor::Device`
//! (burn's wgpu backend on the simulator's device, or a CPU backend on a software adapter):
//! the tanh-squashed Gaussian policy distribution, running observation normalization, Polyak
//! averaging of target networks, and the on-device replay ring buffer. The SAC learner of
//! issue 6 is built from these.

pub mod check;
pub mod checkpoint;
pub mod dist;
pub mod normalizer;
pub mod overrides;
pub mod polyak;
pub mod presets;
pub mod replay;
pub mod sac;
pub mod train;
pub mod train_probe;
pub mod translog;
