//! What soft rows add to the module: the slacks' penalty in the linear cost
//! and the objective, the `slack` field of `Solution`, and the constants.

use super::super::expr::lit;
use super::super::tokens::range_literals;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// The soft rows' pieces of the module; every piece is empty without them.
#[derive(Default)]
pub(crate) struct SoftRowTokens {
    /// `SOFT_ROWS`'s value: `Some((rho_1, rho_2))` or `None`.
    pub(crate) contract_const: TokenStream,
    /// `SOFT_LINEAR` and `SOFT_QUADRATIC`.
    pub(crate) weights: TokenStream,
    /// rho_1 on every slack of q (in `setup`).
    pub(crate) linear_cost: TokenStream,
    /// The penalty's terms of the objective.
    pub(crate) objective: TokenStream,
    /// `Solution::slack`, its zero, and its extraction from z.
    pub(crate) field: TokenStream,
    pub(crate) zero: TokenStream,
    pub(crate) extract: TokenStream,
    /// The interior point's start: each slack's sigma >= 0 multiplier at
    /// least rho_1 (in `initialise`).
    pub(crate) start: TokenStream,
}

impl SoftRowTokens {
    pub(crate) fn of(p: &Problem) -> SoftRowTokens {
        let Some(w) = p.soft_rows.as_ref() else {
            return SoftRowTokens {
                contract_const: quote!(None),
                ..Default::default()
            };
        };
        let (l, q) = (lit(w.linear), lit(w.quadratic));
        SoftRowTokens {
            contract_const: quote!(Some((#l, #q))),
            weights: quote! {
                const SOFT_LINEAR: f64 = #l;
                const SOFT_QUADRATIC: f64 = #q;
            },
            linear_cost: quote! {
                __pvi_comment!("rho_1 on every slack");
                for i in 0..N * NC { self.q[N * (NU + NX) + i] = SOFT_LINEAR; }
            },
            objective: quote! {
                for i in 0..N * NC {
                    let s = z[N * (NU + NX) + i];
                    f += SOFT_LINEAR * s + SOFT_QUADRATIC * s * s;
                }
            },
            field: quote! {
                /// Slacks of the soft rows: A_j x_j <= b_j + `slack[j - 1]`.
                pub slack: [[f64; NC]; N],
            },
            zero: quote!(slack: [[0.0; NC]; N],),
            start: {
                let slacks = p.slack_rows();
                let (start, end) = range_literals(&slacks);
                quote! {
                    __pvi_comment!("sigma >= 0's multiplier is rho_1 at every optimum where its row holds (rho_1 - lam_row): from the generic start's O(1) it takes the first iterations many steps to grow that far");
                    for lam in self.lam[#start..#end].iter_mut() { *lam = lam.max(SOFT_LINEAR); }
                }
            },
            extract: quote! {
                for j in 0..N {
                    sol.slack[j].copy_from_slice(&self.z[N * (NU + NX) + j * NC..N * (NU + NX) + (j + 1) * NC]);
                }
            },
        }
    }
}
