//! The generated solvers against Clarabel on seeded random instances
//! (pvi_codegen::verify holds the instance generator and the comparison).

use pvi_codegen::verify::{self, Bars};

const INSTANCES: usize = 1000;

/// Bars of the stress families (the tests/ specs: random dynamics,
/// multipliers up to about 1e9, input bounds and rows binding together):
/// the worst differences measured on these seeds (docs/verification.md)
/// with about 3 times headroom. The project's own specs keep the default bars.
const STRESS_BARS: Bars = Bars {
    objective: 1e-6,
    solution: 1e-5,
    multiplier: 1e-3,
};

/// The project's spec `spec` (under generated/specs/) and `solver`'s report
/// against Clarabel on INSTANCES seeded instances.
fn family_report(
    spec: &str,
    solver: &mut dyn verify::GeneratedSolver,
    seed: u64,
) -> (pvi_codegen::Problem, verify::Report) {
    let path = format!("{}/generated/specs/{spec}", env!("CARGO_MANIFEST_DIR"));
    let problem = pvi_codegen::load(&path).expect("the project's specs are valid");
    // box_only is the common MPC family, not a stress family: default bars
    let stress = spec.starts_with("tests/") && spec != "tests/box_only.toml";
    let bars = if stress {
        STRESS_BARS
    } else {
        Bars::for_family(&problem)
    };
    let report = verify::run(&problem, solver, INSTANCES, seed, &bars);
    println!("{spec}:\n{report}");
    (problem, report)
}

fn check_family(spec: &str, solver: &mut dyn verify::GeneratedSolver, seed: u64) {
    let (problem, report) = family_report(spec, solver, seed);
    assert_eq!(report.instances, INSTANCES);
    assert!(report.max_iterations_solved <= problem.settings.max_iterations);
    // no stall, no inconclusive reference, no wrong answer: every instance agrees
    assert!(report.all_agree(), "{spec}: disagreements\n{report}");
    assert_covers(&problem, &report);
}

/// The suite's own coverage, as `verify` reports it: where the family has
/// rows, input bounds or infeasible instances, the instances exercise them.
fn assert_covers(problem: &pvi_codegen::Problem, report: &verify::Report) {
    let c = &report.coverage;
    let share = |part: usize, whole: usize| part as f64 / whole.max(1) as f64;
    assert!(share(c.feasible, c.instances) >= 0.6, "{report}");
    if problem.state_rows > 0 {
        assert!(share(c.with_rows, c.feasible) >= 0.4, "rows: {report}");
    }
    if problem.input_bounds.is_some() {
        assert!(share(c.with_bounds, c.feasible) >= 0.3, "bounds: {report}");
    }
    if problem.input_rate.is_some() {
        assert!(share(c.with_rate, c.feasible) >= 0.3, "rate rows: {report}");
    }
    if verify::can_be_infeasible(problem) {
        assert!(
            share(c.infeasible, c.instances) >= 0.05,
            "infeasible: {report}"
        );
    }
    assert!(share(c.non_finite, c.instances) >= 0.05, "{report}");
    assert!(
        c.iterations.iter().any(|&k| k > 0),
        "no iteration: {report}"
    );
}

macro_rules! equivalence_test {
    ($test:ident, $adapter:ident, $($module:ident)::+, $spec:literal, $seed:literal) => {
        #[test]
        fn $test() {
            pvi_codegen::adapt_solver!($adapter, $($module)::+);
            check_family($spec, &mut $adapter::new(), $seed);
        }
    };
}

equivalence_test!(
    panda_pvi,
    PandaPvi,
    pvi_generated::panda_pvi,
    "panda_pvi.toml",
    1000
);
equivalence_test!(
    panda_one_step,
    PandaOneStep,
    pvi_generated::panda_one_step,
    "panda_one_step.toml",
    2000
);
equivalence_test!(di2d, Di2d, pvi_generated::di2d, "di2d.toml", 3000);
equivalence_test!(
    bounded_rows,
    BoundedRows,
    pvi_generated::test_specs::bounded_rows,
    "tests/bounded_rows.toml",
    4000
);
equivalence_test!(
    full_weights_terminal,
    FullWeightsTerminal,
    pvi_generated::test_specs::full_weights_terminal,
    "tests/full_weights_terminal.toml",
    5000
);
equivalence_test!(
    time_varying_affine,
    TimeVaryingAffine,
    pvi_generated::test_specs::time_varying_affine,
    "tests/time_varying_affine.toml",
    6000
);
equivalence_test!(
    per_stage_bounded,
    PerStageBounded,
    pvi_generated::test_specs::per_stage_bounded,
    "tests/per_stage_bounded.toml",
    7000
);
equivalence_test!(
    soft_rows,
    SoftRows,
    pvi_generated::test_specs::soft_rows,
    "tests/soft_rows.toml",
    8000
);
equivalence_test!(
    looped_stagewise,
    LoopedStagewise,
    pvi_generated::test_specs::looped_stagewise,
    "tests/looped_stagewise.toml",
    10000
);
equivalence_test!(
    box_only,
    BoxOnly,
    pvi_generated::test_specs::box_only,
    "tests/box_only.toml",
    12000
);
equivalence_test!(
    looped_schur,
    LoopedSchur,
    pvi_generated::test_specs::looped_schur,
    "tests/looped_schur.toml",
    11000
);
equivalence_test!(
    rate_rows,
    RateRows,
    pvi_generated::test_specs::rate_rows,
    "tests/rate_rows.toml",
    13000
);
equivalence_test!(
    rate_only,
    RateOnly,
    pvi_generated::test_specs::rate_only,
    "tests/rate_only.toml",
    14000
);
equivalence_test!(
    panda_pvi_soft,
    PandaPviSoft,
    pvi_generated::panda_pvi_soft,
    "panda_pvi_soft.toml",
    9000
);

/// The active-set finish ends nearly every Panda solve in one step: the rows
/// the unconstrained optimum violates, corrected by active-set steps in the
/// multipliers' space. A regression there shows here (as an iteration count,
/// not a time) before it shows in the bench. Measured: all 900 solved
/// instances take 0 or 1 step (898 with 3 steps in the multipliers' space,
/// the other two took 2).
#[test]
fn panda_solves_end_in_the_active_set_finish() {
    pvi_codegen::adapt_solver!(PandaFinish, pvi_generated::panda_pvi);
    let (_, report) = family_report("panda_pvi.toml", &mut PandaFinish::new(), 1000);
    assert!(report.all_agree(), "{report}");
    let h = &report.iteration_histogram;
    let (solved, in_one) = (h.total(), h.count(0) + h.count(1));
    assert!(
        in_one as f64 >= 0.95 * solved as f64,
        "{in_one} of {solved} in at most one step\n{report}"
    );
    assert!(report.max_iterations_solved <= 6, "{report}");
}

/// The full path's finish (`full_finish`) on bounded_rows (input bounds and
/// three rows per stage): a regression there shows as iteration counts.
/// Measured on these 1000 seeded instances, where input bounds bind in half
/// of the feasible ones: of the 799 solved, 150 take no step and 266 end in
/// the finish (1 step) of the 649 constrained; the rest take 7-17
/// interior-point iterations, then the finish's polish.
#[test]
fn bounded_rows_solves_end_in_the_full_path_finish() {
    pvi_codegen::adapt_solver!(BoundedFinish, pvi_generated::test_specs::bounded_rows);
    let (_, report) = family_report("tests/bounded_rows.toml", &mut BoundedFinish::new(), 1);
    assert!(report.all_agree(), "{report}");
    let h = &report.iteration_histogram;
    let (in_finish, constrained) = (h.count(1), h.total() - h.count(0));
    assert!(
        100 * in_finish >= 35 * constrained,
        "{in_finish} of {constrained} constrained solves in the finish\n{report}"
    );
}

/// Multipliers of 1e9: instance 303 of the full_weights_terminal family
/// (seed 5303, rows cut at some stages). Its dual residual sits at the
/// rounding of G'lam (about 2 eps |lam|, 5e-9 to 2e-8) against a tolerance
/// of 7.6e-10, so before the test's rounding floor (ROUNDING_FLOOR in the
/// generated code) it polished for 48 steps and ended MaxIterations, with
/// the right answer. It must end Solved and agree with Clarabel at the
/// family's bars (it now ends in the active-set finish, in 1 step, with
/// the objective 1.6e-9 from Clarabel's).
#[test]
fn huge_multipliers_end_solved_at_the_rounding_floor() {
    use verify::GeneratedSolver;
    pvi_codegen::adapt_solver!(
        HugeMultipliers,
        pvi_generated::test_specs::full_weights_terminal
    );
    let path = format!(
        "{}/generated/specs/tests/full_weights_terminal.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let problem = pvi_codegen::load(&path).expect("the project's specs are valid");
    let activity = verify::activity_for(&problem, 303);
    let instance = verify::random_instance(&problem, 5000 + 303, activity);
    let reference = verify::reference_solve(&problem, &instance);
    let largest = reference
        .y
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(largest > 1e8, "the stress case: multipliers of {largest:e}");
    let ours = HugeMultipliers::new().solve_instance(&instance);
    assert_eq!(
        ours.status,
        Some(verify::Status::Solved),
        "{} iterations",
        ours.iterations
    );
    let comparison = verify::compare(
        &problem,
        &instance,
        activity,
        &ours,
        Some(&reference),
        &Bars::default(),
    );
    assert!(comparison.disagreement.is_none(), "{comparison:?}");
}
