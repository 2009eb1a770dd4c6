//! The module's free functions: small vector helpers, and the emitted
//! kernels behind their signatures (KKT and Hessian products, the LDL' solve).

use super::super::tokens::param;
use super::super::Kernels;
use proc_macro2::TokenStream;
use quote::quote;

/// The helpers, the kernels and `Residuals`; `primal_products` are the
/// guess's block products ([`super::guess::primal_products`]).
pub(crate) fn free_functions(kernels: &Kernels, primal_products: &TokenStream) -> TokenStream {
    let (solve_body, product_body, hessian_body) =
        (&kernels.solve, &kernels.product, &kernels.hessian);
    let kkt_mul_p = param("p", product_body);
    let kkt_mul_a_s = param("a_s", product_body);
    let hessian_mul_v = param("v", hessian_body);
    let ldl_solve_l = param("l", solve_body);
    let ldl_solve_dinv = param("dinv", solve_body);
    quote! {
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
        fn kkt_mul(#kkt_mul_p: &Params, #kkt_mul_a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NK], out: &mut [f64; NK]) {
            #product_body
        }

        /// out = P v (the cost's Hessian, weights folded in).
        fn hessian_mul(#hessian_mul_v: &[f64; NZ], out: &mut [f64; NZ]) {
            #hessian_body
        }

        #primal_products

        /// x = (L D L')^{-1} b with the factor of the regularised KKT matrix.
        fn ldl_solve(#ldl_solve_l: &[f64; NL], #ldl_solve_dinv: &[f64; NK], b: &[f64; NK], x: &mut [f64; NK]) {
            #solve_body
        }

        /// Residuals at the current iterate.
        struct Residuals { primal: f64, dual: f64, gap: f64, objective: f64 }
    }
}
