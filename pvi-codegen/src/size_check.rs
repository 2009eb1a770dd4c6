//! The size of the solver a checked spec asks for: an order the generator
//! would take gigabytes to emit is refused at the key that asks for it. A
//! check of its own after the spec's checks, since it needs the plan's
//! analysis, which the spec module does not depend on.

use crate::kkt::Kkt;
use crate::plan::{emittable, MAX_SCHUR_FLOPS};
use crate::problem::{OrderingChoice, Problem};
use crate::spec::diagnostic::{Report, SpecErrors};
use crate::symbolic::{self, Strategy};

/// Refuses `ordering = "schur"` where that order's factorisation has more
/// than [`MAX_SCHUR_FLOPS`]. `auto` never takes such an order, so only a
/// spec that names it is analysed (the analysis costs a symbolic
/// factorisation). `text` is the spec `p` was checked from, for the line.
pub(crate) fn check_size(p: &Problem, text: &str, origin: &str) -> Result<(), SpecErrors> {
    if p.settings.ordering != OrderingChoice::Schur {
        return Ok(());
    }
    let schur = symbolic::analyse(p, &Kkt::build(p), Strategy::Schur);
    if emittable(&schur) {
        return Ok(());
    }
    // the text parsed once already, so its spans are there to find
    let span = crate::spec::syntax::parse_spanned(text)
        .ok()
        .and_then(|spec| {
            spec.solver
                .and_then(|s| s.into_inner().ordering)
                .map(|v| v.span())
        });
    let mut report = Report::new(Some(text));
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
    Err(SpecErrors {
        origin: origin.to_owned(),
        diagnostics: report.diagnostics,
    })
}

#[cfg(test)]
mod tests {
    /// 20 stages of 4 rows, 4 input bounds and 4 rate rows, soft: 480
    /// inequality rows, whose dense block in the Schur order is about 2e7 flops.
    const MANY_ROWS: &str =
        "name = \"big\"\nhorizon = 20\nstates = 1\ninputs = 4\n[cost]\nstate = [1]\n\
        input = [1, 1, 1, 1]\n[constraints]\nstate_rows = 4\ninput_lower = [-1, -1, -1, -1]\n\
        input_upper = [1, 1, 1, 1]\ninput_rate = [1, 1, 1, 1]\nsoft_penalty = 100\n[solver]\n";

    #[test]
    fn a_schur_order_too_large_to_emit_is_refused_at_its_key() {
        let asked = format!("{MANY_ROWS}ordering = \"schur\"\n");
        let refused = crate::parse_spec(&asked, "spec.toml").expect_err("too large");
        let first = refused.diagnostics[0].to_string();
        assert!(
            first.starts_with("line 15: `solver.ordering`: the Schur order's factorisation has "),
            "{first}"
        );
        assert!(first.contains("480 inequality rows"), "{first}");
        // auto passes it over, and says so; the same order on 2 stages is emitted
        let auto = crate::parse_spec(&format!("{MANY_ROWS}ordering = \"auto\"\n"), "spec.toml")
            .expect("valid");
        let summary = crate::generate(&auto).summary;
        assert_ne!(summary.strategy, "schur");
        assert!(
            summary.strategy_reason.contains("not the Schur order"),
            "{}",
            summary.strategy_reason
        );
        let short = crate::parse_spec(&asked.replace("horizon = 20", "horizon = 2"), "spec.toml")
            .expect("valid");
        assert_eq!(crate::generate(&short).summary.strategy, "schur");
    }
}
