//! # pvi
//!
//! The runtime of the PVI toolchain: model-predictive variable impedance
//! control for the Franka Emika Panda. The solvers it runs are generated at
//! build time from spec files (the `pvi-generated` crate, by `pvi-codegen`);
//! this crate re-exports them.
//!
//! - [`panda`]: parameters, kinematics, dynamics and operational space.
//! - [`impedance`], [`barrier`], [`prediction`]: the model, the safety rows
//!   and the force predictor of the paper's QP.
//! - [`controller`]: the PVI controller and the 1-step baselines (one adds a
//!   force, [`controller::gain_variation`] varies the impedance gains);
//!   [`robot`]: the Panda's tick around it, with [`joint_guard`] keeping
//!   the joints within their velocity limits and ranges; [`qp`]: the
//!   solvers it drives.
//! - [`sim`]: the plant simulator and the scenarios.
//! - [`sweep`]: a scenario over a grid of its keys; [`campaign`]: randomized
//!   scenarios by the thousand; [`parallel`]: the thread pool both use.

#![warn(missing_docs)]

pub mod campaign;
pub mod cli;
pub mod panda;
pub mod parallel;
pub mod sim;
pub mod sweep;

pub use pvi_generated::{di2d, panda_one_step, panda_pvi, panda_pvi_soft};
pub mod barrier;
pub mod controller;
pub mod impedance;
pub mod joint_guard;
pub mod prediction;
pub mod qp;
pub mod robot;
