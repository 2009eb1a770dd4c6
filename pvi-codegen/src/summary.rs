//! The summary of one generated solver: its structure, the plan's choices
//! and its cost. `check` prints it, and it heads every generated file.

use crate::symbolic::Candidate;

/// Structure and cost of one generated solver.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The module's name.
    pub name: String,
    /// N.
    pub horizon: usize,
    /// NX.
    pub states: usize,
    /// NU.
    pub inputs: usize,
    /// NC, state rows per stage.
    pub state_rows: usize,
    /// Entries of z (inputs, states and slacks of every stage).
    pub primal_variables: usize,
    /// Rows of the dynamics.
    pub equality_rows: usize,
    /// State rows, their slacks' rows and input-bound rows.
    pub inequality_rows: usize,
    /// Side of the KKT matrix.
    pub kkt_size: usize,
    /// Nonzeros of the lower triangle of the KKT matrix.
    pub kkt_nonzeros: usize,
    /// Strictly lower nonzeros of the factor L.
    pub factor_nonzeros: usize,
    /// Stored entries of L: runtime values, one slot per distinct value (the
    /// rest are folded constants or repeat an earlier entry's value).
    pub factor_stored: usize,
    /// The elimination order, as the spec spells it.
    pub strategy: &'static str,
    /// Why that strategy: the spec's `ordering`, or `auto`'s reason.
    pub strategy_reason: String,
    /// "unrolled" or "looped" (stages rolled into loops), and why.
    pub code: &'static str,
    /// Every candidate order and its estimated cost.
    pub candidates: Vec<Candidate>,
    /// Flops of the part of the factorisation redone every iteration.
    pub flops_factor_per_iteration: usize,
    /// Flops once per solve (the W-free part of the factorisation).
    pub flops_setup: usize,
    /// Flops of one LDL' solve.
    pub flops_solve: usize,
    /// Flops of one product with the KKT matrix.
    pub flops_product: usize,
    /// Flops of one interior-point iteration.
    pub flops_per_iteration: usize,
    /// The iteration bound.
    pub max_iterations: u32,
    /// Size of the solver's workspace.
    pub workspace_bytes: usize,
    /// What the solver keeps between solves (warm start, the static factor).
    pub between_solves: String,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "spec `{}`: N = {}, NX = {}, NU = {}, NC = {}",
            self.name, self.horizon, self.states, self.inputs, self.state_rows
        )?;
        writeln!(
            f,
            "variables: {} primal, {} equality rows, {} inequality rows",
            self.primal_variables, self.equality_rows, self.inequality_rows
        )?;
        writeln!(
            f,
            "KKT: {} x {}, {} nonzeros (lower triangle)",
            self.kkt_size, self.kkt_size, self.kkt_nonzeros
        )?;
        for c in &self.candidates {
            writeln!(
                f,
                "  candidate order {}: nnz(L) = {}, factorisation {} flops ({} once per solve, {} per iteration), about {} flops per solve",
                c.strategy.name(),
                c.nnz_l,
                c.flops_factor,
                c.flops_static,
                c.flops_dynamic,
                c.flops_estimate
            )?;
        }
        writeln!(
            f,
            "elimination strategy: {} (nnz(L) = {}, {} stored entries after folding constants and sharing repeated values)",
            self.strategy, self.factor_nonzeros, self.factor_stored
        )?;
        writeln!(f, "  chosen by: {}", self.strategy_reason)?;
        writeln!(f, "code: {}", self.code)?;
        writeln!(
            f,
            "flops: once per solve {}, per iteration {} (factorisation part {}, LDL' solve {}, KKT product {})",
            self.flops_setup,
            self.flops_per_iteration,
            self.flops_factor_per_iteration,
            self.flops_solve,
            self.flops_product
        )?;
        writeln!(f, "between solves: {}", self.between_solves)?;
        write!(
            f,
            "iteration bound: {}; workspace: {} bytes",
            self.max_iterations, self.workspace_bytes
        )
    }
}
