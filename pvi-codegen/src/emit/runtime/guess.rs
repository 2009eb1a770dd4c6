//! The reference guess of the full path: z = (u_ref, x_ref) with nu = 0
//! and lam = 0, checked by block products before any factorisation; and the
//! block products it (and the finish) multiply by.

use super::super::tokens::{param, range_literals};
use super::super::Kernels;
use crate::paths::Paths;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// `rows_mul` and `dynamics_mul`, where the guess or the finish is emitted.
pub(crate) fn primal_products(kernels: &Kernels, guesses: bool) -> TokenStream {
    if !guesses {
        return quote!();
    }
    let (rows, dynamics) = (&kernels.rows, &kernels.dynamics);
    let rows_mul_p = param("p", rows);
    let rows_mul_a_s = param("a_s", rows);
    let rows_mul_v = param("v", rows);
    // with no inequality row (NI = 0) the body is empty
    let rows_mul_out = param("out", rows);
    let dynamics_mul_p = param("p", dynamics);
    let dynamics_mul_v = param("v", dynamics);
    quote! {
        /// out = G v[..NZ]: the inequality rows on the primal part of a KKT vector.
        fn rows_mul(#rows_mul_p: &Params, #rows_mul_a_s: &[[[f64; NX]; NC]; NA], #rows_mul_v: &[f64; NK], #rows_mul_out: &mut [f64; NI]) {
            #rows
        }

        /// out = E v: the dynamics' rows on a primal vector.
        fn dynamics_mul(#dynamics_mul_p: &Params, #dynamics_mul_v: &[f64; NZ], out: &mut [f64; NE]) {
            #dynamics
        }
    }
}

/// The guess's part of `solve`; `full_first_finish` is the finish's first
/// attempt, which the guess primes when it finds the unconstrained optimum.
/// Without the guess (soft rows) the finish starts from its own first set.
pub(crate) fn full_guess(
    p: &Problem,
    guesses: bool,
    full_first_finish: &TokenStream,
) -> TokenStream {
    if !guesses {
        return finish_start_without_guess(p, full_first_finish);
    }
    // a solve the guess ends counts for the finish's memory as one its first solve would have ended
    let (declare, counted, start) = if full_first_finish.is_empty() {
        (quote!(), quote!(), quote!())
    } else {
        (
            quote! {
                let mut held_first = [false; NI];
                let mut first_solved = false;
            },
            quote!(self.finish_steps();),
            quote! {
                __pvi_comment!("the guess is the unconstrained optimum when stationarity and the dynamics hold at it; the finish's first solve would find it again, so the rows it violates are held from the start");
                let r = self.summarise(p);
                if r.objective.is_finite()
                    && r.dual <= self.settings.tolerance * self.dual_scale
                    && norm_inf(&self.res[NZ..NZ + NE]) <= self.settings.tolerance * self.primal_scale
                {
                    for i in 0..NI {
                        held_first[i] = self.res[NZ + NE + i] > self.settings.tolerance * self.primal_scale;
                    }
                    first_solved = true;
                }
            },
        )
    };
    quote! {
        #declare
        __pvi_comment!("the guess z = (u_ref, x_ref), nu = 0, lam = 0 first: the optimum when the references follow the dynamics and satisfy every row, which one product checks before any factorisation");
        self.z = reference_guess(p);
        __pvi_comment!("the dynamics first (E z = d, the product's equality block): references that do not follow them make the guess neither the optimum nor the unconstrained one, and the rest of the product is skipped");
        let mut e_z = [0.0; NE];
        dynamics_mul(p, &self.z, &mut e_z);
        let follows = (0..NE).all(|i| abs(e_z[i] - self.d[i]) <= self.settings.tolerance * self.primal_scale);
        if follows {
        self.nu = [0.0; NE];
        self.lam = [0.0; NI];
        self.s = [0.0; NI];
        __pvi_comment!("the KKT residual at (z, 0, 0, s = 0) by blocks (P z + q; E z - d; G z - h): nu and lam are 0, so the full product's other terms vanish; then s = max(h - G z, 0)");
        let mut p_z = [0.0; NZ];
        hessian_mul(&self.z, &mut p_z);
        let mut g_z = [0.0; NI];
        self.tmp[..NZ].copy_from_slice(&self.z);
        rows_mul(p, &self.a_s, &self.tmp, &mut g_z);
        for i in 0..NZ { self.res[i] = p_z[i] + self.q[i]; }
        for i in 0..NE { self.res[NZ + i] = e_z[i] - self.d[i]; }
        for i in 0..NI { self.res[NZ + NE + i] = g_z[i] - self.h[i]; }
        let mut fits = true;
        for i in 0..NI {
            let slack = -self.res[NZ + NE + i];
            fits &= slack >= 0.0;
            self.s[i] = slack.max(0.0);
            self.res[NZ + NE + i] += self.s[i];
        }
        if fits {
            let r = self.summarise(p);
            if self.converged(&r) {
                #counted
                self.extract(p, Status::Solved, 0, &r);
                return &self.solution;
            }
        }
        #start
        }
    }
}

/// `reference_guess`: z at the references.
pub(crate) fn reference_guess(paths: Paths) -> TokenStream {
    if !(paths.guess || paths.dual) {
        return quote!();
    }
    quote! {
        /// The solver's first guess: z = (u_0, x_1, ..., u_{N-1}, x_N) at the
        /// references (slacks, if any, at 0). With references that follow the
        /// dynamics it is the unconstrained optimum, with nu = 0.
        fn reference_guess(p: &Params) -> [f64; NZ] {
            let mut z = [0.0; NZ];
            for j in 0..N {
                let u0 = j * (NU + NX);
                z[u0..u0 + NU].copy_from_slice(&p.u_ref[j]);
                z[u0 + NU..u0 + NU + NX].copy_from_slice(&p.x_ref[j]);
            }
            z
        }
    }
}

/// The finish's first set where there is no guess: with soft rows, every
/// slack's sigma >= 0 held (the slacks at 0), so that the first solve is the
/// hard problem's unconstrained optimum; a slack is released only where its
/// row's multiplier passes the penalty's rho_1 (the row is violated at the
/// optimum).
fn finish_start_without_guess(p: &Problem, full_first_finish: &TokenStream) -> TokenStream {
    if full_first_finish.is_empty() {
        return quote!();
    }
    let slacks = p.slack_rows();
    let (start, end) = range_literals(&slacks);
    quote! {
        __pvi_comment!("the slacks at 0 (sigma >= 0 held): the first solve is the hard problem's unconstrained optimum");
        let mut held_first = [false; NI];
        for held in held_first[#start..#end].iter_mut() { *held = true; }
        let first_solved = false;
    }
}
