//! The PVI project's own solvers, generated at build time from `specs/*.toml`
//! by `pvi-codegen` (see solver-contract.md for the module's API).
//!
//! - [`panda_pvi`]: the PVI QP of the paper (N = 10, NX = 6, NU = 3, one row per stage).
//! - [`panda_one_step`]: the 1-step baseline (N = 1).
//! - [`di2d`]: the 2-D double integrator of the paper's section V.
//! - [`panda_pvi_soft`]: the PVI QP with soft barrier rows (the controller's fallback when the hard one is infeasible).
#![no_std]

include!(concat!(env!("OUT_DIR"), "/panda_pvi.rs"));
include!(concat!(env!("OUT_DIR"), "/panda_one_step.rs"));
pvi_macros::include_solver!("di2d");
include!(concat!(env!("OUT_DIR"), "/panda_pvi_soft.rs"));

/// Solvers for the extra test specs in `specs/tests/` (feature `test-specs`).
#[cfg(feature = "test-specs")]
pub mod test_specs {
    include!(concat!(env!("OUT_DIR"), "/bounded_rows.rs"));
    include!(concat!(env!("OUT_DIR"), "/full_weights_terminal.rs"));
    include!(concat!(env!("OUT_DIR"), "/time_varying_affine.rs"));
    include!(concat!(env!("OUT_DIR"), "/per_stage_bounded.rs"));
    include!(concat!(env!("OUT_DIR"), "/soft_rows.rs"));
    include!(concat!(env!("OUT_DIR"), "/extreme_weights.rs"));
    include!(concat!(env!("OUT_DIR"), "/looped_stagewise.rs"));
    include!(concat!(env!("OUT_DIR"), "/unrolled_stagewise.rs"));
    include!(concat!(env!("OUT_DIR"), "/looped_schur.rs"));
    include!(concat!(env!("OUT_DIR"), "/box_only.rs"));
}
