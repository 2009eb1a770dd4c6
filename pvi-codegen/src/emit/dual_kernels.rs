//! The dual path's kernels, when the inequality rows come last (Schur
//! order): solves with the leading and trailing blocks of the factor and
//! the products with M = G H^-1 G' and G'.

use super::expr::{ix, Mono, Sum};
use super::factor::Factor;
use super::products::emit_block_product;
use super::sweeps::{emit_h_solve_gt, emit_triangular, Forward};
use crate::kkt::Kkt;
use crate::problem::Problem;
use crate::symbolic::Symbolic;
use proc_macro2::TokenStream;
use quote::quote;

/// The dual kernels, when the inequality rows come last (Schur order):
/// x = H^-1 b on the leading block, x = (-W - M)^-1 b on the trailing one,
/// and out = M v with M = G H^-1 G' from the once-per-solve partial sums.
pub(crate) struct DualKernels {
    pub(crate) h_solve: TokenStream,
    pub(crate) h_solve_gt: TokenStream,
    pub(crate) lam_solve: TokenStream,
    pub(crate) m_mul: TokenStream,
    /// m[a][b] = M_ab for the structurally nonzero entries (the rest stay zero).
    pub(crate) m_fill: TokenStream,
    /// G' lam: the block of K_struct between lam and z (G z is `Kernels::rows`).
    pub(crate) gt_mul: TokenStream,
    /// Flops of one dual iteration's kernels (two trailing solves, one M product).
    pub(crate) flops: usize,
}

pub(crate) fn emit_dual_kernels(
    p: &Problem,
    kkt: &Kkt,
    sym: &Symbolic,
    f: &Factor,
    looped: bool,
) -> DualKernels {
    let (n, split) = (kkt.size, sym.static_columns);
    let lam0 = kkt.num_primal + kkt.num_equalities;
    // H^-1 b on the leading block; (-W - M)^-1 b on the trailing one, indexed by inequality row.
    let (h_solve, _) = emit_triangular(kkt, sym, f, 0..split, 0, looped, Forward::Plain);
    let (lam_solve, mut flops) =
        emit_triangular(kkt, sym, f, split..n, lam0, looped, Forward::Plain);
    // out = M v, M_ab = -(partial sum of the pair), symmetric.
    let ni = n - split;
    let mut rows: Vec<Vec<(usize, Mono)>> = vec![Vec::new(); ni];
    for (&(i, j), m) in &f.schur {
        let (a, b) = (sym.perm[i] - lam0, sym.perm[j] - lam0);
        let neg = Mono {
            coef: -m.coef,
            factors: m.factors.clone(),
        };
        rows[a].push((b, neg.clone()));
        if a != b {
            rows[b].push((a, neg));
        }
    }
    let mut m_mul = TokenStream::new();
    let mut m_fill = TokenStream::new();
    for (a, entries) in rows.iter_mut().enumerate() {
        entries.sort_by_key(|e| e.0);
        let mut s = Sum::default();
        for (b, m) in entries.iter() {
            let (row, col) = (ix(a), ix(*b));
            let e = Sum::from(m.clone()).to_tokens();
            m_fill.extend(quote!(m[#row][#col] = #e;));
            let b = ix(*b);
            s.add(m.mul(&Mono::atom(1.0, quote!(v[#b]))));
        }
        flops += s.flops();
        let (e, a) = (s.to_tokens(), ix(a));
        m_mul.extend(quote!(out[#a] = #e;));
    }
    let nz = kkt.num_primal;
    let (gt_mul, _) = emit_block_product(p, kkt, 0..nz, lam0..n, looped);
    DualKernels {
        h_solve,
        h_solve_gt: emit_h_solve_gt(kkt, sym, f, looped),
        lam_solve,
        m_mul,
        m_fill,
        gt_mul,
        flops,
    }
}
