//! Products with blocks of the KKT matrix (K_struct, P, G, E), straight-line.

use super::expr::{ix, Mono, Sum};
use super::roll::StageChunks;
use super::tokens::coef_mono;
use crate::kkt::{Coef, Kkt};
use crate::problem::Problem;
use crate::render::comment;
use proc_macro2::TokenStream;
use quote::quote;

/// Straight-line product out = K_struct v (both triangles, no -W, no regularisation).
/// out = K_struct[rows, cols] v, straight-line: out indexed from `rows.start`,
/// v from `cols.start`. The KKT product, the Hessian product and the G, G'
/// products of the dual path are all blocks of the same matrix.
pub(crate) fn emit_block_product(
    p: &Problem,
    kkt: &Kkt,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
    looped: bool,
) -> (TokenStream, usize) {
    let row0 = rows.start;
    let mut entries: Vec<Vec<(usize, Coef)>> = vec![Vec::new(); rows.len()];
    let mut add = |r: usize, c: usize, v: Coef| {
        if rows.contains(&r) && cols.contains(&c) {
            entries[r - rows.start].push((c - cols.start, v));
        }
    };
    for (i, &c) in kkt.diag.iter().enumerate() {
        if c != Coef::Const(0.0) {
            add(i, i, c);
        }
    }
    for (&(r, c), &v) in &kkt.lower {
        add(r, c, v);
        add(c, r, v);
    }
    let mut chunks = StageChunks::default();
    let mut flops = 0;
    for (r, row) in entries.iter_mut().enumerate() {
        row.sort_by_key(|e| e.0);
        let mut s = Sum::default();
        for &(c, v) in row.iter() {
            let c = ix(c);
            s.add(coef_mono(p, v).mul(&Mono::atom(1.0, quote!(v[#c]))));
        }
        flops += s.flops();
        let e = s.to_tokens();
        let node = r + row0;
        // key: the row's kind and stage, so that a chunk never spans two blocks
        let key = 3 * kkt.stage[node] + kkt.kinds[node] as usize;
        let r = ix(r);
        chunks.push(key, quote!(out[#r] = #e;));
    }
    (chunks.finish(looped), flops)
}

pub(crate) fn emit_product(p: &Problem, kkt: &Kkt, looped: bool) -> (TokenStream, usize) {
    let mut body = comment("rows: z (P, E', G'), then nu (E), then lam (G)");
    let (rows, flops) = emit_block_product(p, kkt, 0..kkt.size, 0..kkt.size, looped);
    body.extend(rows);
    if p.settings.mutation == Some(crate::problem::Mutation::KernelSign) {
        body.extend(quote!(out[0] = -out[0];));
    }
    (body, flops)
}

/// Straight-line product out = P v on the primal variables (the weights, constants).
pub(crate) fn emit_hessian_product(p: &Problem, kkt: &Kkt, looped: bool) -> TokenStream {
    let nz = kkt.num_primal;
    emit_block_product(p, kkt, 0..nz, 0..nz, looped).0
}
