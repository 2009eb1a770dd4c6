//! The module's constants: the family's dimensions and weights (public,
//! the contract's), and the solver's sizes and algorithm parameters.

use super::super::expr::{ix, lit};
use super::super::factor::{Factor, DYNAMIC_REGULARISATION};
use super::super::tokens::{matrix_tokens, vector_tokens};
use super::rate_rows::RateRowTokens;
use super::soft_rows::SoftRowTokens;
use crate::kkt::Kkt;
use crate::paths::Paths;
use crate::problem::Problem;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// Every `const` of the module.
pub(crate) fn constants(p: &Problem, kkt: &Kkt, factor: &Factor, paths: Paths) -> TokenStream {
    let path_constants = path_constants(paths);
    let (n, nx, nu, nc) = (ix(p.horizon), ix(p.states), ix(p.inputs), ix(p.state_rows));
    let (nz, ne, ni, nk) = (
        ix(kkt.num_primal),
        ix(kkt.num_equalities),
        ix(kkt.num_inequalities),
        ix(kkt.size),
    );
    let nl = ix(factor.stored_l.max(1));
    let np = ix(factor.stored_partial.max(1));
    let na = ix(p.num_constraint_matrices());
    let max_iter = p.settings.max_iterations;
    let tol = lit(p.settings.tolerance);
    let refine = p.settings.refinement_steps;
    let always_feasible = p.always_feasible();
    let radius_items = super::infeasibility_radius::radius_items(p);
    let delta = lit(DYNAMIC_REGULARISATION);
    let q_w = matrix_tokens(&p.state_weight);
    let r_w = matrix_tokens(&p.input_weight);
    let qn_w = matrix_tokens(&p.terminal_weight);
    let (tv, aff, ps) = (p.time_varying, p.affine, p.per_stage_constraints);
    let (lower_c, upper_c) = match &p.input_bounds {
        Some(b) => {
            let (lo, hi) = (vector_tokens(&b.lower), vector_tokens(&b.upper));
            (quote!(Some(#lo)), quote!(Some(#hi)))
        }
        None => (quote!(None), quote!(None)),
    };

    let soft = SoftRowTokens::of(p);
    let (soft_const, soft_weights) = (&soft.contract_const, &soft.weights);
    let rate_consts = RateRowTokens::of(p).contract_consts;
    quote! {
        /// Horizon.
        pub const N: usize = #n;
        /// States per stage.
        pub const NX: usize = #nx;
        /// Inputs per stage.
        pub const NU: usize = #nu;
        /// State-constraint rows per stage.
        pub const NC: usize = #nc;
        /// Hard bound on interior-point iterations.
        pub const MAX_ITERATIONS: u32 = #max_iter;
        /// Relative tolerance on residuals and gap.
        pub const TOLERANCE: f64 = #tol;
        /// Q, baked into the code.
        pub const STATE_WEIGHT: [[f64; NX]; NX] = #q_w;
        /// R, baked into the code.
        pub const INPUT_WEIGHT: [[f64; NU]; NU] = #r_w;
        /// Q_N, baked into the code.
        pub const TERMINAL_WEIGHT: [[f64; NX]; NX] = #qn_w;
        /// Constant lower input bounds, when the spec has them.
        pub const INPUT_LOWER: Option<[f64; NU]> = #lower_c;
        /// Constant upper input bounds, when the spec has them.
        pub const INPUT_UPPER: Option<[f64; NU]> = #upper_c;
        /// Phi_j, Gamma_j are given per stage.
        pub const TIME_VARYING: bool = #tv;
        /// The offsets c_j are parameters.
        pub const AFFINE: bool = #aff;
        /// One A_j per stage.
        pub const PER_STAGE_CONSTRAINTS: bool = #ps;
        /// Exact-penalty weights (rho_1, rho_2) of soft state rows, when the
        /// spec makes them soft: cost + rho_1 sum sigma + rho_2 sum sigma^2.
        pub const SOFT_ROWS: Option<(f64, f64)> = #soft_const;
        #soft_weights
        #rate_consts

        const NZ: usize = #nz;
        const NE: usize = #ne;
        const NI: usize = #ni;
        const NK: usize = #nk;
        const NL: usize = #nl;
        const NP: usize = #np;
        const NA: usize = #na;
        const REFINEMENT_STEPS: u32 = #refine;
        const DELTA: f64 = #delta;
        /// eps of the Farkas test (`infeasible`): a certificate that passes
        /// it leaves no feasible point within 1 / eps times the iterate's
        /// l1 norm, since y'(G z - h) <= 0 on every feasible z gives
        /// -(d'nu + h'lam) <= ||E'nu + G'lam||_inf ||z||_1. A feasible
        /// problem whose solutions lie far beyond the iterate shows the same
        /// signature, so the ball is wide: at 100 times, hostile instances
        /// feasible only with huge inputs were declared infeasible.
        const INFEASIBILITY_TOLERANCE: f64 = 1e-3;
        /// Every instance of the family has a feasible point
        /// (`Problem::always_feasible`): an infeasibility certificate would be
        /// false, so none is looked for.
        const ALWAYS_FEASIBLE: bool = #always_feasible;
        const STEP_FRACTION: f64 = 0.99;
        /// The dual residual sums G'lam and E'nu, each rounded to about eps
        /// times its size: with multipliers so large that this rounding
        /// exceeds the tolerance, the test holds it to ROUNDING_FLOOR eps
        /// max(|lam|, |nu|) instead.
        const ROUNDING_FLOOR: f64 = 10.0;
        /// The floor never admits a dual residual above this many times the
        /// plain bound: past that, double precision cannot certify the
        /// answer, and the solve says MaxIterations.
        const ROUNDING_CAP: f64 = 1e4;
        #path_constants
        #radius_items
    }
}

/// The constants of the parts a module has: the full path's finish, the
/// dual path, and the refinement's stop that both finishes use.
fn path_constants(paths: Paths) -> TokenStream {
    let mut out = TokenStream::new();
    if paths.full_finish || paths.dual {
        out.extend(quote! {
            /// Refinement stops once the residual is below this fraction of
            /// the convergence test's tolerance (see `refined_enough`).
            const REFINED_FRACTION: f64 = 0.1;
        });
    }
    if paths.full_finish {
        // the generator's estimates count the same bound
        let finish_passes = Literal::u64_unsuffixed(crate::cost_model::FINISH_REFINEMENT_PASSES);
        let polish_passes = Literal::u64_unsuffixed(crate::cost_model::POLISH_REFINEMENT_PASSES);
        out.extend(quote! {
            /// Primal-dual active-set steps of the full path's finish, per
            /// attempt (each one a factorisation of the KKT matrix): enough for
            /// the active sets of the project's families to settle.
            const ACTIVE_SET_STEPS: usize = 6;
            /// Refinement passes per solve of the finish's attempts, and of the
            /// polish after an interior-point solve, at most (they stop at
            /// `refined_enough`).
            const FINISH_REFINEMENT_STEPS: u32 = #finish_passes;
            const POLISH_REFINEMENT_STEPS: u32 = #polish_passes;
        });
    }
    if paths.dual {
        out.extend(quote! {
            /// The same steps in the dual path's finish, which takes them in
            /// the multipliers' space (a k x k factor each, no H-solve): fewer
            /// leave the set of the rows the unconstrained optimum violates
            /// unsettled, and the solve pays the interior point's start.
            const MULTIPLIER_SPACE_STEPS: usize = 6;
            /// Recoveries the active-set finish may spend per solve (after them,
            /// the interior point goes on alone).
            const FINISH_RECOVERIES: u32 = 2;
            /// Iterate on the inequality multipliers only (Schur order, see
            /// `solve_dual`); the interior point on the full system after it
            /// is the polish.
            const DUAL: bool = true;
            /// Side of the dense M of the dual path's active-set finish.
            const NM: usize = NI;
        });
    }
    out
}
