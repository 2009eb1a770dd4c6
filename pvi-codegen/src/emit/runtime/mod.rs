//! The emitted solver module, construct by construct: the constants, the
//! `Params` and result types, the `Solver` workspace, the free kernels and
//! the methods of the interior-point method (driver, Newton step, guess,
//! active-set finish, dual path).

mod constants;
mod driver;
mod dual;
mod finish;
mod guess;
mod infeasibility_radius;
mod kernels;
mod newton;
mod params;
mod rate_rows;
mod settings;
mod soft_rows;
mod static_cache;
mod types;
mod warm_start;

use super::dual_kernels::DualKernels;
use super::factor::Factor;
use super::Kernels;
use crate::kkt::Kkt;
use crate::paths::Paths;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// Words the static-factor cache adds to the workspace (full path only).
pub(crate) fn static_cache_words(p: &Problem) -> usize {
    static_cache::cache_words(p)
}

/// The workspace a dynamic factorisation (`factor_dynamic`,
/// `factor_rows_deleted`) may name, bound where `body` names it.
fn dynamic_slots(body: &TokenStream) -> TokenStream {
    super::tokens::used_slots(
        body,
        &[
            ("w", quote!(let w = &self.w;)),
            ("l", quote!(let l = &mut self.l;)),
            ("partial", quote!(let partial = &self.partial;)),
            ("d", quote!(let d = &mut self.dd;)),
            ("dinv", quote!(let dinv = &mut self.dinv;)),
        ],
    )
}

/// The workspace the static factorisation's parts may name, bound where
/// `body` names it.
fn static_slots(body: &TokenStream) -> TokenStream {
    super::tokens::used_slots(
        body,
        &[
            ("a_s", quote!(let a_s = &self.a_s;)),
            ("l", quote!(let l = &mut self.l;)),
            ("partial", quote!(let partial = &mut self.partial;)),
            ("d", quote!(let d = &mut self.dd;)),
            ("dinv", quote!(let dinv = &mut self.dinv;)),
        ],
    )
}

/// The whole `pub mod <name> { ... }`.
pub(crate) fn module(
    p: &Problem,
    kkt: &Kkt,
    factor: &Factor,
    kernels: &Kernels,
    dual: Option<&DualKernels>,
    paths: Paths,
) -> TokenStream {
    let dual_code = dual
        .map(|d| dual::dual_solver_code(d, &kernels.rows, p.settings.infeasibility_radius))
        .unwrap_or_default();
    let (full_code, full_first_finish, polish) = if paths.full_finish {
        finish::full_finish_code(p, kernels)
    } else {
        (quote!(), quote!(), quote!())
    };
    let primal_products = guess::primal_products(kernels, paths.guess || paths.full_finish);
    let (warm_methods, warm_attempt) = warm_start::warm_start_code(p, paths.full_finish);
    // the dual path factorises its leading block within its own iteration
    let (cache_methods, factor_static) = if paths.dual {
        (quote!(), quote!(self.factor_static(p);))
    } else {
        let cache = static_cache::StaticCache::of(p);
        (cache.methods, cache.factor)
    };
    let solve = driver::solve_method(
        p,
        &driver::dual_dispatch(paths.dual),
        &guess::full_guess(p, paths.guess, &full_first_finish),
        &full_first_finish,
        &warm_attempt,
        &factor_static,
        &polish,
    );
    let items = [
        constants::constants(p, kkt, factor, paths),
        params::params(p),
        types::result_types(p),
        settings::settings_types(),
        types::solver_struct(p, paths),
        kernels::free_functions(kernels, &primal_products),
    ];
    let methods = [
        types::solver_new(p, paths),
        settings::settings_methods(),
        solve,
        warm_methods,
        cache_methods,
        driver::setup_method(p),
        dual_code,
        full_code,
        newton::factor_methods(p, factor),
        newton::start_and_residuals(p, paths),
        newton::step_methods(p),
    ];
    let free_after = [
        guess::reference_guess(paths),
        driver::objective_function(p),
        params::params_finite(p),
    ];
    let name = format_ident!("{}", p.name);
    let (mod_doc, dims_doc) = module_docs(p);
    quote! {
        #[doc = #mod_doc]
        #[doc = ""]
        #[doc = #dims_doc]
        // rustc's lints hold inside the module, which emits only what it
        // uses; dead_code, for a binary crate that includes the module and
        // uses part of its public API; clippy's style lints do not fit
        // straight-line kernels, and a user's clippy should not lint
        // generated code
        #[allow(dead_code, clippy::all, clippy::pedantic)]
        pub mod #name {
            #(#items)*

            impl Solver {
                #(#methods)*
            }

            #(#free_after)*
        }
    }
}

/// The module's doc lines: what it is, and the family's dimensions and options.
fn module_docs(p: &Problem) -> (String, String) {
    let (tv, aff, ps) = (p.time_varying, p.affine, p.per_stage_constraints);
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let dims_doc = format!(
        " N = {n}, NX = {nx}, NU = {nu}, NC = {nc}{}{}{}{}{}{}.",
        if p.input_bounds.is_some() {
            ", input bounds"
        } else {
            ""
        },
        if p.input_rate.is_some() {
            ", input-rate rows"
        } else {
            ""
        },
        if p.soft_rows.is_some() {
            ", soft state rows"
        } else {
            ""
        },
        if tv { ", time-varying dynamics" } else { "" },
        if aff { ", affine dynamics" } else { "" },
        if ps {
            ", per-stage constraint matrices"
        } else {
            ""
        },
    );
    let mod_doc = format!(
        " Interior-point solver for the QP family `{}` (generated by pvi-codegen).",
        p.name
    );
    (mod_doc, dims_doc)
}
