//! The spec's `solver.infeasibility_radius` in the emitted Farkas tests.
//!
//! For lam >= 0 and r = E'nu + G'lam, every feasible z has
//! r'z = nu'E z + lam'G z <= d'nu + h'lam = -c, so c <= ||r||_1 ||z||_inf:
//! when c >= R ||r||_1, every feasible point has an entry of magnitude R or
//! more. A user who knows that such a plan is meaningless (forces of
//! kilonewtons for a robot arm) names R, and the solve says Infeasible there
//! instead of running to its bound towards points it could never use.
//! Without the key nothing is emitted.

use super::super::expr::lit;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// The radius and its test, for the module's constants.
pub(crate) fn radius_items(p: &Problem) -> TokenStream {
    let Some(radius) = p.settings.infeasibility_radius else {
        return quote!();
    };
    let radius = lit(radius);
    quote! {
        /// `solver.infeasibility_radius`: a problem whose every feasible point
        /// has an entry of this magnitude or more is reported Infeasible.
        const INFEASIBILITY_RADIUS: f64 = #radius;

        /// certificate >= R ||r||_1 with r = E'nu + G'lam: r'z <= -certificate
        /// on every feasible z, so each has ||z||_inf >= R.
        fn beyond_radius(r: &[f64], certificate: f64) -> bool {
            let mut r_1 = 0.0;
            for &v in r.iter() { r_1 += abs(v); }
            r_1 * INFEASIBILITY_RADIUS <= certificate
        }
    }
}

/// The Farkas test's condition: `relative`, the test against the
/// iterate's norm, or the radius test on `residual` (r) when the spec names
/// a radius; `relative` alone, token for token, without one.
pub(crate) fn farkas_condition(
    radius: Option<f64>,
    relative: TokenStream,
    residual: TokenStream,
) -> TokenStream {
    match radius {
        Some(_) => quote!((#relative || beyond_radius(#residual, certificate))),
        None => relative,
    }
}
