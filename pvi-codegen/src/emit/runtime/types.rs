//! The module's result types (`Status`, `Info`, `Solution`) and the
//! `Solver` workspace with its constructor.

use super::rate_rows::RateRowTokens;
use super::soft_rows::SoftRowTokens;
use super::static_cache::StaticCache;
use crate::paths::Paths;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// `Status`, `Info` and `Solution`.
pub(crate) fn result_types(p: &Problem) -> TokenStream {
    let slack_field = SoftRowTokens::of(p).field;
    let rate = RateRowTokens::of(p);
    let (rate_fields, rate_accessor) = (&rate.solution_fields, &rate.solution_accessor);
    quote! {
        /// How a solve ended.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Status {
            /// Residuals and gap below the tolerance.
            Solved,
            /// The iteration bound was hit; the solution holds the last iterate.
            MaxIterations,
            /// A certificate of primal infeasibility was found.
            Infeasible,
            /// A parameter was not finite; nothing was iterated.
            InvalidInput,
        }

        /// Solve statistics.
        #[derive(Clone, Copy, Debug)]
        pub struct Info {
            /// How the solve ended.
            pub status: Status,
            /// Newton steps taken.
            pub iterations: u32,
            /// Infinity norm of the equality and inequality residuals (rows scaled).
            pub primal_residual: f64,
            /// Infinity norm of the stationarity residual.
            pub dual_residual: f64,
            /// Complementarity s'lam.
            pub gap: f64,
        }

        /// The solution of one solve.
        #[derive(Clone, Debug)]
        pub struct Solution {
            /// `u[j]` is u_j, j = 0..N-1.
            pub u: [[f64; NU]; N],
            /// `x[j - 1]` is x_j, j = 1..N.
            pub x: [[f64; NX]; N],
            /// Multipliers (>= 0) of A_j x_j <= b_j, in the original row scaling.
            pub y: [[f64; NC]; N],
            /// Multipliers (>= 0) of u_lo <= u_j: `y_lower[j]`, j = 0..N-1
            /// (zero when the spec has no input bounds).
            pub y_lower: [[f64; NU]; N],
            /// Multipliers (>= 0) of u_j <= u_hi (zero without input bounds).
            pub y_upper: [[f64; NU]; N],
            #slack_field
            #rate_fields
            /// The cost at (u, x), constants included (and the slack penalty when soft).
            pub objective: f64,
            /// How the solve went: status, iterations, residuals.
            pub info: Info,
        }

        impl Solution {
            #rate_accessor
        }
    }
}

/// The `Solver` struct: a fixed-size workspace.
pub(crate) fn solver_struct(p: &Problem, paths: Paths) -> TokenStream {
    let path_fields = path_fields(p, paths).0;
    quote! {
        /// Fixed-size workspace; build it once, solve many times.
        #[derive(Clone, Debug)]
        pub struct Solver {
            a_s: [[[f64; NX]; NC]; NA],
            row_scale: [[f64; NC]; NA],
            q: [f64; NZ],
            d: [f64; NE],
            h: [f64; NI],
            z: [f64; NZ],
            nu: [f64; NE],
            s: [f64; NI],
            lam: [f64; NI],
            w: [f64; NI],
            l: [f64; NL],
            partial: [f64; NP],
            dd: [f64; NK],
            dinv: [f64; NK],
            res: [f64; NK],
            rhs: [f64; NK],
            step: [f64; NK],
            kres: [f64; NK],
            corr: [f64; NK],
            tmp: [f64; NK],
            ds_aff: [f64; NI],
            dlam_aff: [f64; NI],
            ds: [f64; NI],
            dlam: [f64; NI],
            rc: [f64; NI],
            /// 1 + max(|d|, |h|) and 1 + |q| (infinity norms), set by `setup`.
            primal_scale: f64,
            dual_scale: f64,
            /// The iteration bound and tolerance of the next solve.
            settings: Settings,
            #path_fields
            solution: Solution,
        }

        impl Default for Solver {
            fn default() -> Self { Self::new() }
        }
    }
}

/// `Solver::new` and `Solver::solution`.
pub(crate) fn solver_new(p: &Problem, paths: Paths) -> TokenStream {
    let slack_zero = SoftRowTokens::of(p).zero;
    let rate_zero = RateRowTokens::of(p).solution_zero;
    let path_zeros = path_fields(p, paths).1;
    quote! {
            /// A zeroed workspace.
            pub fn new() -> Self {
                Solver {
                    a_s: [[[0.0; NX]; NC]; NA],
                    row_scale: [[1.0; NC]; NA],
                    q: [0.0; NZ],
                    d: [0.0; NE],
                    h: [0.0; NI],
                    z: [0.0; NZ],
                    nu: [0.0; NE],
                    s: [0.0; NI],
                    lam: [0.0; NI],
                    w: [0.0; NI],
                    l: [0.0; NL],
                    partial: [0.0; NP],
                    dd: [0.0; NK],
                    dinv: [0.0; NK],
                    res: [0.0; NK],
                    rhs: [0.0; NK],
                    step: [0.0; NK],
                    kres: [0.0; NK],
                    corr: [0.0; NK],
                    tmp: [0.0; NK],
                    ds_aff: [0.0; NI],
                    dlam_aff: [0.0; NI],
                    ds: [0.0; NI],
                    dlam: [0.0; NI],
                    rc: [0.0; NI],
                    primal_scale: 1.0,
                    dual_scale: 1.0,
                    settings: Settings::DEFAULT,
                    #path_zeros
                    solution: Solution {
                        u: [[0.0; NU]; N],
                        x: [[0.0; NX]; N],
                        y: [[0.0; NC]; N],
                        y_lower: [[0.0; NU]; N],
                        y_upper: [[0.0; NU]; N],
                        #slack_zero
                        #rate_zero
                        objective: 0.0,
                        info: Info { status: Status::InvalidInput, iterations: 0, primal_residual: 0.0, dual_residual: 0.0, gap: 0.0 },
                    },
                }
            }

            /// The last solution.
            pub fn solution(&self) -> &Solution { &self.solution }
    }
}

/// The workspace of the parts a module has, and its zero values: the full
/// path's static-factor cache and finish, and the dual path.
fn path_fields(p: &Problem, paths: Paths) -> (TokenStream, TokenStream) {
    let (mut fields, mut zeros) = (TokenStream::new(), TokenStream::new());
    if !paths.dual {
        let cache = StaticCache::of(p);
        fields.extend(cache.fields);
        zeros.extend(cache.zeros);
    }
    if paths.full_finish {
        fields.extend(quote! {
            /// The finish's right-hand side, swept over the static columns (`forward_static`).
            forward: [f64; NK],
            /// The full path's finish: failed attempts in a row, solves since it was last tried in full.
            finish_misses: u32,
            finish_skipped: u32,
        });
        zeros.extend(quote! {
            forward: [0.0; NK],
            finish_misses: 0,
            finish_skipped: 0,
        });
    }
    if paths.dual {
        fields.extend(quote! {
            /// [z; nu] at lam = 0 (the dual path's recovery starts from it).
            unconstrained: [f64; NK],
            /// c = h - G z_unc and the dual residual of the multipliers' iteration.
            c_dual: [f64; NI],
            r_dual: [f64; NI],
            /// The active-set finish's last failed set, and its recoveries this solve.
            finish_failed: [bool; NI],
            finish_recoveries: u32,
            /// H's factor (`factor_leading`) is current for this solve.
            leading_factored: bool,
            /// M = G H^-1 G' in full, and the LDL' factor of its active block.
            m_dense: [[f64; NM]; NM],
            m_active: [[f64; NM]; NM],
        });
        zeros.extend(quote! {
            unconstrained: [0.0; NK],
            c_dual: [0.0; NI],
            r_dual: [0.0; NI],
            finish_failed: [false; NI],
            finish_recoveries: 0,
            leading_factored: false,
            m_dense: [[0.0; NM]; NM],
            m_active: [[0.0; NM]; NM],
        });
    }
    (fields, zeros)
}
