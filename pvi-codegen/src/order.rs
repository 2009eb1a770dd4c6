//! The elimination orders of the KKT matrix that the generator compares:
//! greedy minimum degree (with the waits that keep its pivots sound), the
//! stage-wise order, the Schur order for looped code and the range-space
//! order.

use crate::kkt::{Kkt, NodeKind};
use crate::problem::Problem;
use std::collections::BTreeSet;

/// Greedy minimum degree with explicit fill: eliminate the node with the
/// fewest neighbours, connect its neighbours, repeat (ties: lowest index).
///
/// Some nodes wait (see [`Wait`]) until a primal neighbour has been eliminated:
/// - a dynamics multiplier nu_k[i] has a structurally zero diagonal (only the
///   static regularisation -eps), and waits for x_{k+1}[i], its -I entry.
///   Another neighbour is not enough: after u_k alone its block is
///   -Gamma_k R^-1 Gamma_k', of rank NU < NX, and the pivots of the other
///   directions are rounding (docs/performance.md). After x_{k+1}[i] the
///   pivot is at most -1 / Q_ii;
/// - a state-row multiplier has the diagonal -W, which tends to zero on active
///   rows: pivoting on it first adds a a'/W to the state block, whose other
///   directions are then lost to cancellation. After its states, its pivot is
///   -W - a'(.)^{-1}a, bounded away from zero.
///
/// Input-bound multipliers may go first: their update only adds 1/W to a
/// diagonal. Input-rate multipliers wait as state rows do: theirs adds
/// g g'/W on the pair (u_j, u_{j-1}).
///
/// Nodes marked `last` are eliminated only after all others.
pub(crate) fn min_degree(adj: &[Vec<usize>], waits: &[Wait], last: &[bool]) -> Vec<usize> {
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
pub(crate) enum Wait {
    /// Nothing: its diagonal is a pivot already (primal nodes, input bounds).
    Free,
    /// The elimination of any neighbour (a state row: any of its states).
    AnyPrimal,
    /// The elimination of this node (a dynamics multiplier: its state x_{k+1}[i]).
    For(usize),
}

/// What each node waits for (see [`min_degree`]).
pub(crate) fn waits(p: &Problem, kkt: &Kkt) -> Vec<Wait> {
    let nz = p.num_primal();
    let state_rows_end = nz + p.num_equalities() + p.horizon * p.state_rows;
    // an input-rate row couples u_j and u_{j-1}: a state row's reason to wait holds for it
    let rate_rows_start = nz + p.num_equalities() + p.rate_row_offset();
    (0..kkt.size)
        .map(|v| match kkt.kinds[v] {
            NodeKind::Equality => {
                // nu_k[i] (node nz + k NX + i) is the row of x_{k+1}[i]
                let (k, i) = ((v - nz) / p.states, (v - nz) % p.states);
                Wait::For(p.x_index(k + 1) + i)
            }
            NodeKind::Inequality if v < state_rows_end || v >= rate_rows_start => Wait::AnyPrimal,
            _ => Wait::Free,
        })
        .collect()
}

/// The stage-wise order, from the last stage back to the first.
pub(crate) fn stagewise(p: &Problem, kkt: &Kkt) -> Vec<usize> {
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
        // the rate rows of u_{j-1} after it: each then couples only u_{j-2}
        if p.input_rate.is_some() {
            let hi0 = lam0 + p.rate_row_offset();
            let lo0 = hi0 + n * nu;
            perm.extend((0..nu).map(|i| hi0 + (j - 1) * nu + i));
            perm.extend((0..nu).map(|i| lo0 + (j - 1) * nu + i));
        }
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
/// fill in an order that does not repeat: it stays the order of unrolled
/// code, where it runs faster.
pub(crate) fn schur_order(p: &Problem, kkt: &Kkt) -> Vec<usize> {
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
pub(crate) fn range_space_order(p: &Problem, kkt: &Kkt) -> Vec<usize> {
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
        if p.input_rate.is_some() {
            let rate_hi0 = lam0 + p.rate_row_offset();
            let rate_lo0 = rate_hi0 + n * nu;
            perm.extend((0..nu).map(|i| rate_hi0 + (j - 1) * nu + i));
            perm.extend((0..nu).map(|i| rate_lo0 + (j - 1) * nu + i));
        }
    }
    debug_assert_eq!(perm.len(), kkt.size);
    perm
}
