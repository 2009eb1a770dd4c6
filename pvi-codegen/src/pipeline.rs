//! The generator as one pure function: spec text -> [`Problem`] -> KKT
//! structure -> plan (order, paths, code mode) -> emitted tokens -> source.

use crate::kkt::Kkt;
use crate::plan;
use crate::problem::Problem;
use crate::render;
use crate::spec::diagnostic::SpecErrors;
use crate::summary::Summary;
use crate::Error;
use std::path::Path;

/// One generated solver: the module's tokens, its formatted source, its summary.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The module, with its layout comments as marker statements.
    pub tokens: proc_macro2::TokenStream,
    /// The formatted file, header included.
    pub source: String,
    /// What `check` prints.
    pub summary: Summary,
}

/// Parse and check a spec file's text; `origin` names it in messages.
pub fn parse_spec(text: &str, origin: &str) -> Result<Problem, SpecErrors> {
    let p = crate::spec::validate::load_str(text, origin)?;
    crate::size_check::check_size(&p, text, origin)?;
    Ok(p)
}

/// Read, parse and check a spec file.
pub fn load(path: impl AsRef<Path>) -> Result<Problem, Error> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io(path.to_owned(), e))?;
    parse_spec(&text, &path.display().to_string()).map_err(Error::Spec)
}

/// The generator: a checked problem in, the module and its summary out. Pure.
pub fn generate(p: &Problem) -> Generated {
    let (tokens, summary) = emit_module(p);
    let source = render::source(&tokens, &summary);
    Generated {
        tokens,
        source,
        summary,
    }
}

/// The module's tokens and summary, not yet rendered.
pub(crate) fn emit_module(p: &Problem) -> (proc_macro2::TokenStream, Summary) {
    let kkt = Kkt::build(p);
    let strategy = plan::strategy(p, &kkt);
    let code = plan::code(p, &kkt, strategy.symbolic);
    let (sym, stats) = (&code.symbolic, &code.emitted.stats);
    let summary = Summary {
        name: p.name.clone(),
        horizon: p.horizon,
        states: p.states,
        inputs: p.inputs,
        state_rows: p.state_rows,
        primal_variables: kkt.num_primal,
        equality_rows: kkt.num_equalities,
        inequality_rows: kkt.num_inequalities,
        kkt_size: kkt.size,
        kkt_nonzeros: kkt.nonzeros(),
        factor_nonzeros: sym.nnz_l,
        factor_stored: stats.stored_l,
        strategy: sym.strategy.name(),
        strategy_reason: strategy.reason,
        code: code.mode,
        candidates: strategy.candidates,
        flops_factor_per_iteration: stats.factor_dynamic_flops,
        flops_setup: stats.setup_flops(),
        flops_solve: stats.solve_flops,
        flops_product: stats.product_flops,
        flops_per_iteration: stats.iteration_flops(&kkt, p.settings.refinement_steps),
        max_iterations: p.settings.max_iterations,
        workspace_bytes: code.emitted.workspace_bytes,
        between_solves: between_solves(p, crate::paths::Paths::of(p, sym)),
    };
    (code.emitted.tokens, summary)
}

/// What a solver keeps from one solve to the next, for `check`.
fn between_solves(p: &Problem, paths: crate::paths::Paths) -> String {
    let warm = if paths.full_finish {
        "solve_warm starts the finish from the last active set"
    } else if paths.dual {
        "solve_warm is solve (the dual path has no full finish to guess for)"
    } else if p.soft_rows.is_some() {
        "solve_warm is solve (soft rows: no active-set finish)"
    } else {
        "solve_warm is solve (no rows)"
    };
    let kept = if paths.dual {
        ""
    } else {
        "; the static factor is kept while Phi_j, Gamma_j and the rows are unchanged"
    };
    let feasible = if p.always_feasible() {
        "; feasible for any parameters, so no infeasibility test"
    } else {
        ""
    };
    format!("{warm}{kept}{feasible}")
}
