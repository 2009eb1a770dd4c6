//! The dual path: the interior-point method on the inequality multipliers
//! alone, with z recovered from the Lagrangian's minimiser, its
//! active-set finish in the multipliers' space, and its Mehrotra start.

use super::super::dual_kernels::DualKernels;
use super::super::tokens::param;
use proc_macro2::TokenStream;
use quote::quote;

/// The solver methods of the dual path (only emitted with the Schur order).
/// `g_mul` is the rows' block product shared with the full path (`Kernels::rows`).
/// `radius` is the spec's `solver.infeasibility_radius`.
pub(crate) fn dual_solver_code(
    k: &DualKernels,
    g_mul: &TokenStream,
    radius: Option<f64>,
) -> TokenStream {
    let mut methods = dual_kernel_methods(k, g_mul);
    methods.extend(multiplier_space_methods());
    methods.extend(active_set_finish_method());
    methods.extend(lagrangian_methods(radius));
    methods.extend(solve_dual_method());
    methods
}

/// The dual kernels behind their signatures, and Mehrotra's start.
fn dual_kernel_methods(k: &DualKernels, g_mul: &TokenStream) -> TokenStream {
    let (h_solve, lam_solve, m_mul, m_fill) = (&k.h_solve, &k.lam_solve, &k.m_mul, &k.m_fill);
    let h_solve_gt = &k.h_solve_gt;
    let gt_mul = &k.gt_mul;
    let g_mul_p = param("p", g_mul);
    let g_mul_a_s = param("a_s", g_mul);
    let gt_mul_p = param("p", gt_mul);
    let gt_mul_a_s = param("a_s", gt_mul);
    let lam_solve_l = param("l", lam_solve);
    let lam_solve_dinv = param("dinv", lam_solve);
    let h_solve_l = param("l", h_solve);
    let h_solve_dinv = param("dinv", h_solve);
    let h_solve_gt_l = param("l", h_solve_gt);
    let h_solve_gt_lam = param("lam", h_solve_gt);
    let m_mul_partial = param("partial", m_mul);
    let m_fill_partial = param("partial", m_fill);
    quote! {
        /// x = H^-1 b on the cost-and-dynamics block (b, x in KKT order; lam part ignored).
        fn h_solve(#h_solve_l: &[f64; NL], #h_solve_dinv: &[f64; NK], b: &[f64; NK], x: &mut [f64; NK]) {
            #h_solve
        }

        /// x = H^-1 [G' lam; 0] on the cost-and-dynamics block (x in KKT order), as
        /// L_11^-T L_21' lam: half an H-solve.
        fn h_solve_gt(#h_solve_gt_l: &[f64; NL], #h_solve_gt_lam: &[f64; NI], x: &mut [f64; NK]) {
            #h_solve_gt
        }

        /// x = (-W - M)^-1 b, M = G H^-1 G', with the per-iteration factor.
        fn lam_solve(#lam_solve_l: &[f64; NL], #lam_solve_dinv: &[f64; NK], b: &[f64; NI], x: &mut [f64; NI]) {
            #lam_solve
        }

        /// out = G v: the (row-scaled) inequality rows on z.
        fn g_mul(#g_mul_p: &Params, #g_mul_a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NZ], out: &mut [f64; NI]) {
            #g_mul
        }

        /// out = G' v: the inequality rows' transpose on the multipliers.
        fn gt_mul(#gt_mul_p: &Params, #gt_mul_a_s: &[[[f64; NX]; NC]; NA], v: &[f64; NI], out: &mut [f64; NZ]) {
            #gt_mul
        }

        /// out = M v, M = G H^-1 G' (from the once-per-solve factorisation).
        fn m_mul(#m_mul_partial: &[f64; NP], v: &[f64; NI], out: &mut [f64; NI]) {
            #m_mul
        }

        /// m = M = G H^-1 G', dense (from the once-per-solve partial sums).
        fn m_fill(#m_fill_partial: &[f64; NP], m: &mut [[f64; NM]; NM]) {
            #m_fill
        }

        /// Mehrotra's starting point from x, with s = -unit x and lam = x (the
        /// solution of the KKT system with W = unit I): both shifted into the
        /// orthant by 1.5 times their most negative entry, then centred,
        /// s += s'lam / (2 sum lam) and lam += s'lam / (2 sum s); s = lam = 1 when
        /// that is degenerate (x = 0).
        fn mehrotra_start(x: &[f64; NI], unit: f64, s: &mut [f64; NI], lam: &mut [f64; NI]) {
            let (mut min_s, mut min_lam) = (f64::INFINITY, f64::INFINITY);
            for i in 0..NI {
                min_s = min_s.min(-unit * x[i]);
                min_lam = min_lam.min(x[i]);
            }
            let shift_s = (-1.5 * min_s).max(0.0);
            let shift_lam = (-1.5 * min_lam).max(0.0);
            let (mut sum_s, mut sum_lam, mut s_lam) = (0.0, 0.0, 0.0);
            for i in 0..NI {
                s[i] = -unit * x[i] + shift_s;
                lam[i] = x[i] + shift_lam;
                sum_s += s[i];
                sum_lam += lam[i];
                s_lam += s[i] * lam[i];
            }
            if s_lam > 0.0 && sum_s > 0.0 && sum_lam > 0.0 && s_lam < f64::INFINITY {
                let (centre_s, centre_lam) = (0.5 * s_lam / sum_lam, 0.5 * s_lam / sum_s);
                for i in 0..NI {
                    s[i] += centre_s;
                    lam[i] += centre_lam;
                }
            } else {
                *s = [1.0; NI];
                *lam = [1.0; NI];
            }
        }
    }
}

/// The active set the iterate predicts, and the dense LDL' of M on it.
fn multiplier_space_methods() -> TokenStream {
    quote! {
        /// The active set predicted by the iterate: the rows with delta lam_i > s_i
        /// (delta converts a multiplier to a slack's units).
        fn predicted_active(&self, delta: f64) -> [bool; NI] {
            let mut active = [false; NI];
            for i in 0..NI { active[i] = delta * self.lam[i] > self.s[i]; }
            active
        }

        /// x_A = M_AA^-1 b_A from the factor of `factor_active` (k active rows, listed in `rows`).
        fn active_solve(&self, rows: &[usize; NI], k: usize, b: &[f64; NI], x: &mut [f64; NI]) {
            let (f, k) = (&self.m_active, k.min(NI));
            let mut y = [0.0; NI];
            for a in 0..k {
                let mut v = b[rows[a]];
                for c in 0..a { v -= f[a][c] * y[c]; }
                y[a] = v;
            }
            for a in (0..k).rev() {
                let mut v = y[a] / f[a][a];
                for c in a + 1..k { v -= f[c][a] * x[rows[c]]; }
                x[rows[a]] = v;
            }
        }

        /// LDL' of M_AA in `m_active` (L strictly below the diagonal, D on it);
        /// false when a pivot is not clearly positive (dependent active rows:
        /// left to the interior point).
        fn factor_active(&mut self, rows: &[usize; NI], k: usize) -> bool {
            let (f, k) = (&mut self.m_active, k.min(NI));
            for a in 0..k {
                for b in 0..a {
                    let mut v = self.m_dense[rows[a]][rows[b]];
                    for c in 0..b { v -= f[a][c] * f[c][c] * f[b][c]; }
                    f[a][b] = v / f[b][b];
                }
                let mut v = self.m_dense[rows[a]][rows[a]];
                for c in 0..a { v -= f[a][c] * f[c][c] * f[a][c]; }
                if !(v > 1e-10 * self.m_dense[rows[a]][rows[a]]) { return false; }
                f[a][a] = v;
            }
            true
        }
    }
}

/// `active_set_finish`: the finish in the multipliers' space.
fn active_set_finish_method() -> TokenStream {
    quote! {
        /// The active-set finish (the crossover of interior-point practice). With
        /// the rows A held as equalities and the rest dropped, the KKT conditions
        /// are M_AA lam_A = -c_A, lam_I = 0, s_A = 0, s_I = c_I + M_IA lam_A.
        /// When lam_A >= 0 and s_I >= 0 that point is the optimum, complementarity
        /// exact; where not, the rows that break it change sides and the test is
        /// repeated (primal-dual active-set steps, no H-solve, at most
        /// MULTIPLIER_SPACE_STEPS). z follows by the recovery, and up to two passes
        /// lam_A += M_AA^-1 (G_A z - h_A) remove the difference between the factor's
        /// M and the exact one, until the active rows hold to the tolerance and
        /// lam_A' |G_A z - h_A| <= tol max(1, objective_floor), the true
        /// complementarity (the reported s is the consistent max(h - G z, 0)).
        /// Returns the residuals when the full test passes; otherwise the
        /// iterate (s, lam) is left as it was. A set whose recovery failed is
        /// not recovered again, and a solve spends at most FINISH_RECOVERIES.
        fn active_set_finish(&mut self, p: &Params, predicted: &[bool; NI], objective_floor: f64) -> Option<Residuals> {
            let primal_scale = self.primal_scale;
            let mut minus_c = [0.0; NI];
            for i in 0..NI { minus_c[i] = -self.c_dual[i]; }
            let mut active = *predicted;
            let (mut rows, mut k) = ([0usize; NI], 0usize);
            let mut lam = [0.0; NI];
            let mut fits = false;
            __pvi_comment!("in the multipliers' space first (no H-solve): lam_A >= 0 and s_I = c_I + M_IA lam_A >= 0; the rows that break it change sides (a primal-dual active-set step), at most MULTIPLIER_SPACE_STEPS times");
            for _ in 0..MULTIPLIER_SPACE_STEPS {
                k = 0;
                for i in 0..NI {
                    if active[i] { rows[k] = i; k += 1; }
                }
                lam = [0.0; NI];
                if k > 0 {
                    if !self.factor_active(&rows, k) { return None; }
                    self.active_solve(&rows, k, &minus_c, &mut lam);
                }
                let mut m_lam = [0.0; NI];
                Self::m_mul(&self.partial, &lam, &mut m_lam);
                let mut changed = false;
                for i in 0..NI {
                    let keeps = if active[i] { lam[i] >= 0.0 } else { self.c_dual[i] + m_lam[i] >= -self.settings.tolerance * primal_scale };
                    if !keeps {
                        active[i] = !active[i];
                        changed = true;
                    }
                }
                if !changed {
                    fits = true;
                    break;
                }
            }
            if !fits || k == 0 { return None; }
            __pvi_comment!("the recovery costs about two H-solves: not for a set that failed it already, and at most FINISH_RECOVERIES times per solve");
            if active == self.finish_failed || self.finish_recoveries >= FINISH_RECOVERIES { return None; }
            self.finish_recoveries += 1;
            let (iterate_s, iterate_lam) = (self.s, self.lam);
            self.lam = lam;
            let mut checked = self.recover(p, true);
            let mut g_z = [0.0; NI];
            let mut excess = [0.0; NI];
            for pass in 0..=2 {
                Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                let (mut worst, mut complementarity) = (0.0f64, 0.0f64);
                for i in 0..NI {
                    excess[i] = g_z[i] - self.h[i];
                    if active[i] {
                        worst = worst.max(abs(excess[i]));
                        complementarity += self.lam[i] * abs(excess[i]);
                    }
                }
                __pvi_comment!("the active rows held to the full test's tolerances: the residual, and lam' |G z - h| (the gap the test will see, and by which much the objective moves); or no pass left");
                let held = worst <= self.settings.tolerance * primal_scale && abs(complementarity) <= self.settings.tolerance * objective_floor;
                if held || pass == 2 { break; }
                __pvi_comment!("refinement on the active rows: M_AA dlam_A = G_A z - h_A, [z; nu] -= H^-1 [G' dlam; 0] (half an H-solve)");
                let mut dlam = [0.0; NI];
                self.active_solve(&rows, k, &excess, &mut dlam);
                Self::h_solve_gt(&self.l, &dlam, &mut self.corr);
                for i in 0..NZ { self.z[i] -= self.corr[i]; }
                for i in 0..NE { self.nu[i] -= self.corr[NZ + i]; }
                for i in 0..NI { self.lam[i] += dlam[i]; }
                checked = false;
            }
            let mut feasible = true;
            for i in 0..NI {
                self.s[i] = (-excess[i]).max(0.0);
                feasible &= self.lam[i] >= 0.0 && self.lam[i] < f64::INFINITY;
            }
            __pvi_comment!("finite, too: with hostile parameters the scales of the test can be infinite");
            if feasible && all_finite(self.z.iter()) && all_finite(self.nu.iter()) {
                let r = if checked { self.residuals_checked(p, &g_z) } else { self.residuals(p) };
                if self.converged(&r) { return Some(r); }
            }
            self.finish_failed = active;
            self.s = iterate_s;
            self.lam = iterate_lam;
            None
        }
    }
}

/// H's lazy factor, the refinement with H, and z recovered from lam.
fn lagrangian_methods(radius: Option<f64>) -> TokenStream {
    let farkas = super::infeasibility_radius::farkas_condition(
        radius,
        quote!(stationarity * z_norm <= INFEASIBILITY_TOLERANCE * certificate),
        quote!(&{
            let mut r = [0.0; NZ];
            for i in 0..NZ {
                r[i] = pz[i] + self.q[i];
            }
            r
        }),
    );
    quote! {
        /// H's factor, unless this solve has it already: a guess that is the
        /// optimum (the references of a controller that follow the dynamics,
        /// every row satisfied) is checked by one product and needs no factor.
        fn ensure_leading(&mut self, p: &Params) {
            if !self.leading_factored {
                self.factor_leading(p);
                self.leading_factored = true;
            }
        }

        /// One refinement pass of `step` as the solution of H step = rhs,
        /// against the unregularised matrix; only the residual's product when
        /// the step is `refined_enough` already (the references followed the
        /// dynamics, or H's factor is exact to rounding). True when it left
        /// `step` as it was: `kres` is then rhs - H step, which
        /// `residuals_checked` reuses.
        fn h_refine(&mut self, p: &Params) -> bool {
            kkt_mul(p, &self.a_s, &self.step, &mut self.kres);
            for i in 0..NZ + NE { self.kres[i] = self.rhs[i] - self.kres[i]; }
            for i in 0..NI { self.kres[NZ + NE + i] = 0.0; }
            if norm_inf(&self.kres) <= self.refined_enough() { return true; }
            self.ensure_leading(p);
            Self::h_solve(&self.l, &self.dinv, &self.kres, &mut self.corr);
            for i in 0..NZ + NE { self.step[i] += self.corr[i]; }
            false
        }

        /// `residuals` without its KKT product, for [z; nu] = step just
        /// checked by `h_refine` (true) against rhs = [-q - G'lam; d]: then
        /// (r_z, r_nu) = -(rhs - H step) = (Pz + q + E'nu + G'lam, Ez - d),
        /// and r_lam = G z + s - h from g_z = G z.
        fn residuals_checked(&mut self, p: &Params, g_z: &[f64; NI]) -> Residuals {
            for i in 0..NZ + NE { self.res[i] = -self.kres[i]; }
            for i in 0..NI { self.res[NZ + NE + i] = g_z[i] + self.s[i] - self.h[i]; }
            self.summarise(p)
        }

        /// [z; nu] = H^-1 [-q - G' lam; d]: the minimiser of the Lagrangian at lam.
        /// By linearity [z; nu](lam) = [z; nu](0) - H^-1 [G' lam; 0], the second
        /// term from the static factor (half an H-solve); the refinement is
        /// against the right-hand side itself. True when the refinement's
        /// check holds for the recovered point (see `h_refine`).
        fn recover(&mut self, p: &Params, refine: bool) -> bool {
            let mut g_lam = [0.0; NZ];
            Self::gt_mul(p, &self.a_s, &self.lam, &mut g_lam);
            for i in 0..NZ { self.rhs[i] = -self.q[i] - g_lam[i]; }
            for i in 0..NE { self.rhs[NZ + i] = self.d[i]; }
            for i in 0..NI { self.rhs[NZ + NE + i] = 0.0; }
            Self::h_solve_gt(&self.l, &self.lam, &mut self.corr);
            for i in 0..NZ + NE { self.step[i] = self.unconstrained[i] - self.corr[i]; }
            for i in NZ + NE..NK { self.step[i] = 0.0; }
            let checked = refine && self.h_refine(p);
            self.z.copy_from_slice(&self.step[..NZ]);
            self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
            checked
        }

        /// The Farkas test of the full method at (z(lam), nu(lam), lam), where
        /// E'nu + G'lam = -(P z + q): checked every tenth iteration, as it costs an H-solve.
        fn dual_infeasible(&mut self, p: &Params) -> bool {
            if ALWAYS_FEASIBLE { return false; }
            self.recover(p, false);
            let mut pz = [0.0; NZ];
            hessian_mul(&self.z, &mut pz);
            let mut stationarity = 0.0f64;
            for i in 0..NZ { stationarity = stationarity.max(abs(pz[i] + self.q[i])); }
            let certificate = -(dot(&self.d, &self.nu) + dot(&self.h, &self.lam));
            let mut z_norm = 1.0;
            for &v in self.z.iter() { z_norm += abs(v); }
            certificate > 0.0 && #farkas
        }
    }
}

/// `solve_dual`: the method's setup, start and loop.
fn solve_dual_method() -> TokenStream {
    let iteration = dual_iteration();
    quote! {
        /// The interior-point method on the multipliers alone. With z(lam) the
        /// minimiser of the Lagrangian over the dynamics, the slacks are
        /// s = c + M lam (c = h - G z_unc, M = G H^-1 G'), and each Newton
        /// step solves (M + W) dlam = r - r_c / lam: an NI x NI system, whose
        /// factor is the trailing block of the KKT factor. Stationarity and
        /// the dynamics hold by construction; z is recovered at the end.
        fn solve_dual(&mut self, p: &Params) -> (Status, u32, Residuals) {
            __pvi_comment!("H alone first, and only once a solve with it is needed: the inequality rows' part of the factor waits until some row is violated");
            self.leading_factored = false;
            __pvi_comment!("unconstrained optimum: H [z; nu] = [-q; d]");
            for i in 0..NZ { self.rhs[i] = -self.q[i]; }
            for i in 0..NE { self.rhs[NZ + i] = self.d[i]; }
            for i in 0..NI { self.rhs[NZ + NE + i] = 0.0; }
            __pvi_comment!("first guess: the references with nu = 0, the optimum itself when they follow the dynamics (as the controller builds them)");
            let mut z_unc = reference_guess(p);
            __pvi_comment!("one refinement step from the guess: a product, and an H-solve unless the guess is the optimum already (then it needs no factor)");
            self.step[..NZ].copy_from_slice(&z_unc);
            for i in NZ..NK { self.step[i] = 0.0; }
            let mut checked = self.h_refine(p);
            z_unc.copy_from_slice(&self.step[..NZ]);
            let mut g_z = [0.0; NI];
            Self::g_mul(p, &self.a_s, &z_unc, &mut g_z);
            for i in 0..NI { self.c_dual[i] = self.h[i] - g_z[i]; }
            if self.c_dual.iter().all(|&c| c >= 0.0) {
                __pvi_comment!("the unconstrained optimum satisfies every row: with lam = 0 it is the solution, if the full test agrees");
                self.lam = [0.0; NI];
                __pvi_comment!("refined once from the guess; one more pass if the full test asks for it");
                for pass in 0..2 {
                    if pass > 0 {
                        checked = self.h_refine(p);
                    }
                    self.z.copy_from_slice(&self.step[..NZ]);
                    self.nu.copy_from_slice(&self.step[NZ..NZ + NE]);
                    Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                    for i in 0..NI { self.s[i] = self.h[i] - g_z[i]; }
                    let r = if checked { self.residuals_checked(p, &g_z) } else { self.residuals(p) };
                    if self.s.iter().all(|&v| v >= 0.0) && self.converged(&r) {
                        return (Status::Solved, 0, r);
                    }
                }
            }
            __pvi_comment!("[z; nu] at lam = 0 (refined if the shortcut above was tried), for the recovery; from here on every part needs H's factor");
            self.ensure_leading(p);
            self.unconstrained.copy_from_slice(&self.step);
            let f_unc = objective(p, &z_unc);
            let objective_floor = (1.0f64).max(f_unc);
            self.factor_coupling(p);
            Self::m_fill(&self.partial, &mut self.m_dense);
            __pvi_comment!("first the finish from the rows the unconstrained optimum violates, before any interior-point work");
            self.finish_failed = [false; NI];
            self.finish_recoveries = 0;
            let mut violated = [false; NI];
            for i in 0..NI { violated[i] = self.c_dual[i] < 0.0; }
            if let Some(r) = self.active_set_finish(p, &violated, objective_floor) {
                return (Status::Solved, 1, r);
            }
            __pvi_comment!("delta, the mean of diag M, puts lam and s in each other's units (s ~ M lam)");
            let mut delta = 0.0;
            for i in 0..NI { delta += self.m_dense[i][i]; }
            delta /= NI as f64;
            if !(delta > 0.0) { delta = 1.0; }
            __pvi_comment!("start (Mehrotra's): (M + delta I) x = -c gives s = -delta x, lam = x; shift both into the orthant, then centre");
            self.w = [delta; NI];
            self.factor_dynamic();
            Self::lam_solve(&self.l, &self.dinv, &self.c_dual, &mut self.dlam);
            Self::mehrotra_start(&self.dlam, delta, &mut self.s, &mut self.lam);
            let primal_scale = self.primal_scale;
            let mut status = Status::MaxIterations;
            let mut iterations = 0u32;
            let mut m_lam = [0.0; NI];
            let mut tried = violated;
            loop {
                #iteration
            }
            let r = if self.recover(p, true) {
                let mut g_z = [0.0; NI];
                Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                self.residuals_checked(p, &g_z)
            } else {
                self.residuals(p)
            };
            if status == Status::Solved && !self.converged(&r) {
                __pvi_comment!("the iterate's s differs from h - G z(lam) by the recovery's rounding: try the recovered z's own slack, clipped at 0, before the full-KKT polish (which keeps s)");
                let iterate_s = self.s;
                let mut g_z = [0.0; NI];
                Self::g_mul(p, &self.a_s, &self.z, &mut g_z);
                for i in 0..NI { self.s[i] = (self.h[i] - g_z[i]).max(0.0); }
                let consistent = self.residuals(p);
                if self.converged(&consistent) {
                    return (status, iterations, consistent);
                }
                self.s = iterate_s;
                // residuals again, not `r`: the polish's Newton step reads self.res
                return (status, iterations, self.residuals(p));
            }
            (status, iterations, r)
        }
    }
}

/// One iteration of `solve_dual`'s loop: the finish at a new predicted
/// active set, the convergence and infeasibility tests, and the
/// predictor-corrector step on the multipliers.
fn dual_iteration() -> TokenStream {
    quote! {
                __pvi_comment!("a new predicted active set: try the finish (it fails cheaply, before any H-solve, when the prediction is wrong)");
                let active = self.predicted_active(delta);
                if active != tried {
                    tried = active;
                    if let Some(r) = self.active_set_finish(p, &active, objective_floor) {
                        return (Status::Solved, iterations + 1, r);
                    }
                }
                Self::m_mul(&self.partial, &self.lam, &mut m_lam);
                for i in 0..NI { self.r_dual[i] = self.s[i] - self.c_dual[i] - m_lam[i]; }
                let gap = dot(&self.s, &self.lam);
                let curvature = dot(&self.lam, &m_lam);
                if norm_inf(&self.r_dual) <= self.settings.tolerance * primal_scale && gap <= self.settings.tolerance * (1.0f64).max(abs(f_unc) + abs(curvature)) {
                    status = Status::Solved;
                    break;
                }
                if iterations >= 10 && iterations % 10 == 0 && self.dual_infeasible(p) {
                    status = Status::Infeasible;
                    break;
                }
                if iterations >= self.settings.max_iterations { break; }
                let mu = gap / NI as f64;
                for i in 0..NI { self.w[i] = self.s[i] / self.lam[i]; }
                self.factor_dynamic();
                __pvi_comment!("predictor: (-W - M) dlam = s - r");
                for i in 0..NI { self.rc[i] = self.s[i] - self.r_dual[i]; }
                Self::lam_solve(&self.l, &self.dinv, &self.rc, &mut self.dlam_aff);
                for i in 0..NI { self.ds_aff[i] = -self.s[i] - self.w[i] * self.dlam_aff[i]; }
                let alpha_aff = max_step(&self.lam, &self.dlam_aff, max_step(&self.s, &self.ds_aff, 1.0));
                let mut mu_aff = 0.0;
                for i in 0..NI {
                    mu_aff += (self.s[i] + alpha_aff * self.ds_aff[i]) * (self.lam[i] + alpha_aff * self.dlam_aff[i]);
                }
                let ratio = (mu_aff / NI as f64 / mu).max(0.0).min(1.0);
                let sigma = ratio * ratio * ratio;
                __pvi_comment!("corrector: (-W - M) dlam = r_c / lam - r");
                for i in 0..NI {
                    let rc = self.s[i] * self.lam[i] + self.ds_aff[i] * self.dlam_aff[i] - sigma * mu;
                    self.ds[i] = rc;
                    self.rc[i] = rc / self.lam[i] - self.r_dual[i];
                }
                Self::lam_solve(&self.l, &self.dinv, &self.rc, &mut self.dlam);
                for i in 0..NI { self.ds[i] = -(self.ds[i] + self.s[i] * self.dlam[i]) / self.lam[i]; }
                let alpha_max = max_step(&self.lam, &self.dlam, max_step(&self.s, &self.ds, 1.0 / STEP_FRACTION));
                let alpha = (STEP_FRACTION * alpha_max).min(1.0);
                for i in 0..NI {
                    self.s[i] += alpha * self.ds[i];
                    self.lam[i] += alpha * self.dlam[i];
                }
                iterations += 1;
    }
}
