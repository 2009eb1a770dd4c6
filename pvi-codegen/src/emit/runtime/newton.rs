//! The interior-point method's own methods on `Solver`: the factorisation
//! in its once-per-solve and per-iteration parts, the refined KKT solve,
//! the starting point, the residuals and the convergence and infeasibility
//! tests, the Mehrotra predictor-corrector step, and the extraction of the
//! solution.

use super::super::factor::Factor;
use super::super::tokens::param;
use super::soft_rows::SoftRowTokens;
use super::{dynamic_slots, static_slots};
use crate::paths::Paths;
use crate::problem::Problem;
use proc_macro2::TokenStream;
use quote::quote;

/// The factorisation's parts, the refined solve and the QP's right-hand side.
pub(crate) fn factor_methods(p: &Problem, factor: &Factor) -> TokenStream {
    let correct = if p.settings.mutation == Some(crate::problem::Mutation::DroppedRefinement) {
        quote!()
    } else {
        quote!(for i in 0..NK {
            self.step[i] += self.corr[i];
        })
    };
    let static_body = &factor.static_body;
    let coupling_body = &factor.coupling_body;
    let (leading_slots, coupling_slots) = (static_slots(static_body), static_slots(coupling_body));
    let (leading_p, coupling_p) = (param("p", static_body), param("p", coupling_body));
    let dynamic_body = &factor.dynamic_body;
    let dynamic_slots = dynamic_slots(dynamic_body);
    quote! {
        /// The part of the LDL' factorisation that does not depend on W:
        /// once per solve.
        fn factor_static(&mut self, p: &Params) {
            self.factor_leading(p);
            self.factor_coupling(p);
        }

        /// The leading block of the static part: the factor of H, the
        /// cost-and-dynamics block (all of the static part off the dual path).
        fn factor_leading(&mut self, #leading_p: &Params) {
            #leading_slots
            #static_body
        }

        /// On the dual path, the rest of the static part: the rows of the
        /// inequality multipliers, L21 = G L11^-T D^-1, and the partial sums
        /// of M = G H^-1 G'. Only needed once some row is violated.
        fn factor_coupling(&mut self, #coupling_p: &Params) {
            #coupling_slots
            #coupling_body
        }

        /// The rest of the factorisation, with the current W = diag(s / lam):
        /// every iteration.
        fn factor_dynamic(&mut self) {
            #dynamic_slots
            #dynamic_body
        }

        /// step = K^{-1} rhs, refined against the unregularised matrix.
        fn solve_refined(&mut self, p: &Params) {
            ldl_solve(&self.l, &self.dinv, &self.rhs, &mut self.step);
            // every pass, as set (no residual is below -inf)
            self.refine(p, REFINEMENT_STEPS, f64::NEG_INFINITY);
        }

        /// Up to `passes` refinement passes of `step` as the solution of
        /// (K_struct - diag(0, 0, W)) step = rhs, against the unregularised
        /// matrix; they stop early once the residual is at most `accurate`.
        fn refine(&mut self, p: &Params, passes: u32, accurate: f64) {
            for _ in 0..passes {
                kkt_mul(p, &self.a_s, &self.step, &mut self.kres);
                for i in 0..NI { self.kres[NZ + NE + i] -= self.w[i] * self.step[NZ + NE + i]; }
                for i in 0..NK { self.kres[i] = self.rhs[i] - self.kres[i]; }
                if norm_inf(&self.kres) <= accurate { break; }
                ldl_solve(&self.l, &self.dinv, &self.kres, &mut self.corr);
                #correct
            }
        }

        /// rhs = [-q; d; h], the right-hand side of the QP's KKT system.
        fn qp_rhs(&mut self) {
            for i in 0..NZ { self.rhs[i] = -self.q[i]; }
            for i in 0..NE { self.rhs[NZ + i] = self.d[i]; }
            for i in 0..NI { self.rhs[NZ + NE + i] = self.h[i]; }
        }
    }
}

/// The starting point, the residuals and the convergence test.
pub(crate) fn start_and_residuals(p: &Problem, paths: Paths) -> TokenStream {
    let soft_start = SoftRowTokens::of(p).start;
    // the finishes' refinement stop
    let refined_enough = if paths.full_finish || paths.dual {
        quote! {
            /// A residual at which refinement stops: REFINED_FRACTION of the
            /// test's tolerance at the smaller of its two scales.
            fn refined_enough(&self) -> f64 {
                REFINED_FRACTION * self.settings.tolerance * self.primal_scale.min(self.dual_scale)
            }
        }
    } else {
        quote!()
    };
    quote! {
        /// Starting point, from the static factor already computed: solve the
        /// KKT system with W = I (as CVXOPT's coneqp), then shift s and lam
        /// into the positive orthant.
        fn initialise(&mut self, p: &Params) {
            self.w = [1.0; NI];
            self.factor_dynamic();
            self.qp_rhs();
            self.solve_refined(p);
            self.z.copy_from_slice(&self.step[..NZ]);
            self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
            // shifted to 1, not Mehrotra's start (the dual path's `mehrotra_start`):
            // on the full system that start takes more iterations
            let mut min_s = f64::INFINITY;
            let mut min_lam = f64::INFINITY;
            for i in 0..NI {
                let v = self.step[NZ + NE + i];
                min_s = min_s.min(-v);
                min_lam = min_lam.min(v);
            }
            let shift_s = if -min_s < 0.0 { 0.0 } else { 1.0 - min_s };
            let shift_lam = if -min_lam < 0.0 { 0.0 } else { 1.0 - min_lam };
            for i in 0..NI {
                let v = self.step[NZ + NE + i];
                self.s[i] = -v + shift_s;
                self.lam[i] = v + shift_lam;
            }
            #soft_start
        }

        /// res = (r_z, r_nu, r_lam) = (Pz + q + E'nu + G'lam, Ez - d, Gz + s - h),
        /// and its norms.
        fn residuals(&mut self, p: &Params) -> Residuals {
            self.fill_residuals(p);
            self.summarise(p)
        }

        /// `res` of `residuals`, without the norms.
        fn fill_residuals(&mut self, p: &Params) {
            self.tmp[..NZ].copy_from_slice(&self.z);
            self.tmp[NZ..NZ + NE].copy_from_slice(&self.nu);
            self.tmp[NZ + NE..].copy_from_slice(&self.lam);
            kkt_mul(p, &self.a_s, &self.tmp, &mut self.res);
            for i in 0..NZ { self.res[i] += self.q[i]; }
            for i in 0..NE { self.res[NZ + i] -= self.d[i]; }
            for i in 0..NI { self.res[NZ + NE + i] += self.s[i] - self.h[i]; }
        }

        /// The norms of `res` (filled by `residuals`), the gap and the objective.
        fn summarise(&self, p: &Params) -> Residuals {
            let primal = norm_inf(&self.res[NZ..]);
            let dual = norm_inf(&self.res[..NZ]);
            let gap = dot(&self.s, &self.lam);
            Residuals { primal, dual, gap, objective: objective(p, &self.z) }
        }

        #refined_enough

        /// The full test: primal residual, dual residual and gap, each
        /// relative to its scale; the dual residual no tighter than
        /// the rounding of its largest terms (see ROUNDING_FLOOR); and
        /// a finite objective (with parameters near overflow the scales,
        /// and so the bounds, can be huge while the objective is not a number).
        fn converged(&self, r: &Residuals) -> bool {
            let tol = self.settings.tolerance;
            r.objective.is_finite()
                && r.primal <= tol * self.primal_scale
                && r.gap <= tol * (1.0f64).max(abs(r.objective))
                && (r.dual <= tol * self.dual_scale || r.dual <= self.rounding_floor(r))
        }

        /// The objective's error at the current point to first order, whose
        /// residuals `res` and `r` hold: the gap plus |nu' r_nu + lam' r_lam|,
        /// what the primal residuals move the objective by through their
        /// multipliers; and the part of that sum rounding can make,
        /// ROUNDING_FLOOR eps primal_scale (||nu||_1 + ||lam||_1). It judges
        /// a point that passes the full test: where the multipliers are large
        /// (an exact penalty's rho_1), a primal residual inside the test
        /// moves the objective by far more than the gap. A refinement
        /// stopped short leaves residuals aligned with the multipliers (W lam
        /// on every held row), which add up; rounding's have mixed signs.
        fn objective_error_estimate(&self, r: &Residuals) -> (f64, f64) {
            let (mut moved, mut weights) = (0.0, 0.0);
            for i in 0..NE {
                moved += self.nu[i] * self.res[NZ + i];
                weights += abs(self.nu[i]);
            }
            for i in 0..NI {
                moved += self.lam[i] * self.res[NZ + NE + i];
                weights += abs(self.lam[i]);
            }
            (r.gap + abs(moved), ROUNDING_FLOOR * f64::EPSILON * self.primal_scale * weights)
        }

        /// ROUNDING_FLOOR eps max(|lam|, |nu|), at most ROUNDING_CAP times
        /// the plain bound; 0 unless z, nu, lam and the objective are all
        /// finite (the norms skip a NaN, and data near overflow must not
        /// pass on a floor). Only computed when the plain dual test
        /// fails, which is rare.
        fn rounding_floor(&self, r: &Residuals) -> f64 {
            let finite = r.objective.is_finite()
                && all_finite(self.z.iter())
                && all_finite(self.nu.iter())
                && all_finite(self.lam.iter());
            if !finite {
                return 0.0;
            }
            let floor = ROUNDING_FLOOR * f64::EPSILON * norm_inf(&self.lam).max(norm_inf(&self.nu));
            floor.min(ROUNDING_CAP * self.settings.tolerance * self.dual_scale)
        }
    }
}

/// The infeasibility test, the Newton step and the extraction.
pub(crate) fn step_methods(p: &Problem) -> TokenStream {
    let has_rows = p.state_rows > 0;
    let y_scaled = if p.settings.mutation == Some(crate::problem::Mutation::MultiplierScale) {
        quote!(sol.y[j][i] = self.lam[j * NC + i] / self.row_scale[k][i];)
    } else {
        quote!(sol.y[j][i] = self.lam[j * NC + i] * self.row_scale[k][i];)
    };
    let y_out = if has_rows {
        quote! {
            for j in 0..N {
                let k = if NA == N { j } else { 0 };
                for i in 0..NC {
                    #y_scaled
                }
            }
        }
    } else {
        quote!()
    };
    // the bound rows follow the state rows in lam: u_j <= u_hi, then -u_j <= -u_lo
    let bounds_out = if p.input_bounds.is_some() {
        quote! {
            for j in 0..N {
                for i in 0..NU {
                    sol.y_upper[j][i] = self.lam[N * NC + j * NU + i];
                    sol.y_lower[j][i] = self.lam[N * NC + N * NU + j * NU + i];
                }
            }
        }
    } else {
        quote!()
    };
    let slack_out = SoftRowTokens::of(p).extract;
    let rate_out = super::rate_rows::RateRowTokens::of(p).extract;
    let farkas = super::infeasibility_radius::farkas_condition(
        p.settings.infeasibility_radius,
        quote!(norm_inf(&self.kres[..NZ]) * z_norm <= INFEASIBILITY_TOLERANCE * certificate),
        quote!(&self.kres[..NZ]),
    );
    quote! {
        /// Farkas certificate from the multipliers: lam >= 0 with
        /// ||E'nu + G'lam|| (1 + ||z||_1) <= eps (-(d'nu + h'lam)).
        /// At an optimum of a feasible problem E'nu + G'lam = -(Pz + q) and
        /// -(d'nu + h'lam) = z'(Pz + q) <= ||z||_1 ||Pz + q||, so the test
        /// cannot fire there for eps < 1; on an infeasible problem the
        /// multipliers grow along a certificate and it does.
        /// Uses the residuals of the current iterate: E'nu + G'lam = r_z - q - P z.
        fn infeasible(&mut self) -> bool {
            if NI == 0 || ALWAYS_FEASIBLE { return false; }
            let mut pz = [0.0; NZ];
            hessian_mul(&self.z, &mut pz);
            for i in 0..NZ { self.kres[i] = self.res[i] - self.q[i] - pz[i]; }
            let certificate = -(dot(&self.d, &self.nu) + dot(&self.h, &self.lam));
            let mut z_norm = 1.0;
            for &v in self.z.iter() { z_norm += abs(v); }
            certificate > 0.0 && #farkas
        }

        /// One Mehrotra predictor-corrector step; without `corrector`, the
        /// predictor (affine-scaling) step alone.
        fn newton_step(&mut self, p: &Params, r: &Residuals, corrector: bool) {
            for i in 0..NI { self.w[i] = self.s[i] / self.lam[i]; }
            self.factor_dynamic();
            let mu = if NI > 0 { r.gap / NI as f64 } else { 0.0 };
            __pvi_comment!("predictor: complementarity target 0");
            for i in 0..NZ + NE { self.rhs[i] = -self.res[i]; }
            for i in 0..NI { self.rhs[NZ + NE + i] = -self.res[NZ + NE + i] + self.s[i]; }
            self.solve_refined(p);
            for i in 0..NI {
                self.dlam_aff[i] = self.step[NZ + NE + i];
                self.ds_aff[i] = -self.s[i] - self.w[i] * self.dlam_aff[i];
            }
            if corrector {
                self.corrector_direction(p, mu);
            } else {
                __pvi_comment!("the affine direction is the step (step already holds it)");
                self.dlam = self.dlam_aff;
                self.ds = self.ds_aff;
            }
            let alpha_max = max_step(&self.lam, &self.dlam, max_step(&self.s, &self.ds, 1.0 / STEP_FRACTION));
            let alpha = (STEP_FRACTION * alpha_max).min(1.0);
            for i in 0..NZ { self.z[i] += alpha * self.step[i]; }
            for i in 0..NE { self.nu[i] += alpha * self.step[NZ + i]; }
            for i in 0..NI {
                self.s[i] += alpha * self.ds[i];
                self.lam[i] += alpha * self.dlam[i];
            }
        }

        /// Mehrotra's corrector: from the affine direction, the centring
        /// parameter sigma, then (dlam, ds) and `step` for r_c = s lam + ds_aff dlam_aff - sigma mu.
        fn corrector_direction(&mut self, p: &Params, mu: f64) {
            let alpha_aff = max_step(&self.lam, &self.dlam_aff, max_step(&self.s, &self.ds_aff, 1.0));
            let mut mu_aff = 0.0;
            for i in 0..NI {
                mu_aff += (self.s[i] + alpha_aff * self.ds_aff[i]) * (self.lam[i] + alpha_aff * self.dlam_aff[i]);
            }
            let sigma = if mu > 0.0 {
                let ratio = (mu_aff / NI as f64 / mu).max(0.0).min(1.0);
                ratio * ratio * ratio
            } else {
                0.0
            };
            __pvi_comment!("corrector: r_c = s lam + ds_aff dlam_aff - sigma mu");
            for i in 0..NI {
                let rc = self.s[i] * self.lam[i] + self.ds_aff[i] * self.dlam_aff[i] - sigma * mu;
                self.rhs[NZ + NE + i] = -self.res[NZ + NE + i] + rc / self.lam[i];
                self.rc[i] = rc;
            }
            self.solve_refined(p);
            for i in 0..NI {
                let dlam = self.step[NZ + NE + i];
                self.dlam[i] = dlam;
                self.ds[i] = -(self.rc[i] + self.s[i] * dlam) / self.lam[i];
            }
        }

        fn extract(&mut self, _p: &Params, status: Status, iterations: u32, r: &Residuals) {
            let sol = &mut self.solution;
            for j in 0..N {
                let u0 = j * (NU + NX);
                sol.u[j].copy_from_slice(&self.z[u0..u0 + NU]);
                sol.x[j].copy_from_slice(&self.z[u0 + NU..u0 + NU + NX]);
            }
            #y_out
            #bounds_out
            #slack_out
            #rate_out
            sol.objective = r.objective;
            sol.info = Info { status, iterations, primal_residual: r.primal, dual_residual: r.dual, gap: r.gap };
        }
    }
}
