//! Warm start (contract 1.4): the previous solve's active set, shifted by
//! the stages the caller's clock moved, as the active-set finish's first
//! guess. Consecutive QPs of a control loop usually share their active
//! set, and then one factorisation ends the solve instead of the cold
//! path's two (the unconstrained solve, then the rows it violates held).

use crate::problem::Problem;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The widths (rows per stage) of the blocks of G, in their order in lam:
/// state rows, upper and lower input bounds, the slacks' sigma >= 0, upper
/// and lower input-rate rows; each block holds N stages.
fn row_block_widths(p: &Problem) -> Vec<usize> {
    let mut widths = Vec::new();
    if p.state_rows > 0 {
        widths.push(p.state_rows);
    }
    if p.input_bounds.is_some() {
        widths.extend([p.inputs, p.inputs]);
    }
    if p.soft_rows.is_some() {
        widths.push(p.state_rows);
    }
    if p.input_rate.is_some() {
        widths.extend([p.inputs, p.inputs]);
    }
    widths
}

/// The public warm-start methods, the private `warm_active_set`, and the
/// warm attempt that `solve_from` makes before the cold finish. Without the
/// full path's finish (the dual path, no rows) the warm methods
/// are the cold solve, so that code calling them does not depend on the spec.
pub(crate) fn warm_start_code(p: &Problem, has_finish: bool) -> (TokenStream, TokenStream) {
    let public = quote! {
        /// `solve`, with the finish first trying the previous solve's active
        /// set shifted by one stage (receding-horizon MPC, whose stage is
        /// the control period). The answer passes the same convergence test
        /// as a cold solve's; only the time and the iteration count change.
        pub fn solve_warm(&mut self, p: &Params) -> &Solution {
            self.solve_warm_shifted(p, 1)
        }
    };
    if !has_finish {
        let public = quote! {
            #public

            /// `solve_warm` with the active set shifted by `stages`; this
            /// module has no active-set finish to guess for (its path is the
            /// dual one, or it has no rows), so it is `solve`.
            pub fn solve_warm_shifted(&mut self, p: &Params, stages: usize) -> &Solution {
                let _ = stages;
                self.solve(p)
            }
        };
        return (public, quote!());
    }
    let widths: Vec<Literal> = row_block_widths(p)
        .into_iter()
        .map(Literal::usize_unsuffixed)
        .collect();
    let blocks = widths.len();
    let methods = quote! {
        #public

        /// `solve_warm` with the active set shifted by `stages`: 1 when a
        /// stage is the control period, 0 for a controller that solves
        /// again within one stage (its stages keep their times), and the
        /// last stage keeps its row's previous side. After a solve that did
        /// not end Solved, or one with no row active, it is `solve`.
        pub fn solve_warm_shifted(&mut self, p: &Params, stages: usize) -> &Solution {
            let active = self.warm_active_set(stages);
            self.solve_from(p, active.as_ref())
        }

        /// The last solve's active rows (lam_i > s_i), each block of G
        /// shifted by `stages`; None when it did not end Solved or held no row.
        fn warm_active_set(&self, stages: usize) -> Option<[bool; NI]> {
            /// Rows per stage of each block of G, in their order in lam.
            const ROW_BLOCK_WIDTHS: [usize; #blocks] = [#(#widths),*];
            if self.solution.info.status != Status::Solved { return None; }
            let mut active = [false; NI];
            let mut start = 0;
            for &width in ROW_BLOCK_WIDTHS.iter() {
                for j in 0..N {
                    __pvi_comment!("saturating: any shift, however large, is a valid call");
                    let from = j.saturating_add(stages).min(N - 1);
                    for c in 0..width {
                        let i = start + from * width + c;
                        active[start + j * width + c] = self.lam[i] > self.s[i];
                    }
                }
                start += N * width;
            }
            if active.iter().any(|&a| a) { Some(active) } else { None }
        }
    };
    let attempt = quote! {
        if let Some(active) = warm {
            __pvi_comment!("the warm guess first: where the active set has not moved, its one factorisation ends the solve");
            if let Some(r) = self.full_finish(p, active, ACTIVE_SET_STEPS + 1, FINISH_REFINEMENT_STEPS) {
                self.extract(p, Status::Solved, 1, &r);
                return &self.solution;
            }
        }
    };
    (methods, attempt)
}
