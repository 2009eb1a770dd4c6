//! Triangular sweeps with the factor: the full LDL' solve, the solves on
//! the leading and trailing blocks, and the finish's cached forward sweep.

use super::expr::{ix, Mono, Sum};
use super::factor::Factor;
use super::roll::StageChunks;
use super::value_numbering::names_in;
use crate::kkt::Kkt;
use crate::render::comment;
use crate::symbolic::Symbolic;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::HashSet;

/// Straight-line solve with the block of the factor on the permuted
/// positions `range`: forward (L y = P b), diagonal, backward, with entries
/// of L outside the block left out. `offset` is subtracted from node indices
/// to index `b` and `x` (0 for KKT-ordered vectors).
/// Where a sweep keeps its intermediate values. Unrolled, they are locals
/// (y3, x3), which the compiler keeps in registers; looped, they live in one
/// array so that a stage's body can be indexed: the backward sweep
/// overwrites y_k with x_k in place (x_k needs y_k and the x_i after it
/// only), which keeps a long horizon's solve within the L1 cache.
pub(crate) struct SweepValues {
    pub(crate) looped: bool,
    pub(crate) start: usize,
}

impl SweepValues {
    pub(crate) fn declare(&self, len: usize) -> TokenStream {
        if self.looped {
            let len = ix(len);
            quote!(let mut vs = [0.0f64; #len];)
        } else {
            TokenStream::new()
        }
    }

    pub(crate) fn value(&self, name: &str, k: usize) -> TokenStream {
        if self.looped {
            let i = ix(k - self.start);
            quote!(vs[#i])
        } else {
            let id = format_ident!("{}{}", name, k);
            quote!(#id)
        }
    }

    pub(crate) fn define(&self, target: TokenStream, e: TokenStream) -> TokenStream {
        if self.looped {
            quote!(#target = #e;)
        } else {
            quote!(let #target = #e;)
        }
    }
}

/// The backward sweep x_k = base_k - sum_{i > k} L_ik x_i over the permuted
/// positions `range`, each x_k also written to `x[perm k - offset]`; the code
/// and its flops.
pub(crate) fn emit_backward(
    kkt: &Kkt,
    sym: &Symbolic,
    f: &Factor,
    range: std::ops::Range<usize>,
    offset: usize,
    values: &SweepValues,
    base: &dyn Fn(usize) -> Sum,
) -> (TokenStream, usize) {
    let l_arr = quote!(l);
    let mut flops = 0;
    let mut backward = StageChunks::default();
    for k in range.clone().rev() {
        let mut s = base(k);
        // oldest first: x_{k+1}, computed just before, enters the chain last, so
        // the sweep waits on one product and one subtraction per row, not on
        // the whole row
        for &i in sym.columns[k].iter().rev().filter(|i| range.contains(i)) {
            s.sub(
                f.l[&(i, k)]
                    .mono(&l_arr)
                    .mul(&Mono::atom(1.0, values.value("x", i))),
            );
        }
        flops += s.flops();
        let (xk, dst) = (values.value("x", k), ix(sym.perm[k] - offset));
        let mut code = values.define(xk.clone(), s.to_tokens());
        code.extend(quote!(x[#dst] = #xk;));
        backward.push(kkt.stage[sym.perm[k]], code);
    }
    (backward.finish(values.looped), flops)
}

/// Where the forward sweep starts.
#[derive(Clone, Copy)]
pub(crate) enum Forward {
    /// From b: y_k = b_{perm k} - sum_j L_kj y_j.
    Plain,
    /// From [`emit_forward_static`]'s cache of b, which holds y_k for the
    /// static columns k and b_{perm k} - sum_{j static} L_kj y_j for the rest.
    Cached,
}

pub(crate) fn emit_triangular(
    kkt: &Kkt,
    sym: &Symbolic,
    f: &Factor,
    range: std::ops::Range<usize>,
    offset: usize,
    looped: bool,
    from: Forward,
) -> (TokenStream, usize) {
    let l_arr = quote!(l);
    let split = sym.static_columns;
    let inside = |i: &usize| range.contains(i);
    let values = SweepValues {
        looped,
        start: range.start,
    };
    let mut body = values.declare(range.len());
    body.extend(comment(match from {
        Forward::Plain => "forward: y_k = b_{perm k} - sum_j L_kj y_j",
        Forward::Cached => "forward: y_k = cache_k - sum_{j dynamic} L_kj y_j (cache_k is y_k itself for a static k)",
    }));
    // (stage, y_k's name, its definition, its flops)
    let mut definitions = Vec::with_capacity(range.len());
    for k in range.clone() {
        let src = ix(sym.perm[k] - offset);
        let (mut s, first) = match from {
            Forward::Plain => (Sum::from(Mono::atom(1.0, quote!(b[#src]))), range.start),
            Forward::Cached => {
                let at = ix(k);
                let first = if k < split { k } else { split };
                (Sum::from(Mono::atom(1.0, quote!(cache[#at]))), first)
            }
        };
        for &j in sym.rows[k].iter().filter(|j| inside(j) && **j >= first) {
            s.sub(
                f.l[&(k, j)]
                    .mono(&l_arr)
                    .mul(&Mono::atom(1.0, values.value("y", j))),
            );
        }
        let name = values.value("y", k);
        let definition = values.define(name.clone(), s.to_tokens());
        definitions.push((kkt.stage[sym.perm[k]], name, definition, s.flops()));
    }
    let base = |k: usize| {
        Sum::from(
            f.dinv[k]
                .mono(&quote!(dinv))
                .mul(&Mono::atom(1.0, values.value("y", k))),
        )
    };
    let (backward, backward_flops) = emit_backward(kkt, sym, f, range, offset, &values, &base);
    if !looped {
        // unrolled, a y_k that nothing reads (a deleted row's, whose D^-1 and
        // L entries are 0) is not computed; looped, the stages keep one shape
        retain_read_values(&mut definitions, &backward);
    }
    let mut flops = 0;
    let mut forward = StageChunks::default();
    for (stage, _, definition, definition_flops) in definitions {
        flops += definition_flops;
        forward.push(stage, definition);
    }
    body.extend(forward.finish(looped));
    body.extend(comment("backward: x_k = y_k / D_k - sum_i L_ik x_i"));
    body.extend(backward);
    (body, flops + backward_flops)
}

/// The forward sweep's definitions that the backward sweep reads, directly
/// or through later definitions.
fn retain_read_values(
    definitions: &mut Vec<(usize, TokenStream, TokenStream, usize)>,
    backward: &TokenStream,
) {
    let mut read = HashSet::new();
    names_in(backward, &mut read);
    let mut keep = vec![false; definitions.len()];
    for (at, (_, name, definition, _)) in definitions.iter().enumerate().rev() {
        if read.contains(&name.to_string()) {
            keep[at] = true;
            names_in(definition, &mut read);
        }
    }
    let mut at = 0;
    definitions.retain(|_| {
        at += 1;
        keep[at - 1]
    });
}

/// x = H^-1 [G' lam; 0] from the static factor alone: with the inequality
/// rows last, L_21 D_11 L_11' = G, so H^-1 G' = L_11^-T L_21'. A product
/// with the stored rows L_21 and one backward sweep: half an H-solve.
pub(crate) fn emit_h_solve_gt(kkt: &Kkt, sym: &Symbolic, f: &Factor, looped: bool) -> TokenStream {
    let split = sym.static_columns;
    let lam0 = kkt.num_primal + kkt.num_equalities;
    let values = SweepValues { looped, start: 0 };
    let mut body = values.declare(split);
    body.extend(comment(
        "backward: x_k = (L_21' lam)_k - sum_i L_ik x_i, the sum over the H block",
    ));
    let base = |k: usize| {
        let mut s = Sum::default();
        for &i in sym.columns[k].iter().filter(|&&i| i >= split) {
            let row = ix(sym.perm[i] - lam0);
            s.add(
                f.l[&(i, k)]
                    .mono(&quote!(l))
                    .mul(&Mono::atom(1.0, quote!(lam[#row]))),
            );
        }
        s
    };
    body.extend(emit_backward(kkt, sym, f, 0..split, 0, &values, &base).0);
    body
}

/// The full solve with the factor.
pub(crate) fn emit_solve(
    kkt: &Kkt,
    sym: &Symbolic,
    f: &Factor,
    looped: bool,
) -> (TokenStream, usize) {
    emit_triangular(kkt, sym, f, 0..kkt.size, 0, looped, Forward::Plain)
}

/// The part of the forward sweep L y = P b that sees only the static
/// columns, for a right-hand side that several factorisations share (the
/// finish's steps change W alone): cache_k = y_k for a static column k, and
/// cache_k = b_{perm k} - sum_{j static} L_kj y_j for the others. The sums
/// run in the plain sweep's order, so a solve from the cache gives the plain
/// solve's result bit for bit.
pub(crate) fn emit_forward_static(
    kkt: &Kkt,
    sym: &Symbolic,
    f: &Factor,
    looped: bool,
) -> TokenStream {
    let split = sym.static_columns;
    let mut forward = StageChunks::default();
    for k in 0..kkt.size {
        let (src, at) = (ix(sym.perm[k]), ix(k));
        let mut s = Sum::from(Mono::atom(1.0, quote!(b[#src])));
        for &j in sym.rows[k].iter().filter(|&&j| j < split) {
            let y = ix(j);
            s.sub(
                f.l[&(k, j)]
                    .mono(&quote!(l))
                    .mul(&Mono::atom(1.0, quote!(cache[#y]))),
            );
        }
        let e = s.to_tokens();
        forward.push(kkt.stage[sym.perm[k]], quote!(cache[#at] = #e;));
    }
    forward.finish(looped)
}
