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
