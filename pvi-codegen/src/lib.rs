//! # pvi-codegen
//!
//! A spec (horizon, dimensions, weights, constraint layout) in; flat Rust for
//! a primal-dual interior-point solver specialised to that one QP family out.
//!
//! The QP family (docs/solver-contract.md):
//!
//! ```text
//! minimise   sum_{j=1..N} (x_j - xr_j)' Q_j (x_j - xr_j) + sum_{j=0..N-1} (u_j - ur_j)' R (u_j - ur_j)
//! subject to x_{j+1} = Phi_j x_j + Gamma_j u_j + c_j,   j = 0..N-1, x_0 given
//!            A_j x_j <= b_j,                            j = 1..N
//!            u_lo <= u_j <= u_hi                        (when the spec has bounds)
//! ```
//!
//! Generation is a pure function, [`generate`]: checked spec in, source out
//! (the pipeline: docs/architecture.md). [`compile`] and [`Builder`] are the
//! `build.rs` front end, `pvi_macros::pvi_solver!` the macro one and the
//! `pvi-codegen` binary the command-line one.
//!
//! ```no_run
//! // build.rs
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     pvi_codegen::compile("specs/panda_pvi.toml")?;
//!     Ok(())
//! }
//! // src/lib.rs:  include!(concat!(env!("OUT_DIR"), "/panda_pvi.rs"));
//! ```

#![warn(missing_docs)]
// Dense linear algebra on small matrices reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod api;
pub mod c_api;
mod cost_model;
mod emit;
mod kkt;
mod order;
mod paths;
mod pipeline;
mod plan;
mod problem;
mod render;
mod size_check;
mod spec;
mod summary;
mod symbolic;

#[doc(hidden)]
pub mod harness;
#[doc(hidden)]
pub mod spec_fuzz;
#[cfg(feature = "verify")]
pub mod verify;

pub use api::builder::{compile, compile_all, write_if_changed, Builder};
pub use pipeline::{generate, load, parse_spec, Generated};
#[doc(hidden)]
pub use problem::Mutation;
pub use problem::{
    CodeChoice, InputBounds, InputRate, Matrix, OrderingChoice, Problem, Settings, SoftRows,
};
pub use spec::diagnostic::{Diagnostic, SpecErrors};
pub use summary::Summary;
pub use symbolic::{Candidate, Strategy};

/// The proc-macro's front end (`pvi_macros::pvi_solver!`); not a stable API.
#[doc(hidden)]
pub mod front {
    pub use crate::api::macro_front::{expand, module_tokens};
}

/// The command line's arguments (feature `cli`); not a stable API.
#[cfg(feature = "cli")]
#[doc(hidden)]
pub use api::command_line;

/// The marker of a layout comment in emitted tokens; not a stable API.
#[doc(hidden)]
pub use render::COMMENT_MARKER;

use std::path::PathBuf;

/// Version of the generator, written into every header.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Errors of the file-level front ends.
#[derive(Debug)]
pub enum Error {
    /// A file could not be read or written.
    Io(PathBuf, std::io::Error),
    /// The spec was refused, with every problem found.
    Spec(SpecErrors),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Io(p, e) => write!(f, "{}: {e}", p.display()),
            Error::Spec(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for Error {}
