//! Value numbering of the once-per-solve slots of the factor.

use super::expr::{ix, Mono, Sum};
use proc_macro2::TokenStream;
use quote::quote;
use std::collections::HashMap;

/// A partial sum folded to a constant, or emitted into `partial[idx]`;
/// with `numbering`, a sum whose value an earlier slot already holds
/// reuses it.
pub(crate) fn settle(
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
pub(crate) struct ValueNumbering {
    pub(crate) l: HashMap<String, usize>,
    pub(crate) partial: HashMap<String, usize>,
    /// The current column's temporaries t_k, by name: their expressions.
    pub(crate) temporaries: HashMap<String, String>,
}

impl ValueNumbering {
    /// The expression's text with the column's temporaries substituted.
    pub(crate) fn key(&self, e: &TokenStream) -> String {
        let mut out = String::new();
        self.expand(e, &mut out);
        out
    }

    pub(crate) fn expand(&self, e: &TokenStream, out: &mut String) {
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
pub(crate) fn names_in(e: &TokenStream, out: &mut std::collections::HashSet<String>) {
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
