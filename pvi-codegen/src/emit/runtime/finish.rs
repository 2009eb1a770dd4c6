//! The active-set finish of the full path (the crossover of interior-point
//! practice): the rows of a guessed active set held as equalities, the rest
//! dropped, one factorisation and solve per primal-dual active-set step.

use super::super::tokens::{param, range_literals};
use super::super::Kernels;
use super::dynamic_slots;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// The active-set finish of the full path: the method, and its one attempt,
/// from the unconstrained optimum, before any interior-point step.
///
/// Consecutive QPs of a control loop are alike, so the finish remembers: after
/// FINISH_MISSES_TOLERATED attempts in a row that held rows and failed, it
/// only takes its first solve (which ends the solves with no row active),
/// and tries in full again every FINISH_RETRY_PERIOD solves. Either way the
/// answer passes the same convergence test; the time and the iteration count
/// depend on the memory, within the same bound.
///
/// One attempt only: each of its steps costs a factorisation, and tries
/// inside the interior-point loop (at each new predicted active set, as the
/// dual path does for the price of a k x k solve) cost up to six
/// factorisations each where they missed.
///
/// `held_row_weight` is the W of a held row in the factorisation: 0 when
/// every row is pivoted after its variables
/// ([`crate::symbolic::Symbolic::rows_follow_their_variables`]), so that the factor is
/// exact and the refinement usually stops at its first residual; else a
/// small positive weight, refined away.
pub(crate) fn full_finish_code(
    p: &Problem,
    kernels: &Kernels,
) -> (TokenStream, TokenStream, TokenStream) {
    let mut methods = finish_kernels(kernels);
    methods.extend(full_finish_method(
        kernels.held_row_weight,
        &project_held_slacks(p),
    ));
    methods.extend(finish_steps_method());
    (methods, first_attempt(p), polish())
}

/// After an interior-point solve that converged, the finish from the active
/// set the iterate predicts (lam_i > POLISH_ACTIVE_RATIO s_i): the interior point's answer is
/// accurate to its tolerance, the finish's to rounding, which matters where
/// input bounds and rows bind together over a long horizon. Where the
/// finish does not pass its test, the iterate stands. It counts as part of
/// the last iteration.
///
/// Its solves may refine longer than the finish's attempts: with W_A > 0 in
/// the factor the refinement contracts by about W over the smallest
/// eigenvalue of the held rows' Schur complement, which is slow where the
/// multipliers are large (an exact penalty's rho_1), and a polish runs once
/// after a whole interior-point solve.
fn polish() -> TokenStream {
    quote! {
        if status == Status::Solved && iterations > 0 {
            /// A row is predicted active when its multiplier is this many times its
            /// slack. At the end lam_i s_i is about mu: a strongly active row's ratio
            /// is lam_i^2 / mu, far above it, while a weakly active row (lam_i and s_i
            /// both near sqrt(mu)) is left out, and the active-set steps hold it if
            /// it is violated. Held together, weakly active rows can be nearly
            /// dependent on the others, and their multipliers then run to -1e6.
            const POLISH_ACTIVE_RATIO: f64 = 100.0;
            let mut predicted = [false; NI];
            for i in 0..NI { predicted[i] = self.lam[i] > POLISH_ACTIVE_RATIO * self.s[i]; }
            let (z, nu, s, lam) = (self.z, self.nu, self.s, self.lam);
            if let Some(polished) = self.full_finish(p, &predicted, ACTIVE_SET_STEPS + 1, POLISH_REFINEMENT_STEPS) {
                r = polished;
            } else {
                __pvi_comment!("the finish missed: the iterate's point, and its residuals, stand");
                self.z = z;
                self.nu = nu;
                self.s = s;
                self.lam = lam;
                r = self.residuals(p);
            }
        }
    }
}

/// With soft rows: each slack whose sigma >= 0 is held set to exactly 0.
/// The solve leaves it at rounding level, maybe below 0, and rho_1 times
/// such a slack moves the objective by more than the tolerance allows.
fn project_held_slacks(p: &Problem) -> TokenStream {
    let slacks = p.slack_rows();
    if slacks.is_empty() {
        return quote!();
    }
    let start = proc_macro2::Literal::usize_unsuffixed(slacks.start);
    let count = proc_macro2::Literal::usize_unsuffixed(slacks.len());
    quote! {
        __pvi_comment!("a held slack bound holds exactly: rho_1 times its rounding would move the objective");
        for k in 0..#count {
            if active[#start + k] {
                self.z[N * (NU + NX) + k] = 0.0;
                gz[#start + k] = 0.0;
            }
        }
    }
}

/// The kernels only the finish calls: the shared forward sweep, the
/// factorisation with every row deleted and the solves from the sweep.
fn finish_kernels(kernels: &Kernels) -> TokenStream {
    let (forward_static, solve_cached) = (&kernels.forward_static, &kernels.solve_cached);
    let (factor_rows_deleted, solve_rows_deleted) =
        (&kernels.factor_rows_deleted, &kernels.solve_rows_deleted);
    let slots = dynamic_slots(factor_rows_deleted);
    // with no static column the sweep copies b and reads no L
    let forward_l = param("l", forward_static);
    quote! {
        /// The forward sweep of b over the static columns, which the
        /// finish's factorisations share: cache_k = y_k for a static k, and
        /// b_{perm k} - sum_{j static} L_kj y_j for the others (by permuted position).
        fn forward_static(#forward_l: &[f64; NL], b: &[f64; NK], cache: &mut [f64; NK]) {
            #forward_static
        }

        /// The dynamic part of the factorisation with every row deleted
        /// (W = infinity, lam = 0), into the full factor's slots: the
        /// equality-constrained QP's factor, for a step that holds no row.
        fn factor_rows_deleted(&mut self) {
            #slots
            #factor_rows_deleted
        }

        /// `solve_cached` with `factor_rows_deleted`'s factor: the rows' terms,
        /// all zero there, left out (lam = 0).
        fn solve_rows_deleted(l: &[f64; NL], dinv: &[f64; NK], cache: &[f64; NK], x: &mut [f64; NK]) {
            #solve_rows_deleted
        }

        /// x = K^-1 b from `forward_static`'s cache of b: the dynamic
        /// columns' forward sweep and the backward sweep (the plain solve's
        /// result, bit for bit, with less work).
        fn solve_cached(l: &[f64; NL], dinv: &[f64; NK], cache: &[f64; NK], x: &mut [f64; NK]) {
            #solve_cached
        }
    }
}

/// `full_finish`: the primal-dual active-set steps on the full KKT system.
fn full_finish_method(held_row_weight: f64, project_held_slacks: &TokenStream) -> TokenStream {
    // Debug writes 0.0 and 1e-8 where Display would write 0.00000001
    let held_row_weight: proc_macro2::Literal = format!("{held_row_weight:?}")
        .parse()
        .expect("a float's Debug form is a Rust literal");
    quote! {
        /// Whether row i stays on its side in the finish: a held row while its
        /// multiplier is >= 0, a dropped one while its excess G_i z - h_i is at
        /// most `bar`.
        fn row_keeps(held: bool, multiplier: f64, excess: f64, bar: f64) -> bool {
            if held { multiplier >= 0.0 } else { excess <= bar }
        }

        /// The active-set finish on the full KKT system (the crossover of
        /// interior-point practice). With the rows A held as equalities
        /// (W_A = 0) and the others dropped (W_I = DROPPED_ROW_WEIGHT, so that
        /// lam_I = (G_I z - h_I) / W_I is negligible), one factorisation of the
        /// chosen order and a refined solve give the optimum of the QP with
        /// G_A z = h_A. When lam_A >= 0 and s_I = h_I - G_I z >= 0 it is the
        /// optimum of the QP, complementarity exact; where not, the rows that
        /// break it change sides and the solve is repeated (primal-dual
        /// active-set steps), at most `steps` solves. A settled set whose
        /// point misses the test is refined `refinement` more passes and
        /// tested once more. Each costs one
        /// factorisation and a refined solve, linear in the horizon in the
        /// stage-wise order. Returns the residuals when the full test passes
        /// and the objective's first-order error is within
        /// FINISH_OBJECTIVE_ALLOWANCE gap bounds (with multipliers of 1e5, a
        /// primal residual of 1e-9 inside the test moves the objective by
        /// 1e-4); otherwise None, and `initialise` sets the iterate afresh.
        fn full_finish(&mut self, p: &Params, guess: &[bool; NI], steps: usize, refinement: u32) -> Option<Residuals> {
            /// The objective error the finish's point may have, in gap bounds
            /// (tol max(1, |f|)), to first order (`objective_error_estimate`).
            const FINISH_OBJECTIVE_ALLOWANCE: f64 = 100.0;
            /// W of a dropped row: lam_i = (G_i z - h_i) / W_i.
            const DROPPED_ROW_WEIGHT: f64 = 1e12;
            /// W of a held row in the factorisation (the refinement is against W = 0):
            /// 0 when every row is pivoted after its variables (its pivot is then nonzero).
            const HELD_ROW_WEIGHT: f64 = #held_row_weight;
            let primal_scale = self.primal_scale;
            let mut active = *guess;
            __pvi_comment!("the right-hand side does not change with W: its sweep over the static columns is shared by every step");
            self.qp_rhs();
            Self::forward_static(&self.l, &self.rhs, &mut self.forward);
            for _ in 0..steps {
                __pvi_comment!("factorised with W_A = HELD_ROW_WEIGHT, refined against W_A = 0");
                for i in 0..NI { self.w[i] = if active[i] { HELD_ROW_WEIGHT } else { DROPPED_ROW_WEIGHT }; }
                let holds = active.iter().any(|&a| a);
                __pvi_comment!("no row held: the rows are deleted from the factor rather than weighted by DROPPED_ROW_WEIGHT, which skips their updates");
                if holds { self.factor_dynamic(); } else { self.factor_rows_deleted(); }
                for i in 0..NI { if active[i] { self.w[i] = 0.0; } }
                if holds { Self::solve_cached(&self.l, &self.dinv, &self.forward, &mut self.step); } else { Self::solve_rows_deleted(&self.l, &self.dinv, &self.forward, &mut self.step); }
                __pvi_comment!("with W_A = 0 in the factor the plain solve is exact but for rounding: it judges the rows, and only the last active set's solve is refined (then judged again)");
                let mut refined = HELD_ROW_WEIGHT != 0.0;
                if refined { self.refine(p, refinement, self.refined_enough()); }
                let mut gz = [0.0; NI];
                let bar = self.settings.tolerance * primal_scale;
                let changed = loop {
                    __pvi_comment!("G z: the rows' block of K_struct alone");
                    rows_mul(p, &self.a_s, &self.step, &mut gz);
                    let mut changed = false;
                    for i in 0..NI {
                        if !Self::row_keeps(active[i], self.step[NZ + NE + i], gz[i] - self.h[i], bar) {
                            active[i] = !active[i];
                            changed = true;
                        }
                    }
                    if changed || refined { break changed; }
                    if !holds {
                        __pvi_comment!("the dropped rows' multipliers of the system the refinement measures (W = DROPPED_ROW_WEIGHT), which the deleted rows' solve leaves at 0");
                        for i in 0..NI { self.step[NZ + NE + i] = (gz[i] - self.h[i]) / DROPPED_ROW_WEIGHT; }
                    }
                    self.refine(p, refinement, self.refined_enough());
                    refined = true;
                };
                if changed { continue; }
                for retry in [false, true] {
                    if retry {
                        __pvi_comment!("the set settled but its point missed the test: with multipliers of 1e4-1e5 a residual at the refinement's stop moves the objective past it; `refinement` more passes, to rounding, and the rows judged again");
                        self.refine(p, refinement, 0.0);
                        rows_mul(p, &self.a_s, &self.step, &mut gz);
                        if !(0..NI).all(|i| Self::row_keeps(active[i], self.step[NZ + NE + i], gz[i] - self.h[i], bar)) { return None; }
                    }
                    self.z.copy_from_slice(&self.step[..NZ]);
                    #project_held_slacks
                    self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
                    for i in 0..NI {
                        self.lam[i] = if active[i] { self.step[NZ + NE + i] } else { 0.0 };
                        self.s[i] = (self.h[i] - gz[i]).max(0.0);
                    }
                    __pvi_comment!("finite, too: with hostile parameters the scales of the test can be infinite");
                    if !(all_finite(self.z.iter()) && all_finite(self.nu.iter()) && all_finite(self.lam.iter())) { return None; }
                    let r = self.residuals(p);
                    __pvi_comment!("and the objective as accurate as the gap test makes it, within FINISH_OBJECTIVE_ALLOWANCE and rounding: large multipliers times a primal residual inside the test can move it further");
                    let (objective_error, rounding) = self.objective_error_estimate(&r);
                    let objective_bound = FINISH_OBJECTIVE_ALLOWANCE * self.settings.tolerance * (1.0f64).max(abs(r.objective)) + rounding;
                    if self.converged(&r) && objective_error <= objective_bound { return Some(r); }
                }
                return None;
            }
            None
        }
    }
}

/// `finish_steps`: how many steps the finish may take in this solve.
fn finish_steps_method() -> TokenStream {
    quote! {
        /// The solves the finish may take in this solve, which it counts:
        /// ACTIVE_SET_STEPS after the first solve, with no row held (which the
        /// dual path gets from H alone); only that first solve while the finish
        /// keeps missing, retried every FINISH_RETRY_PERIOD solves.
        fn finish_steps(&mut self) -> usize {
            /// Failed full attempts in a row after which only the first solve is
            /// taken, and the solves between full retries.
            const FINISH_MISSES_TOLERATED: u32 = 3;
            const FINISH_RETRY_PERIOD: u32 = 4;
            let retry = self.finish_skipped >= FINISH_RETRY_PERIOD;
            let steps = if self.finish_misses < FINISH_MISSES_TOLERATED || retry { ACTIVE_SET_STEPS + 1 } else { 1 };
            if steps > 1 { self.finish_skipped = 0; } else { self.finish_skipped += 1; }
            steps
        }
    }
}

/// The finish's one attempt in `solve`, from the unconstrained optimum.
/// A solve "held rows" when a row other than a slack's sigma >= 0 is active:
/// the slacks at 0 are the unconstrained optimum of the hard problem.
fn first_attempt(p: &Problem) -> TokenStream {
    let slacks = p.slack_rows();
    let held = if slacks.is_empty() {
        quote!(self.lam.iter().any(|&v| v != 0.0))
    } else {
        let (start, end) = range_literals(&slacks);
        quote!(self.lam[..#start].iter().chain(&self.lam[#end..]).any(|&v| v != 0.0))
    };
    quote! {
        __pvi_comment!("the active-set finish from the unconstrained optimum (no row held, unless the guess was that optimum), before any interior-point step: the rows it violates are held next");
        let steps = self.finish_steps();
        let finished = self.full_finish(p, &held_first, steps - first_solved as usize, FINISH_REFINEMENT_STEPS);
        let held = #held;
        if let Some(r) = finished {
            if held { self.finish_misses = 0; }
            self.extract(p, Status::Solved, if held { 1 } else { 0 }, &r);
            return &self.solution;
        }
        if steps > 1 { self.finish_misses = self.finish_misses.saturating_add(1); }
    }
}
