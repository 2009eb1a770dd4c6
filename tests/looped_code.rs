//! `code = "looped"` against `code = "unrolled"` on the same spec: rolling
//! the stages into loops must not change a single bit of any answer (same
//! operations in the same order), and must shorten the file.

use pvi_codegen::verify;

pvi_codegen::adapt_solver!(Looped, pvi_generated::test_specs::looped_stagewise);
pvi_codegen::adapt_solver!(Unrolled, pvi_generated::test_specs::unrolled_stagewise);

fn spec(name: &str) -> pvi_codegen::Problem {
    let path = format!(
        "{}/generated/specs/tests/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    pvi_codegen::load(&path).expect("the project's specs are valid")
}

fn bits(v: &[Vec<f64>]) -> Vec<u64> {
    v.iter().flatten().map(|x| x.to_bits()).collect()
}

#[test]
fn looped_and_unrolled_solvers_agree_bit_for_bit() {
    let problem = spec("looped_stagewise.toml");
    let (mut looped, mut unrolled) = (Looped::new(), Unrolled::new());
    let mut statuses = std::collections::BTreeMap::new();
    let mut iterated = 0;
    for i in 0..400 {
        // inactive, active, all-active, infeasible and non-finite instances in turn
        let activity = verify::activity_for(&problem, i);
        let inst = verify::random_instance(&problem, 77_000 + i as u64, activity);
        let (a, b) = (
            verify::GeneratedSolver::solve_instance(&mut looped, &inst),
            verify::GeneratedSolver::solve_instance(&mut unrolled, &inst),
        );
        assert_eq!(a.status, b.status, "instance {i}");
        assert_eq!(a.iterations, b.iterations, "instance {i}");
        assert_eq!(a.objective.to_bits(), b.objective.to_bits(), "instance {i}");
        assert_eq!(bits(&a.u), bits(&b.u), "instance {i}: u");
        assert_eq!(bits(&a.x), bits(&b.x), "instance {i}: x");
        assert_eq!(bits(&a.y), bits(&b.y), "instance {i}: y");
        // InvalidInput exactly on the non-finite instances
        assert_eq!(
            a.status == Some(verify::Status::InvalidInput),
            activity == verify::Activity::NonFinite,
            "instance {i}: {:?} for {activity:?}",
            a.status
        );
        iterated += usize::from(a.iterations > 1);
        *statuses.entry(format!("{:?}", a.status)).or_insert(0) += 1;
    }
    println!("statuses: {statuses:?}, {iterated} solves past the finish");
    // the comparison covers every ending and the interior point's loops
    for status in ["Some(Solved)", "Some(Infeasible)", "Some(InvalidInput)"] {
        assert!(statuses.contains_key(status), "no {status}: {statuses:?}");
    }
    assert!(iterated >= 10, "{iterated} solves iterated: {statuses:?}");
}

/// The Schur strategy's looped code: H's factor and its solves (the code
/// every solve runs) roll into loops over the stages; the inequality rows'
/// coupling, triangular in the stages, stays unrolled. Measured: 8005 lines
/// against 10762 unrolled (Panda family, N = 10).
#[test]
fn schur_looped_code_rolls_the_h_block() {
    let looped = pvi_codegen::generate(&spec("looped_schur.toml"));
    let mut unrolled_problem = spec("looped_schur.toml");
    unrolled_problem.settings.code = pvi_codegen::CodeChoice::Unrolled;
    let unrolled = pvi_codegen::generate(&unrolled_problem);
    let (l, u) = (
        looped.source.lines().count(),
        unrolled.source.lines().count(),
    );
    println!("looped {l} lines, unrolled {u} lines");
    let body = |name: &str| {
        let start = looped.source.find(&format!("fn {name}(")).expect(name);
        let end = looped.source[start + 3..]
            .find("\n        fn ")
            .map_or(looped.source.len(), |e| start + 3 + e);
        looped.source[start..end].to_owned()
    };
    for kernel in ["factor_leading", "h_solve"] {
        assert!(
            body(kernel).contains("for rep in 0.."),
            "{kernel} did not roll"
        );
    }
    assert!(l < u, "looped {l} lines against unrolled {u}");
    assert_eq!(looped.summary.strategy, "schur");
}

#[test]
fn looped_code_is_shorter_and_has_loops() {
    let looped = pvi_codegen::generate(&spec("looped_stagewise.toml"));
    let unrolled = pvi_codegen::generate(&spec("unrolled_stagewise.toml"));
    let (l, u) = (
        looped.source.lines().count(),
        unrolled.source.lines().count(),
    );
    println!("looped {l} lines, unrolled {u} lines");
    assert!(looped.source.contains("for rep in 0.."));
    assert!(!unrolled.source.contains("for rep in 0.."));
    assert!(2 * l < u, "looped {l} lines against unrolled {u}");
    assert_eq!(looped.summary.code, "looped");
    assert_eq!(unrolled.summary.code, "unrolled");
}

/// `code = "auto"` with the Schur strategy: unrolled while the once-per-solve
/// factorisation is small, looped past `AUTO_SCHUR_LOOP_FLOPS` (the Panda
/// family, N = 10: 17,332 flops), whatever the file's length. With the
/// range-space order, which the Panda's own spec takes, looped at any
/// horizon.
#[test]
fn auto_rolls_the_schur_strategy_past_the_instruction_cache() {
    let path = format!(
        "{}/generated/specs/panda_pvi.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).expect("the Panda spec");
    let at = |horizon: usize, ordering: &str| {
        let spec = text
            .replace("horizon = 10", &format!("horizon = {horizon}"))
            .replace("[solver]", &format!("[solver]\nordering = \"{ordering}\""));
        let problem = pvi_codegen::parse_spec(&spec, "panda_pvi.toml").expect("valid");
        assert_eq!(problem.settings.code, pvi_codegen::CodeChoice::Auto);
        pvi_codegen::generate(&problem).summary
    };
    let (short, long) = (at(5, "schur"), at(10, "schur"));
    assert_eq!((short.strategy, long.strategy), ("schur", "schur"));
    assert!(
        short.flops_setup < long.flops_setup,
        "{} against {}",
        short.flops_setup,
        long.flops_setup
    );
    assert_eq!(short.code, "unrolled", "N = 5");
    assert!(
        long.code.starts_with("looped (auto"),
        "N = 10: {}",
        long.code
    );
    for horizon in [5, 10] {
        let own = at(horizon, "auto");
        assert_eq!(own.strategy, "range_space", "N = {horizon}");
        assert!(
            own.code.starts_with("looped (auto"),
            "N = {horizon}: {}",
            own.code
        );
    }
}
