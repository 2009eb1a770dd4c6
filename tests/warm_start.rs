//! Warm start and runtime settings (contract 1.4) on the project's solvers:
//! on closed-loop sequences, `solve_warm` ends each QP with the status of a
//! cold `solve` and the same answer to the equivalence bars; a setting out
//! of range is refused and leaves the solver's settings as they were.

use pvi_codegen::verify::{self, Bars};

/// Sequences and steps per family: enough for the active set to move
/// through the stages (the shift) and to leave them (the fallback).
const SEQUENCES: usize = 40;
const STEPS: usize = 25;

fn check_warm(
    spec: &str,
    cold: &mut dyn verify::GeneratedSolver,
    warm: &mut dyn verify::GeneratedSolver,
) {
    let path = format!("{}/generated/specs/{spec}", env!("CARGO_MANIFEST_DIR"));
    let problem = pvi_codegen::load(&path).expect("the project's specs are valid");
    let report = verify::warm_start_check(&problem, cold, warm, SEQUENCES, STEPS, 2026);
    println!("{spec}: {report}");
    assert_eq!(report.status_changes, 0, "{spec}: {report}");
    assert!(
        report.agrees(&Bars::for_family(&problem)),
        "{spec}: {report}"
    );
    // the sequences exercise the warm guess, not only the cold fallback
    assert!(report.guessed * 4 >= report.steps, "{spec}: {report}");
}

macro_rules! warm_test {
    ($test:ident, $($module:ident)::+, $spec:literal) => {
        #[test]
        fn $test() {
            pvi_codegen::adapt_solver!(Adapter, pvi_generated::$($module)::+);
            check_warm($spec, &mut Adapter::new(), &mut Adapter::new());
        }
    };
}

warm_test!(warm_panda_pvi, panda_pvi, "panda_pvi.toml");
warm_test!(warm_panda_pvi_rate, panda_pvi_rate, "panda_pvi_rate.toml");
warm_test!(
    warm_panda_pvi_rate4,
    panda_pvi_rate4,
    "panda_pvi_rate4.toml"
);
warm_test!(warm_di2d, di2d, "di2d.toml");
warm_test!(
    warm_panda_pvi_rate_n20,
    panda_pvi_rate_n20,
    "panda_pvi_rate_n20.toml"
);
// soft rows: the finish guesses the slacks' sides too (sigma >= 0 held or not)
warm_test!(warm_panda_pvi_soft, panda_pvi_soft, "panda_pvi_soft.toml");
// the campaign's soft fallback with four rows: exact penalty, multipliers of 1e5
warm_test!(
    warm_panda_pvi_rate4_soft,
    panda_pvi_rate4_soft,
    "panda_pvi_rate4_soft.toml"
);
warm_test!(
    warm_soft_rows,
    test_specs::soft_rows,
    "tests/soft_rows.toml"
);
warm_test!(
    warm_bounded_rows,
    test_specs::bounded_rows,
    "tests/bounded_rows.toml"
);
warm_test!(warm_box_only, test_specs::box_only, "tests/box_only.toml");
warm_test!(
    warm_time_varying_affine,
    test_specs::time_varying_affine,
    "tests/time_varying_affine.toml"
);
warm_test!(
    warm_per_stage_bounded,
    test_specs::per_stage_bounded,
    "tests/per_stage_bounded.toml"
);
warm_test!(
    warm_rate_rows,
    test_specs::rate_rows,
    "tests/rate_rows.toml"
);

mod settings {
    use pvi_codegen::verify::{self, Activity, GeneratedSolver};
    use pvi_generated::panda_pvi_rate::{self as m, Settings, SettingsError, Solver};

    pvi_codegen::adapt_solver!(Adapter, pvi_generated::panda_pvi_rate);

    #[test]
    fn defaults_are_the_specs() {
        let solver = Solver::new();
        assert_eq!(solver.settings(), Settings::DEFAULT);
        assert_eq!(Settings::default().max_iterations, m::MAX_ITERATIONS);
        assert_eq!(Settings::default().tolerance, m::TOLERANCE);
    }

    #[test]
    fn out_of_range_is_refused_and_changes_nothing() {
        let mut solver = Solver::new();
        let good = Settings {
            max_iterations: 50,
            tolerance: 1e-7,
        };
        solver.set_settings(good).expect("in range");
        let refused = [
            (
                Settings {
                    max_iterations: 0,
                    ..good
                },
                SettingsError::MaxIterations(0),
            ),
            (
                Settings {
                    max_iterations: 1001,
                    ..good
                },
                SettingsError::MaxIterations(1001),
            ),
            (
                Settings {
                    tolerance: 0.0,
                    ..good
                },
                SettingsError::Tolerance(0.0),
            ),
            (
                Settings {
                    tolerance: 1.0,
                    ..good
                },
                SettingsError::Tolerance(1.0),
            ),
            (
                Settings {
                    tolerance: -1e-9,
                    ..good
                },
                SettingsError::Tolerance(-1e-9),
            ),
            (
                Settings {
                    tolerance: f64::INFINITY,
                    ..good
                },
                SettingsError::Tolerance(f64::INFINITY),
            ),
        ];
        for (settings, error) in refused {
            assert_eq!(solver.set_settings(settings), Err(error));
            assert_eq!(solver.settings(), good, "a refused setting left its mark");
        }
        let nan = Settings {
            tolerance: f64::NAN,
            ..good
        };
        assert!(matches!(solver.set_settings(nan), Err(SettingsError::Tolerance(t)) if t.is_nan()));
        assert!(Solver::with_settings(Settings {
            max_iterations: 0,
            ..good
        })
        .is_err());
        let message = SettingsError::MaxIterations(0).to_string();
        assert_eq!(
            message,
            "max_iterations must be between 1 and 1000, found 0"
        );
    }

    /// The settings reach the solve: instances that take interior-point
    /// steps at the defaults stop at a bound of 1 with MaxIterations, and a
    /// looser tolerance never takes more steps than the default one.
    #[test]
    fn the_settings_reach_the_solve() {
        let path = format!(
            "{}/generated/specs/panda_pvi_rate.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let problem = pvi_codegen::load(&path).expect("valid spec");
        let (mut default, mut bounded, mut loose) =
            (Adapter::new(), Adapter::new(), Adapter::new());
        bounded
            .solver()
            .set_settings(Settings {
                max_iterations: 1,
                ..Settings::DEFAULT
            })
            .unwrap();
        loose
            .solver()
            .set_settings(Settings {
                tolerance: 1e-5,
                ..Settings::DEFAULT
            })
            .unwrap();
        let mut stepped = 0;
        for i in 0..200 {
            let inst = verify::random_instance(&problem, 7_000 + i, Activity::All);
            let d = default.solve_instance(&inst);
            let b = bounded.solve_instance(&inst);
            let l = loose.solve_instance(&inst);
            assert!(b.iterations <= 1);
            if d.status == Some(verify::Status::Solved) && d.iterations > 1 {
                stepped += 1;
                assert_eq!(
                    b.status,
                    Some(verify::Status::MaxIterations),
                    "instance {i}"
                );
                assert!(
                    l.iterations <= d.iterations,
                    "instance {i}: {} > {}",
                    l.iterations,
                    d.iterations
                );
            }
        }
        assert!(
            stepped >= 10,
            "only {stepped} instances took interior-point steps"
        );
    }
}
