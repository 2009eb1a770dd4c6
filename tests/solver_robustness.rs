//! The generated Panda solver under hostile parameters: NaN and infinities,
//! huge and tiny magnitudes, singular and unstable Phi, zero Gamma,
//! contradictory rows. Never a panic, never a non-finite number in a Solved
//! solution, and InvalidInput exactly when a parameter is not finite.

use pvi_codegen::verify::Rng;
use pvi_generated::panda_pvi::{Params, Solver, Status, N, NX};

fn hostile(rng: &mut Rng) -> f64 {
    match rng.below(12) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => 1e300 * (rng.uniform() - 0.5),
        4 => 1e-300 * (rng.uniform() - 0.5),
        5 => 0.0,
        6 => 1e8 * (rng.uniform() - 0.5),
        _ => rng.normal(),
    }
}

fn params(rng: &mut Rng) -> Params {
    let mut p = Params::default();
    let wild = rng.uniform() < 0.3;
    let value = |rng: &mut Rng, base: f64| {
        if wild && rng.uniform() < 0.05 {
            hostile(rng)
        } else {
            base
        }
    };
    let kind = rng.below(4);
    for r in 0..NX {
        for c in 0..NX {
            // 0: stable, 1: singular (zero), 2: unstable, 3: random
            let random = rng.normal();
            let base = match kind {
                0 => {
                    if r == c {
                        0.9
                    } else {
                        0.0
                    }
                }
                1 => 0.0,
                2 => {
                    if r == c {
                        3.0
                    } else {
                        0.5
                    }
                }
                _ => random,
            };
            p.phi[r][c] = value(rng, base);
        }
        for c in 0..3 {
            let base = if rng.uniform() < 0.2 {
                0.0
            } else {
                0.1 * rng.normal()
            };
            p.gamma[r][c] = value(rng, base);
        }
        let base = rng.normal();
        p.x0[r] = value(rng, base);
        let base = rng.normal();
        p.a[0][r] = value(rng, base);
    }
    for j in 0..N {
        for i in 0..NX {
            let base = rng.normal();
            p.x_ref[j][i] = value(rng, base);
        }
        for i in 0..3 {
            let base = rng.normal();
            p.u_ref[j][i] = value(rng, base);
        }
        // Contradictory rows now and then: b far below anything reachable.
        let base = if rng.uniform() < 0.1 {
            -1e6
        } else {
            rng.normal()
        };
        p.b[j][0] = value(rng, base);
    }
    p
}

fn finite(p: &Params) -> bool {
    p.phi
        .iter()
        .flatten()
        .chain(p.gamma.iter().flatten())
        .chain(&p.x0)
        .chain(p.x_ref.iter().flatten())
        .chain(p.u_ref.iter().flatten())
        .chain(p.a.iter().flatten())
        .chain(p.b.iter().flatten())
        .all(|v| v.is_finite())
}

#[test]
fn hostile_parameters_give_a_status_never_a_panic_or_a_nan() {
    let mut rng = Rng::new(2026);
    let mut solver = Solver::new();
    let mut counts = std::collections::BTreeMap::new();
    let cases = 20_000;
    for _ in 0..cases {
        let p = params(&mut rng);
        let sol = solver.solve(&p);
        *counts.entry(format!("{:?}", sol.info.status)).or_insert(0) += 1;
        assert_eq!(
            sol.info.status == Status::InvalidInput,
            !finite(&p),
            "InvalidInput exactly for non-finite parameters"
        );
        if sol.info.status == Status::Solved {
            let values = sol
                .u
                .iter()
                .flatten()
                .chain(sol.x.iter().flatten())
                .chain(sol.y.iter().flatten());
            assert!(
                values.chain([&sol.objective]).all(|v| v.is_finite()),
                "non-finite value in a Solved solution"
            );
            assert!(
                sol.y.iter().flatten().all(|&y| y >= 0.0),
                "negative multiplier"
            );
        }
        assert!(sol.info.iterations <= pvi_generated::panda_pvi::MAX_ITERATIONS);
    }
    println!("{cases} hostile cases: {counts:?}");
}

mod fuzzed {
    //! `pvi-codegen fuzz`'s cases (`pvi_codegen::verify::fuzz`) in process,
    //! through every project solver and the test families with bounds,
    //! soft rows, per-stage data and rate rows: no panic, no NaN in a
    //! Solved solution, InvalidInput exactly for non-finite parameters,
    //! every kind of spoiling exercised.
    use pvi_codegen::verify::fuzz::{run, KINDS};
    use pvi_codegen::verify::GeneratedSolver;

    pvi_codegen::adapt_solver!(PandaPvi, pvi_generated::panda_pvi);
    pvi_codegen::adapt_solver!(PandaPviRate4Soft, pvi_generated::panda_pvi_rate4_soft);
    pvi_codegen::adapt_solver!(OneStep, pvi_generated::panda_one_step);
    pvi_codegen::adapt_solver!(Di2d, pvi_generated::di2d);
    pvi_codegen::adapt_solver!(Bounded, pvi_generated::test_specs::per_stage_bounded);
    pvi_codegen::adapt_solver!(Affine, pvi_generated::test_specs::time_varying_affine);
    pvi_codegen::adapt_solver!(Rate, pvi_generated::test_specs::rate_rows);

    fn fuzz(spec: &str, solver: &mut dyn GeneratedSolver) {
        let path = format!("{}/generated/specs/{spec}", env!("CARGO_MANIFEST_DIR"));
        let p = pvi_codegen::load(&path).expect("spec");
        let report = run(&p, solver, 4_000, 7, &mut |_, _| {});
        println!("{report}");
        assert!(report.passed(), "{report}");
        for kind in KINDS {
            assert!(
                report.kinds.get(kind).is_some_and(|k| k.cases > 100),
                "{kind}: {report}"
            );
        }
        let invalid = report
            .total
            .statuses
            .get("invalid_input")
            .copied()
            .unwrap_or(0);
        assert!(invalid >= report.kinds["non_finite"].cases, "{report}");
    }

    #[test]
    fn hostile_cases_through_every_kind_of_family() {
        fuzz("panda_pvi.toml", &mut PandaPvi::new());
        fuzz("panda_pvi_rate4_soft.toml", &mut PandaPviRate4Soft::new());
        fuzz("panda_one_step.toml", &mut OneStep::new());
        fuzz("di2d.toml", &mut Di2d::new());
        fuzz("tests/per_stage_bounded.toml", &mut Bounded::new());
        fuzz("tests/time_varying_affine.toml", &mut Affine::new());
        fuzz("tests/rate_rows.toml", &mut Rate::new());
    }
}
