//! The emitted numeric factorisation: its slots (folded constants or
//! stored values), its code in the once-per-solve, coupling and
//! per-iteration bodies, and its counts ([`super::factor_columns`] fills it).

use super::expr::{ix, Mono};
use proc_macro2::TokenStream;
use quote::quote;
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
