//! Emission: the checked problem, its KKT structure and the chosen symbolic
//! factorisation become the tokens of one `pub mod <name> { ... }`.
//!
//! The kernels (the factorisation, the triangular solves, the products with
//! blocks of the KKT matrix) are emitted as straight-line code with the
//! spec's weights folded in, or rolled into loops over the stages; the
//! interior-point driver around them ([`runtime`]) is ordinary loops over
//! fixed-size arrays.

mod dual_kernels;
pub(crate) mod expr;
mod factor;
mod factor_columns;
mod products;
pub(crate) mod roll;
mod runtime;
mod sweeps;
mod tokens;
mod value_numbering;

use crate::kkt::Kkt;
use crate::paths::Paths;
use crate::problem::Problem;
use crate::symbolic::Symbolic;
use dual_kernels::emit_dual_kernels;
use factor::Factor;
use factor_columns::{emit_factor, emit_factor_rows_deleted};
use proc_macro2::TokenStream;
use products::{emit_block_product, emit_hessian_product, emit_product};
use sweeps::{emit_forward_static, emit_solve, emit_triangular, Forward};

/// Counts of the emitted kernels, for the header and `check`.
#[derive(Clone, Debug, Default)]
pub struct KernelStats {
    /// Flops of the numeric factorisation once per solve (the part that
    /// does not depend on W).
    pub factor_static_flops: usize,
    /// Flops of the rest of the factorisation, every iteration.
    pub factor_dynamic_flops: usize,
    /// With the dual path: flops of one iteration's trailing solves and M product.
    pub dual_iteration_flops: Option<usize>,
    /// Runtime flops of one LDL' solve.
    pub solve_flops: usize,
    /// Runtime flops of one product with K_struct.
    pub product_flops: usize,
    /// Stored (non-constant) entries of L.
    pub stored_l: usize,
}

impl KernelStats {
    /// Flops once per solve: the W-free factorisation, and on the dual path two
    /// refined H-solves (two solves and a product each) and two KKT products.
    pub fn setup_flops(&self) -> usize {
        self.factor_static_flops
            + if self.dual_iteration_flops.is_some() {
                2 * (2 * self.solve_flops + self.product_flops) + 2 * self.product_flops
            } else {
                0
            }
    }

    /// Flops of one interior-point iteration. The full path: one factorisation,
    /// two solves each with `refinement` refinement passes (a product and a
    /// solve), the residual product and O(n) vector work, about 40 flops per
    /// KKT row. The dual path: its factorisation part, its kernels and about 30
    /// flops per inequality row.
    pub fn iteration_flops(&self, kkt: &Kkt, refinement: u32) -> usize {
        if let Some(kernels) = self.dual_iteration_flops {
            return self.factor_dynamic_flops + kernels + 30 * kkt.num_inequalities;
        }
        let refinement = refinement as usize;
        let refined_solve = self.solve_flops * (1 + refinement) + refinement * self.product_flops;
        self.factor_dynamic_flops + 2 * refined_solve + self.product_flops + 40 * kkt.size
    }
}

/// One emitted module and its facts for the header.
#[derive(Clone, Debug)]
pub struct Emitted {
    /// The module.
    pub tokens: TokenStream,
    /// Its kernels' counts.
    pub stats: KernelStats,
    /// Size of its `Solver` workspace.
    pub workspace_bytes: usize,
}

/// Emits the whole module for `p`, with runs of identical stages rolled
/// into loops when `looped`.
pub fn emit(p: &Problem, kkt: &Kkt, sym: &Symbolic, looped: bool) -> Emitted {
    let factor = emit_factor(p, kkt, sym, looped);
    let (solve_body, solve_flops) = emit_solve(kkt, sym, &factor, looped);
    let (product_body, product_flops) = emit_product(p, kkt, looped);
    let hessian_body = emit_hessian_product(p, kkt, looped);
    let paths = Paths::of(p, sym);
    let dual = paths
        .dual
        .then(|| emit_dual_kernels(p, kkt, sym, &factor, looped));
    let dual_iteration_flops = dual.as_ref().map(|k| k.flops);
    let stats = KernelStats {
        dual_iteration_flops,
        factor_static_flops: factor.flops_static,
        factor_dynamic_flops: factor.flops_dynamic,
        solve_flops,
        product_flops,
        stored_l: factor.stored_l,
    };
    let lam0 = kkt.num_primal + kkt.num_equalities;
    let (forward_static, solve_cached) = if paths.full_finish {
        (
            emit_forward_static(kkt, sym, &factor, looped),
            emit_triangular(kkt, sym, &factor, 0..kkt.size, 0, looped, Forward::Cached).0,
        )
    } else {
        Default::default()
    };
    let (factor_rows_deleted, solve_rows_deleted) = if paths.full_finish {
        emit_factor_rows_deleted(p, kkt, sym, looped, &factor)
    } else {
        Default::default()
    };
    let kernels = Kernels {
        solve: solve_body,
        product: product_body,
        hessian: hessian_body,
        rows: emit_block_product(p, kkt, lam0..kkt.size, 0..kkt.num_primal, looped).0,
        forward_static,
        solve_cached,
        factor_rows_deleted,
        solve_rows_deleted,
        dynamics: emit_block_product(
            p,
            kkt,
            kkt.num_primal..kkt.num_primal + kkt.num_equalities,
            0..kkt.num_primal,
            looped,
        )
        .0,
        held_row_weight: if sym.rows_follow_their_variables {
            0.0
        } else {
            HELD_ROW_WEIGHT
        },
    };
    let tokens = runtime::module(p, kkt, &factor, &kernels, dual.as_ref(), paths);
    Emitted {
        tokens,
        workspace_bytes: workspace_bytes(p, kkt, &factor, paths),
        stats,
    }
}

/// W of a held row in the full path's finish when a row may be pivoted
/// before its variables (a pivot of exactly 0 would then be clamped to DELTA).
const HELD_ROW_WEIGHT: f64 = 1e-8;

/// The emitted kernels every path uses.
pub(crate) struct Kernels {
    /// x = K^-1 b with the factor.
    pub(crate) solve: TokenStream,
    /// out = K_struct v.
    pub(crate) product: TokenStream,
    /// out = P v.
    pub(crate) hessian: TokenStream,
    /// out = G v over the primal part of v (the guess and the full path's
    /// finish: `rows_mul`; the dual path's `g_mul`).
    pub(crate) rows: TokenStream,
    /// The full path's finish: the static columns' part of the forward
    /// sweep, once per right-hand side ([`emit_forward_static`]), and the
    /// solve from it.
    pub(crate) forward_static: TokenStream,
    pub(crate) solve_cached: TokenStream,
    /// The finish's first factorisation, which holds no row, and the solve
    /// with it ([`emit_factor_rows_deleted`]).
    pub(crate) factor_rows_deleted: TokenStream,
    pub(crate) solve_rows_deleted: TokenStream,
    /// out = E v over the primal part (the dynamics' residual of the guess).
    pub(crate) dynamics: TokenStream,
    /// W of a held row in the full path's finish ([`full_finish_code`]).
    pub(crate) held_row_weight: f64,
}

/// Bytes of the emitted `Solver` workspace (`emit/runtime/types.rs`): its
/// f64 arrays and scalars, the embedded `Solution` and its `Info`, and the
/// small fields of the paths it has, padded to 8 bytes.
/// `tests/workspace_size.rs` holds it to `size_of::<Solver>()`.
fn workspace_bytes(p: &Problem, kkt: &Kkt, factor: &Factor, paths: Paths) -> usize {
    let (n, nx, nu, nc) = (p.horizon, p.states, p.inputs, p.state_rows);
    let (nz, ne, ni, nk) = (
        kkt.num_primal,
        kkt.num_equalities,
        kkt.num_inequalities,
        kkt.size,
    );
    let (nl, np) = (factor.stored_l.max(1), factor.stored_partial.max(1));
    let na = p.num_constraint_matrices();
    let slack = if p.soft_rows.is_some() { n * nc } else { 0 };
    let rate_multipliers = if p.input_rate.is_some() {
        2 * n * nu
    } else {
        0
    };
    // a_s, row_scale; q, z; d, nu; nine NI arrays; l, partial; eight NK
    // arrays; the two scales; the settings (an f64 and a u32, padded)
    let mut words = na * nc * nx + na * nc + 2 * nz + 2 * ne + 9 * ni + nl + np + 8 * nk + 2 + 2;
    let mut small = 0;
    if !paths.dual {
        // the static-factor cache: its key, and its flag
        words += runtime::static_cache_words(p);
        small += 1;
    }
    if paths.full_finish {
        // forward; finish_misses, finish_skipped
        words += nk;
        small += 8;
    }
    if paths.dual {
        // unconstrained, c_dual, r_dual, m_dense, m_active; finish_failed,
        // finish_recoveries, leading_factored
        words += nk + 2 * ni + 2 * ni * ni;
        small += ni + 4 + 1;
    }
    // u, x, y, y_lower, y_upper, slack, y_rate_lower, y_rate_upper, objective
    let solution_words = n * (nu + nx + nc + 2 * nu) + slack + rate_multipliers + 1;
    // Info: three f64, a u32 and the status, padded
    let info_bytes = 32;
    8 * (words + solution_words) + info_bytes + small.div_ceil(8) * 8
}
