//! Elimination order and symbolic LDL' factorisation of the KKT matrix.
//!
//! The generator tries several orders, computes the fill of each, and keeps the
//! one with the fewest flops per factorisation (or the one the spec names).
//! Because the KKT matrix is quasi-definite once regularised (positive pivots
//! for primal nodes, negative for multipliers), every symmetric order has an
//! LDL' factorisation, so the order is free to be chosen for speed alone.

use crate::ir::{OrderingChoice, Problem};
use crate::kkt::{Kkt, NodeKind};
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
    /// `position[node]` = k with `perm[k] == node`.
    pub position: Vec<usize>,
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
    pub strategy: Strategy,
    pub nnz_l: usize,
    pub flops_factor: u64,
    pub flops_static: u64,
    pub flops_dynamic: u64,
    /// Estimated flops of one solve: setup plus ITERATIONS_ESTIMATE iterations
    /// (factorisation part and two solves each).
    pub flops_estimate: u64,
}

/// Iterations assumed when comparing orders for a family the active-set
/// finish does not end (no rows, or soft rows: the interior point runs;
/// the Panda family's median was about 10).
pub const ITERATIONS_ESTIMATE: u64 = 10;

/// Factorisations of the full KKT system that the full path's active-set
/// finish takes per solve, assumed when comparing orders for a family with
/// hard rows. Measured on the Panda family (range-space order, the first
/// solve of 900 instances, a third each with no row, some rows and every
/// row cut): mean 1.5 at N = 10 and 1.9 at N = 40, median 1 and 2; every
/// solved Panda instance of the equivalence suite ended in the finish.
pub const FINISH_FACTORISATIONS_ESTIMATE: u64 = 2;

/// Refinement passes the full path's finish allows a solve
/// (FINISH_REFINEMENT_STEPS in the emitted code), all counted where held
/// rows are factorised with W > 0.
pub const FINISH_REFINEMENT_PASSES: u64 = 3;

/// `auto` takes the range-space order while its estimate is at most this
/// many times the fewest. The flop counts do not see the code mode, and
/// that order's code is always looped, which measured faster than the
/// unrolled code of the orders that beat it on flops by a little: on
/// full_weights_terminal (estimates within 4 %) the minimum-degree order
/// ran at 3.1 / 35.1 us median / p99 against 2.0 / 4.4 us (`cargo bench
/// --bench solvers`, 2026-12-15), the stage-wise order at 2.9-3.7 us
/// against 1.9 us (`verify`, two runs each).
pub const AUTO_RANGE_SPACE_SLACK: f64 = 1.25;

/// H-solves per solve on the dual path: the unconstrained optimum, the
/// recovery of z and its refinement.
pub const DUAL_H_SOLVES_ESTIMATE: u64 = 3;

/// Whether the active-set finish ends most solves of `p`'s family: it has
/// hard rows (state rows or input bounds) and no soft rows.
pub fn finishes(p: &Problem) -> bool {
    (p.state_rows > 0 || p.input_bounds.is_some()) && p.soft_rows.is_none()
}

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

/// Chooses and computes the symbolic factorisation for `p`'s KKT matrix.
pub fn analyse(p: &Problem, kkt: &Kkt) -> (Symbolic, Vec<Candidate>) {
    let adj = kkt.adjacency();
    let candidates: Vec<Symbolic> = [
        Strategy::MinDegree,
        Strategy::Stagewise,
        Strategy::Schur,
        Strategy::RangeSpace,
    ]
    .into_iter()
    .map(|s| {
        let perm = match s {
            Strategy::MinDegree => min_degree(&adj, &waits(p, kkt), &vec![false; kkt.size]),
            Strategy::Stagewise => stagewise(p, kkt),
            Strategy::Schur => {
                let last: Vec<bool> = kkt
                    .kinds
                    .iter()
                    .map(|k| *k == NodeKind::Inequality)
                    .collect();
                min_degree(&adj, &waits(p, kkt), &last)
            }
            Strategy::RangeSpace => range_space_order(p, kkt),
        };
        factorise_symbolic(s, perm, &adj, &kkt.kinds)
    })
    .collect();
    let summary = candidates
        .iter()
        .map(|c| Candidate {
            strategy: c.strategy,
            nnz_l: c.nnz_l,
            flops_factor: c.flops_factor,
            flops_static: c.flops_static,
            flops_dynamic: c.flops_dynamic,
            flops_estimate: c.flops_estimate(finishes(p)),
        })
        .collect();
    let conditioned = weight_spread(p) <= RANGE_SPACE_MAX_WEIGHT_SPREAD;
    let chosen = match p.settings.ordering {
        OrderingChoice::MinDegree => candidates[0].clone(),
        OrderingChoice::Stagewise => candidates[1].clone(),
        OrderingChoice::Schur => candidates[2].clone(),
        OrderingChoice::RangeSpace => candidates[3].clone(),
        OrderingChoice::Auto => {
            // within the slack of the others' fewest is within it of all candidates' fewest
            let estimate = |c: &Symbolic| c.flops_estimate(finishes(p));
            let (others, range) = (&candidates[..3], &candidates[3]);
            let fewest = others
                .iter()
                .min_by_key(|c| (estimate(c), c.nnz_l))
                .expect("three candidates");
            let slack = AUTO_RANGE_SPACE_SLACK * estimate(fewest) as f64;
            if conditioned && estimate(range) as f64 <= slack {
                range.clone()
            } else {
                fewest.clone()
            }
        }
    };
    (chosen, summary)
}

/// Largest spread of the weights' eigenvalues (`weight_spread`) for which
/// `ordering = "auto"` considers the range-space order. That order inverts
/// the weights (its first pivots are P's), so it loses about log10(spread)
/// more digits than an order that eliminates through the dynamics: on `extreme_weights`
/// (spread 1e12) its solutions differed from Clarabel's by 1e-5, while
/// families up to a spread of about 100 agreed as closely as with the
/// other orders.
pub const RANGE_SPACE_MAX_WEIGHT_SPREAD: f64 = 1e4;

/// The largest eigenvalue of Q, R and Q_N over the smallest (infinite when
/// a weight is not positive definite, which `check` rejects).
pub fn weight_spread(p: &Problem) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for w in [&p.state_weight, &p.input_weight, &p.terminal_weight] {
        for e in symmetric_eigenvalues(w) {
            lo = lo.min(e);
            hi = hi.max(e);
        }
    }
    if lo > 0.0 {
        hi / lo
    } else {
        f64::INFINITY
    }
}

/// Eigenvalues of a small symmetric matrix by cyclic Jacobi rotations.
fn symmetric_eigenvalues(m: &[Vec<f64>]) -> Vec<f64> {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    for _sweep in 0..50 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off <= 1e-30 * (1.0 + (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>()) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                // the rotation that zeroes a[p][q] (Golub and Van Loan, 8.5.2)
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|i| a[i][i]).collect()
}

/// Greedy minimum degree with explicit fill: eliminate the node with the
/// fewest neighbours, connect its neighbours, repeat (ties: lowest index).
///
/// Some nodes wait (see [`Wait`]) until a primal neighbour has been eliminated:
/// - a dynamics multiplier nu_k[i] has a structurally zero diagonal (only the
///   static regularisation -eps), and waits for x_{k+1}[i], its -I entry.
///   Another neighbour is not enough: after u_k alone its block is
///   -Gamma_k R^-1 Gamma_k', of rank NU < NX, and the pivots of the other
///   directions are rounding (measured on the Panda family: pivots of 3e-10,
///   entries of L of 5e10, an H-solve's residual 1e6 times what refinement
///   leaves). After x_{k+1}[i] the pivot is at most -1 / Q_ii;
/// - a state-row multiplier has the diagonal -W, which tends to zero on active
///   rows: pivoting on it first adds a a'/W to the state block, whose other
///   directions are then lost to cancellation. After its states, its pivot is
///   -W - a'(.)^{-1}a, bounded away from zero.
///
/// Input-bound multipliers may go first: their update only adds 1/W to a diagonal.
///
/// Nodes marked `last` are eliminated only after all others.
fn min_degree(adj: &[Vec<usize>], waits: &[Wait], last: &[bool]) -> Vec<usize> {
    let n = adj.len();
    let mut diagonal_filled: Vec<bool> = waits.iter().map(|w| *w == Wait::Free).collect();
    let mut graph: Vec<BTreeSet<usize>> = adj.iter().map(|a| a.iter().copied().collect()).collect();
    let mut done = vec![false; n];
    let mut perm = Vec::with_capacity(n);
    for _ in 0..n {
        let first_phase = (0..n).any(|v| !done[v] && !last[v]);
        let v = (0..n)
            .filter(|&v| !done[v] && (diagonal_filled[v] || last[v]) && (last[v] != first_phase))
            .min_by_key(|&v| (graph[v].len(), v))
            .expect("a node is left");
        done[v] = true;
        perm.push(v);
        let neighbours: Vec<usize> = graph[v].iter().copied().collect();
        for &a in &neighbours {
            diagonal_filled[a] |= match waits[a] {
                Wait::Free | Wait::AnyPrimal => true,
                Wait::For(anchor) => anchor == v,
            };
            graph[a].remove(&v);
            for &b in &neighbours {
                if a != b {
                    graph[a].insert(b);
                }
            }
        }
        graph[v].clear();
    }
    perm
}

/// What a node waits for before [`min_degree`] may pivot on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wait {
    /// Nothing: its diagonal is a pivot already (primal nodes, input bounds).
    Free,
    /// The elimination of any neighbour (a state row: any of its states).
    AnyPrimal,
    /// The elimination of this node (a dynamics multiplier: its state x_{k+1}[i]).
    For(usize),
}

/// What each node waits for (see [`min_degree`]).
fn waits(p: &Problem, kkt: &Kkt) -> Vec<Wait> {
    let nz = p.num_primal();
    let state_rows_end = nz + p.num_equalities() + p.horizon * p.state_rows;
    (0..kkt.size)
        .map(|v| match kkt.kinds[v] {
            NodeKind::Equality => {
                // nu_k[i] (node nz + k NX + i) is the row of x_{k+1}[i]
                let (k, i) = ((v - nz) / p.states, (v - nz) % p.states);
                Wait::For(p.x_index(k + 1) + i)
            }
            NodeKind::Inequality if v < state_rows_end => Wait::AnyPrimal,
            _ => Wait::Free,
        })
        .collect()
}

/// The stage-wise order, from the last stage back to the first.
fn stagewise(p: &Problem, kkt: &Kkt) -> Vec<usize> {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let nz = p.num_primal();
    let lam0 = nz + p.num_equalities();
    let mut perm = Vec::with_capacity(kkt.size);
    let sigma0 = lam0 + n * nc + p.num_bound_rows();
    for j in (1..=n).rev() {
        if p.soft_rows.is_some() {
            perm.extend((0..nc).map(|i| sigma0 + (j - 1) * nc + i));
            perm.extend((0..nc).map(|i| p.slack_index(j, i)));
        }
        perm.extend((0..nx).map(|i| p.x_index(j) + i));
        perm.extend((0..nc).map(|i| lam0 + (j - 1) * nc + i));
        perm.extend((0..nx).map(|i| nz + (j - 1) * nx + i));
        if p.input_bounds.is_some() {
            let hi0 = lam0 + n * nc;
            let lo0 = hi0 + n * nu;
            perm.extend((0..nu).map(|i| hi0 + (j - 1) * nu + i));
            perm.extend((0..nu).map(|i| lo0 + (j - 1) * nu + i));
        }
        perm.extend((0..nu).map(|i| p.u_index(j - 1) + i));
    }
    debug_assert_eq!(perm.len(), kkt.size);
    perm
}

/// The Schur order: every primal variable stage by stage from the start of
/// the horizon (each pivot of a diagonal-block cost), then the dynamics
/// multipliers, whose block is then a chain of stages, eliminated from both
/// ends towards the middle (so an inequality row's fill runs only from its
/// stage to the middle), then the inequality multipliers.
///
/// Every part is a run of congruent stages, so the code of H's factor and
/// solves rolls into loops (`roll.rs`). Minimum degree finds a little less
/// fill (7542 against 8142 entries of L for the Panda family at N = 40) in an
/// order that does not repeat: it stays the order of unrolled code, where it
/// measured faster (Panda, N = 10: 9.8 against 10.3 us median, before
/// `min_degree` made nu_k[i] wait for x_{k+1}[i]).
fn schur_order(p: &Problem, kkt: &Kkt) -> Vec<usize> {
    let forward: Vec<usize> = stagewise(p, kkt).into_iter().rev().collect();
    let of = |kind: NodeKind| {
        forward
            .iter()
            .copied()
            .filter(move |&v| kkt.kinds[v] == kind)
    };
    // the multipliers' stages, in order, each with its nodes
    let mut stages: Vec<Vec<usize>> = Vec::new();
    for v in of(NodeKind::Equality) {
        match stages.last_mut() {
            Some(last) if kkt.stage[last[0]] == kkt.stage[v] => last.push(v),
            _ => stages.push(vec![v]),
        }
    }
    let middle = stages.len().div_ceil(2);
    let chain = stages[..middle]
        .iter()
        .chain(stages[middle..].iter().rev())
        .flatten()
        .copied();
    of(NodeKind::Primal)
        .chain(chain)
        .chain(of(NodeKind::Inequality))
        .collect()
}

/// The range-space order ([`Strategy::RangeSpace`]): the primal variables
/// of stages 1..N (u_{j-1}, x_j, the slacks of stage j), then for each stage
/// its multipliers: the bound rows of u_{j-1}, nu_{j-1}, the state rows of
/// x_j, the rows sigma_j >= 0. After the primal pivots a multiplier of stage
/// j is coupled only to those of stages j - 1 and j + 1, so the chain fills
/// one stage ahead. A row's pivot comes after its variables, as
/// [`min_degree`] requires: -W - g' P^-1 g (less the chain's part), bounded
/// away from zero for any W >= 0 while the rows held are independent.
fn range_space_order(p: &Problem, kkt: &Kkt) -> Vec<usize> {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let nz = p.num_primal();
    let lam0 = nz + p.num_equalities();
    let hi0 = lam0 + n * nc;
    let lo0 = hi0 + n * nu;
    let sigma0 = lam0 + n * nc + p.num_bound_rows();
    let mut perm = Vec::with_capacity(kkt.size);
    for j in 1..=n {
        perm.extend((0..nu).map(|i| p.u_index(j - 1) + i));
        perm.extend((0..nx).map(|i| p.x_index(j) + i));
        if p.soft_rows.is_some() {
            perm.extend((0..nc).map(|i| p.slack_index(j, i)));
        }
    }
    for j in 1..=n {
        if p.input_bounds.is_some() {
            perm.extend((0..nu).map(|i| hi0 + (j - 1) * nu + i));
            perm.extend((0..nu).map(|i| lo0 + (j - 1) * nu + i));
        }
        perm.extend((0..nx).map(|i| nz + (j - 1) * nx + i));
        perm.extend((0..nc).map(|i| lam0 + (j - 1) * nc + i));
        if p.soft_rows.is_some() {
            perm.extend((0..nc).map(|i| sigma0 + (j - 1) * nc + i));
        }
    }
    debug_assert_eq!(perm.len(), kkt.size);
    perm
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
        position,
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

    /// The Jacobi eigenvalues of a symmetric matrix: trace and determinant
    /// of a 2 x 2 with known eigenvalues 1 and 3, and a diagonal unchanged.
    #[test]
    fn jacobi_finds_the_eigenvalues() {
        let mut e = symmetric_eigenvalues(&[vec![2.0, 1.0], vec![1.0, 2.0]]);
        e.sort_by(f64::total_cmp);
        assert!(
            (e[0] - 1.0).abs() < 1e-12 && (e[1] - 3.0).abs() < 1e-12,
            "{e:?}"
        );
        let d = symmetric_eigenvalues(&[vec![5.0, 0.0], vec![0.0, 1e-6]]);
        assert_eq!(d, vec![5.0, 1e-6]);
    }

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
            let p = crate::load(&path).unwrap();
            let kkt = Kkt::build(&p);
            let mut forced = p.clone();
            for ordering in [OrderingChoice::MinDegree, OrderingChoice::Schur] {
                forced.settings.ordering = ordering;
                let (sym, _) = analyse(&forced, &kkt);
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
