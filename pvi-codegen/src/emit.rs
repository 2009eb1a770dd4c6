//! Emission: the checked problem, its KKT structure and the chosen symbolic
//! factorisation become the tokens of one `pub mod <name> { ... }`.
//!
//! The factorisation, the triangular solves and the KKT product are emitted
//! as straight-line code with the spec's weights folded in; the interior-point
//! driver around them is ordinary loops over fixed-size arrays.

use crate::expr::{ix, lit, Mono, Sum};
use crate::ir::Problem;
use crate::kkt::{Coef, Kkt, NodeKind, ParamSource};
use crate::symbolic::{pivot_sign, Symbolic};
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

/// Smallest pivot magnitude kept by the dynamic regularisation.
const DYNAMIC_REGULARISATION: f64 = 1e-13;

/// Counts of the emitted kernels, for the header and `check`.
#[derive(Clone, Debug, Default)]
pub struct KernelStats {
    /// Runtime flops of one numeric factorisation (constants folded).
    pub factor_flops: usize,
    /// Of which once per solve (the part that does not depend on W).
    pub factor_static_flops: usize,
    /// Of which every iteration.
    pub factor_dynamic_flops: usize,
    /// Partial sums stored between the two parts.
    pub stored_partial: usize,
    /// With the dual path: flops of one iteration's trailing solves and M product.
    pub dual_iteration_flops: Option<usize>,
    /// Runtime flops of one LDL' solve.
    pub solve_flops: usize,
    /// Runtime flops of one product with K_struct.
    pub product_flops: usize,
    /// Stored (non-constant) entries of L.
    pub stored_l: usize,
}

impl KernelStats {
    /// Flops of one interior-point iteration: one factorisation, two solves each
    /// with `refinement` refinement passes (a product and a solve), plus the
    /// residual product and O(n) vector work.
    pub fn flops_per_iteration(&self, refinement: u32, vector_work: usize) -> usize {
        if let Some(kernels) = self.dual_iteration_flops {
            return self.factor_dynamic_flops + kernels + vector_work;
        }
        let refined_solve =
            self.solve_flops * (1 + refinement as usize) + refinement as usize * self.product_flops;
        self.factor_dynamic_flops + 2 * refined_solve + self.product_flops + vector_work
    }
}

/// `e' W e` with the spec's weights folded in: one term per nonzero entry of
/// the upper triangle (off-diagonal entries doubled), so a diagonal weight
/// costs one product per component instead of a full double loop.
fn quadratic_form(w: &[Vec<f64>], e: &Ident) -> TokenStream {
    let mut sum = Sum::default();
    for a in 0..w.len() {
        for b in a..w.len() {
            let coef = if a == b { w[a][a] } else { w[a][b] + w[b][a] };
            if coef != 0.0 {
                let (ia, ib) = (ix(a), ix(b));
                sum.add(Mono {
                    coef,
                    factors: vec![quote!(#e[#ia]), quote!(#e[#ib])],
                });
            }
        }
    }
    sum.to_tokens()
}

/// `out[base + a] = -2 (W v)_a` for every component, nonzero weights only:
/// the linear cost of the tracking term (v - ref)' W (v - ref).
fn linear_cost(w: &[Vec<f64>], reference: &TokenStream, base: &Ident) -> TokenStream {
    let mut out = TokenStream::new();
    for (a, row) in w.iter().enumerate() {
        let mut sum = Sum::default();
        for (b, &coef) in row.iter().enumerate() {
            if coef != 0.0 {
                let ib = ix(b);
                sum.add(Mono::atom(-2.0 * coef, quote!(#reference[#ib])));
            }
        }
        let e = sum.to_tokens();
        let at = if a == 0 {
            quote!(#base)
        } else {
            let ia = ix(a);
            quote!(#base + #ia)
        };
        out.extend(quote!(self.q[#at] = #e;));
    }
    out
}

/// A layout comment: a marker statement that `lib.rs` turns into `// text`
/// after formatting (token streams carry no comments).
pub const COMMENT_MARKER: &str = "__pvi_comment";

fn comment(text: &str) -> TokenStream {
    let m = Ident::new(COMMENT_MARKER, Span::call_site());
    quote!(#m!(#text);)
}

/// Where a parameter entry lives in the emitted code.
fn param_tokens(p: &Problem, s: ParamSource) -> TokenStream {
    match s {
        ParamSource::Phi { k, row, col } => {
            let (k, row, col) = (ix(k), ix(row), ix(col));
            if p.time_varying {
                quote!(p.phi[#k][#row][#col])
            } else {
                quote!(p.phi[#row][#col])
            }
        }
        ParamSource::Gamma { k, row, col } => {
            let (k, row, col) = (ix(k), ix(row), ix(col));
            if p.time_varying {
                quote!(p.gamma[#k][#row][#col])
            } else {
                quote!(p.gamma[#row][#col])
            }
        }
        ParamSource::ConstraintRow { k, row, col } => {
            let (k, row, col) = (ix(k), ix(row), ix(col));
            quote!(a_s[#k][#row][#col])
        }
    }
}

fn coef_mono(p: &Problem, c: Coef) -> Mono {
    match c {
        Coef::Const(v) => Mono::constant(v),
        Coef::Param { source, negate } => {
            Mono::atom(if negate { -1.0 } else { 1.0 }, param_tokens(p, source))
        }
    }
}

/// A value of the factor: folded at generation time or stored at an index.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Const(f64),
    Stored(usize),
}

impl Slot {
    fn mono(self, array: &TokenStream) -> Mono {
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
struct Factor {
    /// Once per solve: the columns that do not see W, and their updates of the later ones.
    static_body: TokenStream,
    /// On the dual path, the part of the once-per-solve work that only the
    /// inequality rows need (L21 and the partial sums of M), split from
    /// `static_body` so that a solve whose unconstrained optimum is feasible
    /// skips it. Empty otherwise.
    coupling_body: TokenStream,
    /// Every iteration: the rest.
    dynamic_body: TokenStream,
    l: HashMap<(usize, usize), Slot>,
    dinv: Vec<Slot>,
    /// W-free partial sums of the trailing columns, by permuted (row, column):
    /// with the inequality rows last these are -G H^-1 G'.
    schur: HashMap<(usize, usize), Mono>,
    stored_l: usize,
    /// Stored entries of H's own factor (the static columns without L21).
    stored_leading: usize,
    /// Stored partial sums handed from the static to the dynamic part.
    stored_partial: usize,
    flops_static: usize,
    flops_dynamic: usize,
}

/// A partial sum folded to a constant, or emitted into `partial[idx]`;
/// with `numbering`, a sum whose value an earlier slot already holds
/// reuses it.
fn settle(
    sum: &Sum,
    body: &mut TokenStream,
    stored: &mut usize,
    flops: &mut usize,
    numbering: Option<&mut ValueNumbering>,
) -> Mono {
    match sum.value() {
        Some(v) => Mono::constant(v),
        None => {
            let e = sum.to_tokens();
            if let Some(n) = numbering {
                let key = n.key(&e);
                if let Some(&at) = n.partial.get(&key) {
                    let at = ix(at);
                    return Mono::atom(1.0, quote!(partial[#at]));
                }
                n.partial.insert(key, *stored);
            }
            let at = ix(*stored);
            *stored += 1;
            *flops += sum.flops();
            body.extend(quote!(partial[#at] = #e;));
            Mono::atom(1.0, quote!(partial[#at]))
        }
    }
}

/// Value numbering of the once-per-solve slots: an entry of L or a partial
/// sum whose expression, with the column's temporaries written out, is the
/// text of an earlier one holds the same value (the same operations on the
/// same slots and parameters, in the same order), so it reuses that slot.
/// On a time-invariant spec the interior stages' static columns repeat one
/// stage's values: they are computed once and stored once, which keeps the
/// factor of a long horizon in the L1 cache.
#[derive(Default)]
struct ValueNumbering {
    l: HashMap<String, usize>,
    partial: HashMap<String, usize>,
    /// The current column's temporaries t_k, by name: their expressions.
    temporaries: HashMap<String, String>,
}

impl ValueNumbering {
    /// The expression's text with the column's temporaries substituted.
    fn key(&self, e: &TokenStream) -> String {
        let mut out = String::new();
        self.expand(e, &mut out);
        out
    }

    fn expand(&self, e: &TokenStream, out: &mut String) {
        for tt in e.clone() {
            match tt {
                proc_macro2::TokenTree::Group(g) => {
                    out.push_str(&format!("{:?}<", g.delimiter()));
                    self.expand(&g.stream(), out);
                    out.push('>');
                }
                proc_macro2::TokenTree::Ident(i) => match self.temporaries.get(&i.to_string()) {
                    Some(definition) => {
                        out.push('(');
                        out.push_str(definition);
                        out.push(')');
                    }
                    None => out.push_str(&i.to_string()),
                },
                other => out.push_str(&other.to_string()),
            }
            out.push(' ');
        }
    }
}

/// The identifiers an expression names, at any depth.
fn names_in(e: &TokenStream, out: &mut std::collections::HashSet<String>) {
    for tt in e.clone() {
        match tt {
            proc_macro2::TokenTree::Group(g) => names_in(&g.stream(), out),
            proc_macro2::TokenTree::Ident(i) => {
                out.insert(i.to_string());
            }
            _ => {}
        }
    }
}

/// Emitted statements grouped into one chunk per run of the same stage key,
/// concatenated or rolled into loops over the stages (`roll.rs`).
#[derive(Default)]
struct StageChunks {
    chunks: Vec<TokenStream>,
    key: Option<usize>,
}

impl StageChunks {
    fn push(&mut self, key: usize, code: TokenStream) {
        if self.key != Some(key) {
            self.chunks.push(TokenStream::new());
            self.key = Some(key);
        }
        self.chunks.last_mut().expect("pushed").extend(code);
    }

    fn finish(self, looped: bool) -> TokenStream {
        if looped {
            crate::roll::roll(&self.chunks).0
        } else {
            self.chunks.into_iter().collect()
        }
    }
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
fn emit_factor(p: &Problem, kkt: &Kkt, sym: &Symbolic, looped: bool) -> Factor {
    let first = emit_factor_at(p, kkt, sym, looped, None, None);
    if !looped || !dual_order(kkt, sym) {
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
fn emit_factor_rows_deleted(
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

/// The dual path: the static columns are exactly the cost-and-dynamics block.
fn dual_order(kkt: &Kkt, sym: &Symbolic) -> bool {
    sym.static_columns == kkt.num_primal + kkt.num_equalities && kkt.num_inequalities > 0
}

/// [`emit_factor`] with the entries of L21 (the inequality rows' part of the
/// static columns, dual path) stored from `l21_base` on, after H's own
/// entries, so that a stage's slots in H's factor move by a fixed stride and
/// its columns roll; `None` interleaves them (the first pass, which counts,
/// and unrolled code, where the interleaved layout measured faster: Panda,
/// criterion 9.0 against 10.1 us).
fn emit_factor_at(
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
    let dual = dual_order(kkt, sym);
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

/// Straight-line solve with the block of the factor on the permuted
/// positions `range`: forward (L y = P b), diagonal, backward, with entries
/// of L outside the block left out. `offset` is subtracted from node indices
/// to index `b` and `x` (0 for KKT-ordered vectors).
/// Where a sweep keeps its intermediate values. Unrolled, they are locals
/// (y3, x3), which the compiler keeps in registers; looped, they live in one
/// array so that a stage's body can be indexed: the backward sweep
/// overwrites y_k with x_k in place (x_k needs y_k and the x_i after it
/// only), which keeps a long horizon's solve within the L1 cache.
struct SweepValues {
    looped: bool,
    start: usize,
}

impl SweepValues {
    fn declare(&self, len: usize) -> TokenStream {
        if self.looped {
            let len = ix(len);
            quote!(let mut vs = [0.0f64; #len];)
        } else {
            TokenStream::new()
        }
    }

    fn value(&self, name: &str, k: usize) -> TokenStream {
        if self.looped {
            let i = ix(k - self.start);
            quote!(vs[#i])
        } else {
            let id = format_ident!("{}{}", name, k);
            quote!(#id)
        }
    }

    fn define(&self, target: TokenStream, e: TokenStream) -> TokenStream {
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
fn emit_backward(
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
enum Forward {
    /// From b: y_k = b_{perm k} - sum_j L_kj y_j.
    Plain,
    /// From [`emit_forward_static`]'s cache of b, which holds y_k for the
    /// static columns k and b_{perm k} - sum_{j static} L_kj y_j for the rest.
    Cached,
}

fn emit_triangular(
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
    let mut flops = 0;
    let mut forward = StageChunks::default();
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
        flops += s.flops();
        forward.push(
            kkt.stage[sym.perm[k]],
            values.define(values.value("y", k), s.to_tokens()),
        );
    }
    body.extend(forward.finish(looped));
    body.extend(comment("backward: x_k = y_k / D_k - sum_i L_ik x_i"));
    let base = |k: usize| {
        Sum::from(
            f.dinv[k]
                .mono(&quote!(dinv))
                .mul(&Mono::atom(1.0, values.value("y", k))),
        )
    };
    let (backward, backward_flops) = emit_backward(kkt, sym, f, range, offset, &values, &base);
    body.extend(backward);
    (body, flops + backward_flops)
}

/// x = H^-1 [G' lam; 0] from the static factor alone: with the inequality
/// rows last, L_21 D_11 L_11' = G, so H^-1 G' = L_11^-T L_21'. A product
/// with the stored rows L_21 and one backward sweep: half an H-solve.
fn emit_h_solve_gt(kkt: &Kkt, sym: &Symbolic, f: &Factor, looped: bool) -> TokenStream {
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
fn emit_solve(kkt: &Kkt, sym: &Symbolic, f: &Factor, looped: bool) -> (TokenStream, usize) {
    emit_triangular(kkt, sym, f, 0..kkt.size, 0, looped, Forward::Plain)
}

/// The part of the forward sweep L y = P b that sees only the static
/// columns, for a right-hand side that several factorisations share (the
/// finish's steps change W alone): cache_k = y_k for a static column k, and
/// cache_k = b_{perm k} - sum_{j static} L_kj y_j for the others. The sums
/// run in the plain sweep's order, so a solve from the cache gives the plain
/// solve's result bit for bit.
fn emit_forward_static(kkt: &Kkt, sym: &Symbolic, f: &Factor, looped: bool) -> TokenStream {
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

/// Straight-line product out = K_struct v (both triangles, no -W, no regularisation).
/// out = K_struct[rows, cols] v, straight-line: out indexed from `rows.start`,
/// v from `cols.start`. The KKT product, the Hessian product and the G, G'
/// products of the dual path are all blocks of the same matrix.
fn emit_block_product(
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

fn emit_product(p: &Problem, kkt: &Kkt, looped: bool) -> (TokenStream, usize) {
    let mut body = comment("rows: z (P, E', G'), then nu (E), then lam (G)");
    let (rows, flops) = emit_block_product(p, kkt, 0..kkt.size, 0..kkt.size, looped);
    body.extend(rows);
    (body, flops)
}

/// The dual kernels, when the inequality rows come last (Schur order):
/// x = H^-1 b on the leading block, x = (-W - M)^-1 b on the trailing one,
/// and out = M v with M = G H^-1 G' from the once-per-solve partial sums.
struct DualKernels {
    h_solve: TokenStream,
    h_solve_gt: TokenStream,
    lam_solve: TokenStream,
    m_mul: TokenStream,
    /// m[a][b] = M_ab for the structurally nonzero entries (the rest stay zero).
    m_fill: TokenStream,
    /// G' lam: the block of K_struct between lam and z (G z is `Kernels::rows`).
    gt_mul: TokenStream,
    /// Flops of one dual iteration's kernels (two trailing solves, one M product).
    flops: usize,
}

fn emit_dual_kernels(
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

/// Straight-line product out = P v on the primal variables (the weights, constants).
fn emit_hessian_product(p: &Problem, kkt: &Kkt, looped: bool) -> TokenStream {
    let nz = kkt.num_primal;
    emit_block_product(p, kkt, 0..nz, 0..nz, looped).0
}

/// The workspace a dynamic factorisation (`factor_dynamic`,
/// `factor_rows_deleted`) names.
fn dynamic_slots() -> TokenStream {
    quote! {
        let w = &self.w;
        let l = &mut self.l;
        let partial = &self.partial;
        let d = &mut self.dd;
        let dinv = &mut self.dinv;
    }
}

/// Whether the module has the full path's active-set finish: not on the
/// dual path (it has its own), not without rows, and not with soft rows
/// (from the unconstrained optimum, a slack with a linear cost and no row
/// is unbounded: it ended 16 of 900 soft_rows solves).
fn has_full_finish(p: &Problem, kkt: &Kkt, is_dual: bool) -> bool {
    !is_dual && kkt.num_inequalities > 0 && p.soft_rows.is_none()
}

/// The active-set finish of the full path: the method, and its one attempt,
/// from the unconstrained optimum, before any interior-point step.
///
/// Consecutive QPs of a control loop are alike, so the finish remembers: after
/// FINISH_MISSES_TOLERATED attempts in a row that held rows and failed, it
/// only takes its first solve (which ends the solves with no row active),
/// and tries in full again every FINISH_RETRY_PERIOD solves. Either way the
/// answer passes the same convergence test; the time and the iteration count
/// depend on the memory, within the same bound.
///
/// One attempt only: each of its steps costs a factorisation, and tries
/// inside the interior-point loop (at each new predicted active set, as the
/// dual path does for the price of a k x k solve) ended 6 of 760 bounded_rows
/// solves for up to six factorisations each.
///
/// `held_row_weight` is the W of a held row in the factorisation: 0 when
/// every row is pivoted after its variables
/// ([`Symbolic::rows_follow_their_variables`]), so that the factor is
/// exact and the refinement usually stops at its first residual; else a
/// small positive weight, refined away.
fn full_finish_code(kernels: &Kernels) -> (TokenStream, TokenStream) {
    let (forward_static, solve_cached) = (&kernels.forward_static, &kernels.solve_cached);
    let (factor_rows_deleted, solve_rows_deleted) =
        (&kernels.factor_rows_deleted, &kernels.solve_rows_deleted);
    let slots = dynamic_slots();
    // the generator's estimates count the same bound (`symbolic::FINISH_REFINEMENT_PASSES`)
    let passes = proc_macro2::Literal::u64_unsuffixed(crate::symbolic::FINISH_REFINEMENT_PASSES);
    // Debug writes 0.0 and 1e-8 where Display would write 0.00000001
    let held_row_weight: proc_macro2::Literal = format!("{:?}", kernels.held_row_weight)
        .parse()
        .expect("a float's Debug form is a Rust literal");
    let method = quote! {
        /// The forward sweep of b over the static columns, which the
        /// finish's factorisations share: cache_k = y_k for a static k, and
        /// b_{perm k} - sum_{j static} L_kj y_j for the others (by permuted position).
        fn forward_static(l: &[f64; NL], b: &[f64; NK], cache: &mut [f64; NK]) {
            #forward_static
        }

        /// The dynamic part of the factorisation with every row deleted
        /// (W = infinity, lam = 0), into the full factor's slots: the
        /// equality-constrained QP's factor, for a step that holds no row.
        fn factor_rows_deleted(&mut self) {
            #slots
            #factor_rows_deleted
        }

        /// `solve_cached` with `factor_rows_deleted`'s factor: the rows' terms,
        /// all zero there, left out (lam = 0).
        fn solve_rows_deleted(l: &[f64; NL], dinv: &[f64; NK], cache: &[f64; NK], x: &mut [f64; NK]) {
            #solve_rows_deleted
        }

        /// x = K^-1 b from `forward_static`'s cache of b: the dynamic
        /// columns' forward sweep and the backward sweep (the plain solve's
        /// result, bit for bit, with less work).
        fn solve_cached(l: &[f64; NL], dinv: &[f64; NK], cache: &[f64; NK], x: &mut [f64; NK]) {
            #solve_cached
        }

        /// The active-set finish on the full KKT system (the crossover of
        /// interior-point practice). With the rows A held as equalities
        /// (W_A = 0) and the others dropped (W_I = DROPPED_ROW_WEIGHT, so that
        /// lam_I = (G_I z - h_I) / W_I is negligible), one factorisation of the
        /// chosen order and a refined solve give the optimum of the QP with
        /// G_A z = h_A. When lam_A >= 0 and s_I = h_I - G_I z >= 0 it is the
        /// optimum of the QP, complementarity exact; where not, the rows that
        /// break it change sides and the solve is repeated (primal-dual
        /// active-set steps), at most `steps` solves. Each costs one
        /// factorisation and a refined solve, linear in the horizon in the
        /// stage-wise order. Returns the residuals when the full test passes;
        /// otherwise None, and `initialise` sets the iterate afresh.
        fn full_finish(&mut self, p: &Params, guess: &[bool; NI], steps: usize) -> Option<Residuals> {
            /// W of a dropped row: lam_i = (G_i z - h_i) / W_i.
            const DROPPED_ROW_WEIGHT: f64 = 1e12;
            /// W of a held row in the factorisation (the refinement is against W = 0):
            /// 0 when every row is pivoted after its variables (its pivot is then nonzero).
            const HELD_ROW_WEIGHT: f64 = #held_row_weight;
            /// Refinement passes per solve, at most (they stop at `refined_enough`).
            const FINISH_REFINEMENT_STEPS: u32 = #passes;
            let primal_scale = self.primal_scale;
            let mut active = *guess;
            __pvi_comment!("the right-hand side does not change with W: its sweep over the static columns is shared by every step");
            self.qp_rhs();
            Self::forward_static(&self.l, &self.rhs, &mut self.forward);
            for _ in 0..steps {
                __pvi_comment!("factorised with W_A = HELD_ROW_WEIGHT, refined against W_A = 0");
                for i in 0..NI { self.w[i] = if active[i] { HELD_ROW_WEIGHT } else { DROPPED_ROW_WEIGHT }; }
                let holds = active.iter().any(|&a| a);
                __pvi_comment!("no row held: the rows are deleted from the factor rather than weighted by DROPPED_ROW_WEIGHT, which skips their updates");
                if holds { self.factor_dynamic(); } else { self.factor_rows_deleted(); }
                for i in 0..NI { if active[i] { self.w[i] = 0.0; } }
                if holds { Self::solve_cached(&self.l, &self.dinv, &self.forward, &mut self.step); } else { Self::solve_rows_deleted(&self.l, &self.dinv, &self.forward, &mut self.step); }
                __pvi_comment!("with W_A = 0 in the factor the plain solve is exact but for rounding: it judges the rows, and only the last active set's solve is refined (then judged again)");
                let mut refined = HELD_ROW_WEIGHT != 0.0;
                if refined { self.refine(p, FINISH_REFINEMENT_STEPS, self.refined_enough()); }
                let mut gz = [0.0; NI];
                let changed = loop {
                    __pvi_comment!("G z: the rows' block of K_struct alone");
                    rows_mul(p, &self.a_s, &self.step, &mut gz);
                    let mut changed = false;
                    for i in 0..NI {
                        let excess = gz[i] - self.h[i];
                        let keeps = if active[i] { self.step[NZ + NE + i] >= 0.0 } else { excess <= TOLERANCE * primal_scale };
                        if !keeps {
                            active[i] = !active[i];
                            changed = true;
                        }
                    }
                    if changed || refined { break changed; }
                    if !holds {
                        __pvi_comment!("the dropped rows' multipliers of the system the refinement measures (W = DROPPED_ROW_WEIGHT), which the deleted rows' solve leaves at 0");
                        for i in 0..NI { self.step[NZ + NE + i] = (gz[i] - self.h[i]) / DROPPED_ROW_WEIGHT; }
                    }
                    self.refine(p, FINISH_REFINEMENT_STEPS, self.refined_enough());
                    refined = true;
                };
                if changed { continue; }
                self.z.copy_from_slice(&self.step[..NZ]);
                self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
                for i in 0..NI {
                    self.lam[i] = if active[i] { self.step[NZ + NE + i] } else { 0.0 };
                    self.s[i] = (self.h[i] - gz[i]).max(0.0);
                }
                __pvi_comment!("finite, too: with hostile parameters the scales of the test can be infinite");
                if all_finite(self.z.iter()) && all_finite(self.nu.iter()) && all_finite(self.lam.iter()) {
                    let r = self.residuals(p);
                    if self.converged(&r) { return Some(r); }
                }
                return None;
            }
            None
        }

        /// The solves the finish may take in this solve, which it counts:
        /// ACTIVE_SET_STEPS after the first solve, with no row held (which the
        /// dual path gets from H alone); only that first solve while the finish
        /// keeps missing, retried every FINISH_RETRY_PERIOD solves.
        fn finish_steps(&mut self) -> usize {
            /// Failed full attempts in a row after which only the first solve is
            /// taken, and the solves between full retries.
            const FINISH_MISSES_TOLERATED: u32 = 3;
            const FINISH_RETRY_PERIOD: u32 = 4;
            let retry = self.finish_skipped >= FINISH_RETRY_PERIOD;
            let steps = if self.finish_misses < FINISH_MISSES_TOLERATED || retry { ACTIVE_SET_STEPS + 1 } else { 1 };
            if steps > 1 { self.finish_skipped = 0; } else { self.finish_skipped += 1; }
            steps
        }
    };
    let first = quote! {
        __pvi_comment!("the active-set finish from the unconstrained optimum (no row held, unless the guess was that optimum), before any interior-point step: the rows it violates are held next");
        let steps = self.finish_steps();
        let finished = self.full_finish(p, &held_first, steps - first_solved as usize);
        let held = self.lam.iter().any(|&v| v != 0.0);
        if let Some(r) = finished {
            if held { self.finish_misses = 0; }
            self.extract(p, Status::Solved, if held { 1 } else { 0 }, &r);
            return &self.solution;
        }
        if steps > 1 { self.finish_misses = self.finish_misses.saturating_add(1); }
    };
    (method, first)
}

/// The solver methods of the dual path (only emitted with the Schur order).
/// `g_mul` is the rows' block product shared with the full path (`Kernels::rows`).
fn dual_solver_code(k: &DualKernels, g_mul: &TokenStream) -> TokenStream {
    let (h_solve, lam_solve, m_mul, m_fill) = (&k.h_solve, &k.lam_solve, &k.m_mul, &k.m_fill);
    let h_solve_gt = &k.h_solve_gt;
    let gt_mul = &k.gt_mul;
    quote! {
        /// x = H^-1 b on the cost-and-dynamics block (b, x in KKT order; lam part ignored).
        fn h_solve(l: &[f64; NL], dinv: &[f64; NK], b: &[f64; NK], x: &mut [f64; NK]) {
            #h_solve
        }

        /// x = H^-1 [G' lam; 0] on the cost-and-dynamics block (x in KKT order), as
        /// L_11^-T L_21' lam: half an H-solve.
        fn h_solve_gt(l: &[f64; NL], lam: &[f64; NI], x: &mut [f64; NK]) {
            #h_solve_gt
        }

        /// x = (-W - M)^-1 b, M = G H^-1 G', with the per-iteration factor.
        fn lam_solve(l: &[f64; NL], dinv: &[f64; NK], b: &[f64; NI], x: &mut [f64; NI]) {
            #lam_solve
        }

        /// out = G v: the (row-scaled) inequality rows on z.
        fn g_mul(p: &Params, a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NZ], out: &mut [f64; NI]) {
            #g_mul
        }

        /// out = G' v: the inequality rows' transpose on the multipliers.
        fn gt_mul(p: &Params, a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NI], out: &mut [f64; NZ]) {
            #gt_mul
        }

        /// out = M v, M = G H^-1 G' (from the once-per-solve factorisation).
        fn m_mul(partial: &[f64; NP], v: &[f64; NI], out: &mut [f64; NI]) {
            #m_mul
        }

        /// m = M = G H^-1 G', dense (from the once-per-solve partial sums).
        fn m_fill(partial: &[f64; NP], m: &mut [[f64; NM]; NM]) {
            #m_fill
        }

        /// Mehrotra's starting point from x, with s = -unit x and lam = x (the
        /// solution of the KKT system with W = unit I): both shifted into the
        /// orthant by 1.5 times their most negative entry, then centred,
        /// s += s'lam / (2 sum lam) and lam += s'lam / (2 sum s); s = lam = 1 when
        /// that is degenerate (x = 0).
        fn mehrotra_start(x: &[f64; NI], unit: f64, s: &mut [f64; NI], lam: &mut [f64; NI]) {
            let (mut min_s, mut min_lam) = (f64::INFINITY, f64::INFINITY);
            for i in 0..NI {
                min_s = min_s.min(-unit * x[i]);
                min_lam = min_lam.min(x[i]);
            }
            let shift_s = (-1.5 * min_s).max(0.0);
            let shift_lam = (-1.5 * min_lam).max(0.0);
            let (mut sum_s, mut sum_lam, mut s_lam) = (0.0, 0.0, 0.0);
            for i in 0..NI {
                s[i] = -unit * x[i] + shift_s;
                lam[i] = x[i] + shift_lam;
                sum_s += s[i];
                sum_lam += lam[i];
                s_lam += s[i] * lam[i];
            }
            if s_lam > 0.0 && sum_s > 0.0 && sum_lam > 0.0 && s_lam < f64::INFINITY {
                let (centre_s, centre_lam) = (0.5 * s_lam / sum_lam, 0.5 * s_lam / sum_s);
                for i in 0..NI {
                    s[i] += centre_s;
                    lam[i] += centre_lam;
                }
            } else {
                *s = [1.0; NI];
                *lam = [1.0; NI];
            }
        }

        /// The active set predicted by the iterate: the rows with delta lam_i > s_i
        /// (delta converts a multiplier to a slack's units).
        fn predicted_active(&self, delta: f64) -> [bool; NI] {
            let mut active = [false; NI];
            for i in 0..NI { active[i] = delta * self.lam[i] > self.s[i]; }
            active
        }

        /// x_A = M_AA^-1 b_A from the factor of `factor_active` (k active rows, listed in `rows`).
        fn active_solve(&self, rows: &[usize; NI], k: usize, b: &[f64; NI], x: &mut [f64; NI]) {
            let (f, k) = (&self.m_active, k.min(NI));
            let mut y = [0.0; NI];
            for a in 0..k {
                let mut v = b[rows[a]];
                for c in 0..a { v -= f[a][c] * y[c]; }
                y[a] = v;
            }
            for a in (0..k).rev() {
                let mut v = y[a] / f[a][a];
                for c in a + 1..k { v -= f[c][a] * x[rows[c]]; }
                x[rows[a]] = v;
            }
        }

        /// LDL' of M_AA in `m_active` (L strictly below the diagonal, D on it);
        /// false when a pivot is not clearly positive (dependent active rows:
        /// left to the interior point).
        fn factor_active(&mut self, rows: &[usize; NI], k: usize) -> bool {
            let (f, k) = (&mut self.m_active, k.min(NI));
            for a in 0..k {
                for b in 0..a {
                    let mut v = self.m_dense[rows[a]][rows[b]];
                    for c in 0..b { v -= f[a][c] * f[c][c] * f[b][c]; }
                    f[a][b] = v / f[b][b];
                }
                let mut v = self.m_dense[rows[a]][rows[a]];
                for c in 0..a { v -= f[a][c] * f[c][c] * f[a][c]; }
                if !(v > 1e-10 * self.m_dense[rows[a]][rows[a]]) { return false; }
                f[a][a] = v;
            }
            true
        }

        /// The active-set finish (the crossover of interior-point practice). With
        /// the rows A held as equalities and the rest dropped, the KKT conditions
        /// are M_AA lam_A = -c_A, lam_I = 0, s_A = 0, s_I = c_I + M_IA lam_A.
        /// When lam_A >= 0 and s_I >= 0 that point is the optimum, complementarity
        /// exact; where not, the rows that break it change sides and the test is
        /// repeated (primal-dual active-set steps, no H-solve, at most
        /// MULTIPLIER_SPACE_STEPS). z follows by the recovery, and up to two passes
        /// lam_A += M_AA^-1 (G_A z - h_A) remove the difference between the factor's
        /// M and the exact one, until the active rows hold to the tolerance and
        /// lam_A' |G_A z - h_A| <= tol max(1, objective_floor), the true
        /// complementarity (the reported s is the consistent max(h - G z, 0)).
        /// Returns the residuals when the full test passes; otherwise the
        /// iterate (s, lam) is left as it was. A set whose recovery failed is
        /// not recovered again, and a solve spends at most FINISH_RECOVERIES.
        fn active_set_finish(&mut self, p: &Params, predicted: &[bool; NI], objective_floor: f64) -> Option<Residuals> {
            let primal_scale = self.primal_scale;
            let mut minus_c = [0.0; NI];
            for i in 0..NI { minus_c[i] = -self.c_dual[i]; }
            let mut active = *predicted;
            let (mut rows, mut k) = ([0usize; NI], 0usize);
            let mut lam = [0.0; NI];
            let mut fits = false;
            __pvi_comment!("in the multipliers' space first (no H-solve): lam_A >= 0 and s_I = c_I + M_IA lam_A >= 0; the rows that break it change sides (a primal-dual active-set step), at most MULTIPLIER_SPACE_STEPS times");
            for _ in 0..MULTIPLIER_SPACE_STEPS {
                k = 0;
                for i in 0..NI {
                    if active[i] { rows[k] = i; k += 1; }
                }
                lam = [0.0; NI];
                if k > 0 {
                    if !self.factor_active(&rows, k) { return None; }
                    self.active_solve(&rows, k, &minus_c, &mut lam);
                }
                let mut m_lam = [0.0; NI];
                Self::m_mul(&self.partial, &lam, &mut m_lam);
                let mut changed = false;
                for i in 0..NI {
                    let keeps = if active[i] { lam[i] >= 0.0 } else { self.c_dual[i] + m_lam[i] >= -TOLERANCE * primal_scale };
                    if !keeps {
                        active[i] = !active[i];
                        changed = true;
                    }
                }
                if !changed {
                    fits = true;
                    break;
                }
            }
            if !fits || k == 0 { return None; }
            __pvi_comment!("the recovery costs about two H-solves: not for a set that failed it already, and at most FINISH_RECOVERIES times per solve");
            if active == self.finish_failed || self.finish_recoveries >= FINISH_RECOVERIES { return None; }
            self.finish_recoveries += 1;
            let (iterate_s, iterate_lam) = (self.s, self.lam);
            self.lam = lam;
            let mut checked = self.recover(p, true);
            let mut g_z = [0.0; NI];
            let mut excess = [0.0; NI];
            for pass in 0..=2 {
                Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                let (mut worst, mut complementarity) = (0.0f64, 0.0f64);
                for i in 0..NI {
                    excess[i] = g_z[i] - self.h[i];
                    if active[i] {
                        worst = worst.max(abs(excess[i]));
                        complementarity += self.lam[i] * abs(excess[i]);
                    }
                }
                __pvi_comment!("the active rows held to the full test's tolerances: the residual, and lam' |G z - h| (the gap the test will see, and by which much the objective moves); or no pass left");
                let held = worst <= TOLERANCE * primal_scale && abs(complementarity) <= TOLERANCE * objective_floor;
                if held || pass == 2 { break; }
                __pvi_comment!("refinement on the active rows: M_AA dlam_A = G_A z - h_A, [z; nu] -= H^-1 [G' dlam; 0] (half an H-solve)");
                let mut dlam = [0.0; NI];
                self.active_solve(&rows, k, &excess, &mut dlam);
                Self::h_solve_gt(&self.l, &dlam, &mut self.corr);
                for i in 0..NZ { self.z[i] -= self.corr[i]; }
                for i in 0..NE { self.nu[i] -= self.corr[NZ + i]; }
                for i in 0..NI { self.lam[i] += dlam[i]; }
                checked = false;
            }
            let mut feasible = true;
            for i in 0..NI {
                self.s[i] = (-excess[i]).max(0.0);
                feasible &= self.lam[i] >= 0.0 && self.lam[i] < f64::INFINITY;
            }
            __pvi_comment!("finite, too: with hostile parameters the scales of the test can be infinite");
            if feasible && all_finite(self.z.iter()) && all_finite(self.nu.iter()) {
                let r = if checked { self.residuals_checked(p, &g_z) } else { self.residuals(p) };
                if self.converged(&r) { return Some(r); }
            }
            self.finish_failed = active;
            self.s = iterate_s;
            self.lam = iterate_lam;
            None
        }

        /// H's factor, unless this solve has it already: a guess that is the
        /// optimum (the references of a controller that follow the dynamics,
        /// every row satisfied) is checked by one product and needs no factor.
        fn ensure_leading(&mut self, p: &Params) {
            if !self.leading_factored {
                self.factor_leading(p);
                self.leading_factored = true;
            }
        }

        /// One refinement pass of `step` as the solution of H step = rhs,
        /// against the unregularised matrix; only the residual's product when
        /// the step is `refined_enough` already (the references followed the
        /// dynamics, or H's factor is exact to rounding). True when it left
        /// `step` as it was: `kres` is then rhs - H step, which
        /// `residuals_checked` reuses.
        fn h_refine(&mut self, p: &Params) -> bool {
            kkt_mul(p, &self.a_s, &self.step, &mut self.kres);
            for i in 0..NZ + NE { self.kres[i] = self.rhs[i] - self.kres[i]; }
            for i in 0..NI { self.kres[NZ + NE + i] = 0.0; }
            if norm_inf(&self.kres) <= self.refined_enough() { return true; }
            self.ensure_leading(p);
            Self::h_solve(&self.l, &self.dinv, &self.kres, &mut self.corr);
            for i in 0..NZ + NE { self.step[i] += self.corr[i]; }
            false
        }

        /// `residuals` without its KKT product, for [z; nu] = step just
        /// checked by `h_refine` (true) against rhs = [-q - G'lam; d]: then
        /// (r_z, r_nu) = -(rhs - H step) = (Pz + q + E'nu + G'lam, Ez - d),
        /// and r_lam = G z + s - h from g_z = G z.
        fn residuals_checked(&mut self, p: &Params, g_z: &[f64; NI]) -> Residuals {
            for i in 0..NZ + NE { self.res[i] = -self.kres[i]; }
            for i in 0..NI { self.res[NZ + NE + i] = g_z[i] + self.s[i] - self.h[i]; }
            self.summarise(p)
        }

        /// [z; nu] = H^-1 [-q - G' lam; d]: the minimiser of the Lagrangian at lam.
        /// By linearity [z; nu](lam) = [z; nu](0) - H^-1 [G' lam; 0], the second
        /// term from the static factor (half an H-solve); the refinement is
        /// against the right-hand side itself. True when the refinement's
        /// check holds for the recovered point (see `h_refine`).
        fn recover(&mut self, p: &Params, refine: bool) -> bool {
            let mut g_lam = [0.0; NZ];
            Self::gt_mul(p, &self.a_s, &self.lam, &mut g_lam);
            for i in 0..NZ { self.rhs[i] = -self.q[i] - g_lam[i]; }
            for i in 0..NE { self.rhs[NZ + i] = self.d[i]; }
            for i in 0..NI { self.rhs[NZ + NE + i] = 0.0; }
            Self::h_solve_gt(&self.l, &self.lam, &mut self.corr);
            for i in 0..NZ + NE { self.step[i] = self.unconstrained[i] - self.corr[i]; }
            for i in NZ + NE..NK { self.step[i] = 0.0; }
            let checked = refine && self.h_refine(p);
            self.z.copy_from_slice(&self.step[..NZ]);
            self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
            checked
        }

        /// The Farkas test of the full method at (z(lam), nu(lam), lam), where
        /// E'nu + G'lam = -(P z + q): checked every tenth iteration, as it costs an H-solve.
        fn dual_infeasible(&mut self, p: &Params) -> bool {
            self.recover(p, false);
            let mut pz = [0.0; NZ];
            hessian_mul(&self.z, &mut pz);
            let mut stationarity = 0.0f64;
            for i in 0..NZ { stationarity = stationarity.max(abs(pz[i] + self.q[i])); }
            let certificate = -(dot(&self.d, &self.nu) + dot(&self.h, &self.lam));
            let mut z_norm = 1.0;
            for &v in self.z.iter() { z_norm += abs(v); }
            certificate > 0.0 && stationarity * z_norm <= INFEASIBILITY_TOLERANCE * certificate
        }

        /// The interior-point method on the multipliers alone. With z(lam) the
        /// minimiser of the Lagrangian over the dynamics, the slacks are
        /// s = c + M lam (c = h - G z_unc, M = G H^-1 G'), and each Newton
        /// step solves (M + W) dlam = r - r_c / lam: an NI x NI system, whose
        /// factor is the trailing block of the KKT factor. Stationarity and
        /// the dynamics hold by construction; z is recovered at the end.
        fn solve_dual(&mut self, p: &Params) -> (Status, u32, Residuals) {
            __pvi_comment!("H alone first, and only once a solve with it is needed: the inequality rows' part of the factor waits until some row is violated");
            self.leading_factored = false;
            __pvi_comment!("unconstrained optimum: H [z; nu] = [-q; d]");
            for i in 0..NZ { self.rhs[i] = -self.q[i]; }
            for i in 0..NE { self.rhs[NZ + i] = self.d[i]; }
            for i in 0..NI { self.rhs[NZ + NE + i] = 0.0; }
            __pvi_comment!("first guess: the references with nu = 0, the optimum itself when they follow the dynamics (as the controller builds them)");
            let mut z_unc = reference_guess(p);
            __pvi_comment!("one refinement step from the guess: a product, and an H-solve unless the guess is the optimum already (then it needs no factor)");
            self.step[..NZ].copy_from_slice(&z_unc);
            for i in NZ..NK { self.step[i] = 0.0; }
            let mut checked = self.h_refine(p);
            z_unc.copy_from_slice(&self.step[..NZ]);
            let mut g_z = [0.0; NI];
            Self::g_mul(p, &self.a_s, &z_unc, &mut g_z);
            for i in 0..NI { self.c_dual[i] = self.h[i] - g_z[i]; }
            if self.c_dual.iter().all(|&c| c >= 0.0) {
                __pvi_comment!("the unconstrained optimum satisfies every row: with lam = 0 it is the solution, if the full test agrees");
                self.lam = [0.0; NI];
                __pvi_comment!("refined once from the guess; one more pass if the full test asks for it");
                for pass in 0..2 {
                    if pass > 0 {
                        checked = self.h_refine(p);
                    }
                    self.z.copy_from_slice(&self.step[..NZ]);
                    self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
                    Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                    for i in 0..NI { self.s[i] = self.h[i] - g_z[i]; }
                    let r = if checked { self.residuals_checked(p, &g_z) } else { self.residuals(p) };
                    if self.s.iter().all(|&v| v >= 0.0) && self.converged(&r) {
                        return (Status::Solved, 0, r);
                    }
                }
            }
            __pvi_comment!("[z; nu] at lam = 0 (refined if the shortcut above was tried), for the recovery; from here on every part needs H's factor");
            self.ensure_leading(p);
            self.unconstrained.copy_from_slice(&self.step);
            let f_unc = objective(p, &z_unc);
            let objective_floor = (1.0f64).max(f_unc);
            self.factor_coupling(p);
            Self::m_fill(&self.partial, &mut self.m_dense);
            __pvi_comment!("first the finish from the rows the unconstrained optimum violates, before any interior-point work");
            self.finish_failed = [false; NI];
            self.finish_recoveries = 0;
            let mut violated = [false; NI];
            for i in 0..NI { violated[i] = self.c_dual[i] < 0.0; }
            if let Some(r) = self.active_set_finish(p, &violated, objective_floor) {
                return (Status::Solved, 1, r);
            }
            __pvi_comment!("delta, the mean of diag M, puts lam and s in each other's units (s ~ M lam)");
            let mut delta = 0.0;
            for i in 0..NI { delta += self.m_dense[i][i]; }
            delta /= NI as f64;
            if !(delta > 0.0) { delta = 1.0; }
            __pvi_comment!("start (Mehrotra's): (M + delta I) x = -c gives s = -delta x, lam = x; shift both into the orthant, then centre");
            self.w = [delta; NI];
            self.factor_dynamic();
            Self::lam_solve(&self.l, &self.dinv, &self.c_dual, &mut self.dlam);
            Self::mehrotra_start(&self.dlam, delta, &mut self.s, &mut self.lam);
            let primal_scale = self.primal_scale;
            let mut status = Status::MaxIterations;
            let mut iterations = 0u32;
            let mut m_lam = [0.0; NI];
            let mut tried = violated;
            loop {
                __pvi_comment!("a new predicted active set: try the finish (it fails cheaply, before any H-solve, when the prediction is wrong)");
                let active = self.predicted_active(delta);
                if active != tried {
                    tried = active;
                    if let Some(r) = self.active_set_finish(p, &active, objective_floor) {
                        return (Status::Solved, iterations + 1, r);
                    }
                }
                Self::m_mul(&self.partial, &self.lam, &mut m_lam);
                for i in 0..NI { self.r_dual[i] = self.s[i] - self.c_dual[i] - m_lam[i]; }
                let gap = dot(&self.s, &self.lam);
                let curvature = dot(&self.lam, &m_lam);
                if norm_inf(&self.r_dual) <= TOLERANCE * primal_scale && gap <= TOLERANCE * (1.0f64).max(abs(f_unc) + abs(curvature)) {
                    status = Status::Solved;
                    break;
                }
                if iterations >= 10 && iterations % 10 == 0 && self.dual_infeasible(p) {
                    status = Status::Infeasible;
                    break;
                }
                if iterations >= MAX_ITERATIONS { break; }
                let mu = gap / NI as f64;
                for i in 0..NI { self.w[i] = self.s[i] / self.lam[i]; }
                self.factor_dynamic();
                __pvi_comment!("predictor: (-W - M) dlam = s - r");
                for i in 0..NI { self.rc[i] = self.s[i] - self.r_dual[i]; }
                Self::lam_solve(&self.l, &self.dinv, &self.rc, &mut self.dlam_aff);
                for i in 0..NI { self.ds_aff[i] = -self.s[i] - self.w[i] * self.dlam_aff[i]; }
                let alpha_aff = max_step(&self.lam, &self.dlam_aff, max_step(&self.s, &self.ds_aff, 1.0));
                let mut mu_aff = 0.0;
                for i in 0..NI {
                    mu_aff += (self.s[i] + alpha_aff * self.ds_aff[i]) * (self.lam[i] + alpha_aff * self.dlam_aff[i]);
                }
                let ratio = (mu_aff / NI as f64 / mu).max(0.0).min(1.0);
                let sigma = ratio * ratio * ratio;
                __pvi_comment!("corrector: (-W - M) dlam = r_c / lam - r");
                for i in 0..NI {
                    let rc = self.s[i] * self.lam[i] + self.ds_aff[i] * self.dlam_aff[i] - sigma * mu;
                    self.ds[i] = rc;
                    self.rc[i] = rc / self.lam[i] - self.r_dual[i];
                }
                Self::lam_solve(&self.l, &self.dinv, &self.rc, &mut self.dlam);
                for i in 0..NI { self.ds[i] = -(self.ds[i] + self.s[i] * self.dlam[i]) / self.lam[i]; }
                let alpha_max = max_step(&self.lam, &self.dlam, max_step(&self.s, &self.ds, 1.0 / STEP_FRACTION));
                let alpha = (STEP_FRACTION * alpha_max).min(1.0);
                for i in 0..NI {
                    self.s[i] += alpha * self.ds[i];
                    self.lam[i] += alpha * self.dlam[i];
                }
                iterations += 1;
            }
            let r = if self.recover(p, true) {
                let mut g_z = [0.0; NI];
                Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                self.residuals_checked(p, &g_z)
            } else {
                self.residuals(p)
            };
            if status == Status::Solved && !self.converged(&r) {
                __pvi_comment!("the iterate's s differs from h - G z(lam) by the recovery's rounding: try the recovered z's own slack, clipped at 0, before the full-KKT polish (which keeps s)");
                let iterate_s = self.s;
                let mut g_z = [0.0; NI];
                Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                for i in 0..NI { self.s[i] = (self.h[i] - g_z[i]).max(0.0); }
                let consistent = self.residuals(p);
                if self.converged(&consistent) {
                    return (status, iterations, consistent);
                }
                self.s = iterate_s;
                // residuals again, not `r`: the polish's Newton step reads self.res
                return (status, iterations, self.residuals(p));
            }
            (status, iterations, r)
        }
    }
}

/// Header facts about one generated solver.
#[derive(Clone, Debug)]
pub struct Emitted {
    pub tokens: TokenStream,
    pub stats: KernelStats,
}

/// Emits the whole module for `p`, with runs of identical stages rolled
/// into loops when `looped`.
pub fn emit(p: &Problem, kkt: &Kkt, sym: &Symbolic, looped: bool) -> Emitted {
    let factor = emit_factor(p, kkt, sym, looped);
    let (solve_body, solve_flops) = emit_solve(kkt, sym, &factor, looped);
    let (product_body, product_flops) = emit_product(p, kkt, looped);
    let hessian_body = emit_hessian_product(p, kkt, looped);
    let dual = (sym.static_columns == kkt.num_primal + kkt.num_equalities
        && kkt.num_inequalities > 0)
        .then(|| emit_dual_kernels(p, kkt, sym, &factor, looped));
    let dual_iteration_flops = dual.as_ref().map(|k| k.flops);
    let stats = KernelStats {
        dual_iteration_flops,
        factor_flops: factor.flops_static + factor.flops_dynamic,
        factor_static_flops: factor.flops_static,
        factor_dynamic_flops: factor.flops_dynamic,
        stored_partial: factor.stored_partial,
        solve_flops,
        product_flops,
        stored_l: factor.stored_l,
    };
    let lam0 = kkt.num_primal + kkt.num_equalities;
    let finishes = has_full_finish(p, kkt, dual.is_some());
    let (forward_static, solve_cached) = if finishes {
        (
            emit_forward_static(kkt, sym, &factor, looped),
            emit_triangular(kkt, sym, &factor, 0..kkt.size, 0, looped, Forward::Cached).0,
        )
    } else {
        Default::default()
    };
    let (factor_rows_deleted, solve_rows_deleted) = if finishes {
        emit_factor_rows_deleted(p, kkt, sym, looped, &factor)
    } else {
        Default::default()
    };
    let kernels = Kernels {
        solve: solve_body,
        product: product_body,
        hessian: hessian_body,
        rows: emit_block_product(p, kkt, lam0..kkt.size, 0..kkt.num_primal, looped).0,
        forward_static,
        solve_cached,
        factor_rows_deleted,
        solve_rows_deleted,
        dynamics: emit_block_product(
            p,
            kkt,
            kkt.num_primal..kkt.num_primal + kkt.num_equalities,
            0..kkt.num_primal,
            looped,
        )
        .0,
        held_row_weight: if sym.rows_follow_their_variables {
            0.0
        } else {
            HELD_ROW_WEIGHT
        },
    };
    let tokens = emit_module(p, kkt, &factor, &kernels, dual.as_ref());
    Emitted { tokens, stats }
}

/// W of a held row in the full path's finish when a row may be pivoted
/// before its variables (a pivot of exactly 0 would then be clamped to DELTA).
const HELD_ROW_WEIGHT: f64 = 1e-8;

/// The emitted kernels every path uses.
struct Kernels {
    /// x = K^-1 b with the factor.
    solve: TokenStream,
    /// out = K_struct v.
    product: TokenStream,
    /// out = P v.
    hessian: TokenStream,
    /// out = G v over the primal part of v (the guess and the full path's
    /// finish: `rows_mul`; the dual path's `g_mul`).
    rows: TokenStream,
    /// The full path's finish: the static columns' part of the forward
    /// sweep, once per right-hand side ([`emit_forward_static`]), and the
    /// solve from it.
    forward_static: TokenStream,
    solve_cached: TokenStream,
    /// The finish's first factorisation, which holds no row, and the solve
    /// with it ([`emit_factor_rows_deleted`]).
    factor_rows_deleted: TokenStream,
    solve_rows_deleted: TokenStream,
    /// out = E v over the primal part (the dynamics' residual of the guess).
    dynamics: TokenStream,
    /// W of a held row in the full path's finish ([`full_finish_code`]).
    held_row_weight: f64,
}

/// `&self.field[k]` when the field is per stage, else `&self.field` (`&mut` when `mutable`).
fn stage_ref(per_stage: bool, field: TokenStream, mutable: bool) -> TokenStream {
    let m = if mutable { quote!(mut) } else { quote!() };
    if per_stage {
        quote!(&#m self.#field[k])
    } else {
        quote!(&#m self.#field)
    }
}

/// The type `[[f64; C]; R]` (`[[[f64; C]; R]; N]` when `per_stage`) and its zero value.
fn matrix_field(
    per_stage: bool,
    rows: TokenStream,
    cols: TokenStream,
) -> (TokenStream, TokenStream) {
    if per_stage {
        (
            quote!([[[f64; #cols]; #rows]; N]),
            quote!([[[0.0; #cols]; #rows]; N]),
        )
    } else {
        (quote!([[f64; #cols]; #rows]), quote!([[0.0; #cols]; #rows]))
    }
}

fn matrix_tokens(m: &[Vec<f64>]) -> TokenStream {
    let rows = m.iter().map(|r| {
        let vals = r.iter().map(|&v| lit(v));
        quote!([#(#vals),*])
    });
    quote!([#(#rows),*])
}

fn vector_tokens(v: &[f64]) -> TokenStream {
    let vals = v.iter().map(|&x| lit(x));
    quote!([#(#vals),*])
}

#[allow(clippy::too_many_lines)]
fn emit_module(
    p: &Problem,
    kkt: &Kkt,
    factor: &Factor,
    kernels: &Kernels,
    dual: Option<&DualKernels>,
) -> TokenStream {
    let (solve_body, product_body, hessian_body) =
        (&kernels.solve, &kernels.product, &kernels.hessian);
    let dual_code = dual
        .map(|d| dual_solver_code(d, &kernels.rows))
        .unwrap_or_default();
    let is_dual = dual.is_some();
    let (full_code, full_first_finish) = if has_full_finish(p, kkt, is_dual) {
        full_finish_code(kernels)
    } else {
        (quote!(), quote!())
    };
    // the guess first on the full path (the dual path starts from it too);
    // not with soft rows, whose slacks' linear cost leaves the guess a dual residual
    let guesses = !is_dual && p.soft_rows.is_none();
    // the blocks of K_struct the guess (and the finish, which it implies) multiply by
    let primal_products = if guesses {
        let (rows, dynamics) = (&kernels.rows, &kernels.dynamics);
        quote! {
            /// out = G v[..NZ]: the inequality rows on the primal part of a KKT vector.
            fn rows_mul(p: &Params, a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NK], out: &mut [f64; NI]) {
                #rows
            }

            /// out = E v: the dynamics' rows on a primal vector.
            fn dynamics_mul(p: &Params, v: &[f64; NZ], out: &mut [f64; NE]) {
                #dynamics
            }
        }
    } else {
        quote!()
    };
    let full_guess = if !guesses {
        quote!()
    } else {
        // a solve the guess ends counts for the finish's memory as one its first solve would have ended
        let (declare, counted, start) = if full_first_finish.is_empty() {
            (quote!(), quote!(), quote!())
        } else {
            (
                quote! {
                    let mut held_first = [false; NI];
                    let mut first_solved = false;
                },
                quote!(self.finish_steps();),
                quote! {
                    __pvi_comment!("the guess is the unconstrained optimum when stationarity and the dynamics hold at it; the finish's first solve would find it again, so the rows it violates are held from the start");
                    let r = self.summarise(p);
                    if r.objective.is_finite()
                        && r.dual <= TOLERANCE * self.dual_scale
                        && norm_inf(&self.res[NZ..NZ + NE]) <= TOLERANCE * self.primal_scale
                    {
                        for i in 0..NI {
                            held_first[i] = self.res[NZ + NE + i] > TOLERANCE * self.primal_scale;
                        }
                        first_solved = true;
                    }
                },
            )
        };
        quote! {
            #declare
            __pvi_comment!("the guess z = (u_ref, x_ref), nu = 0, lam = 0 first: the optimum when the references follow the dynamics and satisfy every row, which one product checks before any factorisation");
            self.z = reference_guess(p);
            __pvi_comment!("the dynamics first (E z = d, the product's equality block): references that do not follow them make the guess neither the optimum nor the unconstrained one, and the rest of the product is skipped");
            let mut e_z = [0.0; NE];
            dynamics_mul(p, &self.z, &mut e_z);
            let follows = (0..NE).all(|i| abs(e_z[i] - self.d[i]) <= TOLERANCE * self.primal_scale);
            if follows {
            self.nu = [0.0; NE];
            self.lam = [0.0; NI];
            self.s = [0.0; NI];
            __pvi_comment!("the KKT residual at (z, 0, 0, s = 0) by blocks (P z + q; E z - d; G z - h): nu and lam are 0, so the full product's other terms vanish; then s = max(h - G z, 0)");
            let mut p_z = [0.0; NZ];
            hessian_mul(&self.z, &mut p_z);
            let mut g_z = [0.0; NI];
            self.tmp[..NZ].copy_from_slice(&self.z);
            rows_mul(p, &self.a_s, &self.tmp, &mut g_z);
            for i in 0..NZ { self.res[i] = p_z[i] + self.q[i]; }
            for i in 0..NE { self.res[NZ + i] = e_z[i] - self.d[i]; }
            for i in 0..NI { self.res[NZ + NE + i] = g_z[i] - self.h[i]; }
            let mut fits = true;
            for i in 0..NI {
                let slack = -self.res[NZ + NE + i];
                fits &= slack >= 0.0;
                self.s[i] = slack.max(0.0);
                self.res[NZ + NE + i] += self.s[i];
            }
            if fits {
                let r = self.summarise(p);
                if self.converged(&r) {
                    #counted
                    self.extract(p, Status::Solved, 0, &r);
                    return &self.solution;
                }
            }
            #start
            }
        }
    };
    let dual_dispatch = if is_dual {
        quote! {
            if DUAL {
                let (status, mut iterations, mut r) = self.solve_dual(p);
                let mut status = status;
                // Polish on the full KKT system: the dual iterates rest on
                // M = G H^-1 G' as factorised; the full residuals are exact.
                if status == Status::Solved {
                    status = Status::MaxIterations;
                    // The first polish step is the affine (predictor) direction alone: at a
                    // point this close to the optimum it is the Newton step, and it costs one
                    // refined solve instead of two.
                    let mut polish = 0;
                    loop {
                        if self.converged(&r) { status = Status::Solved; break; }
                        if iterations >= MAX_ITERATIONS { break; }
                        self.newton_step(p, &r, polish > 0);
                        polish += 1;
                        iterations += 1;
                        r = self.residuals(p);
                    }
                }
                self.extract(p, status, iterations, &r);
                return &self.solution;
            }
        }
    } else {
        quote!()
    };
    let name = format_ident!("{}", p.name);
    let (n, nx, nu, nc) = (ix(p.horizon), ix(p.states), ix(p.inputs), ix(p.state_rows));
    let (nz, ne, ni, nk) = (
        ix(kkt.num_primal),
        ix(kkt.num_equalities),
        ix(kkt.num_inequalities),
        ix(kkt.size),
    );
    let nl = ix(factor.stored_l.max(1));
    let np = ix(factor.stored_partial.max(1));
    let static_body = &factor.static_body;
    let coupling_body = &factor.coupling_body;
    // the workspace slots both parts of the static factorisation write
    let static_slots = quote! {
        let a_s = &self.a_s;
        let l = &mut self.l;
        let partial = &mut self.partial;
        let d = &mut self.dd;
        let dinv = &mut self.dinv;
    };
    let dynamic_body = &factor.dynamic_body;
    let dynamic_slots = dynamic_slots();
    let na = ix(p.num_constraint_matrices());
    let max_iter = p.settings.max_iterations;
    let tol = lit(p.settings.tolerance);
    let refine = p.settings.refinement_steps;
    let delta = lit(DYNAMIC_REGULARISATION);
    let (eu, ex, u0, x0) = (
        format_ident!("eu"),
        format_ident!("ex"),
        format_ident!("u0"),
        format_ident!("x0"),
    );
    let input_form = quadratic_form(&p.input_weight, &eu);
    let state_form = quadratic_form(&p.state_weight, &ex);
    let terminal_form = quadratic_form(&p.terminal_weight, &ex);
    let q_input = linear_cost(&p.input_weight, &quote!(p.u_ref[j]), &u0);
    let q_state = linear_cost(&p.state_weight, &quote!(p.x_ref[j]), &x0);
    let q_terminal = linear_cost(&p.terminal_weight, &quote!(p.x_ref[j]), &x0);
    let q_w = matrix_tokens(&p.state_weight);
    let r_w = matrix_tokens(&p.input_weight);
    let qn_w = matrix_tokens(&p.terminal_weight);
    let (tv, aff, ps) = (p.time_varying, p.affine, p.per_stage_constraints);
    let has_rows = p.state_rows > 0;
    let has_bounds = p.input_bounds.is_some();
    let (lower_c, upper_c) = match &p.input_bounds {
        Some(b) => {
            let (lo, hi) = (vector_tokens(&b.lower), vector_tokens(&b.upper));
            (quote!(Some(#lo)), quote!(Some(#hi)))
        }
        None => (quote!(None), quote!(None)),
    };

    // Params fields: a matrix, or one per stage when the spec says so.
    let (phi_ty, phi_zero) = matrix_field(tv, quote!(NX), quote!(NX));
    let (gamma_ty, gamma_zero) = matrix_field(tv, quote!(NX), quote!(NU));
    let (a_ty, a_zero) = matrix_field(ps, quote!(NC), quote!(NX));
    let c_field = if aff {
        quote! {
            /// Offsets: `c[j]` is c_j, j = 0..N-1.
            pub c: [[f64; NX]; N],
        }
    } else {
        quote!()
    };
    let c_zero = if aff {
        quote!(c: [[0.0; NX]; N],)
    } else {
        quote!()
    };
    let ab_fields = if has_rows {
        quote! {
            /// State-constraint rows: `a[i]` is row i of A (`a[j - 1]` is A_j when per stage).
            pub a: #a_ty,
            /// Right-hand sides: `b[j - 1]` is b_j, j = 1..N.
            pub b: [[f64; NC]; N],
        }
    } else {
        quote!()
    };
    let ab_zero = if has_rows {
        quote!(a: #a_zero, b: [[0.0; NC]; N],)
    } else {
        quote!()
    };

    // Accessors that hide the per-stage/shared distinction.
    let (phi_at, phi_at_mut) = (
        stage_ref(tv, quote!(phi), false),
        stage_ref(tv, quote!(phi), true),
    );
    let (gamma_at, gamma_at_mut) = (
        stage_ref(tv, quote!(gamma), false),
        stage_ref(tv, quote!(gamma), true),
    );
    let c_at = if aff {
        quote!(self.c[k])
    } else {
        quote!([0.0; NX])
    };
    let c_at_mut = if aff {
        quote!(Some(&mut self.c[k]))
    } else {
        quote!(None)
    };
    let a_at = match (has_rows, ps) {
        (false, _) => quote!(&[]),
        (true, true) => quote!(&self.a[k]),
        (true, false) => quote!(&self.a),
    };
    let a_at_mut = match (has_rows, ps) {
        (false, _) => quote!(None),
        (true, true) => quote!(Some(&mut self.a[k])),
        (true, false) => quote!(Some(&mut self.a)),
    };
    let b_at = if has_rows {
        quote!(self.b[k])
    } else {
        quote!([0.0; NC])
    };
    let b_at_mut = if has_rows {
        quote!(Some(&mut self.b[k]))
    } else {
        quote!(None)
    };
    let unused_k = if tv && aff && has_rows && ps {
        quote!()
    } else {
        quote!(let _ = k;)
    };

    // Finite check of every parameter field.
    let mut finite = vec![
        quote!(all_finite(p.x0.iter())),
        quote!(all_finite(p.x_ref.iter().flatten())),
        quote!(all_finite(p.u_ref.iter().flatten())),
    ];
    finite.push(if tv {
        quote!(all_finite(p.phi.iter().flatten().flatten()))
    } else {
        quote!(all_finite(p.phi.iter().flatten()))
    });
    finite.push(if tv {
        quote!(all_finite(p.gamma.iter().flatten().flatten()))
    } else {
        quote!(all_finite(p.gamma.iter().flatten()))
    });
    if aff {
        finite.push(quote!(all_finite(p.c.iter().flatten())));
    }
    if has_rows {
        finite.push(if ps {
            quote!(all_finite(p.a.iter().flatten().flatten()))
        } else {
            quote!(all_finite(p.a.iter().flatten()))
        });
        finite.push(quote!(all_finite(p.b.iter().flatten())));
    }

    // Soft rows keep their units: the penalty prices the violation of A x <= b as written.
    let soft = p.soft_rows.as_ref();
    let row_inverse = if soft.is_some() {
        quote!(1.0)
    } else {
        quote!(if norm > 0.0 { 1.0 / norm } else { 1.0 })
    };
    // Row scaling of A (each row to unit infinity norm) and the constraint rhs h.
    let a_src = if ps {
        quote!(p.a[k][i])
    } else {
        quote!(p.a[i])
    };
    let scale_rows = if has_rows {
        quote! {
            for k in 0..NA {
                for i in 0..NC {
                    let row = &#a_src;
                    let mut norm = 0.0f64;
                    for &v in row.iter() {
                        norm = norm.max(abs(v));
                    }
                    let inv = #row_inverse;
                    self.row_scale[k][i] = inv;
                    for c in 0..NX {
                        self.a_s[k][i][c] = row[c] * inv;
                    }
                }
            }
            for j in 0..N {
                let k = if NA == N { j } else { 0 };
                for i in 0..NC {
                    self.h[j * NC + i] = p.b[j][i] * self.row_scale[k][i];
                }
            }
        }
    } else {
        quote!()
    };
    let soft_const = match soft {
        Some(w) => {
            let (l, q) = (lit(w.linear), lit(w.quadratic));
            quote!(Some((#l, #q)))
        }
        None => quote!(None),
    };
    let (soft_q, soft_objective, slack_field, slack_zero, slack_out) = if soft.is_some() {
        (
            quote! {
                __pvi_comment!("rho_1 on every slack");
                for i in 0..N * NC { self.q[N * (NU + NX) + i] = SOFT_LINEAR; }
            },
            quote! {
                for i in 0..N * NC {
                    let s = z[N * (NU + NX) + i];
                    f += SOFT_LINEAR * s + SOFT_QUADRATIC * s * s;
                }
            },
            quote! {
                /// Slacks of the soft rows: A_j x_j <= b_j + `slack[j - 1]`.
                pub slack: [[f64; NC]; N],
            },
            quote!(slack: [[0.0; NC]; N],),
            quote! {
                for j in 0..N {
                    sol.slack[j].copy_from_slice(&self.z[N * (NU + NX) + j * NC..N * (NU + NX) + (j + 1) * NC]);
                }
            },
        )
    } else {
        Default::default()
    };
    let soft_weights = if let Some(w) = soft {
        let (l, q) = (lit(w.linear), lit(w.quadratic));
        quote! {
            const SOFT_LINEAR: f64 = #l;
            const SOFT_QUADRATIC: f64 = #q;
        }
    } else {
        quote!()
    };
    let bounds_h = if has_bounds {
        let b = p.input_bounds.as_ref().expect("bounds");
        let (lo, hi) = (vector_tokens(&b.lower), vector_tokens(&b.upper));
        quote! {
            const LOWER: [f64; NU] = #lo;
            const UPPER: [f64; NU] = #hi;
            for j in 0..N {
                for i in 0..NU {
                    self.h[N * NC + j * NU + i] = UPPER[i];
                    self.h[N * NC + N * NU + j * NU + i] = -LOWER[i];
                }
            }
        }
    } else {
        quote!()
    };
    let phi0 = if tv { quote!(p.phi[0]) } else { quote!(p.phi) };
    let c_add = if aff {
        quote! {
            for j in 0..N {
                for r in 0..NX {
                    self.d[j * NX + r] += p.c[j][r];
                }
            }
        }
    } else {
        quote!()
    };
    let y_out = if has_rows {
        quote! {
            for j in 0..N {
                let k = if NA == N { j } else { 0 };
                for i in 0..NC {
                    sol.y[j][i] = self.lam[j * NC + i] * self.row_scale[k][i];
                }
            }
        }
    } else {
        quote!()
    };

    let dims_doc = format!(
        " N = {n}, NX = {nx}, NU = {nu}, NC = {nc}{}{}{}{}{}.",
        if has_bounds { ", input bounds" } else { "" },
        if soft.is_some() {
            ", soft state rows"
        } else {
            ""
        },
        if tv { ", time-varying dynamics" } else { "" },
        if aff { ", affine dynamics" } else { "" },
        if ps {
            ", per-stage constraint matrices"
        } else {
            ""
        },
    );
    let mod_doc = format!(
        " Interior-point solver for the QP family `{}` (generated by pvi-codegen).",
        p.name
    );

    quote! {
        #[doc = #mod_doc]
        #[doc = ""]
        #[doc = #dims_doc]
        #[allow(
            clippy::all,
            clippy::pedantic,
            unused_variables,
            unused_mut,
            unused_parens,
            non_snake_case,
            dead_code
        )]
        pub mod #name {
            /// Horizon.
            pub const N: usize = #n;
            /// States per stage.
            pub const NX: usize = #nx;
            /// Inputs per stage.
            pub const NU: usize = #nu;
            /// State-constraint rows per stage.
            pub const NC: usize = #nc;
            /// Hard bound on interior-point iterations.
            pub const MAX_ITERATIONS: u32 = #max_iter;
            /// Relative tolerance on residuals and gap.
            pub const TOLERANCE: f64 = #tol;
            /// Q, baked into the code.
            pub const STATE_WEIGHT: [[f64; NX]; NX] = #q_w;
            /// R, baked into the code.
            pub const INPUT_WEIGHT: [[f64; NU]; NU] = #r_w;
            /// Q_N, baked into the code.
            pub const TERMINAL_WEIGHT: [[f64; NX]; NX] = #qn_w;
            /// Constant lower input bounds, when the spec has them.
            pub const INPUT_LOWER: Option<[f64; NU]> = #lower_c;
            /// Constant upper input bounds, when the spec has them.
            pub const INPUT_UPPER: Option<[f64; NU]> = #upper_c;
            /// Phi_j, Gamma_j are given per stage.
            pub const TIME_VARYING: bool = #tv;
            /// The offsets c_j are parameters.
            pub const AFFINE: bool = #aff;
            /// One A_j per stage.
            pub const PER_STAGE_CONSTRAINTS: bool = #ps;
            /// Exact-penalty weights (rho_1, rho_2) of soft state rows, when the
            /// spec makes them soft: cost + rho_1 sum sigma + rho_2 sum sigma^2.
            pub const SOFT_ROWS: Option<(f64, f64)> = #soft_const;
            #soft_weights

            const NZ: usize = #nz;
            const NE: usize = #ne;
            const NI: usize = #ni;
            const NK: usize = #nk;
            const NL: usize = #nl;
            const NP: usize = #np;
            const NA: usize = #na;
            const REFINEMENT_STEPS: u32 = #refine;
            const DELTA: f64 = #delta;
            const INFEASIBILITY_TOLERANCE: f64 = 1e-3;
            const STEP_FRACTION: f64 = 0.99;
            /// Refinement stops once the residual is below this fraction of
            /// the convergence test's tolerance (see `refined_enough`).
            const REFINED_FRACTION: f64 = 0.1;
            /// The dual residual sums G'lam and E'nu, each rounded to about eps
            /// times its size: with multipliers so large that this rounding
            /// exceeds the tolerance, the test holds it to ROUNDING_FLOOR eps
            /// max(|lam|, |nu|) instead (a stress family with multipliers of 1e8
            /// sat at 2 eps |lam| through 48 polish steps).
            const ROUNDING_FLOOR: f64 = 10.0;
            /// The floor never admits a dual residual above this many times the
            /// plain bound: past that, double precision cannot certify the
            /// answer, and the solve says MaxIterations (that case: 340 times).
            const ROUNDING_CAP: f64 = 1e4;
            /// Primal-dual active-set steps of the full path's finish, per
            /// attempt (each one a factorisation of the KKT matrix). With 3,
            /// 5 of the 900 solved Panda instances of the equivalence suite
            /// (range-space order) did not settle and took 12-15
            /// interior-point iterations; with 6 none, and bounded_rows
            /// ended 391 of its 760 solves in the finish instead of 253.
            const ACTIVE_SET_STEPS: usize = 6;
            /// The same steps in the dual path's finish, which takes them in
            /// the multipliers' space (a k x k factor each, no H-solve). With 3
            /// the set of the rows the unconstrained optimum violates did not
            /// settle on about half the active Panda solves, which then paid
            /// the interior point's start for a second set.
            const MULTIPLIER_SPACE_STEPS: usize = 6;
            /// Recoveries the active-set finish may spend per solve (after them,
            /// the interior point goes on alone).
            const FINISH_RECOVERIES: u32 = 2;
            /// Iterate on the inequality multipliers only (Schur order, see `solve_dual`).
            const DUAL: bool = #is_dual;
            /// Side of the dense M of the active-set finish (NI on the dual path, else 0).
            const NM: usize = if DUAL { NI } else { 0 };

            /// The runtime parameters of one QP instance. `Default` is all zeros.
            #[derive(Clone, Debug)]
            pub struct Params {
                /// Phi (`phi[r][c]` is Phi(r, c); `phi[j]` is Phi_j when time-varying).
                pub phi: #phi_ty,
                /// Gamma (`gamma[r][c]`; `gamma[j]` is Gamma_j when time-varying).
                pub gamma: #gamma_ty,
                #c_field
                /// Initial state x_0.
                pub x0: [f64; NX],
                /// State references: `x_ref[j - 1]` is xr_j, j = 1..N.
                pub x_ref: [[f64; NX]; N],
                /// Input references: `u_ref[j]` is ur_j, j = 0..N-1.
                pub u_ref: [[f64; NU]; N],
                #ab_fields
            }

            impl Default for Params {
                fn default() -> Self {
                    Params {
                        phi: #phi_zero,
                        gamma: #gamma_zero,
                        #c_zero
                        x0: [0.0; NX],
                        x_ref: [[0.0; NX]; N],
                        u_ref: [[0.0; NU]; N],
                        #ab_zero
                    }
                }
            }

            impl Params {
                /// Phi_k (the shared Phi unless time-varying). Panics if k >= N.
                pub fn stage_phi(&self, k: usize) -> &[[f64; NX]; NX] { #unused_k #phi_at }
                /// Mutable Phi_k (the shared Phi unless time-varying).
                pub fn stage_phi_mut(&mut self, k: usize) -> &mut [[f64; NX]; NX] { #unused_k #phi_at_mut }
                /// Gamma_k (the shared Gamma unless time-varying).
                pub fn stage_gamma(&self, k: usize) -> &[[f64; NU]; NX] { #unused_k #gamma_at }
                /// Mutable Gamma_k.
                pub fn stage_gamma_mut(&mut self, k: usize) -> &mut [[f64; NU]; NX] { #unused_k #gamma_at_mut }
                /// c_k (zero unless affine).
                pub fn stage_offset(&self, k: usize) -> [f64; NX] { #unused_k #c_at }
                /// Mutable c_k, when the dynamics are affine.
                pub fn stage_offset_mut(&mut self, k: usize) -> Option<&mut [f64; NX]> { #unused_k #c_at_mut }
                /// A_{k+1} (the shared A unless per stage).
                pub fn stage_constraint(&self, k: usize) -> &[[f64; NX]; NC] { #unused_k #a_at }
                /// Mutable A_{k+1}, when NC > 0.
                pub fn stage_constraint_mut(&mut self, k: usize) -> Option<&mut [[f64; NX]; NC]> { #unused_k #a_at_mut }
                /// b_{k+1}.
                pub fn stage_rhs(&self, k: usize) -> [f64; NC] { #unused_k #b_at }
                /// Mutable b_{k+1}, when NC > 0.
                pub fn stage_rhs_mut(&mut self, k: usize) -> Option<&mut [f64; NC]> { #unused_k #b_at_mut }
            }

            /// How a solve ended.
            #[derive(Clone, Copy, Debug, PartialEq, Eq)]
            pub enum Status {
                /// Residuals and gap below the tolerance.
                Solved,
                /// The iteration bound was hit; the solution holds the last iterate.
                MaxIterations,
                /// A certificate of primal infeasibility was found.
                Infeasible,
                /// A parameter was not finite; nothing was iterated.
                InvalidInput,
            }

            /// Solve statistics.
            #[derive(Clone, Copy, Debug)]
            pub struct Info {
                pub status: Status,
                /// Newton steps taken.
                pub iterations: u32,
                /// Infinity norm of the equality and inequality residuals (rows scaled).
                pub primal_residual: f64,
                /// Infinity norm of the stationarity residual.
                pub dual_residual: f64,
                /// Complementarity s'lam.
                pub gap: f64,
            }

            /// The solution of one solve.
            #[derive(Clone, Debug)]
            pub struct Solution {
                /// `u[j]` is u_j, j = 0..N-1.
                pub u: [[f64; NU]; N],
                /// `x[j - 1]` is x_j, j = 1..N.
                pub x: [[f64; NX]; N],
                /// Multipliers (>= 0) of A_j x_j <= b_j, in the original row scaling.
                pub y: [[f64; NC]; N],
                #slack_field
                /// The cost at (u, x), constants included (and the slack penalty when soft).
                pub objective: f64,
                pub info: Info,
            }

            /// Fixed-size workspace; build it once, solve many times.
            #[derive(Clone, Debug)]
            pub struct Solver {
                a_s: [[[f64; NX]; NC]; NA],
                row_scale: [[f64; NC]; NA],
                q: [f64; NZ],
                d: [f64; NE],
                h: [f64; NI],
                z: [f64; NZ],
                nu: [f64; NE],
                s: [f64; NI],
                lam: [f64; NI],
                w: [f64; NI],
                l: [f64; NL],
                partial: [f64; NP],
                dd: [f64; NK],
                dinv: [f64; NK],
                res: [f64; NK],
                rhs: [f64; NK],
                step: [f64; NK],
                kres: [f64; NK],
                corr: [f64; NK],
                tmp: [f64; NK],
                /// The finish's right-hand side, swept over the static columns (`forward_static`).
                forward: [f64; NK],
                /// [z; nu] at lam = 0 (the dual path's recovery starts from it).
                unconstrained: [f64; NK],
                ds_aff: [f64; NI],
                dlam_aff: [f64; NI],
                ds: [f64; NI],
                dlam: [f64; NI],
                rc: [f64; NI],
                c_dual: [f64; NI],
                r_dual: [f64; NI],
                /// 1 + max(|d|, |h|) and 1 + |q| (infinity norms), set by `setup`.
                primal_scale: f64,
                dual_scale: f64,
                /// The active-set finish's last failed set, and its recoveries this solve.
                finish_failed: [bool; NI],
                finish_recoveries: u32,
                /// The dual path: H's factor (`factor_leading`) is current for this solve.
                leading_factored: bool,
                /// The full path's finish: failed attempts in a row, solves since it was last tried in full.
                finish_misses: u32,
                finish_skipped: u32,
                /// M = G H^-1 G' in full, and the LDL' factor of its active block.
                m_dense: [[f64; NM]; NM],
                m_active: [[f64; NM]; NM],
                solution: Solution,
            }

            impl Default for Solver {
                fn default() -> Self { Self::new() }
            }

            #[inline]
            fn abs(x: f64) -> f64 { if x < 0.0 { -x } else { x } }

            fn all_finite<'a>(mut it: impl Iterator<Item = &'a f64>) -> bool {
                it.all(|v| v.is_finite())
            }

            fn norm_inf(v: &[f64]) -> f64 {
                let mut m = 0.0f64;
                for &x in v { m = m.max(abs(x)); }
                m
            }

            fn dot(a: &[f64], b: &[f64]) -> f64 {
                let mut s = 0.0;
                for i in 0..a.len() { s += a[i] * b[i]; }
                s
            }

            /// Largest alpha in (0, 1] with v + alpha dv >= 0.
            /// Branch-free (a select and a min per entry): the signs of dv change
            /// from one iteration to the next and would defeat branch prediction.
            fn max_step(v: &[f64], dv: &[f64], mut alpha: f64) -> f64 {
                for i in 0..v.len() {
                    let a = if dv[i] < 0.0 { -v[i] / dv[i] } else { alpha };
                    alpha = alpha.min(a);
                }
                alpha
            }

            /// out = K_struct v: the KKT matrix without -W and without regularisation.
            fn kkt_mul(p: &Params, a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NK], out: &mut [f64; NK]) {
                #product_body
            }

            /// out = P v (the cost's Hessian, weights folded in).
            fn hessian_mul(v: &[f64; NZ], out: &mut [f64; NZ]) {
                #hessian_body
            }

            #primal_products

            /// x = (L D L')^{-1} b with the factor of the regularised KKT matrix.
            fn ldl_solve(l: &[f64; NL], dinv: &[f64; NK], b: &[f64; NK], x: &mut [f64; NK]) {
                #solve_body
            }

            /// Residuals at the current iterate.
            struct Residuals { primal: f64, dual: f64, gap: f64, objective: f64 }

            impl Solver {
                /// A zeroed workspace.
                pub fn new() -> Self {
                    Solver {
                        a_s: [[[0.0; NX]; NC]; NA],
                        row_scale: [[1.0; NC]; NA],
                        q: [0.0; NZ],
                        d: [0.0; NE],
                        h: [0.0; NI],
                        z: [0.0; NZ],
                        nu: [0.0; NE],
                        s: [0.0; NI],
                        lam: [0.0; NI],
                        w: [0.0; NI],
                        l: [0.0; NL],
                        partial: [0.0; NP],
                        dd: [0.0; NK],
                        dinv: [0.0; NK],
                        res: [0.0; NK],
                        rhs: [0.0; NK],
                        step: [0.0; NK],
                        kres: [0.0; NK],
                        corr: [0.0; NK],
                        tmp: [0.0; NK],
                        forward: [0.0; NK],
                        unconstrained: [0.0; NK],
                        ds_aff: [0.0; NI],
                        dlam_aff: [0.0; NI],
                        ds: [0.0; NI],
                        dlam: [0.0; NI],
                        rc: [0.0; NI],
                        c_dual: [0.0; NI],
                        r_dual: [0.0; NI],
                        primal_scale: 1.0,
                        dual_scale: 1.0,
                        finish_failed: [false; NI],
                        finish_recoveries: 0,
                        leading_factored: false,
                        finish_misses: 0,
                        finish_skipped: 0,
                        m_dense: [[0.0; NM]; NM],
                        m_active: [[0.0; NM]; NM],
                        solution: Solution {
                            u: [[0.0; NU]; N],
                            x: [[0.0; NX]; N],
                            y: [[0.0; NC]; N],
                            #slack_zero
                            objective: 0.0,
                            info: Info { status: Status::InvalidInput, iterations: 0, primal_residual: 0.0, dual_residual: 0.0, gap: 0.0 },
                        },
                    }
                }

                /// The last solution.
                pub fn solution(&self) -> &Solution { &self.solution }

                /// Solves one instance: infeasible-start primal-dual interior point
                /// with Mehrotra's predictor-corrector, at most MAX_ITERATIONS Newton steps.
                /// On the dual path (`DUAL`), an active-set finish is tried first and at
                /// each new predicted active set; it counts as one step. Never
                /// allocates, never panics.
                pub fn solve(&mut self, p: &Params) -> &Solution {
                    if !params_finite(p) {
                        self.solution.u = [[0.0; NU]; N];
                        self.solution.x = [[0.0; NX]; N];
                        self.solution.y = [[0.0; NC]; N];
                        self.solution.objective = f64::INFINITY;
                        self.solution.info = Info { status: Status::InvalidInput, iterations: 0, primal_residual: f64::INFINITY, dual_residual: f64::INFINITY, gap: f64::INFINITY };
                        return &self.solution;
                    }
                    self.setup(p);
                    #dual_dispatch
                    #full_guess
                    self.factor_static(p);
                    #full_first_finish
                    self.initialise(p);
                    let mut status = Status::MaxIterations;
                    let mut iterations = 0u32;
                    let mut r = self.residuals(p);
                    loop {
                        if self.converged(&r) { status = Status::Solved; break; }
                        if iterations > 0 && self.infeasible() { status = Status::Infeasible; break; }
                        if iterations >= MAX_ITERATIONS { break; }
                        self.newton_step(p, &r, true);
                        iterations += 1;
                        r = self.residuals(p);
                    }
                    self.extract(p, status, iterations, &r);
                    &self.solution
                }

                /// Linear cost, equality and inequality right-hand sides, and the row scaling.
                fn setup(&mut self, p: &Params) {
                    #scale_rows
                    #bounds_h
                    __pvi_comment!("q = -2 R ur_j on u_j and -2 Q_j xr_j on x_j");
                    for j in 0..N {
                        let u0 = j * (NU + NX);
                        let x0 = u0 + NU;
                        #q_input
                        if j + 1 < N {
                            #q_state
                        } else {
                            #q_terminal
                        }
                    }
                    #soft_q
                    __pvi_comment!("d = (Phi_0 x_0, 0, ..., 0) + c");
                    self.d = [0.0; NE];
                    for r in 0..NX {
                        let mut acc = 0.0;
                        for c in 0..NX { acc += #phi0[r][c] * p.x0[c]; }
                        self.d[r] = acc;
                    }
                    #c_add
                    __pvi_comment!("the convergence test's scales, fixed for the solve");
                    self.primal_scale = 1.0 + norm_inf(&self.d).max(norm_inf(&self.h));
                    self.dual_scale = 1.0 + norm_inf(&self.q);
                }

                #dual_code
                #full_code

                /// The part of the LDL' factorisation that does not depend on W:
                /// once per solve.
                fn factor_static(&mut self, p: &Params) {
                    self.factor_leading(p);
                    self.factor_coupling(p);
                }

                /// The leading block of the static part: the factor of H, the
                /// cost-and-dynamics block (all of the static part off the dual path).
                fn factor_leading(&mut self, p: &Params) {
                    #static_slots
                    #static_body
                }

                /// On the dual path, the rest of the static part: the rows of the
                /// inequality multipliers, L21 = G L11^-T D^-1, and the partial sums
                /// of M = G H^-1 G'. Only needed once some row is violated.
                fn factor_coupling(&mut self, p: &Params) {
                    #static_slots
                    #coupling_body
                }

                /// The rest of the factorisation, with the current W = diag(s / lam):
                /// every iteration.
                fn factor_dynamic(&mut self) {
                    #dynamic_slots
                    #dynamic_body
                }

                /// step = K^{-1} rhs, refined against the unregularised matrix.
                fn solve_refined(&mut self, p: &Params) {
                    ldl_solve(&self.l, &self.dinv, &self.rhs, &mut self.step);
                    // every pass, as set (no residual is below -inf)
                    self.refine(p, REFINEMENT_STEPS, f64::NEG_INFINITY);
                }

                /// Up to `passes` refinement passes of `step` as the solution of
                /// (K_struct - diag(0, 0, W)) step = rhs, against the unregularised
                /// matrix; they stop early once the residual is at most `accurate`.
                fn refine(&mut self, p: &Params, passes: u32, accurate: f64) {
                    for _ in 0..passes {
                        kkt_mul(p, &self.a_s, &self.step, &mut self.kres);
                        for i in 0..NI { self.kres[NZ + NE + i] -= self.w[i] * self.step[NZ + NE + i]; }
                        for i in 0..NK { self.kres[i] = self.rhs[i] - self.kres[i]; }
                        if norm_inf(&self.kres) <= accurate { break; }
                        ldl_solve(&self.l, &self.dinv, &self.kres, &mut self.corr);
                        for i in 0..NK { self.step[i] += self.corr[i]; }
                    }
                }

                /// rhs = [-q; d; h], the right-hand side of the QP's KKT system.
                fn qp_rhs(&mut self) {
                    for i in 0..NZ { self.rhs[i] = -self.q[i]; }
                    for i in 0..NE { self.rhs[NZ + i] = self.d[i]; }
                    for i in 0..NI { self.rhs[NZ + NE + i] = self.h[i]; }
                }

                /// Starting point, from the static factor already computed: solve the
                /// KKT system with W = I (as CVXOPT's coneqp), then shift s and lam
                /// into the positive orthant.
                fn initialise(&mut self, p: &Params) {
                    self.w = [1.0; NI];
                    self.factor_dynamic();
                    self.qp_rhs();
                    self.solve_refined(p);
                    self.z.copy_from_slice(&self.step[..NZ]);
                    self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
                    // shifted to 1, not Mehrotra's start (the dual path's `mehrotra_start`):
                    // on the full system that start measured slower (bounded_rows: 10-22
                    // iterations against 9-16)
                    let mut min_s = f64::INFINITY;
                    let mut min_lam = f64::INFINITY;
                    for i in 0..NI {
                        let v = self.step[NZ + NE + i];
                        min_s = min_s.min(-v);
                        min_lam = min_lam.min(v);
                    }
                    let shift_s = if -min_s < 0.0 { 0.0 } else { 1.0 - min_s };
                    let shift_lam = if -min_lam < 0.0 { 0.0 } else { 1.0 - min_lam };
                    for i in 0..NI {
                        let v = self.step[NZ + NE + i];
                        self.s[i] = -v + shift_s;
                        self.lam[i] = v + shift_lam;
                    }
                }

                /// res = (r_z, r_nu, r_lam) = (Pz + q + E'nu + G'lam, Ez - d, Gz + s - h),
                /// and its norms.
                fn residuals(&mut self, p: &Params) -> Residuals {
                    self.fill_residuals(p);
                    self.summarise(p)
                }

                /// `res` of `residuals`, without the norms.
                fn fill_residuals(&mut self, p: &Params) {
                    self.tmp[..NZ].copy_from_slice(&self.z);
                    self.tmp[NZ..NZ + NE].copy_from_slice(&self.nu);
                    self.tmp[NZ + NE..].copy_from_slice(&self.lam);
                    kkt_mul(p, &self.a_s, &self.tmp, &mut self.res);
                    for i in 0..NZ { self.res[i] += self.q[i]; }
                    for i in 0..NE { self.res[NZ + i] -= self.d[i]; }
                    for i in 0..NI { self.res[NZ + NE + i] += self.s[i] - self.h[i]; }
                }

                /// The norms of `res` (filled by `residuals`), the gap and the objective.
                fn summarise(&self, p: &Params) -> Residuals {
                    let primal = norm_inf(&self.res[NZ..]);
                    let dual = norm_inf(&self.res[..NZ]);
                    let gap = dot(&self.s, &self.lam);
                    Residuals { primal, dual, gap, objective: objective(p, &self.z) }
                }

                /// A residual at which refinement stops: REFINED_FRACTION of the
                /// test's tolerance at the smaller of its two scales.
                fn refined_enough(&self) -> f64 {
                    REFINED_FRACTION * TOLERANCE * self.primal_scale.min(self.dual_scale)
                }

                /// The full test: primal residual, dual residual and gap, each
                /// relative to its scale; the dual residual no tighter than
                /// the rounding of its largest terms (see ROUNDING_FLOOR); and
                /// a finite objective (with parameters near overflow the scales,
                /// and so the bounds, can be huge while the objective is not a number).
                fn converged(&self, r: &Residuals) -> bool {
                    let tol = TOLERANCE;
                    r.objective.is_finite()
                        && r.primal <= tol * self.primal_scale
                        && r.gap <= tol * (1.0f64).max(abs(r.objective))
                        && (r.dual <= tol * self.dual_scale || r.dual <= self.rounding_floor(r))
                }

                /// ROUNDING_FLOOR eps max(|lam|, |nu|), at most ROUNDING_CAP times
                /// the plain bound; 0 unless z, nu, lam and the objective are all
                /// finite (the norms skip a NaN, and data near overflow must not
                /// pass on a floor). Only computed when the plain dual test
                /// fails, which is rare.
                fn rounding_floor(&self, r: &Residuals) -> f64 {
                    let finite = r.objective.is_finite()
                        && all_finite(self.z.iter())
                        && all_finite(self.nu.iter())
                        && all_finite(self.lam.iter());
                    if !finite {
                        return 0.0;
                    }
                    let floor = ROUNDING_FLOOR * f64::EPSILON * norm_inf(&self.lam).max(norm_inf(&self.nu));
                    floor.min(ROUNDING_CAP * TOLERANCE * self.dual_scale)
                }

                /// Farkas certificate from the multipliers: lam >= 0 with
                /// ||E'nu + G'lam|| (1 + ||z||_1) <= eps (-(d'nu + h'lam)).
                /// At an optimum of a feasible problem E'nu + G'lam = -(Pz + q) and
                /// -(d'nu + h'lam) = z'(Pz + q) <= ||z||_1 ||Pz + q||, so the test
                /// cannot fire there for eps < 1; on an infeasible problem the
                /// multipliers grow along a certificate and it does.
                /// Uses the residuals of the current iterate: E'nu + G'lam = r_z - q - P z.
                fn infeasible(&mut self) -> bool {
                    if NI == 0 { return false; }
                    let mut pz = [0.0; NZ];
                    hessian_mul(&self.z, &mut pz);
                    for i in 0..NZ { self.kres[i] = self.res[i] - self.q[i] - pz[i]; }
                    let certificate = -(dot(&self.d, &self.nu) + dot(&self.h, &self.lam));
                    let mut z_norm = 1.0;
                    for &v in self.z.iter() { z_norm += abs(v); }
                    certificate > 0.0 && norm_inf(&self.kres[..NZ]) * z_norm <= INFEASIBILITY_TOLERANCE * certificate
                }

                /// One Mehrotra predictor-corrector step; without `corrector`, the
                /// predictor (affine-scaling) step alone.
                fn newton_step(&mut self, p: &Params, r: &Residuals, corrector: bool) {
                    for i in 0..NI { self.w[i] = self.s[i] / self.lam[i]; }
                    self.factor_dynamic();
                    let mu = if NI > 0 { r.gap / NI as f64 } else { 0.0 };
                    __pvi_comment!("predictor: complementarity target 0");
                    for i in 0..NZ + NE { self.rhs[i] = -self.res[i]; }
                    for i in 0..NI { self.rhs[NZ + NE + i] = -self.res[NZ + NE + i] + self.s[i]; }
                    self.solve_refined(p);
                    for i in 0..NI {
                        self.dlam_aff[i] = self.step[NZ + NE + i];
                        self.ds_aff[i] = -self.s[i] - self.w[i] * self.dlam_aff[i];
                    }
                    if corrector {
                        self.corrector_direction(p, mu);
                    } else {
                        __pvi_comment!("the affine direction is the step (step already holds it)");
                        self.dlam = self.dlam_aff;
                        self.ds = self.ds_aff;
                    }
                    let alpha_max = max_step(&self.lam, &self.dlam, max_step(&self.s, &self.ds, 1.0 / STEP_FRACTION));
                    let alpha = (STEP_FRACTION * alpha_max).min(1.0);
                    for i in 0..NZ { self.z[i] += alpha * self.step[i]; }
                    for i in 0..NE { self.nu[i] += alpha * self.step[NZ + i]; }
                    for i in 0..NI {
                        self.s[i] += alpha * self.ds[i];
                        self.lam[i] += alpha * self.dlam[i];
                    }
                }

                /// Mehrotra's corrector: from the affine direction, the centring
                /// parameter sigma, then (dlam, ds) and `step` for r_c = s lam + ds_aff dlam_aff - sigma mu.
                fn corrector_direction(&mut self, p: &Params, mu: f64) {
                    let alpha_aff = max_step(&self.lam, &self.dlam_aff, max_step(&self.s, &self.ds_aff, 1.0));
                    let mut mu_aff = 0.0;
                    for i in 0..NI {
                        mu_aff += (self.s[i] + alpha_aff * self.ds_aff[i]) * (self.lam[i] + alpha_aff * self.dlam_aff[i]);
                    }
                    let sigma = if mu > 0.0 {
                        let ratio = (mu_aff / NI as f64 / mu).max(0.0).min(1.0);
                        ratio * ratio * ratio
                    } else {
                        0.0
                    };
                    __pvi_comment!("corrector: r_c = s lam + ds_aff dlam_aff - sigma mu");
                    for i in 0..NI {
                        let rc = self.s[i] * self.lam[i] + self.ds_aff[i] * self.dlam_aff[i] - sigma * mu;
                        self.rhs[NZ + NE + i] = -self.res[NZ + NE + i] + rc / self.lam[i];
                        self.rc[i] = rc;
                    }
                    self.solve_refined(p);
                    for i in 0..NI {
                        let dlam = self.step[NZ + NE + i];
                        self.dlam[i] = dlam;
                        self.ds[i] = -(self.rc[i] + self.s[i] * dlam) / self.lam[i];
                    }
                }

                fn extract(&mut self, p: &Params, status: Status, iterations: u32, r: &Residuals) {
                    let sol = &mut self.solution;
                    for j in 0..N {
                        let u0 = j * (NU + NX);
                        sol.u[j].copy_from_slice(&self.z[u0..u0 + NU]);
                        sol.x[j].copy_from_slice(&self.z[u0 + NU..u0 + NU + NX]);
                    }
                    #y_out
                    #slack_out
                    sol.objective = r.objective;
                    sol.info = Info { status, iterations, primal_residual: r.primal, dual_residual: r.dual, gap: r.gap };
                }
            }

            /// The solver's first guess: z = (u_0, x_1, ..., u_{N-1}, x_N) at the
            /// references (slacks, if any, at 0). With references that follow the
            /// dynamics it is the unconstrained optimum, with nu = 0.
            fn reference_guess(p: &Params) -> [f64; NZ] {
                let mut z = [0.0; NZ];
                for j in 0..N {
                    let u0 = j * (NU + NX);
                    z[u0..u0 + NU].copy_from_slice(&p.u_ref[j]);
                    z[u0 + NU..u0 + NU + NX].copy_from_slice(&p.x_ref[j]);
                }
                z
            }

            /// The cost of the contract at z, constants included.
            fn objective(p: &Params, z: &[f64; NZ]) -> f64 {
                let mut f = 0.0;
                for j in 0..N {
                    let u0 = j * (NU + NX);
                    let x0 = u0 + NU;
                    let eu: [f64; NU] = core::array::from_fn(|a| z[u0 + a] - p.u_ref[j][a]);
                    let ex: [f64; NX] = core::array::from_fn(|a| z[x0 + a] - p.x_ref[j][a]);
                    f += #input_form;
                    f += if j + 1 < N { #state_form } else { #terminal_form };
                }
                #soft_objective
                f
            }

            fn params_finite(p: &Params) -> bool {
                #(#finite)&&*
            }
        }
    }
}
