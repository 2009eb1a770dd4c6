//! Flop estimates per solve, by which the plan compares elimination orders.

use crate::symbolic::Symbolic;

/// Iterations assumed when comparing orders for a family the active-set
/// finish does not end (no rows, or soft rows: the interior point runs;
/// the Panda family's median was about 10).
pub const ITERATIONS_ESTIMATE: u64 = 10;

/// Factorisations of the full KKT system that the full path's active-set
/// finish takes per solve, assumed when comparing orders for a family with
/// hard rows: the Panda family's median is 1 at N = 10 and 2 at N = 40
/// (docs/performance.md).
pub const FINISH_FACTORISATIONS_ESTIMATE: u64 = 2;

/// Refinement passes the full path's finish allows a solve
/// (FINISH_REFINEMENT_STEPS in the emitted code), all counted where held
/// rows are factorised with W > 0.
pub const FINISH_REFINEMENT_PASSES: u64 = 3;

/// Refinement passes of the polish after an interior-point solve
/// (POLISH_REFINEMENT_STEPS): it runs once per such solve, where large
/// multipliers make the refinement against W_A = 0 contract slowly.
pub const POLISH_REFINEMENT_PASSES: u64 = 12;

/// H-solves per solve on the dual path: the unconstrained optimum, the
/// recovery of z and its refinement.
pub const DUAL_H_SOLVES_ESTIMATE: u64 = 3;

impl Symbolic {
    /// Flops per solve, to compare orders by. With the finish (`finishes`),
    /// the dual path costs its once-per-solve factorisation and
    /// DUAL_H_SOLVES_ESTIMATE H-solves; the full path its once-per-solve
    /// part and FINISH_FACTORISATIONS_ESTIMATE factorisations and solves,
    /// each solve refined FINISH_REFINEMENT_PASSES more times where a held
    /// row is factorised with W > 0 (`rows_follow_their_variables`).
    /// Without it, ITERATIONS_ESTIMATE interior-point iterations: on the
    /// dual path two solves with the trailing block and one product with M
    /// each, plus three H-solves per solve; on the full path a
    /// refactorisation of the dynamic part and two full solves each.
    pub fn flops_estimate(&self, finishes: bool) -> u64 {
        match (self.dual, finishes) {
            (true, true) => self.flops_static + DUAL_H_SOLVES_ESTIMATE * self.flops_solve,
            (false, true) => {
                // with W_A > 0 in the factor each step's solve is refined, by up to
                // FINISH_REFINEMENT_PASSES more solves
                let solves = if self.rows_follow_their_variables {
                    1
                } else {
                    1 + FINISH_REFINEMENT_PASSES
                };
                self.flops_static
                    + FINISH_FACTORISATIONS_ESTIMATE
                        * (self.flops_dynamic + solves * self.flops_solve)
            }
            (true, false) => {
                let ni = (self.perm.len() - self.static_columns) as u64;
                let trailing = self.trailing_nnz as u64;
                self.flops_static
                    + 3 * self.flops_solve
                    + ITERATIONS_ESTIMATE
                        * (self.flops_dynamic + 2 * (4 * trailing + ni) + 2 * ni * ni)
            }
            (false, false) => {
                self.flops_static
                    + ITERATIONS_ESTIMATE * (self.flops_dynamic + 2 * self.flops_solve)
            }
        }
    }
}
