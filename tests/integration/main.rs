//! lift's integration tests: one binary, one module per behaviour.

mod adapter;
mod burn_share;
mod cli_flags;
mod cli_pretrain;
mod codegen_golden;
mod env_layout;
mod env_playground;
mod env_tasks;
mod ft_cli;
mod ft_judge;
mod ft_pendulum;
mod fuzz;
mod kill;
mod layout;
mod quat_kernel;
mod rl_learning;
mod robot_dynamics;
mod robot_load;
mod sim_physics;
mod sim_reference;
mod support;
mod wm_data;
mod wm_op;
mod wm_physics;
mod wm_residual;
mod wm_train;
