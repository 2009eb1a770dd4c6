//! # pvi
//!
//! The runtime of the PVI toolchain: model-predictive variable impedance
//! control for the Franka Emika Panda. The solvers it runs are generated at
//! build time from spec files (see the `pvi-generated` crate and
//! `pvi-codegen`); this crate re-exports them.
//!
//! The Panda dynamics, impedance model, barrier, controller and simulator are
//! tracked by their own issues and land here as they are built.

pub use pvi_generated::{di2d, panda_one_step, panda_pvi};
