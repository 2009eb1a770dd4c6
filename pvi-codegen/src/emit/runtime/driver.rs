//! The driver: `solve` (the finite check, the setup, the dual path's
//! dispatch, the guess, the finish and the interior-point loop), `setup`
//! (the right-hand sides, the linear cost and the row scaling) and the
//! objective.

use super::super::tokens::{linear_cost, quadratic_form, vector_tokens};
use super::rate_rows::RateRowTokens;
use super::soft_rows::SoftRowTokens;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// The dual path's dispatch at the start of `solve`, and its polish on the
/// full KKT system.
pub(crate) fn dual_dispatch(is_dual: bool) -> TokenStream {
    if !is_dual {
        return quote!();
    }
    quote! {
        if DUAL {
            let (status, mut iterations, mut r) = self.solve_dual(p);
            let mut status = status;
            // Polish on the full KKT system: the dual iterates rest on
            // M = G H^-1 G' as factorised; the full residuals are exact.
            if status == Status::Solved {
                status = Status::MaxIterations;
                // The first polish step is the affine (predictor) direction alone: at a
                // point this close to the optimum it is the Newton step, and it costs one
                // refined solve instead of two.
                let mut polish = 0;
                loop {
                    if self.converged(&r) { status = Status::Solved; break; }
                    if iterations >= self.settings.max_iterations { break; }
                    self.newton_step(p, &r, polish > 0);
                    polish += 1;
                    iterations += 1;
                    r = self.residuals(p);
                }
            }
            self.extract(p, status, iterations, &r);
            return &self.solution;
        }
    }
}

/// `Solver::solve`.
pub(crate) fn solve_method(
    p: &Problem,
    dual_dispatch: &TokenStream,
    full_guess: &TokenStream,
    full_first_finish: &TokenStream,
    warm_attempt: &TokenStream,
    factor_static: &TokenStream,
    polish: &TokenStream,
) -> TokenStream {
    let rate_reset = RateRowTokens::of(p).solution_reset;
    let doc = quote! {
        /// Solves one instance: infeasible-start primal-dual interior point
        /// with Mehrotra's predictor-corrector, at most `settings().max_iterations` Newton steps.
        /// On the dual path (`DUAL`), an active-set finish is tried first and at
        /// each new predicted active set; it counts as one step. Never
        /// allocates, never panics.
    };
    // with a warm attempt, `solve` is the cold call of the one body
    let head = if warm_attempt.is_empty() {
        quote! {
            #doc
            pub fn solve(&mut self, p: &Params) -> &Solution
        }
    } else {
        quote! {
            #doc
            pub fn solve(&mut self, p: &Params) -> &Solution {
                self.solve_from(p, None)
            }

            /// `solve`, the finish trying `warm` (an active set) before its cold attempt.
            fn solve_from(&mut self, p: &Params, warm: Option<&[bool; NI]>) -> &Solution
        }
    };
    quote! {
        #head {
            if !params_finite(p) {
                self.solution.u = [[0.0; NU]; N];
                self.solution.x = [[0.0; NX]; N];
                self.solution.y = [[0.0; NC]; N];
                self.solution.y_lower = [[0.0; NU]; N];
                self.solution.y_upper = [[0.0; NU]; N];
                #rate_reset
                self.solution.objective = f64::INFINITY;
                self.solution.info = Info { status: Status::InvalidInput, iterations: 0, primal_residual: f64::INFINITY, dual_residual: f64::INFINITY, gap: f64::INFINITY };
                return &self.solution;
            }
            self.setup(p);
            #dual_dispatch
            #full_guess
            #factor_static
            #warm_attempt
            #full_first_finish
            self.initialise(p);
            let mut status = Status::MaxIterations;
            let mut iterations = 0u32;
            let mut r = self.residuals(p);
            loop {
                if self.converged(&r) { status = Status::Solved; break; }
                if iterations > 0 && self.infeasible() { status = Status::Infeasible; break; }
                if iterations >= self.settings.max_iterations { break; }
                self.newton_step(p, &r, true);
                iterations += 1;
                r = self.residuals(p);
            }
            #polish
            self.extract(p, status, iterations, &r);
            &self.solution
        }
    }
}

/// `Solver::setup`.
pub(crate) fn setup_method(p: &Problem) -> TokenStream {
    let u0 = format_ident!("u0");
    let x0 = format_ident!("x0");
    let q_input = linear_cost(&p.input_weight, &quote!(p.u_ref[j]), &u0);
    let q_state = linear_cost(&p.state_weight, &quote!(p.x_ref[j]), &x0);
    let q_terminal = linear_cost(&p.terminal_weight, &quote!(p.x_ref[j]), &x0);
    let (tv, aff, ps) = (p.time_varying, p.affine, p.per_stage_constraints);
    let has_rows = p.state_rows > 0;
    let has_bounds = p.input_bounds.is_some();
    // Soft rows keep their units: the penalty prices the violation of A x <= b as written.
    let soft = p.soft_rows.as_ref();
    let row_inverse = if soft.is_some() {
        quote!(1.0)
    } else {
        quote!(if norm > 0.0 { 1.0 / norm } else { 1.0 })
    };
    // Row scaling of A (each row to unit infinity norm) and the constraint rhs h.
    let a_src = if ps {
        quote!(p.a[k][i])
    } else {
        quote!(p.a[i])
    };
    let scale_rows = if has_rows {
        quote! {
            for k in 0..NA {
                for i in 0..NC {
                    let row = &#a_src;
                    let mut norm = 0.0f64;
                    for &v in row.iter() {
                        norm = norm.max(abs(v));
                    }
                    let inv = #row_inverse;
                    self.row_scale[k][i] = inv;
                    for c in 0..NX {
                        self.a_s[k][i][c] = row[c] * inv;
                    }
                }
            }
            for j in 0..N {
                let k = if NA == N { j } else { 0 };
                for i in 0..NC {
                    self.h[j * NC + i] = p.b[j][i] * self.row_scale[k][i];
                }
            }
        }
    } else {
        quote!()
    };
    let soft_q = SoftRowTokens::of(p).linear_cost;
    let rate_h = RateRowTokens::of(p).rhs;
    let bounds_h = if has_bounds {
        let b = p.input_bounds.as_ref().expect("bounds");
        let (lo, hi) = (vector_tokens(&b.lower), vector_tokens(&b.upper));
        quote! {
            const LOWER: [f64; NU] = #lo;
            const UPPER: [f64; NU] = #hi;
            for j in 0..N {
                for i in 0..NU {
                    self.h[N * NC + j * NU + i] = UPPER[i];
                    self.h[N * NC + N * NU + j * NU + i] = -LOWER[i];
                }
            }
        }
    } else {
        quote!()
    };
    let phi0 = if tv { quote!(p.phi[0]) } else { quote!(p.phi) };
    let c_add = if aff {
        quote! {
            for j in 0..N {
                for r in 0..NX {
                    self.d[j * NX + r] += p.c[j][r];
                }
            }
        }
    } else {
        quote!()
    };
    quote! {
        /// Linear cost, equality and inequality right-hand sides, and the row scaling.
        fn setup(&mut self, p: &Params) {
            #scale_rows
            #bounds_h
            #rate_h
            __pvi_comment!("q = -2 R ur_j on u_j and -2 Q_j xr_j on x_j");
            for j in 0..N {
                let u0 = j * (NU + NX);
                let x0 = u0 + NU;
                #q_input
                if j + 1 < N {
                    #q_state
                } else {
                    #q_terminal
                }
            }
            #soft_q
            __pvi_comment!("d = (Phi_0 x_0, 0, ..., 0) + c");
            self.d = [0.0; NE];
            for r in 0..NX {
                let mut acc = 0.0;
                for c in 0..NX { acc += #phi0[r][c] * p.x0[c]; }
                self.d[r] = acc;
            }
            #c_add
            __pvi_comment!("the convergence test's scales, fixed for the solve");
            self.primal_scale = 1.0 + norm_inf(&self.d).max(norm_inf(&self.h));
            self.dual_scale = 1.0 + norm_inf(&self.q);
        }
    }
}

/// `objective`: the contract's cost at z, constants included.
pub(crate) fn objective_function(p: &Problem) -> TokenStream {
    let (eu, ex) = (format_ident!("eu"), format_ident!("ex"));
    let input_form = quadratic_form(&p.input_weight, &eu);
    let state_form = quadratic_form(&p.state_weight, &ex);
    let terminal_form = quadratic_form(&p.terminal_weight, &ex);
    let soft_objective = SoftRowTokens::of(p).objective;
    quote! {
        /// The cost of the contract at z, constants included.
        fn objective(p: &Params, z: &[f64; NZ]) -> f64 {
            let mut f = 0.0;
            for j in 0..N {
                let u0 = j * (NU + NX);
                let x0 = u0 + NU;
                let eu: [f64; NU] = core::array::from_fn(|a| z[u0 + a] - p.u_ref[j][a]);
                let ex: [f64; NX] = core::array::from_fn(|a| z[x0 + a] - p.x_ref[j][a]);
                f += #input_form;
                f += if j + 1 < N { #state_form } else { #terminal_form };
            }
            #soft_objective
            f
        }
    }
}
