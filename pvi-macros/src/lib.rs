//! `pvi_solver!`: a generated interior-point solver without a build script.
//!
//! ```ignore
//! pvi_macros::pvi_solver!("specs/my_robot.toml");          // path relative to CARGO_MANIFEST_DIR
//! pvi_macros::pvi_solver!(MyRobot<horizon = 10, states = 6, inputs = 3> {
//!     cost.state = diag(1, 1, 1, 1, 1, 1),
//!     cost.input = diag(0.1, 0.1, 0.1),
//!     constraints.state_rows = 1,
//! });
//! ```
//!
//! Both expand to `pub mod <name> { ... }`, the module the build-time
//! generator writes for the same spec (its tokens, without rendering them).
//! Inline keys are the spec file's key paths (`cost.state` is `[cost]
//! state`). Everything but parsing lives in `pvi_codegen::front`.
//!
//! A double integrator held to |u| <= 1, solved once:
//!
//! ```
//! pvi_macros::pvi_solver!(Tiny<horizon = 5, states = 2, inputs = 1> {
//!     cost.state = diag(1, 0.1),
//!     cost.input = diag(0.01),
//!     constraints.input_lower = [-1],
//!     constraints.input_upper = [1],
//! });
//!
//! let mut params = tiny::Params::default(); // references x_ref, u_ref stay 0
//! params.phi = [[1.0, 0.1], [0.0, 1.0]];    // position and velocity, 0.1 s steps
//! params.gamma = [[0.005], [0.1]];
//! params.x0 = [1.0, 0.0];                   // 1 m away, at rest
//! let mut solver = tiny::Solver::new();
//! let solution = solver.solve(&params);
//! assert_eq!(solution.info.status, tiny::Status::Solved);
//! // it pushes back as hard as it may: the lower bound binds, with a multiplier
//! assert!((solution.u[0][0] + 1.0).abs() < 1e-9);
//! assert!(solution.y_lower[0][0] > 0.0 && solution.y_upper[0][0] == 0.0);
//! ```

#![warn(missing_docs)]

use proc_macro::TokenStream;

/// Expands a spec (a file or inline keys) into its solver module.
#[proc_macro]
pub fn pvi_solver(input: TokenStream) -> TokenStream {
    let manifest_dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    pvi_codegen::front::expand(input.into(), &manifest_dir).into()
}

/// Includes the module that `pvi_codegen::compile` (or `Builder`) wrote to
/// `OUT_DIR` from `build.rs`: `pvi_macros::include_solver!("my_robot");` is
/// `include!(concat!(env!("OUT_DIR"), "/my_robot.rs"));`, as
/// `tonic::include_proto!` is for protobuf.
#[proc_macro]
pub fn include_solver(input: TokenStream) -> TokenStream {
    let name = input.to_string();
    let name = name.trim();
    let valid = name.len() > 2
        && name.starts_with('"')
        && name.ends_with('"')
        && name[1..name.len() - 1]
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_');
    let code = if valid {
        format!("include!(concat!(env!(\"OUT_DIR\"), \"/\", {name}, \".rs\"));")
    } else {
        "compile_error!(\"include_solver! takes the spec's name as a string literal: include_solver!(\\\"my_robot\\\")\");".to_owned()
    };
    code.parse().expect("valid tokens")
}
