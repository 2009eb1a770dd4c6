//! Which parts of the interior-point method a module has, decided once
//! from the problem and its symbolic factorisation, for the plan, the
//! emitter and the header alike.

use crate::problem::Problem;
use crate::symbolic::Symbolic;

/// Whether the active-set finish ends most solves of `p`'s family: it has
/// rows (state rows, hard or soft, input bounds or input-rate rows).
pub fn finishes(p: &Problem) -> bool {
    p.state_rows > 0 || p.input_bounds.is_some() || p.input_rate.is_some()
}

/// Which parts of the interior-point solver a module has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Paths {
    /// Iterations on the inequality multipliers alone (the static columns are
    /// the cost-and-dynamics block: [`Symbolic::dual`]).
    pub dual: bool,
    /// The full path's active-set finish: not on the dual path (it has its
    /// own) and not without rows. With soft rows it starts with every slack
    /// held at 0 (sigma >= 0 active): a slack's optimum without its rows is
    /// -rho_1 / (2 rho_2), below its bound.
    pub full_finish: bool,
    /// The reference guess checked before any factorisation, on the full
    /// path (the dual path starts from it too); not with soft rows, whose
    /// slacks' linear cost leaves the guess a dual residual.
    pub guess: bool,
}

impl Paths {
    pub fn of(p: &Problem, sym: &Symbolic) -> Paths {
        Paths {
            dual: sym.dual,
            full_finish: !sym.dual && finishes(p),
            guess: !sym.dual && p.soft_rows.is_none(),
        }
    }
}
