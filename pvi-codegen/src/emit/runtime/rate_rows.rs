//! What input-rate rows add to the module: the `u_prev` parameter, the
//! rows' right-hand sides, the multipliers in `Solution`, and the
//! constants. Rows (after every other row in lam, `kkt.rs`):
//!
//! ```text
//!  u_j - u_{j-1} <= delta_j,   -(u_j - u_{j-1}) <= delta_j,   u_{-1} = u_prev,
//! ```
//!
//! delta_0 = `first`, delta_j = `step` for j >= 1; at j = 0 the parameter
//! moves into h.

use super::super::expr::ix;
use super::super::tokens::vector_tokens;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// The rate rows' pieces of the module; every piece but the constants and
/// the accessors is empty without them.
pub(crate) struct RateRowTokens {
    /// `INPUT_RATE` and `INPUT_RATE_FIRST`.
    pub(crate) contract_consts: TokenStream,
    /// `Params::u_prev`, its zero, and its finite check (an `&&` term).
    pub(crate) param_field: TokenStream,
    pub(crate) param_zero: TokenStream,
    pub(crate) param_finite: Option<TokenStream>,
    /// `Params::previous_input` and `previous_input_mut`.
    pub(crate) param_accessors: TokenStream,
    /// The rows' h (in `setup`).
    pub(crate) rhs: TokenStream,
    /// `Solution::y_rate_lower` and `y_rate_upper`, their zero, their
    /// extraction from lam, and the accessor `rate_multipliers`.
    pub(crate) solution_fields: TokenStream,
    pub(crate) solution_zero: TokenStream,
    pub(crate) solution_reset: TokenStream,
    pub(crate) extract: TokenStream,
    pub(crate) solution_accessor: TokenStream,
}

impl RateRowTokens {
    pub(crate) fn of(p: &Problem) -> RateRowTokens {
        let Some(rate) = p.input_rate.as_ref() else {
            return RateRowTokens {
                contract_consts: quote! {
                    /// Bound on |u_j - u_{j-1}|, j >= 1, when the spec has input-rate rows.
                    pub const INPUT_RATE: Option<[f64; NU]> = None;
                    /// Bound on |u_0 - u_prev|, when the spec has input-rate rows.
                    pub const INPUT_RATE_FIRST: Option<[f64; NU]> = None;
                },
                param_field: quote!(),
                param_zero: quote!(),
                param_finite: None,
                param_accessors: quote! {
                    /// u_prev, when the spec has input-rate rows.
                    pub fn previous_input(&self) -> Option<&[f64; NU]> { None }
                    /// Mutable u_prev, when the spec has input-rate rows.
                    pub fn previous_input_mut(&mut self) -> Option<&mut [f64; NU]> { None }
                },
                rhs: quote!(),
                solution_fields: quote!(),
                solution_zero: quote!(),
                solution_reset: quote!(),
                extract: quote!(),
                solution_accessor: quote! {
                    /// The multipliers (lower, upper) of the input-rate rows, when the spec has them.
                    pub fn rate_multipliers(&self) -> Option<(&[[f64; NU]; N], &[[f64; NU]; N])> { None }
                },
            };
        };
        let (step, first) = (vector_tokens(&rate.step), vector_tokens(&rate.first));
        let offset = ix(p.rate_row_offset());
        RateRowTokens {
            contract_consts: quote! {
                /// Bound on |u_j - u_{j-1}|, j >= 1 (input-rate rows).
                pub const INPUT_RATE: Option<[f64; NU]> = Some(#step);
                /// Bound on |u_0 - u_prev| (input-rate rows).
                pub const INPUT_RATE_FIRST: Option<[f64; NU]> = Some(#first);
            },
            param_field: quote! {
                /// The input applied last, u_{-1}: the input-rate rows bound u_0 - u_prev.
                pub u_prev: [f64; NU],
            },
            param_zero: quote!(u_prev: [0.0; NU],),
            param_finite: Some(quote!(all_finite(p.u_prev.iter()))),
            param_accessors: quote! {
                /// u_prev, when the spec has input-rate rows.
                pub fn previous_input(&self) -> Option<&[f64; NU]> { Some(&self.u_prev) }
                /// Mutable u_prev, when the spec has input-rate rows.
                pub fn previous_input_mut(&mut self) -> Option<&mut [f64; NU]> { Some(&mut self.u_prev) }
            },
            rhs: quote! {
                __pvi_comment!("input-rate rows: delta, with u_prev moved into h at stage 0");
                const RATE_STEP: [f64; NU] = #step;
                const RATE_FIRST: [f64; NU] = #first;
                for i in 0..NU {
                    self.h[#offset + i] = RATE_FIRST[i] + p.u_prev[i];
                    self.h[#offset + N * NU + i] = RATE_FIRST[i] - p.u_prev[i];
                }
                for j in 1..N {
                    for i in 0..NU {
                        self.h[#offset + j * NU + i] = RATE_STEP[i];
                        self.h[#offset + N * NU + j * NU + i] = RATE_STEP[i];
                    }
                }
            },
            solution_fields: quote! {
                /// Multipliers (>= 0) of u_j - u_{j-1} >= -delta: `y_rate_lower[j]`,
                /// j = 0..N-1 (u_{-1} = `u_prev`).
                pub y_rate_lower: [[f64; NU]; N],
                /// Multipliers (>= 0) of u_j - u_{j-1} <= delta.
                pub y_rate_upper: [[f64; NU]; N],
            },
            solution_zero: quote!(y_rate_lower: [[0.0; NU]; N], y_rate_upper: [[0.0; NU]; N],),
            solution_reset: quote! {
                self.solution.y_rate_lower = [[0.0; NU]; N];
                self.solution.y_rate_upper = [[0.0; NU]; N];
            },
            extract: quote! {
                for j in 0..N {
                    for i in 0..NU {
                        sol.y_rate_upper[j][i] = self.lam[#offset + j * NU + i];
                        sol.y_rate_lower[j][i] = self.lam[#offset + N * NU + j * NU + i];
                    }
                }
            },
            solution_accessor: quote! {
                /// The multipliers (lower, upper) of the input-rate rows, when the spec has them.
                pub fn rate_multipliers(&self) -> Option<(&[[f64; NU]; N], &[[f64; NU]; N])> {
                    Some((&self.y_rate_lower, &self.y_rate_upper))
                }
            },
        }
    }
}
