//! The generator's choice of elimination strategy (`ordering = "auto"`) and
//! the reason `check` gives for it.

fn summary(path: &str, edit: impl Fn(String) -> String) -> pvi_codegen::Summary {
    let path = format!("{}/../generated/specs/{path}", env!("CARGO_MANIFEST_DIR"));
    let text = edit(std::fs::read_to_string(&path).expect("spec"));
    let problem = pvi_codegen::parse_spec(&text, &path).expect("valid spec");
    pvi_codegen::generate(&problem).summary
}

/// The Panda's spec at `horizon`, the range-space order forced.
fn panda_range_space(horizon: usize) -> pvi_codegen::Summary {
    summary("panda_pvi.toml", |t| {
        t.replace("horizon = 10", &format!("horizon = {horizon}"))
            .replace("[solver]", "[solver]\nordering = \"range_space\"")
    })
}

/// The Panda's spec: the range-space order has the fewest estimated flops
/// once the finish's two factorisations are counted, and `check` says so.
#[test]
fn the_panda_takes_the_range_space_order_by_its_flops() {
    let s = summary("panda_pvi.toml", |t| t);
    assert_eq!(s.strategy, "range_space");
    assert!(
        s.strategy_reason.contains("fewest estimated flops")
            && s.strategy_reason.contains("2 factorisations"),
        "{}",
        s.strategy_reason
    );
    let range = s
        .candidates
        .iter()
        .find(|c| c.strategy.name() == "range_space")
        .unwrap();
    assert!(
        s.candidates
            .iter()
            .all(|c| c.flops_estimate >= range.flops_estimate),
        "{:?}",
        s.candidates
    );
    // full_weights_terminal: within AUTO_RANGE_SPACE_SLACK of the fewest, not the fewest
    let f = summary("tests/full_weights_terminal.toml", |t| t);
    let fewest = f.candidates.iter().map(|c| c.flops_estimate).min().unwrap();
    let range = f
        .candidates
        .iter()
        .find(|c| c.strategy.name() == "range_space")
        .unwrap()
        .flops_estimate;
    assert!(range > fewest, "{:?}", f.candidates);
    assert_eq!(f.strategy, "range_space");
    assert!(s.to_string().contains("chosen by: auto"));
}

/// Weights spanning 1e12: the range-space order, which inverts them, is
/// left out of `auto` (its solutions differed from Clarabel by 1e-5 there), and `check`
/// names the spread; the spec may still ask for it.
#[test]
fn ill_conditioned_weights_keep_auto_off_the_range_space_order() {
    let s = summary("tests/extreme_weights.toml", |t| t);
    assert_ne!(s.strategy, "range_space");
    assert!(
        s.strategy_reason.contains("a ratio of 1.0e12"),
        "{}",
        s.strategy_reason
    );
    let forced = summary("tests/extreme_weights.toml", |t| {
        t.replace("[solver]", "[solver]\nordering = \"range_space\"")
    });
    assert_eq!(forced.strategy, "range_space");
    assert_eq!(forced.strategy_reason, "the spec's `ordering`");
}

/// Soft rows: the active-set finish ends most solves (it holds the slacks
/// at 0 first), so the estimates count its factorisations; without any row
/// they count interior-point iterations. `check` says which model applied.
#[test]
fn soft_rows_are_estimated_by_the_finish_and_no_rows_by_iterations() {
    let s = summary("panda_pvi_soft.toml", |t| t);
    assert!(
        s.strategy_reason.contains("2 factorisations"),
        "{}",
        s.strategy_reason
    );
    let free = summary("di2d.toml", |t| t.replace("state_rows = 1", ""));
    assert!(
        free.strategy_reason.contains("interior-point iterations"),
        "{}",
        free.strategy_reason
    );
}

/// The range-space order is linear in the horizon: every stage added to the
/// Panda family adds the same factorisation flops per step (792 at the time
/// of writing) and the same nonzeros of L, whatever the active set, since
/// the pattern does not depend on it.
#[test]
fn the_range_space_factorisation_grows_by_a_fixed_cost_per_stage() {
    let (a, b, c) = (
        panda_range_space(10),
        panda_range_space(20),
        panda_range_space(40),
    );
    assert_eq!(
        (b.flops_factor_per_iteration - a.flops_factor_per_iteration) * 2,
        c.flops_factor_per_iteration - b.flops_factor_per_iteration,
        "{} / {} / {}",
        a.flops_factor_per_iteration,
        b.flops_factor_per_iteration,
        c.flops_factor_per_iteration
    );
    assert_eq!(
        (b.factor_nonzeros - a.factor_nonzeros) * 2,
        c.factor_nonzeros - b.factor_nonzeros
    );
}

/// Value numbering: on the Panda's time-invariant spec every interior
/// stage's static columns repeat one stage's values, so the once-per-solve
/// part of the factorisation costs the same at every horizon and the stored
/// factor grows by the dynamic part's fixed count per stage. On a
/// time-varying spec (each stage its own Phi and Gamma) nothing repeats
/// and the once-per-solve part grows with the horizon.
#[test]
fn repeated_stages_are_factorised_once_per_solve() {
    let (a, b, c) = (
        panda_range_space(10),
        panda_range_space(20),
        panda_range_space(40),
    );
    assert_eq!(a.flops_setup, b.flops_setup);
    assert_eq!(b.flops_setup, c.flops_setup);
    assert_eq!(
        (b.factor_stored - a.factor_stored) * 2,
        c.factor_stored - b.factor_stored
    );
    // far fewer slots than entries: the static columns' repeats share slots
    assert!(c.factor_stored * 3 < c.factor_nonzeros * 2, "{c}");
    let varying = |horizon: usize| {
        summary("tests/time_varying_affine.toml", |t| {
            let n = t
                .lines()
                .find_map(|l| l.strip_prefix("horizon = "))
                .expect("a horizon")
                .to_string();
            t.replace(&format!("horizon = {n}"), &format!("horizon = {horizon}"))
        })
    };
    assert!(varying(10).flops_setup < varying(20).flops_setup);
}

/// Held rows are factorised with W = 0 where every row is pivoted after its
/// variables (the range-space order), and with a small W where a row comes
/// first (the stage-wise order puts the input-bound rows of u_{j-1} before
/// u_{j-1}). bounded_rows has both kinds of row.
#[test]
fn held_rows_are_exact_where_rows_follow_their_variables() {
    let source = |ordering: &str| {
        let path = format!(
            "{}/../generated/specs/tests/bounded_rows.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path)
            .expect("spec")
            .replace("[solver]", &format!("[solver]\nordering = \"{ordering}\""));
        let problem = pvi_codegen::parse_spec(&text, &path).expect("valid spec");
        pvi_codegen::generate(&problem).source
    };
    assert!(source("range_space").contains("const HELD_ROW_WEIGHT: f64 = 0.0;"));
    assert!(source("stagewise").contains("const HELD_ROW_WEIGHT: f64 = 1e-8;"));
}
