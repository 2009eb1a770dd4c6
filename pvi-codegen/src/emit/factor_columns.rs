//! The left-looking numeric factorisation, column by column: for column j,
//! t_k = L_jk D_k; D_j = K_jj + reg_j - sum_k L_jk t_k, clamped away from
//! zero with its known sign; L_ij = (K_ij - sum_k L_ik t_k) / D_j. Each sum
//! is split into its once-per-solve part (the static columns') and its
//! per-iteration part, constants folded, and each piece of code goes to the
//! body that runs it.

use super::expr::{ix, lit, Mono, Sum};
use super::factor::{Factor, Slot, DYNAMIC_REGULARISATION};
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
use std::collections::{BTreeSet, HashMap, HashSet};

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
/// and unrolled code, where the interleaved layout runs faster).
fn emit_factor_at(
    p: &Problem,
    kkt: &Kkt,
    sym: &Symbolic,
    looped: bool,
    l21_base: Option<usize>,
    rows_deleted_from: Option<&Factor>,
) -> Factor {
    ColumnFactoriser::new(p, kkt, sym, looped, l21_base, rows_deleted_from).run()
}

/// The factorisation being emitted, and what it has filled so far.
struct ColumnFactoriser<'a> {
    p: &'a Problem,
    kkt: &'a Kkt,
    sym: &'a Symbolic,
    looped: bool,
    /// Where L21's entries start when they have a range of their own.
    l21_base: Option<usize>,
    /// With the rows deleted: the full factor whose slots are written.
    full: Option<&'a Factor>,
    split: usize,
    dual: bool,
    lam0: usize,
    l: HashMap<(usize, usize), Slot>,
    schur: HashMap<(usize, usize), Mono>,
    d: Vec<Slot>,
    dinv: Vec<Slot>,
    static_chunks: StageChunks,
    dynamic_chunks: StageChunks,
    coupling_chunks: StageChunks,
    stored: usize,
    stored_partial: usize,
    /// H's own entries, and L21's when they have their own range.
    stored_leading: usize,
    stored_l21: usize,
    flops_static: usize,
    flops_dynamic: usize,
    /// The dual path keeps one slot per entry: its L21 has a range of its own.
    numbering: Option<ValueNumbering>,
}

/// One column's code and temporaries while it is emitted.
#[derive(Default)]
struct Column {
    /// Once-per-solve and per-iteration statements.
    s_col: TokenStream,
    d_col: TokenStream,
    /// The static temporaries, kept apart so that those no statement uses
    /// can be left out: (name, definition, flops).
    s_temporaries: Vec<(String, TokenStream, usize)>,
    /// L21 entries of this column, and the t_k they need (restated:
    /// `s_col`'s are out of scope).
    c_col: TokenStream,
    t_code: HashMap<usize, TokenStream>,
    c_needed: BTreeSet<usize>,
    /// t_k = L_jk D_k, in the part that owns column k.
    t: HashMap<usize, Mono>,
}

fn l_arr() -> TokenStream {
    quote!(l)
}

impl<'a> ColumnFactoriser<'a> {
    fn new(
        p: &'a Problem,
        kkt: &'a Kkt,
        sym: &'a Symbolic,
        looped: bool,
        l21_base: Option<usize>,
        full: Option<&'a Factor>,
    ) -> Self {
        let n = kkt.size;
        ColumnFactoriser {
            p,
            kkt,
            sym,
            looped,
            l21_base,
            full,
            split: sym.static_columns,
            dual: sym.dual,
            lam0: kkt.num_primal + kkt.num_equalities,
            l: HashMap::new(),
            schur: HashMap::new(),
            d: Vec::with_capacity(n),
            dinv: Vec::with_capacity(n),
            static_chunks: StageChunks::default(),
            dynamic_chunks: StageChunks::default(),
            coupling_chunks: StageChunks::default(),
            stored: 0,
            stored_partial: 0,
            stored_leading: 0,
            stored_l21: l21_base.unwrap_or(0),
            flops_static: 0,
            flops_dynamic: 0,
            numbering: (!sym.dual).then(ValueNumbering::default),
        }
    }

    /// Every column, then the factor.
    fn run(mut self) -> Factor {
        for j in 0..self.kkt.size {
            self.column(j);
        }
        let mut static_body = TokenStream::new();
        let mut dynamic_body = TokenStream::new();
        static_body.extend(self.static_chunks.finish(self.looped));
        dynamic_body.extend(self.dynamic_chunks.finish(self.looped));
        Factor {
            static_body,
            coupling_body: self.coupling_chunks.finish(self.looped),
            dynamic_body,
            l: self.l,
            dinv: self.dinv,
            schur: self.schur,
            stored_l: self.stored,
            stored_leading: self.stored_leading,
            stored_partial: self.stored_partial,
            flops_static: self.flops_static,
            flops_dynamic: self.flops_dynamic,
        }
    }

    fn column(&mut self, j: usize) {
        let node = self.sym.perm[j];
        let kind = self.kkt.kinds[node];
        if let Some(full) = self.full {
            if j < self.split {
                self.copy_static_column(j, full);
                return;
            }
            if kind == NodeKind::Inequality {
                self.delete_row_column(j, full);
                return;
            }
        }
        if j == self.split && self.l21_base.is_some() {
            // the per-iteration entries follow L21's range
            self.stored = self.stored_l21;
        }
        let mut col = Column::default();
        if let Some(n) = self.numbering.as_mut() {
            n.temporaries.clear();
        }
        self.temporaries(j, &mut col);
        self.pivot(j, &mut col);
        for &i in &self.sym.columns[j] {
            self.entry(i, j, &mut col);
        }
        self.finish_column(j, col);
    }

    /// With the rows deleted, a static column is `full`'s: only its slots
    /// are recorded, the rows' entries as zeros, for the solve with this factor.
    fn copy_static_column(&mut self, j: usize, full: &Factor) {
        self.d.push(Slot::Const(0.0));
        self.dinv.push(full.dinv[j]);
        for &i in &self.sym.columns[j] {
            let row = self.kkt.kinds[self.sym.perm[i]] == NodeKind::Inequality;
            self.l.insert(
                (i, j),
                if row {
                    Slot::Const(0.0)
                } else {
                    full.l[&(i, j)]
                },
            );
        }
    }

    /// A deleted row's column: its pivot and its stored entries zeroed.
    fn delete_row_column(&mut self, j: usize, full: &Factor) {
        let node = self.sym.perm[j];
        let jl = ix(j);
        let mut code = quote!(d[#jl] = 0.0; dinv[#jl] = 0.0;);
        for &i in &self.sym.columns[j] {
            if let Some(Slot::Stored(at)) = full.l.get(&(i, j)) {
                let at = ix(*at);
                code.extend(quote!(l[#at] = 0.0;));
            }
            self.l.insert((i, j), Slot::Const(0.0));
        }
        self.d.push(Slot::Const(0.0));
        self.dinv.push(Slot::Const(0.0));
        let mut chunk = comment(&format!(
            "column {j}: row {}, deleted",
            self.kkt.labels[node]
        ));
        chunk.extend(quote!({ #code }));
        self.dynamic_chunks.push(self.kkt.stage[node], chunk);
    }

    /// t_k = L_jk D_k for every k of row j, named by position in the row
    /// so that congruent stages match for rolling.
    fn temporaries(&mut self, j: usize, col: &mut Column) {
        for (position, &k) in self.sym.rows[j].iter().enumerate() {
            if self.full.is_some() && k < self.split {
                continue;
            }
            let prod = Sum::from(
                self.l[&(j, k)]
                    .mono(&l_arr())
                    .mul(&self.d[k].mono(&quote!(d))),
            );
            let m = match prod.value() {
                Some(v) => Mono::constant(v),
                None => {
                    let name = format_ident!("t{}", position + 1);
                    let e = prod.to_tokens();
                    if k < self.split {
                        let definition = quote!(let #name = #e;);
                        if let Some(n) = self.numbering.as_mut() {
                            let text = n.key(&e);
                            n.temporaries.insert(name.to_string(), text);
                        }
                        col.s_temporaries.push((
                            name.to_string(),
                            definition.clone(),
                            prod.flops(),
                        ));
                        col.t_code.insert(k, definition);
                    } else {
                        self.flops_dynamic += prod.flops();
                        col.d_col.extend(quote!(let #name = #e;));
                    }
                    Mono::atom(1.0, quote!(#name))
                }
            };
            col.t.insert(k, m);
        }
    }

    /// D_j: the W-free part (diagonal, regularisation, updates from static
    /// columns), then -W_i and the updates from dynamic columns; folded,
    /// or emitted with the dynamic regularisation's clamp.
    fn pivot(&mut self, j: usize, col: &mut Column) {
        let node = self.sym.perm[j];
        let kind = self.kkt.kinds[node];
        let sign = pivot_sign(kind);
        let is_static = j < self.split;
        let eps = self.p.settings.regularisation;
        let mut pivot_static = Sum::default();
        if kind == NodeKind::Primal {
            pivot_static.add(coef_mono(self.p, self.kkt.diag[node]));
        }
        match kind {
            NodeKind::Primal => pivot_static.add(Mono::constant(eps)),
            NodeKind::Equality => pivot_static.add(Mono::constant(-eps)),
            NodeKind::Inequality => {}
        }
        let mut pivot_dynamic = Sum::default();
        for &k in &self.sym.rows[j] {
            if self.full.is_some() && k < self.split {
                continue;
            }
            let term = self.l[&(j, k)].mono(&l_arr()).mul(&col.t[&k]);
            if k < self.split {
                pivot_static.sub(term);
            } else {
                pivot_dynamic.sub(term);
            }
        }
        let pivot = if is_static {
            pivot_static
        } else {
            let settled = self.settled(j, j, &pivot_static, col);
            let mut full = Sum::from(settled);
            if kind == NodeKind::Inequality {
                let i = ix(node - self.lam0);
                full.add(Mono::atom(-1.0, quote!(w[#i])));
            }
            full.add_sum(&pivot_dynamic);
            full
        };
        // a pivot that `full` stores is stored here too, for the solves
        let stored_in_full = matches!(self.full.map(|f| f.dinv[j]), Some(Slot::Stored(_)));
        match pivot.value().filter(|_| !stored_in_full) {
            Some(v) => {
                let v = if sign * v >= DYNAMIC_REGULARISATION {
                    v
                } else {
                    sign * DYNAMIC_REGULARISATION
                };
                self.d.push(Slot::Const(v));
                self.dinv.push(Slot::Const(1.0 / v));
            }
            None => {
                let flops = pivot.flops() + 1;
                // a constant pivot that `full` stores stands alone: no parentheses
                let e = match pivot.value() {
                    Some(v) if v < 0.0 => {
                        let magnitude = proc_macro2::Literal::f64_unsuffixed(-v);
                        quote!(-#magnitude)
                    }
                    _ => pivot.to_tokens(),
                };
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
                    self.flops_static += flops;
                    col.s_col.extend(code);
                } else {
                    self.flops_dynamic += flops;
                    col.d_col.extend(code);
                }
                self.d.push(Slot::Stored(j));
                self.dinv.push(Slot::Stored(j));
            }
        }
    }

    /// The once-per-solve partial sum of entry (i, j) of a dynamic column,
    /// settled into `partial` (or `full`'s, with the rows deleted), and
    /// recorded as that entry's part of the Schur complement.
    fn settled(&mut self, i: usize, j: usize, sum: &Sum, col: &mut Column) -> Mono {
        let settled = match self.full {
            Some(full) => full.schur[&(i, j)].clone(),
            None => settle(
                sum,
                &mut col.s_col,
                &mut self.stored_partial,
                &mut self.flops_static,
                self.numbering.as_mut(),
            ),
        };
        self.schur.insert((i, j), settled.clone());
        settled
    }

    /// L_ij, below the pivot of column j.
    fn entry(&mut self, i: usize, j: usize, col: &mut Column) {
        if let Some(Slot::Const(v)) = self.full.map(|f| f.l[&(i, j)]) {
            // folded in `full` (no row reaches it): the same constant
            self.l.insert((i, j), Slot::Const(v));
            return;
        }
        if self.full.is_some() && self.kkt.kinds[self.sym.perm[i]] == NodeKind::Inequality {
            // a deleted row's entries: zero, so that its forward value stays finite
            if let Some(Slot::Stored(at)) = self.full.and_then(|f| f.l.get(&(i, j))) {
                let at = ix(*at);
                col.d_col.extend(quote!(l[#at] = 0.0;));
            }
            self.l.insert((i, j), Slot::Const(0.0));
            return;
        }
        let sum = self.entry_sum(i, j, col);
        // with the rows deleted, an entry goes to `full`'s slot (the solves read it there)
        let full_slot = match self.full.map(|f| f.l[&(i, j)]) {
            Some(Slot::Stored(at)) => Some(at),
            _ => None,
        };
        let folded = match (sum.value(), self.dinv[j]) {
            (Some(v), Slot::Const(di)) if full_slot.is_none() => Some(v * di),
            _ => None,
        };
        match folded {
            Some(v) => {
                self.l.insert((i, j), Slot::Const(v));
            }
            None => self.store_entry(i, j, &sum, full_slot, col),
        }
    }

    /// K_ij - sum_k L_ik t_k, the static part settled where column j is dynamic.
    fn entry_sum(&mut self, i: usize, j: usize, col: &mut Column) -> Sum {
        let is_static = j < self.split;
        let (a, b) = (self.sym.perm[i], self.sym.perm[j]);
        let key = if a > b { (a, b) } else { (b, a) };
        let (mut s_sum, mut d_sum) = (Sum::default(), Sum::default());
        if let Some(&c) = self.kkt.lower.get(&key) {
            s_sum.add(coef_mono(self.p, c));
        }
        let (rows_i, rows_j) = (&self.sym.rows[i], &self.sym.rows[j]);
        let (mut ri, mut rj) = (rows_i.iter().peekable(), rows_j.iter().peekable());
        while let (Some(&&x), Some(&&y)) = (ri.peek(), rj.peek()) {
            if x == y && self.full.is_some() && x < self.split {
                // the static columns' part is `full`'s partial sum
                ri.next();
                rj.next();
            } else if x == y {
                let term = self.l[&(i, x)].mono(&l_arr()).mul(&col.t[&x]);
                if x < self.split {
                    if is_static && self.dual && i >= self.split {
                        col.c_needed.insert(x);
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
        if is_static {
            s_sum
        } else {
            let mut full = Sum::from(self.settled(i, j, &s_sum, col));
            full.add_sum(&d_sum);
            full
        }
    }

    /// An entry that is not a constant: a slot of `l` (an earlier one when
    /// value numbering finds its value there) and the statement that fills it.
    fn store_entry(
        &mut self,
        i: usize,
        j: usize,
        sum: &Sum,
        full_slot: Option<usize>,
        col: &mut Column,
    ) {
        let is_static = j < self.split;
        let coupling = is_static && self.dual && i >= self.split;
        let e = sum.to_factor_tokens();
        let factor = match self.dinv[j] {
            Slot::Const(di) => lit(di),
            Slot::Stored(k) => {
                let k = ix(k);
                quote!(dinv[#k])
            }
        };
        // a static entry whose value an earlier slot holds
        let key = match self.numbering.as_ref() {
            Some(n) if is_static => Some(format!("{} * {}", n.key(&e), factor)),
            _ => None,
        };
        let known = key
            .as_ref()
            .and_then(|key| self.numbering.as_ref().and_then(|n| n.l.get(key)));
        if let Some(&idx) = known {
            self.l.insert((i, j), Slot::Stored(idx));
            return;
        }
        let idx = match (full_slot, self.l21_base) {
            (Some(at), _) => at,
            (None, Some(_)) if coupling => {
                self.stored_l21 += 1;
                self.stored_l21 - 1
            }
            (None, _) => {
                self.stored += 1;
                self.stored - 1
            }
        };
        if is_static && !coupling {
            self.stored_leading += 1;
        }
        if let (Some(n), Some(key)) = (self.numbering.as_mut(), key) {
            n.l.insert(key, idx);
        }
        let at = ix(idx);
        let code = quote!(l[#at] = #e * #factor;);
        if coupling {
            self.flops_static += sum.flops() + 1;
            col.c_col.extend(code);
        } else if is_static {
            self.flops_static += sum.flops() + 1;
            col.s_col.extend(code);
        } else {
            self.flops_dynamic += sum.flops() + 1;
            col.d_col.extend(code);
        }
        self.l.insert((i, j), Slot::Stored(idx));
    }

    /// The column's code into the bodies that run it: L21's part into the
    /// coupling body, the rest by whether it sees W.
    fn finish_column(&mut self, j: usize, col: Column) {
        let node = self.sym.perm[j];
        let label = &self.kkt.labels[node];
        let is_static = j < self.split;
        let note = format!(
            "column {j}: pivot {label}, {} entries below",
            self.sym.columns[j].len()
        );
        let stage = self.kkt.stage[node];
        if !col.c_col.is_empty() {
            // in rows[j]'s order, as in `s_col`
            let mut c_ts = TokenStream::new();
            for k in &self.sym.rows[j] {
                if col.c_needed.contains(k) {
                    if let Some(code) = col.t_code.get(k) {
                        c_ts.extend(code.clone());
                    }
                }
            }
            let c_col = &col.c_col;
            let mut code = comment(&format!("column {j}: pivot {label}, its inequality rows"));
            code.extend(quote!({ #c_ts #c_col }));
            self.coupling_chunks.push(stage, code);
        }
        // with value numbering a temporary may have lost its every use
        let mut used = HashSet::new();
        names_in(&col.s_col, &mut used);
        let mut temporaries = TokenStream::new();
        for (name, definition, flops) in &col.s_temporaries {
            if self.numbering.is_none() || used.contains(name) {
                temporaries.extend(definition.clone());
                self.flops_static += flops;
            }
        }
        if !col.s_col.is_empty() {
            let s_col = &col.s_col;
            let mut code = comment(&note);
            code.extend(quote!({ #temporaries #s_col }));
            if self.dual && !is_static {
                self.coupling_chunks.push(stage, code);
            } else {
                self.static_chunks.push(stage, code);
            }
        }
        if !col.d_col.is_empty() {
            let d_col = &col.d_col;
            let mut code = comment(&note);
            code.extend(quote!({ #d_col }));
            self.dynamic_chunks.push(stage, code);
        }
    }
}
