//! The static factor kept between solves: the part of the factorisation
//! that does not depend on W reads only Phi_j, Gamma_j and the scaled rows,
//! so a control loop with a fixed model (the common linear MPC) factorises
//! it once. The key is compared bit for bit, so a reused factor is the one a
//! fresh factorisation would compute.

use super::super::tokens::matrix_field;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// The pieces of the cache, for the full path (the dual path factorises its
/// leading block lazily, within the solve).
pub(crate) struct StaticCache {
    /// Workspace fields and their zero values.
    pub fields: TokenStream,
    pub zeros: TokenStream,
    /// `static_factor_is_current` and `remember_static_factor`.
    pub methods: TokenStream,
    /// The part of `solve` that replaces `self.factor_static(p);`.
    pub factor: TokenStream,
}

/// Words (f64) the cache adds to the workspace: the key's Phi_j, Gamma_j
/// and scaled rows (its flag is a small field).
pub(crate) fn cache_words(p: &Problem) -> usize {
    let stages = if p.time_varying { p.horizon } else { 1 };
    stages * p.states * (p.states + p.inputs)
        + p.num_constraint_matrices() * p.state_rows * p.states
}

impl StaticCache {
    pub(crate) fn of(p: &Problem) -> StaticCache {
        let (phi_ty, phi_zero) = matrix_field(p.time_varying, quote!(NX), quote!(NX));
        let (gamma_ty, gamma_zero) = matrix_field(p.time_varying, quote!(NX), quote!(NU));
        // the depth of the arrays, for a flat bitwise comparison
        let flat = |per_stage: bool| {
            if per_stage {
                quote!(.iter().flatten().flatten())
            } else {
                quote!(.iter().flatten())
            }
        };
        let (phi_flat, gamma_flat) = (flat(p.time_varying), flat(p.time_varying));
        let fields = quote! {
            /// Phi, Gamma and the scaled rows the static factor in `l` was
            /// computed from, and whether it was (`static_factor_is_current`).
            factored_phi: #phi_ty,
            factored_gamma: #gamma_ty,
            factored_a_s: [[[f64; NX]; NC]; NA],
            static_factored: bool,
        };
        let zeros = quote! {
            factored_phi: #phi_zero,
            factored_gamma: #gamma_zero,
            factored_a_s: [[[0.0; NX]; NC]; NA],
            static_factored: false,
        };
        let methods = quote! {
            /// Whether the static factor in the workspace is that of `p`:
            /// the last factorisation read bit-identical Phi_j, Gamma_j and
            /// scaled rows (`setup` has scaled this solve's).
            fn static_factor_is_current(&self, p: &Params) -> bool {
                fn same<'a>(a: impl Iterator<Item = &'a f64>, b: impl Iterator<Item = &'a f64>) -> bool {
                    a.zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
                }
                self.static_factored
                    && same(p.phi #phi_flat, self.factored_phi #phi_flat)
                    && same(p.gamma #gamma_flat, self.factored_gamma #gamma_flat)
                    && same(self.a_s.iter().flatten().flatten(), self.factored_a_s.iter().flatten().flatten())
            }

            /// Keeps the key of the static factor just computed.
            fn remember_static_factor(&mut self, p: &Params) {
                self.factored_phi = p.phi;
                self.factored_gamma = p.gamma;
                self.factored_a_s = self.a_s;
                self.static_factored = true;
            }
        };
        let factor = quote! {
            __pvi_comment!("the static factor only when the model changed: a loop with a fixed model factorises it once");
            if !self.static_factor_is_current(p) {
                self.factor_static(p);
                self.remember_static_factor(p);
            }
        };
        StaticCache {
            fields,
            zeros,
            methods,
            factor,
        }
    }
}
