//! The batched simulator: GPU model and state buffers and the step kernels' host side.

pub mod kernels;
