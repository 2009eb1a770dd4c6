//! The numeric LDL' factorisation, emitted column by column in the chosen
//! elimination order, with the spec's constants folded in.

use super::expr::{ix, lit, Mono, Sum};
use super::roll::StageChunks;
use super::sweeps::{emit_triangular, Forward};
use super::tokens::coef_mono;
use super::value_numbering::{names_in, settle, ValueNumbering};
use crate::kkt::{Kkt, NodeKind};
use crate::problem::Problem;
use crate::render::comment;
use crate::symbolic::{pivot_sign, Symbolic};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::HashMap;

/// Smallest pivot magnitude kept by the dynamic regularisation.
pub(crate) const DYNAMIC_REGULARISATION: f64 = 1e-13;

/// A value of the factor: folded at generation time or stored at an index.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Slot {
    Const(f64),
    Stored(usize),
}

impl Slot {
    pub(crate) fn mono(self, array: &TokenStream) -> Mono {
        match self {
            Slot::Const(v) => Mono::constant(v),
            Slot::Stored(i) => {
                let i = ix(i);
                Mono::atom(1.0, quote!(#array[#i]))
            }
        }
    }
}

/// The numeric factorisation, emitted, with the slots it fills.
pub(crate) struct Factor {
    /// Once per solve: the columns that do not see W, and their updates of the later ones.
    pub(crate) static_body: TokenStream,
    /// On the dual path, the part of the once-per-solve work that only the
    /// inequality rows need (L21 and the partial sums of M), split from
    /// `static_body` so that a solve whose unconstrained optimum is feasible
    /// skips it. Empty otherwise.
    pub(crate) coupling_body: TokenStream,
    /// Every iteration: the rest.
    pub(crate) dynamic_body: TokenStream,
    pub(crate) l: HashMap<(usize, usize), Slot>,
    pub(crate) dinv: Vec<Slot>,
    /// W-free partial sums of the trailing columns, by permuted (row, column):
    /// with the inequality rows last these are -G H^-1 G'.
    pub(crate) schur: HashMap<(usize, usize), Mono>,
    pub(crate) stored_l: usize,
    /// Stored entries of H's own factor (the static columns without L21).
    pub(crate) stored_leading: usize,
    /// Stored partial sums handed from the static to the dynamic part.
    pub(crate) stored_partial: usize,
    pub(crate) flops_static: usize,
    pub(crate) flops_dynamic: usize,
}

/// Straight-line LDL' of the regularised KKT matrix in the chosen order.
///
/// Column j (left-looking): t_k = L_jk D_k; D_j = K_jj + reg_j - sum_k L_jk t_k,
/// clamped away from zero with its known sign (dynamic regularisation);
/// L_ij = (K_ij - sum_k L_ik t_k) / D_j.
///
/// Columns before `sym.static_columns` do not depend on W = diag(s / lam):
/// they, and the sums over them that later columns need, are computed once
/// per solve (`partial[..]`); each iteration finishes the remaining columns.
pub(crate) fn emit_factor(p: &Problem, kkt: &Kkt, sym: &Symbolic, looped: bool) -> Factor {
    let first = emit_factor_at(p, kkt, sym, looped, None, None);
    if !looped || !sym.dual {
        return first;
    }
    emit_factor_at(p, kkt, sym, looped, Some(first.stored_leading), None)
}

/// The dynamic part of the factorisation with every inequality row deleted
/// (W = infinity, lam = 0): the factor of the equality-constrained QP, for
/// the finish's first solve, which holds no row. It writes `full`'s slots,
/// with zeros for the rows (D^-1 = 0 and L = 0 below and beside their
/// pivots), so that the plain solves and the refinement work on it as they
/// are; it skips every update a row would make, which the full factor
/// computes at W = DROPPED_ROW_WEIGHT only to add terms of 1e-12.
/// Returns the factorisation's code and the code of the solve from
/// `forward_static`'s cache with that factor, in which the rows' terms,
/// all zero, are left out.
pub(crate) fn emit_factor_rows_deleted(
    p: &Problem,
    kkt: &Kkt,
    sym: &Symbolic,
    looped: bool,
    full: &Factor,
) -> (TokenStream, TokenStream) {
    let f = emit_factor_at(p, kkt, sym, looped, None, Some(full));
    let solve = emit_triangular(kkt, sym, &f, 0..kkt.size, 0, looped, Forward::Cached).0;
    (f.dynamic_body, solve)
}

/// [`emit_factor`] with the entries of L21 (the inequality rows' part of the
/// static columns, dual path) stored from `l21_base` on, after H's own
/// entries, so that a stage's slots in H's factor move by a fixed stride and
/// its columns roll; `None` interleaves them (the first pass, which counts,
/// and unrolled code, where the interleaved layout measured faster: Panda,
/// criterion 9.0 against 10.1 us).
pub(crate) fn emit_factor_at(
    p: &Problem,
    kkt: &Kkt,
    sym: &Symbolic,
    looped: bool,
    l21_base: Option<usize>,
    rows_deleted_from: Option<&Factor>,
) -> Factor {
    let n = kkt.size;
    let (mut static_chunks, mut dynamic_chunks) = (StageChunks::default(), StageChunks::default());
    let mut coupling_chunks = StageChunks::default();
    let split = sym.static_columns;
    let dual = sym.dual;
    let eps = p.settings.regularisation;
    let mut l: HashMap<(usize, usize), Slot> = HashMap::new();
    let mut schur: HashMap<(usize, usize), Mono> = HashMap::new();
    let mut d: Vec<Slot> = Vec::with_capacity(n);
    let mut dinv = Vec::with_capacity(n);
    let (mut static_body, mut dynamic_body) = (TokenStream::new(), TokenStream::new());
    let (mut stored, mut stored_partial) = (0usize, 0usize);
    // H's own entries, and L21's when they have their own range
    let (mut stored_leading, mut stored_l21) = (0usize, l21_base.unwrap_or(0));
    let (mut flops_static, mut flops_dynamic) = (0usize, 0usize);
    let l_arr = quote!(l);
    let lam0 = kkt.num_primal + kkt.num_equalities;
    // the dual path keeps one slot per entry: its L21 has a range of its own
    let mut numbering = (!dual).then(ValueNumbering::default);
    for j in 0..n {
        let node = sym.perm[j];
        let kind = kkt.kinds[node];
        let sign = pivot_sign(kind);
        let is_static = j < split;
        if let Some(full) = rows_deleted_from {
            // only the dynamic columns are emitted; the static part is `full`'s
            if is_static {
                d.push(Slot::Const(0.0));
                dinv.push(full.dinv[j]);
                // for the solve with this factor: `full`'s entries, the rows' as zeros
                for &i in &sym.columns[j] {
                    let row = kkt.kinds[sym.perm[i]] == NodeKind::Inequality;
                    l.insert(
                        (i, j),
                        if row {
                            Slot::Const(0.0)
                        } else {
                            full.l[&(i, j)]
                        },
                    );
                }
                continue;
            }
            if kind == NodeKind::Inequality {
                let jl = ix(j);
                let mut code = quote!(d[#jl] = 0.0; dinv[#jl] = 0.0;);
                for &i in &sym.columns[j] {
                    if let Some(Slot::Stored(at)) = full.l.get(&(i, j)) {
                        let at = ix(*at);
                        code.extend(quote!(l[#at] = 0.0;));
                    }
                    l.insert((i, j), Slot::Const(0.0));
                }
                d.push(Slot::Const(0.0));
                dinv.push(Slot::Const(0.0));
                let mut chunk = comment(&format!("column {j}: row {}, deleted", kkt.labels[node]));
                chunk.extend(quote!({ #code }));
                dynamic_chunks.push(kkt.stage[node], chunk);
                continue;
            }
        }
        if j == split && l21_base.is_some() {
            // the per-iteration entries follow L21's range
            stored = stored_l21;
        }
        let (mut s_col, mut d_col) = (TokenStream::new(), TokenStream::new());
        // the static temporaries, kept apart so that those no statement uses can be left out
        let mut s_temporaries: Vec<(String, TokenStream, usize)> = Vec::new();
        if let Some(n) = numbering.as_mut() {
            n.temporaries.clear();
        }
        // L21 entries of this column, and the t_k they need (restated: `s_col`'s are out of scope)
        let (mut c_col, mut c_ts) = (TokenStream::new(), TokenStream::new());
        let mut t_code: HashMap<usize, TokenStream> = HashMap::new();
        let mut c_needed: std::collections::BTreeSet<usize> = std::collections::BTreeSet::new();
        // t_k = L_jk D_k, in the part that owns column k
        let mut t: HashMap<usize, Mono> = HashMap::new();
        for (position, &k) in sym.rows[j].iter().enumerate() {
            if rows_deleted_from.is_some() && k < split {
                continue;
            }
            let prod = Sum::from(l[&(j, k)].mono(&l_arr).mul(&d[k].mono(&quote!(d))));
            let m = match prod.value() {
                Some(v) => Mono::constant(v),
                None => {
                    // named by position in the row, so that congruent stages match for rolling
                    let name = format_ident!("t{}", position + 1);
                    let e = prod.to_tokens();
                    if k < split {
                        let definition = quote!(let #name = #e;);
                        if let Some(n) = numbering.as_mut() {
                            let text = n.key(&e);
                            n.temporaries.insert(name.to_string(), text);
                        }
                        s_temporaries.push((name.to_string(), definition.clone(), prod.flops()));
                        t_code.insert(k, definition);
                    } else {
                        flops_dynamic += prod.flops();
                        d_col.extend(quote!(let #name = #e;));
                    }
                    Mono::atom(1.0, quote!(#name))
                }
            };
            t.insert(k, m);
        }
        // pivot: the W-free part (diagonal, regularisation, updates from static columns) ...
        let mut pivot_static = Sum::default();
        if kind == NodeKind::Primal {
            pivot_static.add(coef_mono(p, kkt.diag[node]));
        }
        match kind {
            NodeKind::Primal => pivot_static.add(Mono::constant(eps)),
            NodeKind::Equality => pivot_static.add(Mono::constant(-eps)),
            NodeKind::Inequality => {}
        }
        let mut pivot_dynamic = Sum::default();
        for &k in &sym.rows[j] {
            if rows_deleted_from.is_some() && k < split {
                continue;
            }
            let term = l[&(j, k)].mono(&l_arr).mul(&t[&k]);
            if k < split {
                pivot_static.sub(term);
            } else {
                pivot_dynamic.sub(term);
            }
        }
        // ... and the rest: -W_i and the updates from dynamic columns.
        let pivot = if is_static {
            pivot_static
        } else {
            let settled = match rows_deleted_from {
                Some(full) => full.schur[&(j, j)].clone(),
                None => settle(
                    &pivot_static,
                    &mut s_col,
                    &mut stored_partial,
                    &mut flops_static,
                    numbering.as_mut(),
                ),
            };
            schur.insert((j, j), settled.clone());
            let mut full = Sum::from(settled);
            if kind == NodeKind::Inequality {
                let i = ix(node - lam0);
                full.add(Mono::atom(-1.0, quote!(w[#i])));
            }
            full.add_sum(&pivot_dynamic);
            full
        };
        let label = &kkt.labels[node];
        // a pivot that `full` stores is stored here too, for the solves
        let stored_in_full = matches!(rows_deleted_from.map(|f| f.dinv[j]), Some(Slot::Stored(_)));
        match pivot.value().filter(|_| !stored_in_full) {
            Some(v) => {
                let v = if sign * v >= DYNAMIC_REGULARISATION {
                    v
                } else {
                    sign * DYNAMIC_REGULARISATION
                };
                d.push(Slot::Const(v));
                dinv.push(Slot::Const(1.0 / v));
            }
            None => {
                let flops = pivot.flops() + 1;
                let e = pivot.to_tokens();
                let clamp = if sign > 0.0 {
                    quote!(if dj > DELTA { dj } else { DELTA })
                } else {
                    quote!(if dj < -DELTA { dj } else { -DELTA })
                };
                let jl = ix(j);
                let code = quote! {
                    let dj = #e;
                    let dj = #clamp;
                    d[#jl] = dj;
                    dinv[#jl] = 1.0 / dj;
                };
                if is_static {
                    flops_static += flops;
                    s_col.extend(code);
                } else {
                    flops_dynamic += flops;
                    d_col.extend(code);
                }
                d.push(Slot::Stored(j));
                dinv.push(Slot::Stored(j));
            }
        }
        // below the pivot
        for &i in &sym.columns[j] {
            if let Some(Slot::Const(v)) = rows_deleted_from.map(|f| f.l[&(i, j)]) {
                // folded in `full` (no row reaches it): the same constant
                l.insert((i, j), Slot::Const(v));
                continue;
            }
            if rows_deleted_from.is_some() && kkt.kinds[sym.perm[i]] == NodeKind::Inequality {
                // a deleted row's entries: zero, so that its forward value stays finite
                if let Some(Slot::Stored(at)) = rows_deleted_from.and_then(|f| f.l.get(&(i, j))) {
                    let at = ix(*at);
                    d_col.extend(quote!(l[#at] = 0.0;));
                }
                l.insert((i, j), Slot::Const(0.0));
                continue;
            }
            let (a, b) = (sym.perm[i], node);
            let key = if a > b { (a, b) } else { (b, a) };
            let (mut s_sum, mut d_sum) = (Sum::default(), Sum::default());
            if let Some(&c) = kkt.lower.get(&key) {
                s_sum.add(coef_mono(p, c));
            }
            let (mut ri, mut rj) = (sym.rows[i].iter().peekable(), sym.rows[j].iter().peekable());
            while let (Some(&&x), Some(&&y)) = (ri.peek(), rj.peek()) {
                if x == y && rows_deleted_from.is_some() && x < split {
                    // the static columns' part is `full`'s partial sum
                    ri.next();
                    rj.next();
                } else if x == y {
                    let term = l[&(i, x)].mono(&l_arr).mul(&t[&x]);
                    if x < split {
                        if is_static && dual && i >= split {
                            c_needed.insert(x);
                        }
                        s_sum.sub(term);
                    } else {
                        d_sum.sub(term);
                    }
                    ri.next();
                    rj.next();
                } else if x < y {
                    ri.next();
                } else {
                    rj.next();
                }
            }
            let sum = if is_static {
                s_sum
            } else {
                let settled = match rows_deleted_from {
                    Some(full) => full.schur[&(i, j)].clone(),
                    None => settle(
                        &s_sum,
                        &mut s_col,
                        &mut stored_partial,
                        &mut flops_static,
                        numbering.as_mut(),
                    ),
                };
                schur.insert((i, j), settled.clone());
                let mut full = Sum::from(settled);
                full.add_sum(&d_sum);
                full
            };
            // with the rows deleted, an entry goes to `full`'s slot (the solves read it there)
            let full_slot = match rows_deleted_from.map(|f| f.l[&(i, j)]) {
                Some(Slot::Stored(at)) => Some(at),
                _ => None,
            };
            let folded = match (sum.value(), dinv[j]) {
                (Some(v), Slot::Const(di)) if full_slot.is_none() => Some(v * di),
                _ => None,
            };
            match folded {
                Some(v) => {
                    l.insert((i, j), Slot::Const(v));
                }
                None => {
                    let coupling = is_static && dual && i >= split;
                    let e = sum.to_factor_tokens();
                    let factor = match dinv[j] {
                        Slot::Const(di) => lit(di),
                        Slot::Stored(k) => {
                            let k = ix(k);
                            quote!(dinv[#k])
                        }
                    };
                    // a static entry whose value an earlier slot holds
                    let key = match numbering.as_ref() {
                        Some(n) if is_static => Some(format!("{} * {}", n.key(&e), factor)),
                        _ => None,
                    };
                    let known = key
                        .as_ref()
                        .and_then(|key| numbering.as_ref().and_then(|n| n.l.get(key)));
                    if let Some(&idx) = known {
                        l.insert((i, j), Slot::Stored(idx));
                        continue;
                    }
                    let idx = match (full_slot, l21_base) {
                        (Some(at), _) => at,
                        (None, Some(_)) if coupling => {
                            stored_l21 += 1;
                            stored_l21 - 1
                        }
                        (None, _) => {
                            stored += 1;
                            stored - 1
                        }
                    };
                    if is_static && !coupling {
                        stored_leading += 1;
                    }
                    if let (Some(n), Some(key)) = (numbering.as_mut(), key) {
                        n.l.insert(key, idx);
                    }
                    let at = ix(idx);
                    let code = quote!(l[#at] = #e * #factor;);
                    if coupling {
                        flops_static += sum.flops() + 1;
                        c_col.extend(code);
                    } else if is_static {
                        flops_static += sum.flops() + 1;
                        s_col.extend(code);
                    } else {
                        flops_dynamic += sum.flops() + 1;
                        d_col.extend(code);
                    }
                    l.insert((i, j), Slot::Stored(idx));
                }
            }
        }
        let note = format!(
            "column {j}: pivot {label}, {} entries below",
            sym.columns[j].len()
        );
        let stage = kkt.stage[node];
        if !c_col.is_empty() {
            // in rows[j]'s order, as in `s_col`
            for k in &sym.rows[j] {
                if c_needed.contains(k) {
                    if let Some(code) = t_code.get(k) {
                        c_ts.extend(code.clone());
                    }
                }
            }
            let mut code = comment(&format!("column {j}: pivot {label}, its inequality rows"));
            code.extend(quote!({ #c_ts #c_col }));
            coupling_chunks.push(stage, code);
        }
        // with value numbering a temporary may have lost its every use
        let mut used = std::collections::HashSet::new();
        names_in(&s_col, &mut used);
        let mut temporaries = TokenStream::new();
        for (name, definition, flops) in &s_temporaries {
            if numbering.is_none() || used.contains(name) {
                temporaries.extend(definition.clone());
                flops_static += flops;
            }
        }
        if !s_col.is_empty() {
            let mut code = comment(&note);
            code.extend(quote!({ #temporaries #s_col }));
            if dual && !is_static {
                coupling_chunks.push(stage, code);
            } else {
                static_chunks.push(stage, code);
            }
        }
        if !d_col.is_empty() {
            let mut code = comment(&note);
            code.extend(quote!({ #d_col }));
            dynamic_chunks.push(stage, code);
        }
    }
    static_body.extend(static_chunks.finish(looped));
    dynamic_body.extend(dynamic_chunks.finish(looped));
    Factor {
        static_body,
        coupling_body: coupling_chunks.finish(looped),
        dynamic_body,
        l,
        dinv,
        schur,
        stored_l: stored,
        stored_leading,
        stored_partial,
        flops_static,
        flops_dynamic,
    }
}
