//! The warm-start table: closed-loop sequences of each family (each QP one
//! control period after the last, the previous solve's input applied, a
//! disturbance added), every QP solved cold by one solver and warm by
//! another (`solve_warm`, shift one stage), one solve each, interleaved.

use crate::common::spec;
use pvi_codegen::verify::{self, Bars, GeneratedSolver};

/// Sequences and steps of each family's run.
const SEQUENCES: usize = 100;
const STEPS: usize = 30;

/// One row: `name`'s family, cold and warm, with the status check.
pub fn warm_family(name: &str, cold: &mut dyn GeneratedSolver, warm: &mut dyn GeneratedSolver) {
    let p = spec(name);
    let r = verify::warm_start_check(&p, cold, warm, SEQUENCES, STEPS, 31_000);
    let label = name.trim_start_matches("tests/").trim_end_matches(".toml");
    println!(
        "| {label} | {} | {} | {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2}x | {:.2} / {:.2} | {:.2} / {:.2} | {:.2}x | {:.1e} | {} |",
        r.steps,
        r.guessed,
        r.status_changes,
        r.cold_us.median,
        r.cold_us.p99,
        r.warm_us.median,
        r.warm_us.p99,
        r.cold_us.median / r.warm_us.median,
        r.cold_guessed_us.median,
        r.cold_guessed_us.p99,
        r.warm_guessed_us.median,
        r.warm_guessed_us.p99,
        r.cold_guessed_us.median / r.warm_guessed_us.median,
        r.worst_objective.max(r.worst_solution),
        if r.agrees(&Bars::for_family(&p)) { "yes" } else { "NO" },
    );
}

/// The table's header.
pub fn header() {
    println!("\n| family | steps | warm guess tried | status changes | cold median / p99 [us] | warm median / p99 [us] | cold / warm | guessed steps: cold median / p99 | warm median / p99 | cold / warm | worst warm-cold difference | agrees |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
}
