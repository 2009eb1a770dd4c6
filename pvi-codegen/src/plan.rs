//! The plan: every automatic choice the generator makes for a family, each
//! with its reason, and every threshold those choices use.
//!
//! - the elimination order ([`strategy`]): the spec's `ordering`, or the
//!   fewest estimated flops per solve ([`crate::cost_model`]), preferring
//!   the range-space order within [`AUTO_RANGE_SPACE_SLACK`];
//! - the paths of the emitted solver ([`crate::paths::Paths`]): the dual
//!   path, the full path's active-set finish, the reference guess;
//! - the code mode ([`code`]): unrolled, or the stages rolled into loops.
//!
//! The measurements behind the thresholds are in docs/performance.md.

use crate::emit::{self, Emitted};
use crate::kkt::Kkt;
use crate::paths::finishes;
use crate::problem::{CodeChoice, OrderingChoice, Problem};
use crate::render::count_lines;
use crate::symbolic::{self, Candidate, Strategy, Symbolic};

/// `auto` takes the range-space order while its estimate is at most this
/// many times the fewest: the flop counts do not see the code mode, and
/// that order's code is always looped, which runs faster than the unrolled
/// code of orders that beat it on flops by a little.
pub const AUTO_RANGE_SPACE_SLACK: f64 = 1.25;

/// Largest spread of the weights' eigenvalues ([`Problem::weight_spread`])
/// for which `ordering = "auto"` considers the range-space order. That order
/// inverts the weights (its first pivots are P's), so it loses about
/// log10(spread) more digits than an order that eliminates through the
/// dynamics.
pub const RANGE_SPACE_MAX_WEIGHT_SPREAD: f64 = 1e4;

/// Above this many lines of unrolled source, `code = "auto"` rolls the
/// stages (when that at least halves the file): past it the file takes
/// minutes to compile.
pub const AUTO_LOOP_LINES: usize = 20_000;

/// Above this many lines of the range-space order's looped file, which
/// then did not roll (input-rate rows couple the stages' multipliers),
/// `code = "auto"` takes the stage-wise order looped where
/// [`stagewise_instead`] allows. Its one straight-line factorisation then
/// outgrows the instruction cache: at 70,000-77,000 lines the stage-wise
/// order ran 3-4 times faster, at 27,000 (panda_pvi_rate4) 1.7 times,
/// while at 22,000 (panda_pvi_rate_soft, whose solves mostly end in the
/// finish) it ran 2 times slower (docs/performance.md).
pub const AUTO_RANGE_SPACE_LINES: usize = 25_000;

/// Above this many flops in the once-per-solve part of the factorisation
/// (H's factor and the rows' coupling: `check`'s "once per solve" figure of
/// the Schur candidate), `code = "auto"` takes the Schur strategy's looped
/// code whatever the file's length. Unrolled, each flop is about 5 bytes of
/// x86-64 code, so past this line that code, which every constrained solve
/// runs, no longer fits a 64 KB L1 instruction cache.
pub const AUTO_SCHUR_LOOP_FLOPS: u64 = 12_000;

/// With `code = "auto"`, the stage-wise order replaces a long file that does
/// not roll when it costs at most this many times the flops.
pub const AUTO_STAGEWISE_FLOPS: f64 = 1.5;

/// Most flops the Schur strategy's factorisation may have. Its block of the
/// inequality multipliers is dense and triangular in the stages, so its code
/// does not roll: past this the generator needs gigabytes and writes tens of
/// megabytes of source. `auto` passes such a Schur order over, and a spec
/// that asks for it is refused (docs/performance.md).
pub const MAX_SCHUR_FLOPS: u64 = 1_000_000;

/// Whether the generator emits `c`'s order: every order but a Schur one past
/// [`MAX_SCHUR_FLOPS`].
pub fn emittable(c: &Symbolic) -> bool {
    c.strategy != Strategy::Schur || c.flops_factor <= MAX_SCHUR_FLOPS
}

/// The chosen elimination order, the cost of every candidate, and why.
pub struct StrategyPlan {
    pub symbolic: Symbolic,
    pub candidates: Vec<Candidate>,
    pub reason: String,
}

/// The elimination order for `p`: the spec's `ordering`, or `auto`'s choice.
pub fn strategy(p: &Problem, kkt: &Kkt) -> StrategyPlan {
    let all = symbolic::candidates(p, kkt);
    let estimate = |c: &Symbolic| c.flops_estimate(finishes(p));
    let candidates = all
        .iter()
        .map(|c| Candidate {
            strategy: c.strategy,
            nnz_l: c.nnz_l,
            flops_factor: c.flops_factor,
            flops_static: c.flops_static,
            flops_dynamic: c.flops_dynamic,
            flops_estimate: estimate(c),
        })
        .collect();
    let named =
        |s: Strategy| all[Strategy::ALL.iter().position(|&a| a == s).expect("listed")].clone();
    let symbolic = match p.settings.ordering {
        OrderingChoice::MinDegree => named(Strategy::MinDegree),
        OrderingChoice::Stagewise => named(Strategy::Stagewise),
        OrderingChoice::Schur => named(Strategy::Schur),
        OrderingChoice::RangeSpace => named(Strategy::RangeSpace),
        OrderingChoice::Auto => {
            // within the slack of the others' fewest is within it of all candidates' fewest
            let range = named(Strategy::RangeSpace);
            let fewest = all
                .iter()
                .filter(|c| c.strategy != Strategy::RangeSpace && emittable(c))
                .min_by_key(|c| (estimate(c), c.nnz_l))
                .expect("the minimum-degree and stage-wise orders are always emittable");
            let slack = AUTO_RANGE_SPACE_SLACK * estimate(fewest) as f64;
            let conditioned = p.weight_spread() <= RANGE_SPACE_MAX_WEIGHT_SPREAD;
            if conditioned && estimate(&range) as f64 <= slack {
                range
            } else {
                fewest.clone()
            }
        }
    };
    StrategyPlan {
        symbolic,
        candidates,
        reason: strategy_reason(p, all.iter().find(|c| !emittable(c))),
    }
}

/// Why [`strategy`] took its order for `p`, for `check` and the header.
fn strategy_reason(p: &Problem, too_large: Option<&Symbolic>) -> String {
    use crate::cost_model::{
        DUAL_H_SOLVES_ESTIMATE, FINISH_FACTORISATIONS_ESTIMATE, ITERATIONS_ESTIMATE,
    };
    if p.settings.ordering != OrderingChoice::Auto {
        return "the spec's `ordering`".into();
    }
    let model = if finishes(p) {
        format!(
            "the active-set finish ends most solves: {FINISH_FACTORISATIONS_ESTIMATE} factorisations and solves on the full path, {DUAL_H_SOLVES_ESTIMATE} H-solves on the dual path"
        )
    } else {
        format!(
            "no active-set finish (no rows), so {ITERATIONS_ESTIMATE} interior-point iterations"
        )
    };
    let spread = p.weight_spread();
    let range = if spread <= RANGE_SPACE_MAX_WEIGHT_SPREAD {
        String::new()
    } else {
        format!(
            "; not the range-space order, the weights' eigenvalues span a ratio of {spread:.1e}, more than {RANGE_SPACE_MAX_WEIGHT_SPREAD:.0e}"
        )
    };
    let schur = too_large.map_or(String::new(), |c| {
        format!(
            "; not the Schur order, whose factorisation of {} flops is more than {MAX_SCHUR_FLOPS} (its rows' dense block does not roll)",
            c.flops_factor
        )
    });
    format!(
        "auto: the fewest estimated flops per solve, the range-space order within {AUTO_RANGE_SPACE_SLACK} times them ({model}){range}{schur}"
    )
}

/// The emitted kernels and module in the chosen code mode.
pub struct CodePlan {
    /// The order the code was emitted in (the Schur strategy changes its
    /// order for looped code; `auto` may fall back to the stage-wise one).
    pub symbolic: Symbolic,
    pub emitted: Emitted,
    /// "unrolled" or "looped", and for `auto` why.
    pub mode: &'static str,
}

/// The code mode of `p.settings.code`, and for `auto` the choice:
/// - the range-space order: looped (its stages repeat, and its looped code
///   runs as fast or faster at every horizon);
/// - the Schur strategy whose once-per-solve factorisation exceeds
///   [`AUTO_SCHUR_LOOP_FLOPS`]: looped;
/// - unrolled up to [`AUTO_LOOP_LINES`] lines;
/// - above that, looped if rolling at least halves the file (stages repeat
///   in the stage-wise order and in the Schur strategy's order for looped
///   code; a minimum-degree order mostly does not);
/// - for the Schur strategy, looped: its H block (the code every solve
///   runs) rolls, while the inequality rows' coupling (triangular in the
///   stages) cannot, so the file never halves;
/// - else, when the order was the generator's choice and the stage-wise
///   order costs at most [`AUTO_STAGEWISE_FLOPS`] times its flops, the
///   stage-wise order looped: a slightly slower solver in a file of constant
///   size instead of one that grows past what compiles in minutes.
pub fn code(p: &Problem, kkt: &Kkt, sym: Symbolic) -> CodePlan {
    let plan = |symbolic, emitted, mode| CodePlan {
        symbolic,
        emitted,
        mode,
    };
    match p.settings.code {
        CodeChoice::Unrolled => {
            let e = emit::emit(p, kkt, &sym, false);
            plan(sym, e, "unrolled")
        }
        CodeChoice::Looped => {
            let (sym, e) = looped(p, kkt, sym);
            plan(sym, e, "looped")
        }
        CodeChoice::Auto => {
            if sym.strategy == Strategy::RangeSpace {
                let (sym, e) = looped(p, kkt, sym);
                let lines = count_lines(&e.tokens);
                // input-rate rows couple the stages' multipliers: the order's code then does not roll
                if lines <= AUTO_RANGE_SPACE_LINES {
                    return plan(
                        sym,
                        e,
                        "looped (auto: the range-space order's stages roll, and its looped code measured faster)",
                    );
                }
                if let Some(instead) = stagewise_instead(p, kkt, &sym, lines) {
                    return instead;
                }
                return plan(
                    sym,
                    e,
                    "looped (auto: the range-space order's file is long and does not roll; no stage-wise order in its place, which the spec's `ordering` or the flops rule out)",
                );
            }
            if sym.strategy == Strategy::Schur && sym.flops_static > AUTO_SCHUR_LOOP_FLOPS {
                let (sym, e) = looped(p, kkt, sym);
                return plan(
                    sym,
                    e,
                    "looped (auto: the unrolled factorisation would not fit the instruction cache)",
                );
            }
            auto_by_length(p, kkt, sym)
        }
    }
}

/// `auto`'s choice by the length of the files, for the orders whose code
/// mode the flops do not settle.
fn auto_by_length(p: &Problem, kkt: &Kkt, sym: Symbolic) -> CodePlan {
    let first = emit::emit(p, kkt, &sym, false);
    let lines = count_lines(&first.tokens);
    let plan = |symbolic, emitted, mode| CodePlan {
        symbolic,
        emitted,
        mode,
    };
    if lines <= AUTO_LOOP_LINES {
        return plan(sym, first, "unrolled");
    }
    let (rolled, second) = looped(p, kkt, sym.clone());
    let rolled_lines = count_lines(&second.tokens);
    if 2 * rolled_lines <= lines {
        return plan(rolled, second, "looped (auto: the unrolled file is long)");
    }
    if rolled.strategy == Strategy::Schur {
        return plan(
            rolled,
            second,
            "looped (auto: the unrolled file is long; H's block rolls)",
        );
    }
    if let Some(instead) = stagewise_instead(p, kkt, &sym, lines) {
        return instead;
    }
    plan(
        sym,
        first,
        "unrolled (auto: rolling would not halve the file)",
    )
}

/// The stage-wise order looped, in place of `sym`'s file of `lines` lines
/// that does not roll: when the order was the generator's choice, the
/// stage-wise one costs at most [`AUTO_STAGEWISE_FLOPS`] times its flops
/// and its file is at most half as long.
fn stagewise_instead(p: &Problem, kkt: &Kkt, sym: &Symbolic, lines: usize) -> Option<CodePlan> {
    if p.settings.ordering != OrderingChoice::Auto || sym.strategy == Strategy::Stagewise {
        return None;
    }
    let mut forced = p.clone();
    forced.settings.ordering = OrderingChoice::Stagewise;
    let stagewise = strategy(&forced, kkt).symbolic;
    let finishes = finishes(p);
    let affordable = stagewise.flops_estimate(finishes) as f64
        <= AUTO_STAGEWISE_FLOPS * sym.flops_estimate(finishes) as f64;
    if !affordable {
        return None;
    }
    let emitted = emit::emit(p, kkt, &stagewise, true);
    (2 * count_lines(&emitted.tokens) <= lines).then(|| CodePlan {
        symbolic: stagewise,
        emitted,
        mode: "looped, stage-wise order (auto: the fewest-flops order's file is long and does not roll)",
    })
}

/// Looped code for `sym`, in the order that rolls: the Schur strategy in
/// its stage order (whose H block rolls), any other unchanged.
fn looped(p: &Problem, kkt: &Kkt, sym: Symbolic) -> (Symbolic, Emitted) {
    let sym = if sym.strategy == Strategy::Schur {
        symbolic::schur_rolling(p, kkt)
    } else {
        sym
    };
    let e = emit::emit(p, kkt, &sym, true);
    (sym, e)
}
