//! Elimination order and symbolic LDL' factorisation of the KKT matrix.
//!
//! The generator computes the fill and the cost of every candidate order
//! ([`candidates`]); [`crate::plan`] keeps one.
//! Because the KKT matrix is quasi-definite once regularised (positive pivots
//! for primal nodes, negative for multipliers), every symmetric order has an
//! LDL' factorisation, so the order is free to be chosen for speed alone.

use crate::kkt::{Kkt, NodeKind};
use crate::order::{min_degree, range_space_order, schur_order, stagewise, waits};
use crate::problem::Problem;
use std::collections::BTreeSet;

/// A named elimination strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// Greedy minimum degree on the KKT graph.
    MinDegree,
    /// Stage by stage from the end of the horizon: x_j, its row multipliers,
    /// nu_{j-1}, bound multipliers of u_{j-1}, u_{j-1} (Riccati-like).
    Stagewise,
    /// The cost-and-dynamics block [[P, E'], [E, 0]] first (minimum degree;
    /// for looped code a stage order that repeats, `schur_order`), the
    /// inequality multipliers last (pvi-math.md section 4): that block and
    /// its contribution to the Schur complement of the inequality rows are
    /// factorised once per solve; each iteration refactorises only the small
    /// dense block -W - G H^-1 G'.
    Schur,
    /// Every primal variable first, stage by stage (its pivots are the
    /// spec's weights, constants), then the multipliers stage by stage:
    /// input-bound rows of u_{j-1}, nu_{j-1}, the state rows of x_j and
    /// their slacks' rows (a range-space method, Nocedal and Wright 16.2).
    /// The primal pivots and their updates, -E P^-1 E' and the rows'
    /// coupling to it, are once per solve; each iteration factorises the
    /// block-bidiagonal chain of multipliers with W on the rows' diagonal,
    /// so it is linear in the horizon for any active set.
    RangeSpace,
}

impl Strategy {
    /// Every strategy, in the order `check` lists the candidates.
    pub const ALL: [Strategy; 4] = [
        Strategy::MinDegree,
        Strategy::Stagewise,
        Strategy::Schur,
        Strategy::RangeSpace,
    ];

    /// The spec's spelling of the order (`[solver] ordering`).
    pub fn name(self) -> &'static str {
        match self {
            Strategy::MinDegree => "min_degree",
            Strategy::Stagewise => "stagewise",
            Strategy::Schur => "schur",
            Strategy::RangeSpace => "range_space",
        }
    }
}

/// The symbolic factorisation: order, fill pattern and cost.
#[derive(Clone, Debug)]
pub struct Symbolic {
    pub strategy: Strategy,
    /// `perm[k]` is the node eliminated k-th.
    pub perm: Vec<usize>,
    /// Column patterns of L in permuted indices (rows > k, sorted).
    pub columns: Vec<Vec<usize>>,
    /// Row patterns of L in permuted indices (columns < k, sorted).
    pub rows: Vec<Vec<usize>>,
    /// Strictly lower nonzeros of L.
    pub nnz_l: usize,
    /// Floating-point operations of one numeric factorisation.
    pub flops_factor: u64,
    /// Leading columns whose values do not depend on W (factorised once per solve).
    pub static_columns: usize,
    /// Flops of the once-per-solve part of the factorisation.
    pub flops_static: u64,
    /// Flops of the per-iteration part.
    pub flops_dynamic: u64,
    /// Every node after the static columns is an inequality multiplier (the
    /// emitted solver then takes the dual path).
    pub dual: bool,
    /// Nonzeros of L within the trailing (W-dependent) block.
    pub trailing_nnz: usize,
    /// Floating-point operations of one solve with the factor.
    pub flops_solve: u64,
    /// Every inequality row is pivoted after all of its primal variables.
    /// Its pivot is then -W minus a definite form in the row (the Schur
    /// complement of what came before is quasi-definite), nonzero at W = 0,
    /// so the active-set finish factorises held rows with W exactly 0 and
    /// its plain solves need no refinement.
    pub rows_follow_their_variables: bool,
}

/// Every candidate order's cost, for `check` to report.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// The elimination order this analysis is of.
    pub strategy: Strategy,
    /// Non-zeros of the factor L.
    pub nnz_l: usize,
    /// Floating-point operations of one factorisation.
    pub flops_factor: u64,
    /// Of those, the ones on entries known at generation time (done once per solve).
    pub flops_static: u64,
    /// Of those, the ones repeated at every Newton step.
    pub flops_dynamic: u64,
    /// Estimated flops of one solve: setup plus ITERATIONS_ESTIMATE iterations
    /// (factorisation part and two solves each).
    pub flops_estimate: u64,
}

/// The symbolic factorisation of every candidate order, in the order of
/// [`Strategy::ALL`]; [`crate::plan`] chooses among them.
pub fn candidates(p: &Problem, kkt: &Kkt) -> Vec<Symbolic> {
    let adj = kkt.adjacency();
    Strategy::ALL
        .into_iter()
        .map(|s| analyse_with(p, kkt, s, &adj))
        .collect()
}

/// The symbolic analysis of one order, as [`candidates`] makes it.
pub fn analyse(p: &Problem, kkt: &Kkt, strategy: Strategy) -> Symbolic {
    analyse_with(p, kkt, strategy, &kkt.adjacency())
}

fn analyse_with(p: &Problem, kkt: &Kkt, s: Strategy, adj: &[Vec<usize>]) -> Symbolic {
    let perm = match s {
        Strategy::MinDegree => min_degree(adj, &waits(p, kkt), &vec![false; kkt.size]),
        Strategy::Stagewise => stagewise(p, kkt),
        Strategy::Schur => {
            let last: Vec<bool> = kkt
                .kinds
                .iter()
                .map(|k| *k == NodeKind::Inequality)
                .collect();
            min_degree(adj, &waits(p, kkt), &last)
        }
        Strategy::RangeSpace => range_space_order(p, kkt),
    };
    factorise_symbolic(s, perm, adj, &kkt.kinds)
}

/// The Schur strategy in [`schur_order`], for looped code.
pub fn schur_rolling(p: &Problem, kkt: &Kkt) -> Symbolic {
    factorise_symbolic(
        Strategy::Schur,
        schur_order(p, kkt),
        &kkt.adjacency(),
        &kkt.kinds,
    )
}

/// Fill pattern of L for the order `perm`, via the elimination tree.
fn factorise_symbolic(
    strategy: Strategy,
    perm: Vec<usize>,
    adj: &[Vec<usize>],
    kinds: &[NodeKind],
) -> Symbolic {
    let n = perm.len();
    let mut position = vec![0; n];
    for (k, &v) in perm.iter().enumerate() {
        position[v] = k;
    }
    let mut columns: Vec<Vec<usize>> = Vec::with_capacity(n);
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for k in 0..n {
        let mut set: BTreeSet<usize> = adj[perm[k]]
            .iter()
            .map(|&m| position[m])
            .filter(|&m| m > k)
            .collect();
        for &c in &children[k] {
            set.extend(columns[c].iter().copied().filter(|&i| i != k));
        }
        if let Some(&parent) = set.iter().next() {
            children[parent].push(k);
        }
        columns.push(set.into_iter().collect());
    }
    let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, col) in columns.iter().enumerate() {
        for &i in col {
            rows[i].push(k);
        }
    }
    let nnz_l = columns.iter().map(Vec::len).sum();
    let flops_factor = columns
        .iter()
        .map(|c| {
            let c = c.len() as u64;
            c * (c + 1) + 2 * c + 1
        })
        .sum();
    let flops_solve = 4 * nnz_l as u64 + n as u64;
    // Columns before the first inequality multiplier do not see W; the
    // updates a column k makes are done once per solve when k is one of them.
    let static_columns = perm
        .iter()
        .position(|&v| kinds[v] == NodeKind::Inequality)
        .unwrap_or(n);
    let (mut flops_static, mut flops_dynamic) = (0u64, 0u64);
    for (k, col) in columns.iter().enumerate() {
        let c = col.len() as u64;
        let updates = c * (c + 1) + c;
        let own = c + 1;
        if k < static_columns {
            flops_static += updates + own;
        } else {
            flops_dynamic += updates + own;
        }
    }
    let dual = static_columns < n
        && perm[static_columns..]
            .iter()
            .all(|&v| kinds[v] == NodeKind::Inequality);
    let trailing_nnz = columns[static_columns..].iter().map(Vec::len).sum();
    let rows_follow_their_variables =
        (0..n)
            .filter(|&v| kinds[v] == NodeKind::Inequality)
            .all(|v| {
                adj[v]
                    .iter()
                    .filter(|&&m| kinds[m] == NodeKind::Primal)
                    .all(|&m| position[m] < position[v])
            });
    Symbolic {
        rows_follow_their_variables,
        static_columns,
        flops_static,
        flops_dynamic,
        dual,
        trailing_nnz,
        strategy,
        perm,
        columns,
        rows,
        nnz_l,
        flops_factor,
        flops_solve,
    }
}

/// Pivot sign of a node: +1 for primal, -1 for multipliers.
pub fn pivot_sign(kind: NodeKind) -> f64 {
    match kind {
        NodeKind::Primal => 1.0,
        NodeKind::Equality | NodeKind::Inequality => -1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every dynamics multiplier nu_k[i] comes after x_{k+1}[i] in the
    /// minimum-degree orders (see [`min_degree`]): before it, its pivot is
    /// rounding for the Panda family. Checked for every spec of the project.
    #[test]
    fn dynamics_multipliers_follow_their_states() {
        let specs = concat!(env!("CARGO_MANIFEST_DIR"), "/../generated/specs");
        let mut paths: Vec<_> = std::fs::read_dir(specs)
            .unwrap()
            .chain(std::fs::read_dir(format!("{specs}/tests")).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        assert!(paths.len() >= 10, "specs found: {paths:?}");
        for path in paths {
            let text = std::fs::read_to_string(&path).unwrap();
            let p = crate::spec::validate::load_str(&text, "spec").unwrap();
            let kkt = Kkt::build(&p);
            let candidates = candidates(&p, &kkt);
            for ordering in [Strategy::MinDegree, Strategy::Schur] {
                let sym = candidates.iter().find(|c| c.strategy == ordering).unwrap();
                let mut position = vec![0; kkt.size];
                for (at, &v) in sym.perm.iter().enumerate() {
                    position[v] = at;
                }
                // by the labels, independently of `waits`: nu_k[i] is the row of x_{k+1}[i]
                let at = |label: &str| kkt.labels.iter().position(|l| l == label);
                for k in 0..p.horizon {
                    for i in 0..p.states {
                        let nu = at(&format!("nu_{k}[{i}]")).unwrap();
                        let x = at(&format!("x_{}[{i}]", k + 1)).unwrap();
                        assert!(
                            position[x] < position[nu],
                            "{}: {ordering:?} pivots on nu_{k}[{i}] before x_{}[{i}]",
                            path.display(),
                            k + 1
                        );
                    }
                }
            }
        }
    }
}
