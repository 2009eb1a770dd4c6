//! Token helpers shared by the kernels and the runtime: quadratic and
//! linear cost terms with the weights folded in, parameter references,
//! constant arrays and the per-stage accessors of `Params`.

use super::expr::{ix, lit, Mono, Sum};
use crate::kkt::{Coef, ParamSource};
use crate::problem::Problem;
use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

/// `e' W e` with the spec's weights folded in: one term per nonzero entry of
/// the upper triangle (off-diagonal entries doubled), so a diagonal weight
/// costs one product per component instead of a full double loop.
pub(crate) fn quadratic_form(w: &[Vec<f64>], e: &Ident) -> TokenStream {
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
pub(crate) fn linear_cost(w: &[Vec<f64>], reference: &TokenStream, base: &Ident) -> TokenStream {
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

/// Where a parameter entry lives in the emitted code.
pub(crate) fn param_tokens(p: &Problem, s: ParamSource) -> TokenStream {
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

pub(crate) fn coef_mono(p: &Problem, c: Coef) -> Mono {
    match c {
        Coef::Const(v) => Mono::constant(v),
        Coef::Param { source, negate } => {
            Mono::atom(if negate { -1.0 } else { 1.0 }, param_tokens(p, source))
        }
    }
}

/// `&self.field[k]` when the field is per stage, else `&self.field` (`&mut` when `mutable`).
pub(crate) fn stage_ref(per_stage: bool, field: TokenStream, mutable: bool) -> TokenStream {
    let m = if mutable { quote!(mut) } else { quote!() };
    if per_stage {
        quote!(&#m self.#field[k])
    } else {
        quote!(&#m self.#field)
    }
}

/// The type `[[f64; C]; R]` (`[[[f64; C]; R]; N]` when `per_stage`) and its zero value.
pub(crate) fn matrix_field(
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

pub(crate) fn matrix_tokens(m: &[Vec<f64>]) -> TokenStream {
    let rows = m.iter().map(|r| {
        let vals = r.iter().map(|&v| lit(v));
        quote!([#(#vals),*])
    });
    quote!([#(#rows),*])
}

pub(crate) fn vector_tokens(v: &[f64]) -> TokenStream {
    let vals = v.iter().map(|&x| lit(x));
    quote!([#(#vals),*])
}

/// The `let` bindings of `slots` that `body` names: a kernel binds only the
/// workspace it uses.
pub(crate) fn used_slots(body: &TokenStream, slots: &[(&str, TokenStream)]) -> TokenStream {
    let mut names = std::collections::HashSet::new();
    super::value_numbering::names_in(body, &mut names);
    slots
        .iter()
        .filter(|(name, _)| names.contains(*name))
        .map(|(_, binding)| binding.clone())
        .collect()
}

/// `name`, or `_name` when `body` does not name it: a kernel's parameter
/// that this family's kernel has no use for.
pub(crate) fn param(name: &str, body: &TokenStream) -> Ident {
    let mut names = std::collections::HashSet::new();
    super::value_numbering::names_in(body, &mut names);
    if names.contains(name) {
        quote::format_ident!("{name}")
    } else {
        quote::format_ident!("_{name}")
    }
}

/// A range of indices as two literals, start and end, for emitted slices.
pub(crate) fn range_literals(r: &core::ops::Range<usize>) -> (Literal, Literal) {
    (
        Literal::usize_unsuffixed(r.start),
        Literal::usize_unsuffixed(r.end),
    )
}
