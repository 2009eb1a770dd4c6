//! The size of the solver a spec asks for: an order the generator would
//! take gigabytes to emit is refused at the key that asks for it.

use crate::kkt::Kkt;
use crate::plan::{emittable, MAX_SCHUR_FLOPS};
use crate::problem::{OrderingChoice, Problem};
use crate::spec::diagnostic::Report;
use crate::spec::syntax::SpecFile;
use crate::symbolic::{self, Strategy};

/// Refuses `ordering = "schur"` where that order's factorisation has more
/// than [`MAX_SCHUR_FLOPS`]. `auto` never takes such an order, so only a
/// spec that names it is checked (the analysis costs a symbolic
/// factorisation).
pub(super) fn check_size(p: &Problem, spec: &SpecFile, report: &mut Report) {
    if p.settings.ordering != OrderingChoice::Schur {
        return;
    }
    let schur = symbolic::analyse(p, &Kkt::build(p), Strategy::Schur);
    if emittable(&schur) {
        return;
    }
    let span = spec
        .solver
        .as_ref()
        .and_then(|s| s.get_ref().ordering.as_ref())
        .map(|v| v.span());
    report.error(
        "solver.ordering",
        span,
        format!(
            "the Schur order's factorisation has {} flops, more than this generator emits ({MAX_SCHUR_FLOPS}): \
             its block of the {} inequality rows is dense and does not roll; \
             \"auto\", \"stagewise\" or \"range_space\" instead",
            schur.flops_factor,
            p.num_inequalities()
        ),
    );
}
