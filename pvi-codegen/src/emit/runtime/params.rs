//! `Params`, the runtime parameters of one QP instance: its fields (shared
//! or per stage, as the spec says), their zero default, the per-stage
//! accessors, and the finite check of every entry.

use super::super::tokens::{matrix_field, stage_ref};
use super::rate_rows::RateRowTokens;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// `Params`, its `Default` and its accessors.
pub(crate) fn params(p: &Problem) -> TokenStream {
    let (tv, aff, ps) = (p.time_varying, p.affine, p.per_stage_constraints);
    let has_rows = p.state_rows > 0;
    let rate = RateRowTokens::of(p);
    let (rate_field, rate_zero, rate_accessors) =
        (&rate.param_field, &rate.param_zero, &rate.param_accessors);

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
    quote! {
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
            #rate_field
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
                    #rate_zero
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
            #rate_accessors
        }
    }
}

/// `params_finite`: every entry of every parameter field is finite.
pub(crate) fn params_finite(p: &Problem) -> TokenStream {
    let (tv, aff, ps) = (p.time_varying, p.affine, p.per_stage_constraints);
    let has_rows = p.state_rows > 0;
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
    finite.extend(RateRowTokens::of(p).param_finite);
    quote! {
        fn params_finite(p: &Params) -> bool {
            #(#finite)&&*
        }
    }
}
